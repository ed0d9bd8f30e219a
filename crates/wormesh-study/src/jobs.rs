//! The one-gait jobs behind `wormesh simulate`, `predict`, `shape` and `gait targets`:
//! each runs a gait, writes its outputs (CSV, JSON summary, plot) and returns what it
//! measured, so that the command line only prints.

use crate::error::StudyError;
use crate::outputs::{safe_name, Rerun, RunFolder, Status};
use crate::progress::{Cancel, Progress};
use crate::record::{Record, Recorded};
use crate::reproduce::corner_bodies;
use crate::source::Source;
use std::path::{Path, PathBuf};
use wormesh_core::analysis::{summarize, MotionSummary};
use wormesh_core::gait::JointTargets;
use wormesh_core::kinematics::{predict as kinematic_prediction, Prediction, SideVelocityModel};
use wormesh_core::shape::ShapeSolver;
use wormesh_core::trajectory::Trajectory;
use wormesh_core::{Formation, Gait};
use wormesh_export::replay::{ReplayOptions, ReplayWritten};
use wormesh_export::summary::{
    engine_settings, write_json, CmSinkage, Inputs, Motion, PredictionSummary, Provenance,
    ShapeSummary, SimulationSummary,
};
use wormesh_export::trajectory::{write_trajectory, TrajectoryWriter};
use wormesh_export::{mm, plot, write_file};
use wormesh_sim::engine::{RUNAWAY_SPEED, RUNAWAY_SPIN};
use wormesh_sim::{EngineConfig, RunConfig, Simulation, Terrain};

/// A simulation of one gait.
#[derive(Debug)]
pub struct Simulate {
    /// The formation.
    pub formation: Formation,
    /// The gait.
    pub gait: Gait,
    /// The ground.
    pub terrain: Terrain,
    /// The engine.
    pub engine: EngineConfig,
    /// Wave cycles.
    pub cycles: f64,
    /// Cycles left out of the averages at the start (None: one when there are two or
    /// more, else none).
    pub skip_cycles: Option<usize>,
    /// Time step, s (None: the engine's default).
    pub dt: Option<f64>,
    /// Output folder; None: nothing written (the results only returned, as the Python
    /// package asks for them).
    pub out: Option<PathBuf>,
    /// Replace a folder that holds another run's results.
    pub force: bool,
    /// Draw every CM's path in the plot (else the corners and the centre).
    pub all_cms: bool,
    /// A rerun recording and an animation of the run (docs/replay.md).
    pub replay: ReplayOptions,
    /// What asked for it.
    pub provenance: Provenance,
}

/// Most trajectory samples a run writes (about 2 GB of CSV for the 3x3 mesh).
pub const MAX_SAMPLES: f64 = 1e7;

/// The default output folder of `command` for a gait (and what else sets the run apart:
/// a non-default engine, formation or terrain), e.g. `out/simulate/table3-rapier`.
pub fn default_folder(command: &str, parts: &[&str]) -> PathBuf {
    let name = parts
        .iter()
        .filter(|p| !p.is_empty())
        .copied()
        .collect::<Vec<_>>()
        .join("-");
    Path::new("out").join(command).join(safe_name(&name))
}

/// The settings of a run of `gait` on `formation` over `terrain` with `engine`.
fn run_settings(
    formation: &Formation,
    gait: &Gait,
    terrain: Option<&Terrain>,
    engine: serde_json::Value,
    run: serde_json::Value,
) -> serde_json::Value {
    serde_json::json!({
        "inputs": Inputs::of(formation, gait, terrain),
        "engine": engine,
        "run": run,
    })
}

/// A finished (or interrupted) simulation.
#[derive(Debug, Clone)]
pub struct Simulated {
    /// The summary (written as `summary.json`).
    pub summary: SimulationSummary,
    /// The motion over the averaged cycles, SI.
    pub motion: MotionSummary,
    /// The bodies the plot shows.
    pub shown: Vec<String>,
    /// The summary file (None: nothing written).
    pub summary_json: Option<PathBuf>,
    /// The plot (PNG; an SVG beside it; None: nothing written).
    pub plot: Option<PathBuf>,
    /// The ground-frame trajectory of the COM and every CM, SI.
    pub trajectory: Trajectory,
    /// The replay's files.
    pub replay: ReplayWritten,
    /// What [`simulate_recording`] was asked to record (empty from [`simulate`]).
    pub recorded: Recorded,
}

