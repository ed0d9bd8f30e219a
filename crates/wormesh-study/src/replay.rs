//! The replay of a run (docs/replay.md): the engines' [`Scene`]s handed to a
//! [`Recorder`] (a rerun recording, an animated GIF) at the instants it asks for; the
//! mesh shape's scenes for `wormesh shape`.

use crate::error::StudyError;
use crate::reproduce::corner_bodies;
use nalgebra::{Isometry3, Vector3};
use wormesh_core::shape::MeshShape;
use wormesh_core::{Formation, Gait};
use wormesh_export::replay::{Recorder, ReplayInfo, ReplayOptions, ReplayWritten};
use wormesh_sim::{Scene, Simulation, Terrain};

/// The CMs whose paths a recording draws: the corners and the centre (as the path plots).
pub fn traced(formation: &Formation) -> Vec<usize> {
    let names = corner_bodies(formation);
    (0..formation.cells().len())
        .filter(|&c| names.contains(&formation.cells()[c].name()))
        .collect()
}

/// Checks `options` before a run of `cycles` cycles (writable paths, ranges, the rerun
/// feature).
pub fn check(options: &ReplayOptions, cycles: f64) -> Result<(), StudyError> {
    options.check()?;
    if let Some(g) = &options.gif {
        g.check_run(cycles)?;
    }
    Ok(())
}

/// A recorder for `options` (None when nothing is asked for) of `gait` on `formation`;
/// `title` names the run, `settings` are shown beside the gait's parameters.
pub fn recorder<'a>(
    options: &ReplayOptions,
    formation: &'a Formation,
    terrain: Option<&'a Terrain>,
    gait: &Gait,
    title: String,
    settings: &serde_json::Value,
) -> Result<Option<Recorder<'a>>, StudyError> {
    if !options.any() {
        return Ok(None);
    }
    let parameters = format!(
        "{}\n{}",
        wormesh_export::table::gait_line(formation, gait),
        serde_json::to_string_pretty(settings).unwrap_or_default()
    );
    let info = ReplayInfo {
        title,
        parameters,
        period: gait.period(),
        traced: traced(formation),
    };
    Ok(Some(Recorder::new(options, formation, terrain, info)?))
}

/// Hands the simulation's scene now to `recorder` when it wants one.
pub fn capture(
    sim: &mut Simulation,
    recorder: &mut Option<Recorder>,
    scene: &mut Scene,
) -> Result<(), StudyError> {
    if let Some(r) = recorder {
        if r.wants(sim.time()) && sim.scene(scene) {
            r.record(scene)?;
        }
    }
    Ok(())
}

/// Finishes `recorder` (nothing written without one).
pub fn finish(recorder: Option<Recorder>) -> Result<ReplayWritten, StudyError> {
    Ok(match recorder {
        Some(r) => r.finish()?,
        None => ReplayWritten::default(),
    })
}

/// The scene of a mesh shape standing on flat ground at the origin: its lowest corner
/// at z = 0, the body frame's axes kept.
pub fn shape_scene(formation: &Formation, shape: &MeshShape, scene: &mut Scene) {
    scene.clear(shape.t);
    let mut probe = Scene::default();
    probe.add_mesh(
        formation,
        (&shape.cms, &shape.jms, &shape.angles),
        &Isometry3::identity(),
    );
    let (lo, _) = probe.bounds();
    let lift = Isometry3::translation(0.0, 0.0, -lo[2]);
    scene.add_mesh(formation, (&shape.cms, &shape.jms, &shape.angles), &lift);
    scene.com = Vector3::new(0.0, 0.0, -lo[2]);
}
