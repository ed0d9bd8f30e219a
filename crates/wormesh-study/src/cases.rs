//! The paper's cases (its figures and tables) as runs of the toolkit's gaits, and the
//! extra runs its claims need.

use crate::error::StudyError;
use wormesh_core::gait::presets;
use wormesh_core::{Formation, Gait};

/// A paper case: a preset, overrides, and what the paper shows.
#[derive(Debug, Clone, Copy)]
pub struct Case {
    /// The case's name in reports.
    pub name: &'static str,
    /// The preset it starts from.
    pub preset: &'static str,
    /// `NAME=VALUE` overrides.
    pub sets: &'static [&'static str],
    /// What the paper shows; empty for the extra runs of the claims.
    pub paper: &'static str,
    /// Its figures' caption in the paper's words; empty for the extra runs.
    pub title: &'static str,
}

impl Case {
    /// The gait of the case on `formation`; its description names the overrides (other
    /// than the name) after the preset's, which they may contradict (`beta = 1.5pi`,
    /// overridden: `beta=pi`).
    pub fn gait(&self, formation: &Formation) -> Result<Gait, StudyError> {
        let mut spec = presets::spec("preset", self.preset)?;
        for s in self.sets {
            spec.set(s)?;
        }
        let mut gait = Gait::resolve(&spec, formation)?;
        let overrides: Vec<&str> = self
            .sets
            .iter()
            .copied()
            .filter(|s| !s.starts_with("name="))
            .collect();
        if !overrides.is_empty() {
            gait.description =
                format!("{}, overridden: {}", gait.description, overrides.join(", "));
        }
        Ok(gait)
    }
}

/// The paper's cases, in the report's order.
pub const CASES: &[Case] = &[
    Case { name: "fig9a", preset: "fig9a", sets: &[], paper: "Fig. 9a: omnidirectional, slightly curved; chain ends M32 and M12 travel 24.8 and 22.2 mm per cycle", title: "Fig. 9a: sidewinding in simulation, Table 1" },
    Case { name: "fig9d", preset: "fig9d", sets: &[], paper: "Fig. 9d: A_h pi/60 on first JMs, pi/64 on second: the path straightens", title: "Fig. 9d: A_h = π/60 and π/64 along the chains" },
    Case { name: "fig9e", preset: "fig9e", sets: &[], paper: "Fig. 9e: beta = pi, motion transverse to the chains only", title: "Fig. 9e: translational sidewinding, β = π" },
    Case { name: "pedal", preset: "pedal", sets: &[], paper: "Fig. 9f: A_h = 0, beta != pi: pedal wave, motion along the chains only", title: "Fig. 9f: pedal wave, A_h = 0" },
    Case { name: "sigma-flipped", preset: "fig9a", sets: &["sigma=1.5pi", "name=sigma-flipped"], paper: "Fig. 9f: sigma = 1.5 pi moves towards X > 0, sigma = 0.5 pi towards X < 0", title: "Fig. 9f: omnidirectional, σ = 3π/2" },
    Case { name: "table2", preset: "table2", sets: &[], paper: "Table 2, Figs. 11-12 (prototype): straight, transverse, 2.5 mm/s", title: "Figs. 11-12: translational sidewinding, Table 2" },
    Case { name: "table3", preset: "table3", sets: &[], paper: "Table 3, Figs. 13-14 (prototype): v_x = 4.13, v_y = 1.53 mm/s (200 mm in x, 100 mm in y)", title: "Figs. 13-14: omnidirectional sidewinding, Table 3" },
    Case { name: "table4", preset: "table4", sets: &[], paper: "Table 4, Figs. 15-16 (prototype): turns, steering radius 1860 mm; beta = 1.5 pi as in the captions of Figs. 15-16 (the preset)", title: "Figs. 15-16: steering sidewinding, Table 4" },
    Case { name: "table4-beta-pi", preset: "table4", sets: &["beta=pi", "name=table4-beta-pi"], paper: "Table 4 (prototype) with the table's i*beta column, beta = pi (the captions of Figs. 15-16 give 1.5 pi, case table4): turns, steering radius 1860 mm", title: "Figs. 15-16: steering, Table 4 with β = π" },
];

/// The extra runs the claims need beside the paper's cases.
pub const EXTRA: &[Case] = &[
    Case {
        name: "table3-sigma-flipped",
        preset: "table3",
        sets: &["sigma=1.5pi", "name=table3-sigma-flipped"],
        paper: "",
        title: "",
    },
    Case {
        name: "table3-delta0.4",
        preset: "table3",
        sets: &["Delta=0.4pi", "name=table3-delta0.4"],
        paper: "",
        title: "",
    },
    Case {
        name: "table4-delta1-0.25",
        preset: "table4",
        sets: &["Delta1=0.25pi", "name=table4-delta1-0.25"],
        paper: "",
        title: "",
    },
];

/// Every run of a reproduction: the cases, then the extra runs.
pub fn all() -> impl Iterator<Item = &'static Case> {
    CASES.iter().chain(EXTRA)
}
