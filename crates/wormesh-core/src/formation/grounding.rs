//! The grounding points P1..P6 of Fig. 7 and the distances a, b, c of Eqs. 5-9.

use super::{Direction, Formation};

/// Which end of a chain a grounding point is at.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ChainEnd {
    /// Near the chain's first JM, at y = -b ("left", V_L; P1, P3, P5).
    First,
    /// Near the chain's last JM, at y = +a ("right", V_R; P2, P4, P6).
    Last,
}

/// A grounding point of Fig. 7: an end CM of an active chain.
#[derive(Debug, Clone, PartialEq)]
pub struct GroundPoint {
    /// `P1`, `P2`, ...: odd at first ends, even at last ends, chains in order F, M, B.
    pub name: String,
    /// Index into [`Formation::chains`].
    pub chain: usize,
    /// Which end.
    pub end: ChainEnd,
    /// The CM index.
    pub cell: usize,
    /// Position in the gait frame relative to the centre of mass, m.
    pub position: [f64; 2],
}

/// Grounding points and the distances of Fig. 7 for one active direction.
#[derive(Debug, Clone, PartialEq)]
pub struct GroundingPoints {
    /// The points, two per chain, chains ordered by decreasing x (F, M, B).
    pub points: Vec<GroundPoint>,
    /// Mean distance along y from the centre of mass to the last ends, m.
    pub a: f64,
    /// Mean distance along y from the centre of mass to the first ends, m.
    pub b: f64,
    /// Half the spread of the chains along x, m (x = +c, 0, -c for F, M, B).
    pub c: f64,
    /// Chain indices ordered by decreasing x (F, M, B for three chains).
    pub chain_order: Vec<usize>,
}

impl GroundingPoints {
    /// The grounding points of the chains along `d` of formation `f`.
    pub fn of(f: &Formation, d: Direction) -> Self {
        let pos = |cell: usize| d.gait_from_body(f.flat_position(cell));
        let mut order: Vec<(f64, usize)> = f
            .chains()
            .iter()
            .enumerate()
            .filter(|(_, ch)| ch.direction == d)
            .map(|(n, ch)| (pos(ch.cells[0])[0], n))
            .collect();
        order.sort_by(|p, q| q.0.total_cmp(&p.0).then(p.1.cmp(&q.1)));
        let mut points = Vec::new();
        let (mut a, mut b) = (0.0, 0.0);
        for (k, &(_, n)) in order.iter().enumerate() {
            let chain = &f.chains()[n];
            let first = chain.cells[0];
            let last = *chain.cells.last().expect("a chain has CMs");
            b += -pos(first)[1];
            a += pos(last)[1];
            points.push(GroundPoint {
                name: format!("P{}", 2 * k + 1),
                chain: n,
                end: ChainEnd::First,
                cell: first,
                position: pos(first),
            });
            points.push(GroundPoint {
                name: format!("P{}", 2 * k + 2),
                chain: n,
                end: ChainEnd::Last,
                cell: last,
                position: pos(last),
            });
        }
        let count = order.len().max(1) as f64;
        let (xmax, xmin) = order.iter().fold((f64::MIN, f64::MAX), |(hi, lo), p| {
            (hi.max(p.0), lo.min(p.0))
        });
        let c = if order.is_empty() {
            0.0
        } else {
            0.5 * (xmax - xmin)
        };
        Self {
            points,
            a: a / count,
            b: b / count,
            c,
            chain_order: order.into_iter().map(|p| p.1).collect(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn imc_grounding_distances_are_one_spacing() {
        let f = Formation::imc();
        let s = f.morphology.spacing();
        for d in [Direction::X, Direction::Y] {
            let g = f.grounding(d);
            assert_eq!(g.points.len(), 6);
            for v in [g.a, g.b, g.c] {
                assert!((v - s).abs() < 1e-12, "{v}");
            }
            assert_eq!(g.points[0].name, "P1");
            assert_eq!(g.points[0].end, ChainEnd::First);
            assert!(
                (g.points[0].position[0] - s).abs() < 1e-12,
                "F chain at x = +c"
            );
            assert!((g.points[1].position[1] - s).abs() < 1e-12, "P2 at y = +a");
        }
    }
}