/// Steps between flushes of the trajectory file and progress reports.
const REPORT_EVERY: usize = 64;

/// Runs `job`, streaming the trajectory to `trajectory.csv` in its folder, then writes
/// `summary.json` and the plot `paths.png`. An unstable run stops with an error that
/// names the file holding the trajectory up to there; Ctrl-C (`cancel`) stops it with the
/// finished cycles summarised (`interrupted` in the summary).
pub fn simulate(
    job: &Simulate,
    progress: &dyn Progress,
    cancel: &Cancel,
) -> Result<Simulated, StudyError> {
    simulate_recording(job, Record::default(), progress, cancel)
}

/// [`simulate`], recording at every trajectory sample the parts of the engine's scene
/// `record` names ([`Simulated::recorded`]; each costs a scene per sample).
pub fn simulate_recording(
    job: &Simulate,
    record: Record,
    progress: &dyn Progress,
    cancel: &Cancel,
) -> Result<Simulated, StudyError> {
    let wall = std::time::Instant::now();
    let (formation, gait) = (&job.formation, &job.gait);
    let skip = match job.skip_cycles {
        Some(k) if k as f64 >= job.cycles => {
            return Err(StudyError::out_of_range(
                "--skip-cycles",
                k,
                &format!("fewer than --cycles ({})", job.cycles),
            ))
        }
        Some(k) => k,
        None => usize::from(job.cycles >= 2.0),
    };
    crate::replay::check(&job.replay, job.cycles)?;
    let run = RunConfig {
        cycles: job.cycles,
        dt: job.dt,
    };
    // The set-up (the shape engine's body model: closed shapes over a cycle, 40 s for a
    // 6x6 mesh; the rapier engine's world) has no steps to count.
    progress.start("setting up the engine", 0);
    let sim = Simulation::new(
        formation,
        Box::new(gait.clone()),
        &job.terrain,
        &job.engine,
        run,
    );
    progress.finish();
    let sim = sim?;
    if sim.total_steps() as f64 > MAX_SAMPLES {
        return Err(StudyError::out_of_range(
            "--cycles / --dt",
            format!(
                "{} steps ({} cycles of {} steps)",
                sim.total_steps(),
                job.cycles,
                (gait.period() / sim.dt()).round()
            ),
            &format!("at most {MAX_SAMPLES:e} trajectory samples (about 2 GB of CSV)"),
        ));
    }
    let Some(out) = &job.out else {
        return run_simulation(job, None, sim, (skip, record), wall, progress, cancel);
    };
    let source = Source::Engine(job.engine.clone());
    let engine = serde_json::json!({
        "name": source.name(),
        "settings": engine_settings(&job.engine, Some(sim.dt())),
    });
    let mut folder = RunFolder::claim(
        out,
        "simulate",
        run_settings(
            formation,
            gait,
            Some(&job.terrain),
            engine,
            serde_json::json!({"cycles": job.cycles, "skip_cycles": skip}),
        ),
        job.provenance.clone(),
        Rerun::Replace,
        job.force,
    )?;
    // Files of an earlier run without a record would otherwise stay beside a failed one.
    folder.clear(&["summary.json", "paths.png", "paths.svg"]);
    let result = run_simulation(
        job,
        Some((out, &mut folder)),
        sim,
        (skip, record),
        wall,
        progress,
        cancel,
    );
    match result {
        Ok(done) if done.summary.interrupted => {
            let at = format!("stopped at t = {:.2} s", done.summary.sim_s);
            folder.end(Status::Interrupted, Some(at))?;
            Ok(done)
        }
        other => folder.close(other),
    }
}

