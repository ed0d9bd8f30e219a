//! The closed loop (docs/control.md): go-to-goal, path following, the engines, the
//! joint targets through gait changes, and the built-in table against the engine.

use std::f64::consts::PI;
use std::path::PathBuf;
use wormesh_control::table::BUILTIN_FILE;
use wormesh_control::{HeadingMode, MocapConfig, Path, VelocityTable};
use wormesh_core::gait::JointTargets;
use wormesh_core::{Formation, GaitSchedule, GaitSequence};
use wormesh_export::summary::Provenance;
use wormesh_sim::{EngineConfig, Terrain, TerrainSpec};
use wormesh_study::control_table::measure_stride;
use wormesh_study::follow::{follow, Follow, Followed};
use wormesh_study::progress::{Cancel, Silent};

fn out(name: &str) -> PathBuf {
    std::env::temp_dir().join(format!("wormesh-follow-{}-{name}", std::process::id()))
}

fn flat() -> Terrain {
    TerrainSpec::default().build().unwrap()
}

fn job(name: &str, path: Path, heading: HeadingMode, engine: EngineConfig) -> Follow {
    Follow {
        formation: Formation::imc(),
        terrain: flat(),
        engine,
        table: VelocityTable::builtin().unwrap(),
        controller: "builtin".into(),
        path,
        heading,
        mocap: MocapConfig::default(),
        pose_timeout: 1.0,
        max_cycles: 400,
        blend: 0.1,
        command: "follow".into(),
        out: out(name),
        force: true,
        provenance: Provenance::new(vec!["test".into()]),
    }
}

fn run_job(job: &Follow) -> Followed {
    let done = follow(job, &Silent, &Cancel::new()).unwrap();
    let _ = std::fs::remove_dir_all(&job.out);
    done
}

fn run(name: &str, path: Path, heading: HeadingMode, engine: EngineConfig) -> Followed {
    run_job(&job(name, path, heading, engine))
}

/// A goal 300 mm along +X with the pose feedback silent from 6 s on: the safe state
/// after the 1 s timeout, then a cycle at rest. The summary, and how far the COM moved
/// in the last second, mm.
fn silent_feedback(
    name: &str,
    engine: EngineConfig,
) -> (wormesh_study::follow::FollowSummary, f64) {
    let mut j = job(
        name,
        Path::to_goal([0.3, 0.0], None).unwrap(),
        HeadingMode::Free,
        engine,
    );
    j.mocap.dropout = Some(6.0);
    let done = follow(&j, &Silent, &Cancel::new()).unwrap();
    let text = std::fs::read_to_string(j.out.join("trajectory.csv")).unwrap();
    let com = |line: &str| -> [f64; 3] {
        let v: Vec<f64> = line
            .split(',')
            .take(4)
            .map(|x| x.parse().unwrap())
            .collect();
        [v[0], v[2], v[3]]
    };
    let rows: Vec<[f64; 3]> = text.lines().skip(1).map(com).collect();
    let end = rows[rows.len() - 1];
    let second_before = rows.iter().find(|r| r[0] >= end[0] - 1.0).unwrap();
    let _ = std::fs::remove_dir_all(&j.out);
    (
        done.summary,
        (end[1] - second_before[1]).hypot(end[2] - second_before[2]),
    )
}

#[test]
fn silent_pose_feedback_brings_the_mesh_to_its_safe_state_on_the_shape_engine() {
    let (s, last_second) = silent_feedback("silent-shape", EngineConfig::default());
    let why = s.halted.as_deref().expect("halted");
    assert!(
        why.contains("safe state") && why.contains("--pose-timeout"),
        "{why}"
    );
    assert!(!s.reached);
    // The last pose taken at 5.9 s arrives at 5.95 s; halted 1 s later, then the first
    // cycle boundary a whole cycle after that (12 s).
    assert!(why.contains("t = 6.9"), "{why}");
    assert!((s.time_s - 12.0).abs() < 0.01, "{}", s.time_s);
    // Quasi-static: with the joints held nothing moves.
    assert!(s.halt_drift_mm.unwrap() < 1e-6, "{:?}", s.halt_drift_mm);
    assert!(last_second < 1e-6);
    assert!(
        s.mean_speed_mm_s > 1.0,
        "it moved before: {}",
        s.mean_speed_mm_s
    );
}

#[test]
fn silent_pose_feedback_halts_the_firmware_nodes() {
    let (s, last_second) = silent_feedback(
        "silent-firmware",
        EngineConfig::rapier(wormesh_sim::engine::rapier::Drive::Firmware),
    );
    assert!(s.halted.is_some(), "{s:?}");
    // The nodes brake their motors: the joints give under the load and the mesh settles
    // (its COM shifts as it sags), then rests; it was walking at over 10 mm/s.
    assert!(s.mean_speed_mm_s > 10.0, "{}", s.mean_speed_mm_s);
    assert!(last_second < 0.5, "{last_second} mm in the last second");
}

#[test]
fn goto_reaches_goals_in_eight_directions_within_10_mm() {
    for k in 0..8 {
        let a = k as f64 * PI / 4.0;
        let goal = [0.3 * a.cos(), 0.3 * a.sin()];
        let path = Path::to_goal(goal, None).unwrap();
        let s = run(
            &format!("goto{k}"),
            path,
            HeadingMode::Free,
            EngineConfig::default(),
        )
        .summary;
        assert!(s.reached, "{k}: {s:?}");
        assert!(s.final_error_mm <= 10.0, "{k}: {} mm", s.final_error_mm);
    }
}

