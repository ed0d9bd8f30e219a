//! Velocity tables measured with an engine (`wormesh control table`): every gait of a
//! lattice run for a few cycles, its stride the mean of its whole cycles after the first.

use crate::error::StudyError;
use crate::progress::{Cancel, Progress};
use rayon::prelude::*;
use wormesh_control::table::{formation_digest, Entry, TABLE_FORMAT};
use wormesh_control::{GaitParams, Lattice, Stride, VelocityTable};
use wormesh_core::kinematics::Pose2;
use wormesh_core::trajectory::Trajectory;
use wormesh_core::Formation;
use wormesh_export::summary::{engine_settings, Provenance};
use wormesh_sim::{EngineConfig, RunConfig, Simulation, Terrain};

/// Cycles each gait runs for a table: the first (from the flat start) is left out.
pub const TABLE_CYCLES: usize = 3;

/// The mesh's pose at sample `k` of a trajectory: the centre of mass, and the heading
/// of the least-squares rigid fit of the formation's flat layout to the CMs' positions
/// (what a motion-capture system with a marker on every CM gives). Unlike the heading
/// of one body, it hardly wiggles within a gait cycle.
pub fn mesh_pose(formation: &Formation, tr: &Trajectory, k: usize) -> Pose2 {
    let row = tr.row(k);
    let (com, cms) = (row[0], &row[1..]);
    let n = cms.len().max(1) as f64;
    let flat: Vec<[f64; 2]> = (0..cms.len()).map(|i| formation.flat_position(i)).collect();
    let mean = |v: &[[f64; 2]]| {
        let s = v.iter().fold([0.0, 0.0], |a, p| [a[0] + p[0], a[1] + p[1]]);
        [s[0] / n, s[1] / n]
    };
    let (pc, qc) = (mean(&flat), mean(cms));
    let (mut dot, mut cross) = (0.0, 0.0);
    for (p, q) in flat.iter().zip(cms) {
        let (px, py) = (p[0] - pc[0], p[1] - pc[1]);
        let (qx, qy) = (q[0] - qc[0], q[1] - qc[1]);
        dot += px * qx + py * qy;
        cross += px * qy - py * qx;
    }
    Pose2 {
        x: com[0],
        y: com[1],
        theta: cross.atan2(dot),
    }
}

/// The name and settings of a terrain, as tables and summaries record them.
pub fn terrain_key(terrain: &Terrain) -> String {
    format!("{} {:?}", terrain.name(), terrain)
}

/// One entry of a table: the mean stride of the lattice gait `params` (at `w` rad/s) over
/// cycles 2..=[`TABLE_CYCLES`] on `engine`, in the mesh frame, and the mesh frame's
/// heading at the start (the fit of the gait's shape at rest).
pub fn measure_stride(
    formation: &Formation,
    terrain: &Terrain,
    engine: &EngineConfig,
    params: &GaitParams,
    w: f64,
) -> Result<(Stride, f64), StudyError> {
    let gait = params.gait(formation, w)?;
    let run = RunConfig {
        cycles: TABLE_CYCLES as f64,
        dt: None,
    };
    let mut sim = Simulation::new(formation, Box::new(gait.clone()), terrain, engine, run)?;
    sim.run(|_| true)?;
    let per_cycle = (gait.period() / sim.dt()).round() as usize;
    let tr = &sim.trajectory;
    let offset = mesh_pose(formation, tr, 0).theta;
    let mut sum = Stride::default();
    for c in 1..TABLE_CYCLES {
        let s = Stride::between(
            &mesh_pose(formation, tr, c * per_cycle),
            &mesh_pose(formation, tr, (c + 1) * per_cycle),
        );
        sum.dx += s.dx;
        sum.dy += s.dy;
        sum.dtheta += s.dtheta;
    }
    let n = (TABLE_CYCLES - 1) as f64;
    let stride = Stride {
        dx: sum.dx / n,
        dy: sum.dy / n,
        dtheta: sum.dtheta / n,
    };
    Ok((stride, offset))
}

/// Measures the table of `lattice` on `formation` over `terrain` with `engine`, in
/// parallel; Ctrl-C (`cancel`) stops it with nothing written.
pub fn measure_table(
    formation: &Formation,
    terrain: &Terrain,
    engine: &EngineConfig,
    lattice: &Lattice,
    provenance: &Provenance,
    progress: &dyn Progress,
    cancel: &Cancel,
) -> Result<VelocityTable, StudyError> {
    lattice.check()?;
    engine.check(formation)?;
    let params = lattice.params(formation);
    // Every gait resolves before any runs (a lattice beyond the joint limits is refused).
    for p in &params {
        p.gait(formation, lattice.w)?;
    }
    progress.start("measuring the gaits", params.len() as u64);
    let strides: Vec<Result<(Stride, f64), StudyError>> = params
        .par_iter()
        .map(|p| {
            if cancel.is_cancelled() {
                return Err(StudyError::Interrupted("no table written".into()));
            }
            let s = measure_stride(formation, terrain, engine, p, lattice.w);
            progress.advance(1);
            s.map_err(|e| StudyError::Invalid(format!("gait {}: {e}", p.label())))
        })
        .collect();
    progress.finish();
    let mut entries = Vec::with_capacity(params.len());
    for (p, s) in params.iter().zip(strides) {
        let (stride, offset) = s?;
        entries.push(Entry {
            gait: *p,
            stride,
            offset,
        });
    }
    let settings = serde_json::to_string(&engine_settings(engine, None)).unwrap_or_default();
    Ok(VelocityTable {
        format: TABLE_FORMAT,
        source: format!(
            "{} ({}), {TABLE_CYCLES} cycles a gait, the first left out",
            engine.label(),
            settings
        ),
        formation: formation.name.clone(),
        formation_digest: formation_digest(formation),
        terrain: terrain_key(terrain),
        lattice: lattice.clone(),
        entries,
        provenance: serde_json::to_value(provenance).unwrap_or_default(),
    })
}