fn run_simulation(
    job: &Simulate,
    mut folder: Option<(&PathBuf, &mut RunFolder)>,
    mut sim: Simulation,
    (skip, record): (usize, Record),
    wall: std::time::Instant,
    progress: &dyn Progress,
    cancel: &Cancel,
) -> Result<Simulated, StudyError> {
    let (formation, gait) = (&job.formation, &job.gait);
    let csv_path = folder.as_ref().map(|(out, _)| out.join("trajectory.csv"));
    let mut csv = match (&csv_path, &mut folder) {
        (Some(path), Some((_, folder))) => {
            let mut csv = TrajectoryWriter::create(path, &sim.trajectory.bodies)?;
            folder.wrote(path)?;
            csv.write_new(&sim.trajectory)?;
            Some(csv)
        }
        _ => None,
    };
    let source = Source::Engine(job.engine.clone());
    let mut recorder = crate::replay::recorder(
        &job.replay,
        formation,
        Some(&job.terrain),
        gait,
        format!("{} on {}, {}", gait.name, formation.name, source.label()),
        &serde_json::json!({
            "engine": source.name(),
            "terrain": job.terrain.name(),
            "cycles": job.cycles,
            "dt_s": sim.dt(),
            "command": job.provenance.command,
            "wormesh": job.provenance.wormesh,
        }),
    )?;
    let mut scene = wormesh_sim::Scene::default();
    crate::replay::capture(&mut sim, &mut recorder, &mut scene)?;
    let mut recorded = Recorded::new(record, formation.cells().len(), formation.jms().len());
    let mut sampled = wormesh_sim::Scene::default();
    let mut keep = |sim: &mut Simulation, recorded: &mut Recorded| {
        if record.any() {
            let has = sim.scene(&mut sampled);
            recorded.push(sim.time(), has.then_some(&sampled));
        }
    };
    keep(&mut sim, &mut recorded);
    progress.start("simulating", sim.total_steps() as u64);
    let mut written = Ok(());
    let mut reported = 0;
    let stepped = loop {
        if sim.done() {
            break Ok(());
        }
        if let Err(e) = sim.step() {
            break Err(e);
        }
        crate::replay::capture(&mut sim, &mut recorder, &mut scene)?;
        keep(&mut sim, &mut recorded);
        let n = sim.steps_done();
        if n.is_multiple_of(REPORT_EVERY) || sim.done() {
            if let Some(csv) = &mut csv {
                written = csv.write_new(&sim.trajectory).and_then(|_| csv.flush());
            }
            progress.advance((n - reported) as u64);
            reported = n;
        }
        if written.is_err() || cancel.is_cancelled() {
            break Ok(());
        }
    };
    progress.finish();
    written?;
    let replay = crate::replay::finish(recorder)?;
    if let Some((_, folder)) = &mut folder {
        for file in replay
            .rerun
            .iter()
            .map(|r| &r.0)
            .chain(replay.gif.iter().map(|g| &g.0))
        {
            folder.wrote(file)?;
        }
    }
    if let Some(csv) = &mut csv {
        csv.write_new(&sim.trajectory)?;
        csv.flush()?;
    }
    if let Err(e) = stepped {
        let kept = match &csv_path {
            Some(path) => format!(
                "; the trajectory up to there ({} samples) is in {}",
                sim.trajectory.len(),
                path.display()
            ),
            None => String::new(),
        };
        return Err(StudyError::Invalid(format!("{e}{kept}")));
    }
    let interrupted = !sim.done();
    let period = gait.period();
    let sim_s = sim.time();
    let summary = summarize(&sim.trajectory, period, skip.min(sim_s as usize))
        .or_else(|| summarize(&sim.trajectory, period, 0))
        .ok_or_else(|| {
            StudyError::Invalid(format!(
                "{sim_s:.3} s of simulated time is less than one whole cycle ({period:.3} s): nothing to average{}",
                if interrupted { " (interrupted)" } else { "" }
            ))
        })?;
    let st = &sim.stats;
    let diagnostics = sim.diagnostics();
    let joints = diagnostics.joints.as_ref();
    let [first, last] = summary.chain_end_travel(formation, gait.active);
    let shown = corner_bodies(formation);
    let frame = Some(summary.frame_heading);
    let mut plot_png = None;
    if let Some((out, folder)) = &mut folder {
        let stem = out.join("paths");
        let figure = crate::figures::paths_plot(
            gait,
            formation,
            &format!("{}, {} cycles", source.label(), job.cycles),
            &sim.trajectory,
            frame,
            job.all_cms,
            Some(&job.terrain),
        );
        for file in plot::write(&stem, &figure)? {
            folder.wrote(&file)?;
        }
        plot_png = Some(stem.with_extension("png"));
    }
    let wall_s = wall.elapsed().as_secs_f64();
    let record = SimulationSummary {
        motion: Motion::new(
            formation,
            gait,
            [summary.v_x, summary.v_y],
            summary.omega,
            summary.heading_per_cycle,
            summary.turning_radius,
            summary.cycles as f64,
        ),
        first_ends_mm_per_cycle: mm(first),
        last_ends_mm_per_cycle: mm(last),
        engine: source.name().to_string(),
        engine_label: source.label().to_string(),
        drive: match &job.engine {
            EngineConfig::Rapier(c) => Some(c.drive.name().to_string()),
            _ => None,
        },
        engine_settings: engine_settings(&job.engine, Some(sim.dt())),
        terrain: job.terrain.name(),
        sim_s,
        wall_s,
        real_time_factor: sim_s / wall_s,
        dt_s: sim.dt(),
        cycles_simulated: sim_s / period,
        skip_cycles: skip,
        slip: st.slip_ratio(),
        per_cycle_displacement_mm: summary
            .per_cycle_displacement
            .iter()
            .filter(|(n, _)| n != "COM")
            .map(|(n, d)| (n.clone(), mm(*d)))
            .collect(),
        normal_force_range_n: [st.normal_range.0, st.normal_range.1],
        max_sinkage_mm: mm(st.max_depth),
        sinkage_per_cm_mm: formation
            .cells()
            .iter()
            .zip(st.cm_sinkage())
            .map(|(c, (mean, max))| {
                (
                    c.name(),
                    CmSinkage {
                        mean: mm(mean),
                        max: mm(max),
                    },
                )
            })
            .collect(),
        ground_power_mw: st.mean_ground_power().map(|w| w * 1e3),
        loaded_contacts_range: [st.contacts_range.0, st.contacts_range.1],
        closure_residual_mm: mm(diagnostics.closure_residual.unwrap_or(0.0)),
        reused_steps: diagnostics.reused_steps,
        joint_tracking_rms_deg: joints.and_then(|j| j.tracking_rms).map(f64::to_degrees),
        joint_tracking_max_deg: joints.and_then(|j| j.tracking_max).map(f64::to_degrees),
        loop_gap_rms_mm: joints.map(|j| mm(j.loop_gap_rms)),
        loop_gap_max_mm: joints.map(|j| mm(j.loop_gap_max)),
        interrupted,
        trajectory_csv: csv_path
            .as_ref()
            .map(|p| p.display().to_string())
            .unwrap_or_default(),
        inputs: Inputs::of(formation, gait, Some(&job.terrain)),
        provenance: job.provenance.clone(),
    };
    let mut summary_json = None;
    if let Some((out, folder)) = &mut folder {
        let path = out.join("summary.json");
        write_json(&path, &record)?;
        folder.wrote(&path)?;
        summary_json = Some(path);
    }
    Ok(Simulated {
        summary: record,
        motion: summary,
        shown,
        summary_json,
        plot: plot_png,
        trajectory: sim.trajectory,
        replay,
        recorded,
    })
}

