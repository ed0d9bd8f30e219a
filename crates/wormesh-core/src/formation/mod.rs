//! Mesh formations: CMs on a grid, a JM between every pair of grid neighbours, the
//! kinematic chains along X_b and Y_b, and the names of Table 1 and Tables 2-4.
//!
//! Names and frames follow docs/model.md, "Names and frames": CM `M_ij` has i along Y_b
//! and j along X_b;
//! a Y-chain is a column M_1j - M_2j - ..., an X-chain a row M_i1 - M_i2 - ....

mod chains;
mod grounding;
mod spec;

pub use chains::{Chain, Direction, EndHinge, HingeKind, JointModule};
pub use grounding::{ChainEnd, GroundPoint, GroundingPoints};
pub use spec::*;

use crate::error::SpecError;
use std::collections::BTreeMap;

/// A control module's place on the grid (1-based; i along Y_b, j along X_b).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Cell {
    /// Row index, along Y_b.
    pub i: usize,
    /// Column index, along X_b.
    pub j: usize,
}

impl Cell {
    /// The paper's name, `M11` (or `M10_3` when an index exceeds 9).
    pub fn name(&self) -> String {
        if self.i < 10 && self.j < 10 {
            format!("M{}{}", self.i, self.j)
        } else {
            format!("M{}_{}", self.i, self.j)
        }
    }
}

/// A spanning tree of the mesh ([`Formation::spanning_tree`]).
#[derive(Debug, Clone, PartialEq)]
pub struct SpanningTree {
    /// The root CM.
    pub root: usize,
    /// Tree edges (jm, parent cell, child cell), breadth-first.
    pub edges: Vec<(usize, usize, usize)>,
    /// JMs off the tree: each closes one loop.
    pub loops: Vec<usize>,
}

/// A validated formation: CMs, JMs, chains and the morphology (SI).
#[derive(Debug, Clone)]
pub struct Formation {
    /// A name for reports.
    pub name: String,
    /// Module sizes, masses, joint ranges and stiffness.
    pub morphology: Morphology,
    cells: Vec<Cell>,
    jms: Vec<JointModule>,
    chains: Vec<Chain>,
    /// The flat centre of mass (m) and the (spacing, CM mass, JM mass) it was computed
    /// for: [`Formation::flat_position`] in O(1) unless the morphology changed since.
    com: ([f64; 3], [f64; 2]),
}

/// Named formations: `imc` (the default) and `wormesh2-prototype` (as calibrated by
/// `wormesh calibrate prototype` to the prototype's figures), `(name, TOML)`.
pub const PRESETS: &[(&str, &str)] = &[
    ("imc", include_str!("presets/imc.toml")),
    (
        "wormesh2-prototype",
        include_str!("presets/wormesh2-prototype.toml"),
    ),
];

impl Formation {
    /// A named formation of [`PRESETS`]; an unknown name is an error listing them.
    pub fn preset(name: &str) -> Result<Self, SpecError> {
        let text = PRESETS
            .iter()
            .find(|p| p.0 == name)
            .map(|p| p.1)
            .ok_or_else(|| {
                SpecError::unknown("formation preset", "formation", name, &Self::preset_names())
            })?;
        Self::from_toml(text)
    }

    /// Whether `name` is one of [`PRESETS`].
    pub fn is_preset(name: &str) -> bool {
        PRESETS.iter().any(|p| p.0 == name)
    }