#[test]
fn the_square_is_followed_within_15_mm_rms_and_40_mm_max() {
    let done = run(
        "square",
        Path::preset("square").unwrap(),
        HeadingMode::Hold,
        EngineConfig::default(),
    );
    let s = &done.summary;
    assert!(s.reached, "{s:?}");
    assert!(s.cross_track_rms_mm <= 15.0, "{}", s.cross_track_rms_mm);
    assert!(s.cross_track_max_mm <= 40.0, "{}", s.cross_track_max_mm);
    assert!(s.final_error_mm <= 20.0, "{}", s.final_error_mm);
    // The heading is held (the mesh translates round the corners).
    assert!(
        s.heading_rms_deg.unwrap() <= 10.0,
        "{:?}",
        s.heading_rms_deg
    );
    assert!(
        s.chain_switches > 0,
        "the square is meant to switch chains: {s:?}"
    );
    assert_no_target_jump(done.schedule.as_ref().unwrap(), s.time_s);
}

/// Every joint target of the run moves by less than 5e-3 rad within 1 ms: the steady
/// gaits move at most A w = 0.6 rad/s, a blend of two gaits over a tenth of a cycle
/// (0.4 s, half of it for a change of chains) at most about 3 rad/s; a jump would be of
/// the order of the amplitudes (0.1-0.4 rad) within one step.
fn assert_no_target_jump(schedule: &GaitSequence, duration: f64) {
    let f = Formation::imc();
    let h = 1e-3;
    let angles = |t: f64| -> Vec<(f64, f64)> {
        (0..f.jms().len())
            .map(|k| match schedule.targets(k, t) {
                JointTargets::Active { pitch, yaw } => (pitch, yaw),
                JointTargets::Inactive => (0.0, 0.0),
            })
            .collect()
    };
    let mut last = angles(0.0);
    let mut t = 0.0;
    while t < duration {
        t += h;
        let now = angles(t);
        for (a, b) in last.iter().zip(&now) {
            let step = (a.0 - b.0).abs().max((a.1 - b.1).abs());
            assert!(step < 5e-3, "a target jumps by {step} rad at t = {t} s");
        }
        last = now;
    }
    assert!(schedule.change_list().len() > 1);
}

#[test]
fn the_circle_is_followed_with_the_heading_tangent_within_25_mm_rms() {
    let s = run(
        "circle",
        Path::preset("circle").unwrap(),
        HeadingMode::Tangent,
        EngineConfig::default(),
    )
    .summary;
    assert!(s.reached, "{s:?}");
    assert!(s.cross_track_rms_mm <= 25.0, "{}", s.cross_track_rms_mm);
    // The robot turns a whole turn, its heading within 10 deg RMS of the tangent.
    assert!(
        s.heading_rms_deg.unwrap() <= 10.0,
        "{:?}",
        s.heading_rms_deg
    );
}

/// The square on a joint-level engine: within twice the shape engine's figures.
fn assert_square_within_twice(name: &str, drive: wormesh_sim::engine::rapier::Drive) {
    let s = run(
        name,
        Path::preset("square").unwrap(),
        HeadingMode::Hold,
        EngineConfig::rapier(drive),
    )
    .summary;
    assert!(s.reached, "{s:?}");
    assert!(s.cross_track_rms_mm <= 30.0, "{}", s.cross_track_rms_mm);
    assert!(s.cross_track_max_mm <= 80.0, "{}", s.cross_track_max_mm);
    assert!(s.final_error_mm <= 40.0, "{}", s.final_error_mm);
}

#[test]
fn the_rapier_engine_follows_the_square_within_twice_the_shape_figures() {
    assert_square_within_twice("square-rapier", wormesh_sim::engine::rapier::Drive::Servo);
}

#[test]
fn the_firmware_drive_follows_the_square_within_twice_the_shape_figures() {
    // The gait changes travel as CAN frames on the simulated bus; the nodes blend them.
    assert_square_within_twice(
        "square-firmware",
        wormesh_sim::engine::rapier::Drive::Firmware,
    );
}

#[test]
fn the_builtin_table_is_what_the_engine_measures_today() {
    // A table that the engine no longer reproduces would steer by stale numbers:
    // re-measure gaits spread over it (both chains, every kind of gait).
    let f = Formation::imc();
    let table = VelocityTable::builtin().unwrap();
    table.check_formation(&f).unwrap();
    let n = table.entries.len();
    for k in [0, n / 7, 2 * n / 5, n / 2 + 3, 4 * n / 5, n - 1] {
        let e = &table.entries[k];
        let (s, offset) = measure_stride(
            &f,
            &flat(),
            &EngineConfig::default(),
            &e.gait,
            table.lattice.w,
        )
        .unwrap();
        assert!(
            (offset - e.offset).abs() <= 1e-9,
            "entry {k}: offset {offset}"
        );
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 + 1e-6 * b.abs();
        assert!(
            close(s.dx, e.stride.dx)
                && close(s.dy, e.stride.dy)
                && close(s.dtheta, e.stride.dtheta),
            "entry {k} ({}) measures {s:?} against {:?}: remake {BUILTIN_FILE} with \
             `wormesh control table -o {BUILTIN_FILE} --force`",
            e.gait.label(),
            e.stride
        );
    }
}