/// A kinematic prediction (Eqs. 2-9) of `gait` on `formation` over `cycles` cycles,
/// sampled `samples_per_cycle` times a cycle: `trajectory.csv` and `summary.json` in
/// `out` (claimed as [`RunFolder`]; `force` replaces another run's results; None: nothing
/// written).
pub fn predict(
    formation: &Formation,
    gait: &Gait,
    model: &dyn SideVelocityModel,
    (cycles, samples_per_cycle): (f64, usize),
    (out, force): (Option<&Path>, bool),
    provenance: Provenance,
) -> Result<(Prediction, PredictionSummary), StudyError> {
    if !(cycles.is_finite() && cycles > 0.0 && cycles <= 1e6) {
        return Err(StudyError::out_of_range(
            "--cycles",
            cycles,
            "a number in (0, 1e6]",
        ));
    }
    if !(1..=10_000).contains(&samples_per_cycle) {
        return Err(StudyError::out_of_range(
            "--samples-per-cycle",
            samples_per_cycle,
            "1..=10000",
        ));
    }
    if cycles * samples_per_cycle as f64 > MAX_SAMPLES {
        return Err(StudyError::out_of_range(
            "--cycles x --samples-per-cycle",
            cycles * samples_per_cycle as f64,
            &format!("at most {MAX_SAMPLES:e} trajectory samples"),
        ));
    }
    let mut folder = match out {
        Some(out) => Some(RunFolder::claim(
            out,
            "predict",
            run_settings(
                formation,
                gait,
                None,
                serde_json::json!({"name": "kinematics", "model": model.name()}),
                serde_json::json!({"cycles": cycles, "samples_per_cycle": samples_per_cycle}),
            ),
            provenance.clone(),
            Rerun::Replace,
            force,
        )?),
        None => None,
    };
    let result = (|| {
        let p = kinematic_prediction(formation, gait, model, cycles, samples_per_cycle);
        // The engines' runaway limits.
        let t = &p.twist;
        if !(t.v_x.hypot(t.v_y) <= RUNAWAY_SPEED && t.omega.abs() <= RUNAWAY_SPIN) {
            return Err(StudyError::Invalid(format!(
                "the {} model predicts a body velocity beyond any physical range (v_x = {:e}, v_y = {:e} m/s, omega = {:e} rad/s; allowed: a speed up to {RUNAWAY_SPEED} m/s, a turn up to {RUNAWAY_SPIN} rad/s): its coefficients are not a model of this robot; nothing written",
                p.model, t.v_x, t.v_y, t.omega
            )));
        }
        let (Some(out), Some(folder)) = (out, folder.as_mut()) else {
            let summary = PredictionSummary::new(formation, gait, &p, "", provenance);
            return Ok((p, summary));
        };
        let csv = out.join("trajectory.csv");
        write_trajectory(&csv, &p.trajectory)?;
        folder.wrote(&csv)?;
        let summary =
            PredictionSummary::new(formation, gait, &p, &csv.display().to_string(), provenance);
        let path = out.join("summary.json");
        write_json(&path, &summary)?;
        folder.wrote(&path)?;
        Ok((p, summary))
    })();
    match &mut folder {
        Some(folder) => folder.close(result),
        None => result,
    }
}