    /// The names of the [`PRESETS`] (`imc`, `wormesh2-prototype`).
    pub fn preset_names() -> Vec<&'static str> {
        PRESETS.iter().map(|p| p.0).collect()
    }

    /// The error for a `--formation` NAME that is neither a preset nor a file that exists
    /// (the reader of files calls it): names the value and lists the presets.
    pub fn neither_preset_nor_file(name: &str) -> SpecError {
        let mut expected = Self::preset_names();
        expected.push("or the path of a formation TOML file that exists");
        SpecError::unknown("formation preset or file", "--formation", name, &expected)
    }

    /// The 3x3 isotropic module composition (IMC) with the default morphology.
    pub fn imc() -> Self {
        Self::from_spec(&FormationSpec::default()).expect("the IMC is a valid formation")
    }

    /// Parses and validates a formation from TOML text.
    pub fn from_toml(text: &str) -> Result<Self, SpecError> {
        Self::from_spec(&FormationSpec::from_toml(text)?)
    }

    /// Validates a spec: morphology in range, at least two CMs, connected.
    pub fn from_spec(spec: &FormationSpec) -> Result<Self, SpecError> {
        let morphology = spec.morphology()?;
        let cells: Vec<Cell> = spec
            .cell_positions()?
            .into_iter()
            .map(|(i, j)| Cell { i, j })
            .collect();
        check_connected(&cells, spec.cells_field())?;
        let (jms, chains) = chains::build(&cells);
        let com = (com_key(&morphology), flat_com(&cells, &jms, &morphology));
        let name = spec.name.clone().unwrap_or_else(|| {
            let rows = cells.iter().map(|c| c.i).max().unwrap_or(0);
            let cols = cells.iter().map(|c| c.j).max().unwrap_or(0);
            if cells.len() == rows * cols {
                if rows == 3 && cols == 3 {
                    "IMC 3x3".to_string()
                } else {
                    format!("{rows}x{cols}")
                }
            } else {
                format!("{} CMs", cells.len())
            }
        });
        Ok(Self {
            name,
            morphology,
            cells,
            jms,
            chains,
            com,
        })
    }

    /// The CMs, sorted by (i, j).
    pub fn cells(&self) -> &[Cell] {
        &self.cells
    }

    /// The JMs: first the Y-direction ones (Mjy1, ...), then the X-direction ones.
    pub fn jms(&self) -> &[JointModule] {
        &self.jms
    }

    /// The kinematic chains of both directions.
    pub fn chains(&self) -> &[Chain] {
        &self.chains
    }

    /// The chains along one direction, ordered by their transverse position.
    pub fn chains_along(&self, d: Direction) -> impl Iterator<Item = &Chain> {
        self.chains.iter().filter(move |c| c.direction == d)
    }

    /// The index of a CM by name (`M22`), if there is one.
    pub fn cell_index(&self, name: &str) -> Option<usize> {
        self.cells.iter().position(|c| c.name() == name)
    }

    /// The JM of a name (`Mjy3`), if there is one.
    pub fn jm_by_name(&self, name: &str) -> Option<&JointModule> {
        self.jms.iter().find(|m| m.name.eq_ignore_ascii_case(name))
    }

    /// Flat-pose position of a CM centre in the body frame, m, relative to the centre of
    /// mass of the flat mesh (CMs and JMs).
    pub fn flat_position(&self, cell: usize) -> [f64; 2] {
        let c = self.cells[cell];
        let com = self.flat_com();
        let s = self.morphology.spacing();
        [(c.j as f64) * s - com[0], (c.i as f64) * s - com[1]]
    }

    /// Centre of mass of the flat mesh in grid coordinates scaled by the spacing, m.
    fn flat_com(&self) -> [f64; 2] {
        if self.com.0 == com_key(&self.morphology) {
            self.com.1
        } else {
            flat_com(&self.cells, &self.jms, &self.morphology)
        }
    }

    /// The CM nearest the flat mesh's centre of mass (the root of the spanning tree).
    pub fn centre_cell(&self) -> usize {
        (0..self.cells.len())
            .min_by(|&a, &b| {
                let (p, q) = (self.flat_position(a), self.flat_position(b));
                p[0].hypot(p[1]).total_cmp(&q[0].hypot(q[1]))
            })
            .unwrap_or(0)
    }

    /// A breadth-first spanning tree of the mesh from [`Formation::centre_cell`]: the tree
    /// edges as (jm, parent cell, child cell) in breadth-first order, and the JMs off the
    /// tree, each closing one loop.
    pub fn spanning_tree(&self) -> SpanningTree {
        let root = self.centre_cell();
        let mut adjacency = vec![Vec::new(); self.cells.len()];
        for (k, m) in self.jms.iter().enumerate() {
            adjacency[m.from].push(k);
            adjacency[m.to].push(k);
        }
        let mut seen = vec![false; self.cells.len()];
        let mut used = vec![false; self.jms.len()];
        let mut edges = Vec::new();
        let mut queue = std::collections::VecDeque::from([root]);
        seen[root] = true;
        while let Some(c) = queue.pop_front() {
            for &k in &adjacency[c] {
                let m = &self.jms[k];
                let other = if m.from == c { m.to } else { m.from };
                if !seen[other] {
                    seen[other] = true;
                    used[k] = true;
                    edges.push((k, c, other));
                    queue.push_back(other);
                }
            }
        }
        let loops = (0..self.jms.len()).filter(|&k| !used[k]).collect();
        SpanningTree { root, edges, loops }
    }

    /// Total mass, kg.
    pub fn mass(&self) -> f64 {
        self.cells.len() as f64 * self.morphology.cm_mass
            + self.jms.len() as f64 * self.morphology.jm_mass
    }

    /// The grounding points P1.. of Fig. 7 and the distances a, b, c for chains along `d`.
    pub fn grounding(&self, d: Direction) -> GroundingPoints {
        GroundingPoints::of(self, d)
    }
}

