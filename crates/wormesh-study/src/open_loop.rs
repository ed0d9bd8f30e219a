//! The controller's open-loop accuracy (`wormesh control check`): over a grid of wanted
//! strides, the gait it chooses run on an engine, and what that gait achieves against
//! what was wanted (direction, length, turn).

use crate::control_table::measure_stride;
use crate::error::StudyError;
use crate::progress::{Cancel, Progress};
use rayon::prelude::*;
use serde::Serialize;
use wormesh_control::{GaitController, Stride};
use wormesh_core::angle::wrap_pi;
use wormesh_core::Formation;
use wormesh_sim::{EngineConfig, Terrain};

/// One wanted stride and what the chosen gait made of it (mm and deg per cycle, body
/// frame).
#[derive(Debug, Clone, Serialize)]
pub struct OpenLoopRow {
    /// Direction wanted, deg from X_b.
    pub direction_deg: f64,
    /// Length wanted, mm.
    pub length_mm: f64,
    /// Turn wanted, deg.
    pub turn_deg: f64,
    /// The gait chosen.
    pub gait: String,
    /// The wanted stride was shortened or not matched.
    pub saturated: bool,
    /// Direction the gait moved, deg from X_b.
    pub achieved_direction_deg: f64,
    /// Length it moved, mm.
    pub achieved_length_mm: f64,
    /// Turn it made, deg.
    pub achieved_turn_deg: f64,
    /// Direction error, deg (achieved minus wanted).
    pub direction_error_deg: f64,
    /// Length achieved over length wanted.
    pub length_ratio: f64,
}

/// The wanted strides of the check: 8 directions, lengths of 20, 50 and 90 mm straight,
/// and 50 mm with a turn of +-3 deg.
pub fn grid() -> Vec<Stride> {
    let mut out = Vec::new();
    for k in 0..8 {
        let a = (k as f64 * 45.0_f64).to_radians();
        for (len, turn) in [
            (0.02, 0.0),
            (0.05, 0.0),
            (0.09, 0.0),
            (0.05, 3.0),
            (0.05, -3.0),
        ] {
            out.push(Stride {
                dx: len * a.cos(),
                dy: len * a.sin(),
                dtheta: f64::to_radians(turn),
            });
        }
    }
    out
}

/// Runs the check: each wanted stride planned from a standing start, its gait measured
/// on `engine` as a table entry is.
pub fn open_loop(
    formation: &Formation,
    terrain: &Terrain,
    engine: &EngineConfig,
    controller: &GaitController,
    progress: &dyn Progress,
    cancel: &Cancel,
) -> Result<Vec<OpenLoopRow>, StudyError> {
    engine.check(formation)?;
    let wanted = grid();
    let w = controller.table().lattice.w;
    progress.start("running the chosen gaits", wanted.len() as u64);
    let rows: Vec<Result<OpenLoopRow, StudyError>> = wanted
        .par_iter()
        .map(|want| {
            if cancel.is_cancelled() {
                return Err(StudyError::Interrupted(
                    "open-loop check not finished".into(),
                ));
            }
            let plan = controller.plan(*want, None);
            let params = controller.table().entries[plan.index].gait;
            let (got, _) = measure_stride(formation, terrain, engine, &params, w)?;
            progress.advance(1);
            let dir = |s: &Stride| s.dy.atan2(s.dx).to_degrees();
            Ok(OpenLoopRow {
                direction_deg: dir(want),
                length_mm: want.length() * 1e3,
                turn_deg: want.dtheta.to_degrees(),
                gait: params.label(),
                saturated: plan.saturated,
                achieved_direction_deg: dir(&got),
                achieved_length_mm: got.length() * 1e3,
                achieved_turn_deg: got.dtheta.to_degrees(),
                direction_error_deg: wrap_pi((dir(&got) - dir(want)).to_radians()).to_degrees(),
                length_ratio: got.length() / want.length(),
            })
        })
        .collect();
    progress.finish();
    rows.into_iter().collect()
}