/// The solved shapes of [`shape`], SI: one row an instant.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Shapes {
    /// The instants, s.
    pub t: Vec<f64>,
    /// Closure residual of each instant, m.
    pub residual_m: Vec<f64>,
    /// Spring energy of each instant, J.
    pub energy_j: Vec<f64>,
    /// Every CM's pose at each instant (instant-major, CMs in the formation's order): x, y,
    /// z in m and roll, pitch, yaw in rad, in the mesh frame.
    pub poses: Vec<[f64; 6]>,
}

/// The closed mesh shape of `gait` at `samples` instants of one cycle: `shape.csv` (every
/// CM's pose, mm and degrees) in `out` (None: nothing written), its summary and the
/// shapes; `progress` counts the instants; `replay` records the shapes standing at the
/// origin (one cycle).
pub fn shape(
    formation: &Formation,
    gait: &Gait,
    samples: usize,
    (out, force): (Option<&Path>, bool),
    provenance: Provenance,
    progress: &dyn Progress,
    replay: &ReplayOptions,
) -> Result<(ShapeSummary, Shapes, ReplayWritten), StudyError> {
    if !(1..=100_000).contains(&samples) {
        return Err(StudyError::out_of_range("--samples", samples, "1..=100000"));
    }
    wormesh_core::shape::check_size(formation)?;
    crate::replay::check(replay, 1.0)?;
    let mut folder = match out {
        Some(out) => Some(RunFolder::claim(
            out,
            "shape",
            run_settings(
                formation,
                gait,
                None,
                serde_json::Value::Null,
                serde_json::json!({"samples": samples}),
            ),
            provenance.clone(),
            Rerun::Replace,
            force,
        )?),
        None => None,
    };
    let mut recorder = crate::replay::recorder(
        replay,
        formation,
        None,
        gait,
        format!("{} on {}: the closed mesh shape", gait.name, formation.name),
        &serde_json::json!({"samples": samples, "command": provenance.command}),
    )?;
    let mut scene = wormesh_sim::Scene::default();
    let mut solver = ShapeSolver::new(formation, gait);
    let mut text = String::from("t_s,residual_mm,residual_deg,energy_mJ");
    for c in formation.cells() {
        for q in ["x_mm", "y_mm", "z_mm", "roll_deg", "pitch_deg", "yaw_deg"] {
            text.push_str(&format!(",{}_{q}", c.name()));
        }
    }
    text.push('\n');
    let mut shapes = Shapes::default();
    let (mut res_m, mut res_rad, mut max_angle, mut max_energy, mut iters) =
        (0.0f64, 0.0f64, 0.0f64, 0.0f64, 0);
    progress.start("mesh shape", samples as u64);
    for k in 0..samples {
        let t = gait.period() * k as f64 / samples as f64;
        let s = solver.solve(t);
        if let Some(r) = recorder.as_mut().filter(|r| r.wants(t)) {
            crate::replay::shape_scene(formation, &s, &mut scene);
            r.record(&scene)?;
        }
        progress.advance(1);
        res_m = res_m.max(s.residual_m);
        res_rad = res_rad.max(s.residual_rad);
        max_angle = max_angle.max(s.max_passive_angle(formation));
        max_energy = max_energy.max(s.energy);
        iters = iters.max(s.iterations);
        shapes.t.push(t);
        shapes.residual_m.push(s.residual_m);
        shapes.energy_j.push(s.energy);
        text.push_str(&format!(
            "{t:.6},{:.3e},{:.3e},{:.6}",
            s.residual_m * 1e3,
            s.residual_rad.to_degrees(),
            s.energy * 1e3
        ));
        for p in &s.cms {
            let v = p.translation.vector;
            let (r, pi, y) = p.rotation.euler_angles();
            shapes.poses.push([v.x, v.y, v.z, r, pi, y]);
            for x in [
                v.x * 1e3,
                v.y * 1e3,
                v.z * 1e3,
                r.to_degrees(),
                pi.to_degrees(),
                y.to_degrees(),
            ] {
                text.push_str(&format!(",{x:.6}"));
            }
        }
        text.push('\n');
    }
    progress.finish();
    let written = crate::replay::finish(recorder)?;
    let mut shape_csv = String::new();
    if let (Some(out), Some(folder)) = (out, folder.as_mut()) {
        let path = out.join("shape.csv");
        write_file(&path, &text)?;
        folder.wrote(&path)?;
        for file in written
            .rerun
            .iter()
            .map(|r| &r.0)
            .chain(written.gif.iter().map(|g| &g.0))
        {
            folder.wrote(file)?;
        }
        folder.end(Status::Finished, None)?;
        shape_csv = path.display().to_string();
    }
    let summary = ShapeSummary {
        gait: gait.name.clone(),
        formation: formation.name.clone(),
        closure_equations: solver.equations(),
        free_angles: solver.unknowns(),
        residual_mm: res_m * 1e3,
        residual_deg: res_rad.to_degrees(),
        closed: res_m < 1e-9 && res_rad < 1e-9,
        max_passive_angle_deg: max_angle.to_degrees(),
        passive_range_deg: formation.morphology.roll_limit.to_degrees(),
        max_energy_mj: max_energy * 1e3,
        max_iterations: iters,
        samples,
        shape_csv,
        provenance,
    };
    Ok((summary, shapes, written))
}

