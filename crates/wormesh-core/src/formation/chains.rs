//! Kinematic chains and JM names (docs/model.md, "1. The robot", Table 1, Tables 2-4).

use super::Cell;
use std::collections::BTreeMap;

/// The two directions of the grid.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Direction {
    /// Along X_b: rows M_i1 - M_i2 - ..., JMs `Mjx k`.
    X,
    /// Along Y_b: columns M_1j - M_2j - ..., JMs `Mjy k`.
    Y,
}

impl Direction {
    /// The other direction.
    pub fn other(self) -> Self {
        match self {
            Self::X => Self::Y,
            Self::Y => Self::X,
        }
    }

    /// The unit vector along this direction in the body frame.
    pub fn unit(self) -> [f64; 3] {
        match self {
            Self::X => [1.0, 0.0, 0.0],
            Self::Y => [0.0, 1.0, 0.0],
        }
    }

    /// z x [`Self::unit`]: the in-plane unit vector a quarter turn counter-clockwise
    /// (a JM's local y axis).
    pub fn side(self) -> [f64; 3] {
        match self {
            Self::X => [0.0, 1.0, 0.0],
            Self::Y => [-1.0, 0.0, 0.0],
        }
    }

    /// `x` or `y`, as in `Mjx`, `PX`.
    pub fn letter(self) -> char {
        match self {
            Self::X => 'x',
            Self::Y => 'y',
        }
    }
}

/// What a JM hinge is (docs/model.md, "1. The robot").
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HingeKind {
    /// The passive spring-loaded roll hinge next to a CM (T_1, T_2).
    Roll,
    /// The yaw axis of a universal joint.
    Yaw,
    /// The pitch axis of a universal joint.
    Pitch,
}

/// One hinge of a JM end, as the joint-level models (the rapier engine, the MJCF export)
/// build it.
#[derive(Debug, Clone, PartialEq)]
pub struct EndHinge {
    /// Joint name (Table 1: `PY_k1`, `YY_k1`, `RY_k1`, ...).
    pub name: String,
    /// Roll, yaw or pitch.
    pub kind: HingeKind,
    /// Axis in the body frame of the flat mesh; a positive angle follows the gait's sign
    /// convention (positive pitch raises the higher-index CM, positive yaw turns towards
    /// gait +x).
    pub axis: [f64; 3],
}

/// A joint module between two neighbouring CMs.
#[derive(Debug, Clone, PartialEq)]
pub struct JointModule {
    /// `Mjy3`, `Mjx1`, ...
    pub name: String,
    /// The number k of `Mjy k` (1-based, within its direction).
    pub number: usize,
    /// The direction of the chain it belongs to.
    pub direction: Direction,
    /// CM index at the lower grid index (the JM's universal joint k1).
    pub from: usize,
    /// CM index at the higher grid index (universal joint k2).
    pub to: usize,
    /// Index into [`crate::formation::Formation::chains`].
    pub chain: usize,
    /// Position along its chain, 1-based (the i of Eq. 1).
    pub position: usize,
}

impl JointModule {
    /// Simulation joint names of Table 1: pitch `PY_k1`, `PY_k2`, yaw `YY_k1`, `YY_k2`
    /// (`PX`, `YX` for X JMs), and our names for the passive roll hinges, `RY_k1`, `RY_k2`.
    pub fn joint_names(&self) -> [String; 6] {
        let d = self.direction.letter().to_ascii_uppercase();
        let k = self.number;
        [
            format!("P{d}_{k}1"),
            format!("P{d}_{k}2"),
            format!("Y{d}_{k}1"),
            format!("Y{d}_{k}2"),
            format!("R{d}_{k}1"),
            format!("R{d}_{k}2"),
        ]
    }
}

impl JointModule {
    /// The hinges at end `end` (0: universal joint k1 at CM A, 1: k2 at CM B) in the order
    /// they act leaving the CM: roll, yaw, pitch. `reversed` when leaving towards CM A (the
    /// end at CM B, or a chain built from B): the inverse rotations, axes negated. Both
    /// universal joints of a JM then take the same pitch and yaw (they turn the same way).
    pub fn end_hinges(&self, end: usize, reversed: bool) -> [EndHinge; 3] {
        let names = self.joint_names();
        let s = if reversed { -1.0 } else { 1.0 };
        let (d, y) = (self.direction.unit(), self.direction.side());
        [
            EndHinge {
                name: names[4 + end].clone(),
                kind: HingeKind::Roll,
                axis: [d[0] * s, d[1] * s, d[2] * s],
            },
            EndHinge {
                name: names[2 + end].clone(),
                kind: HingeKind::Yaw,
                axis: [0.0, 0.0, -s],
            },
            EndHinge {
                name: names[end].clone(),
                kind: HingeKind::Pitch,
                axis: [-y[0] * s, -y[1] * s, -y[2] * s],
            },
        ]
    }
}