fn com_key(m: &Morphology) -> [f64; 3] {
    [m.spacing(), m.cm_mass, m.jm_mass]
}

/// Centre of mass of the flat mesh in grid coordinates scaled by the spacing, m.
fn flat_com(cells: &[Cell], jms: &[JointModule], m: &Morphology) -> [f64; 2] {
    let s = m.spacing();
    let (mc, mj) = (m.cm_mass, m.jm_mass);
    let mut sum = [0.0; 2];
    let mut mass = 0.0;
    for c in cells {
        sum[0] += mc * c.j as f64 * s;
        sum[1] += mc * c.i as f64 * s;
        mass += mc;
    }
    for jm in jms {
        let (a, b) = (cells[jm.from], cells[jm.to]);
        sum[0] += mj * 0.5 * (a.j + b.j) as f64 * s;
        sum[1] += mj * 0.5 * (a.i + b.i) as f64 * s;
        mass += mj;
    }
    [sum[0] / mass, sum[1] / mass]
}

fn check_connected(cells: &[Cell], field: &str) -> Result<(), SpecError> {
    let index: BTreeMap<(usize, usize), usize> = cells
        .iter()
        .enumerate()
        .map(|(n, c)| ((c.i, c.j), n))
        .collect();
    let mut seen = vec![false; cells.len()];
    let mut stack = vec![0usize];
    seen[0] = true;
    while let Some(n) = stack.pop() {
        let c = cells[n];
        let neighbours = [
            (c.i + 1, c.j),
            (c.i.wrapping_sub(1), c.j),
            (c.i, c.j + 1),
            (c.i, c.j.wrapping_sub(1)),
        ];
        for key in neighbours {
            if let Some(&m) = index.get(&key) {
                if !seen[m] {
                    seen[m] = true;
                    stack.push(m);
                }
            }
        }
    }
    match seen.iter().position(|s| !s) {
        None => Ok(()),
        Some(n) => Err(SpecError::Disconnected {
            field: field.into(),
            cell: cells[n].name(),
            root: cells[0].name(),
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn imc_has_9_cms_12_jms_and_3_chains_each_way() {
        let f = Formation::imc();
        assert_eq!(f.cells().len(), 9);
        assert_eq!(f.jms().len(), 12);
        assert_eq!(f.chains_along(Direction::X).count(), 3);
        assert_eq!(f.chains_along(Direction::Y).count(), 3);
        let p = f.flat_position(f.cell_index("M22").unwrap());
        assert!(p[0].abs() < 1e-12 && p[1].abs() < 1e-12);
    }

    #[test]
    fn disconnected_formation_is_an_error_naming_the_cm() {
        let err = Formation::from_toml("cells = [[1, 1], [1, 2], [3, 3]]")
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("not connected") && err.contains("M33"),
            "{err}"
        );
    }

    #[test]
    fn a_disconnected_layout_is_reported_as_a_layout_problem() {
        // Today the error said "`cells` is not connected" for a layout.
        let err = Formation::from_toml("layout = \"\"\"\n##.\n...\n.##\n\"\"\"\n")
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("`layout` is not connected") && err.contains("M32"),
            "{err}"
        );
        assert!(!err.contains("`cells`"), "{err}");
    }

    #[test]
    fn a_formation_name_neither_file_nor_preset_lists_the_presets() {
        assert_eq!(Formation::preset_names(), vec!["imc", "wormesh2-prototype"]);
        let err = Formation::neither_preset_nor_file("mesh.tmol").to_string();
        assert!(
            err.contains("`mesh.tmol`")
                && err.contains("`--formation`")
                && err.contains("imc, wormesh2-prototype")
                && err.contains("file"),
            "{err}"
        );
    }

    #[test]
    fn formation_presets_parse() {
        for (name, _) in PRESETS {
            let f = Formation::preset(name).unwrap();
            assert_eq!(f.cells().len(), 9, "{name}");
        }
        let err = Formation::preset("hexagon").unwrap_err().to_string();
        assert!(err.contains("hexagon") && err.contains("imc"), "{err}");
    }

    #[test]
    fn two_by_four_has_ten_jms() {
        let f = Formation::from_toml("rows = 2\ncolumns = 4").unwrap();
        assert_eq!(f.jms().len(), 2 * 3 + 4);
        assert_eq!(f.chains_along(Direction::X).count(), 2);
        assert_eq!(f.chains_along(Direction::Y).count(), 4);
    }
}