/// The joint targets (Eq. 1, every joint of Table 1) and motor targets (phi_1, phi_2 of
/// every active JM) of `gait` over one cycle at `samples` instants, as CSV text in
/// degrees, and the number of active JMs.
pub fn targets(
    formation: &Formation,
    gait: &Gait,
    samples: usize,
) -> Result<(String, usize), StudyError> {
    if !(1..=100_000).contains(&samples) {
        return Err(StudyError::out_of_range("--samples", samples, "1..=100000"));
    }
    let active: Vec<usize> = (0..formation.jms().len())
        .filter(|&k| gait.wave(k).is_some())
        .collect();
    let mut header = vec!["t_s".to_string()];
    for &k in &active {
        let names = formation.jms()[k].joint_names();
        for n in &names[..4] {
            header.push(format!("{n}_deg"));
        }
        header.push(format!("{}_phi1_deg", formation.jms()[k].name));
        header.push(format!("{}_phi2_deg", formation.jms()[k].name));
    }
    let mut text = header.join(",") + "\n";
    for i in 0..samples {
        let t = gait.period() * i as f64 / samples as f64;
        let mut row = vec![format!("{t:.6}")];
        for &k in &active {
            if let JointTargets::Active { pitch, yaw } = gait.targets(k, t) {
                for a in [pitch, pitch, yaw, yaw] {
                    row.push(format!("{:.6}", a.to_degrees()));
                }
            }
            match gait.motor_targets(k, t)? {
                Some((p1, p2)) => {
                    row.push(format!("{:.6}", p1.to_degrees()));
                    row.push(format!("{:.6}", p2.to_degrees()));
                }
                None => row.extend([String::new(), String::new()]),
            }
        }
        text.push_str(&row.join(","));
        text.push('\n');
    }
    Ok((text, active.len()))
}