/// A kinematic chain: a maximal straight run of CMs joined by JMs along one direction.
#[derive(Debug, Clone, PartialEq)]
pub struct Chain {
    /// Along X_b or Y_b.
    pub direction: Direction,
    /// CM indices in order of increasing grid index.
    pub cells: Vec<usize>,
    /// JM indices in order (position 1, 2, ...).
    pub jms: Vec<usize>,
}

impl Chain {
    /// The paper's label of a chain, `M11-M12-M13`.
    pub fn label(&self, cells: &[Cell]) -> String {
        self.cells
            .iter()
            .map(|&c| cells[c].name())
            .collect::<Vec<_>>()
            .join("-")
    }
}

/// Builds the JMs (Y first: column by column, then X: row by row) and the chains.
pub(super) fn build(cells: &[Cell]) -> (Vec<JointModule>, Vec<Chain>) {
    let index: BTreeMap<(usize, usize), usize> = cells
        .iter()
        .enumerate()
        .map(|(n, c)| ((c.i, c.j), n))
        .collect();
    let mut jms = Vec::new();
    let mut chains = Vec::new();
    for direction in [Direction::Y, Direction::X] {
        // Lines: columns for Y (key j, run over i), rows for X (key i, run over j).
        let mut lines: BTreeMap<usize, Vec<(usize, usize)>> = BTreeMap::new();
        for (n, c) in cells.iter().enumerate() {
            let (line, along) = match direction {
                Direction::Y => (c.j, c.i),
                Direction::X => (c.i, c.j),
            };
            lines.entry(line).or_default().push((along, n));
        }
        let mut number = 0;
        for (_, mut run) in lines {
            run.sort_unstable();
            let mut start = 0;
            while start < run.len() {
                let mut end = start + 1;
                while end < run.len() && run[end].0 == run[end - 1].0 + 1 {
                    end += 1;
                }
                if end - start >= 2 {
                    let chain_index = chains.len();
                    let mut chain = Chain {
                        direction,
                        cells: run[start..end].iter().map(|&(_, n)| n).collect(),
                        jms: Vec::new(),
                    };
                    for (p, pair) in chain.cells.windows(2).enumerate() {
                        number += 1;
                        chain.jms.push(jms.len());
                        jms.push(JointModule {
                            name: format!("Mj{}{}", direction.letter(), number),
                            number,
                            direction,
                            from: pair[0],
                            to: pair[1],
                            chain: chain_index,
                            position: p + 1,
                        });
                    }
                    chains.push(chain);
                }
                start = end;
            }
        }
    }
    debug_assert!(jms
        .iter()
        .all(|m| index.contains_key(&(cells[m.to].i, cells[m.to].j))));
    (jms, chains)
}

impl Direction {
    /// Body-frame (X_b, Y_b) to gait-frame (x, y) coordinates when the chains along `self`
    /// are active (docs/model.md, "1. The robot"): for Y-chains the identity; for X-chains y = X_b and
    /// x = -Y_b (the body frame turned by -90 degrees, so the frame stays right-handed).
    pub fn gait_from_body(self, v: [f64; 2]) -> [f64; 2] {
        match self {
            Self::Y => v,
            Self::X => [-v[1], v[0]],
        }
    }

    /// The inverse of [`Direction::gait_from_body`].
    pub fn body_from_gait(self, v: [f64; 2]) -> [f64; 2] {
        match self {
            Self::Y => v,
            Self::X => [v[1], -v[0]],
        }
    }

    /// The angle of the gait frame in the body frame, rad (0 for Y, -pi/2 for X).
    pub fn gait_angle(self) -> f64 {
        match self {
            Self::Y => 0.0,
            Self::X => -std::f64::consts::FRAC_PI_2,
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::formation::Formation;

    #[test]
    fn imc_names_follow_the_paper() {
        let f = Formation::imc();
        let name = |k: usize| f.cells()[k].name();
        let y1 = f.jm_by_name("Mjy1").unwrap();
        assert_eq!((name(y1.from), name(y1.to)), ("M11".into(), "M21".into()));
        let y2 = f.jm_by_name("Mjy2").unwrap();
        assert_eq!(
            (name(y2.from), name(y2.to), y2.position),
            ("M21".into(), "M31".into(), 2)
        );
        let x4 = f.jm_by_name("Mjx4").unwrap();
        assert_eq!((name(x4.from), name(x4.to)), ("M22".into(), "M23".into()));
        assert_eq!(y1.joint_names()[0], "PY_11");
        assert_eq!(x4.joint_names()[3], "YX_42");
        let labels: Vec<String> = f.chains().iter().map(|c| c.label(f.cells())).collect();
        assert!(labels.contains(&"M11-M12-M13".to_string()));
        assert!(labels.contains(&"M12-M22-M32".to_string()));
    }
}
