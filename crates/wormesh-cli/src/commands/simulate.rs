//! `wormesh simulate`: the contact simulation of a gait (the shape-driven engine or the
//! joint-level rapier engine).

use crate::input::GaitArgs;
use crate::output::{mm, motion_json, Motion};
use crate::plot;
use anyhow::{bail, Context, Result};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use serde_json::json;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;
use wormesh_core::analysis::summarize;
use wormesh_sim::engine::rapier::{Drive, RapierConfig};
use wormesh_sim::{Mode, SimConfig, Simulation};

/// Options of `wormesh simulate`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub gait: GaitArgs,
    /// A terrain TOML file [default: flat ground, mu = 0.5].
    #[arg(long, short = 't')]
    pub terrain: Option<String>,
    /// The engine: `shape` (the shape-driven contact engine) or `rapier` (joint-level
    /// rigid-body dynamics).
    #[arg(long, default_value = "shape")]
    pub engine: String,
    /// Shape engine: `quasi-static` (force balance every step) or `inertial`
    /// (Newton-Euler) [default: quasi-static].
    #[arg(long)]
    pub mode: Option<String>,
    /// Rapier engine: `servo` (ideal position servos) or `firmware` (the firmware nodes
    /// on a simulated CAN bus driving DC motors).
    #[arg(long, default_value = "servo")]
    pub drive: String,
    /// Rapier engine: the longest solver substep, s [default: 1/240].
    #[arg(long)]
    pub substep: Option<f64>,
    /// Rapier engine: Gauss-Seidel iterations per substep [default: 8].
    #[arg(long)]
    pub iterations: Option<usize>,
    /// Wave cycles to simulate.
    #[arg(long, default_value_t = 5.0)]
    pub cycles: f64,
    /// Cycles left out of the averages at the start.
    #[arg(long, default_value_t = 1)]
    pub skip_cycles: usize,
    /// Time step, s [default: period/200 quasi-static, 0.5 ms inertial, 1/60 s rapier
    /// (1/240 s with the firmware drive)].
    #[arg(long)]
    pub dt: Option<f64>,
    /// Output directory [default: out/simulate/<gait>].
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Print one JSON object instead of the text summary.
    #[arg(long)]
    pub json: bool,
}

/// Runs `wormesh simulate`.
pub fn run(args: &Args) -> Result<()> {
    let wall = Instant::now();
    let drive = match args.drive.as_str() {
        "servo" => Drive::Servo,
        "firmware" => Drive::Firmware,
        other => bail!("`--drive {other}` is unknown: allowed `servo` or `firmware`"),
    };
    let mode = match (args.engine.as_str(), args.mode.as_deref()) {
        ("shape", None | Some("quasi-static")) => Mode::QuasiStatic,
        ("shape", Some("inertial")) => Mode::Inertial,
        ("shape", Some(other)) => {
            bail!("`--mode {other}` is unknown: allowed `quasi-static` or `inertial`")
        }
        ("rapier", None) => Mode::Rapier,
        ("rapier", Some(m)) => bail!(
            "`--mode {m}` applies to the shape engine only; the rapier engine takes `--drive servo|firmware`"
        ),
        (other, _) => bail!("`--engine {other}` is unknown: allowed `shape` or `rapier`"),
    };
    if mode != Mode::Rapier && drive != Drive::Servo {
        bail!(
            "`--drive {}` needs `--engine rapier` (the shape engine prescribes the shape)",
            args.drive
        );
    }
    if mode != Mode::Rapier && (args.substep.is_some() || args.iterations.is_some()) {
        bail!(
            "`--substep` and `--iterations` set the rapier engine's solver: add `--engine rapier`"
        );
    }
    let defaults = RapierConfig::default();
    let (formation, gait) = args.gait.load()?;
    let terrain_spec = crate::input::load_terrain(args.terrain.as_deref())?;
    let terrain = terrain_spec.build()?;
    let config = SimConfig {
        mode,
        cycles: args.cycles,
        dt: args.dt,
        rapier: RapierConfig {
            drive,
            substep: args.substep.unwrap_or(defaults.substep),
            iterations: args.iterations.unwrap_or(defaults.iterations),
            ..defaults
        },
        ..SimConfig::default()
    };
    let model = config.body_model(&formation, &gait);
    let mut sim = Simulation::with(&formation, &gait, terrain.as_ref(), model.as_ref(), config)?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("out/simulate").join(&gait.name));
    std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
    let csv_path = out.join("trajectory.csv");
    let mut csv = TrajectoryWriter::create(&csv_path, &sim.trajectory.bodies)?;
    csv.write_from(&sim.trajectory, 0)?;

    let stop = Arc::new(AtomicBool::new(false));
    {
        let stop = stop.clone();
        // A second handler cannot be set in one process (tests run one command each).
        let _ = ctrlc::set_handler(move || stop.store(true, Ordering::SeqCst));
    }
    let bar =
        ProgressBar::with_draw_target(Some(sim.total_steps() as u64), ProgressDrawTarget::hidden());
    bar.set_style(
        ProgressStyle::with_template("{spinner} simulating {bar:40} {percent}% ({eta} left)")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let steps_per_cycle = (gait.period() / sim.dt()).round() as usize;
    let mut failure = None;
    let mut interrupted = false;
    while !sim.done() {
        if stop.load(Ordering::SeqCst) {
            interrupted = true;
            break;
        }
        let before = sim.trajectory.len();
        if let Err(e) = sim.step() {
            failure = Some(e);
            break;
        }
        csv.write_from(&sim.trajectory, before)?;
        if sim.steps_done() % steps_per_cycle.max(1) == 0 {
            csv.flush()?;
        }
        if bar.is_hidden() && wall.elapsed().as_secs_f64() > 1.0 && !args.json {
            bar.set_draw_target(ProgressDrawTarget::stderr());
        }
        bar.set_position(sim.steps_done() as u64);
    }
    bar.finish_and_clear();
    csv.flush()?;
    if let Some(e) = failure {
        bail!(
            "{e}; the trajectory up to there ({} samples) is in {}",
            sim.trajectory.len(),
            csv_path.display()
        );
    }
    let sim_s = sim.time();
    let summary = summarize(
        &sim.trajectory,
        gait.period(),
        args.skip_cycles.min(sim_s as usize),
    )
    .or_else(|| summarize(&sim.trajectory, gait.period(), 0));
    let Some(summary) = summary else {
        bail!(
            "{} of simulated time is less than one whole cycle ({:.3} s): nothing to average{}",
            format_args!("{sim_s:.3} s"),
            gait.period(),
            if interrupted { " (interrupted)" } else { "" }
        );
    };
    let wall_s = wall.elapsed().as_secs_f64();
    let motion = Motion {
        v: [summary.v_x, summary.v_y],
        omega: summary.omega,
        heading_per_cycle: summary.heading_per_cycle,
        turning_radius: summary.turning_radius,
        cycles: summary.cycles as f64,
        period: gait.period(),
    };
    let mut map = motion_json(&formation, &gait, &motion);
    let displacement: serde_json::Map<String, serde_json::Value> = summary
        .per_cycle_displacement
        .iter()
        .filter(|(n, _)| n != "COM")
        .map(|(n, d)| (n.clone(), json!(mm(*d))))
        .collect();
    let st = &sim.stats;
    let joints = sim.joints();
    // Mean per-cycle travel of the active chains' first and last end CMs (Fig. 7 P_odd, P_even).
    let grounding = formation.grounding(gait.active);
    let end_mean = |end: wormesh_core::formation::ChainEnd| {
        let values: Vec<f64> = grounding
            .points
            .iter()
            .filter(|p| p.end == end)
            .filter_map(|p| {
                let name = formation.cells()[p.cell].name();
                summary
                    .per_cycle_displacement
                    .iter()
                    .find(|(n, _)| *n == name)
                    .map(|(_, d)| *d)
            })
            .collect();
        mm(values.iter().sum::<f64>() / values.len().max(1) as f64)
    };
    let extra = json!({
        "first_ends_mm_per_cycle": end_mean(wormesh_core::formation::ChainEnd::First),
        "last_ends_mm_per_cycle": end_mean(wormesh_core::formation::ChainEnd::Last),
        "engine": args.engine,
        "mode": mode.name(),
        "terrain": terrain.name(),
        "sim_s": sim_s,
        "wall_s": wall_s,
        "real_time_factor": sim_s / wall_s,
        "dt_s": sim.dt(),
        "cycles_simulated": sim_s / gait.period(),
        "skip_cycles": args.skip_cycles,
        "slip": st.slip_ratio(),
        "per_cycle_displacement_mm": displacement,
        "normal_force_range_n": [st.normal_range.0, st.normal_range.1],
        "max_sinkage_mm": mm(st.max_depth),
        "loaded_contacts_range": [st.contacts_range.0, st.contacts_range.1],
        // Shape engine: the solved shapes' loop closure; rapier: the welds' largest gap.
        "closure_residual_mm": mm(model
            .as_ref()
            .map(|m| m.closure_residual)
            .or(joints.as_ref().map(|j| j.loop_gap_max))
            .unwrap_or(0.0)),
        "drive": (mode == Mode::Rapier).then(|| drive.name()),
        "joint_tracking_rms_deg": joints.as_ref().map(|j| j.tracking_rms.to_degrees()),
        "joint_tracking_max_deg": joints.as_ref().map(|j| j.tracking_max.to_degrees()),
        "loop_gap_rms_mm": joints.as_ref().map(|j| mm(j.loop_gap_rms)),
        "loop_gap_max_mm": joints.as_ref().map(|j| mm(j.loop_gap_max)),
        "interrupted": interrupted,
        "trajectory_csv": csv_path.display().to_string(),
    });
    if let serde_json::Value::Object(e) = extra {
        map.extend(e);
    }
    let value = serde_json::Value::Object(map);
    std::fs::write(
        out.join("summary.json"),
        serde_json::to_string_pretty(&value)? + "\n",
    )?;
    let png = out.join("paths.png");
    let title = format!(
        "{} on {}: CM paths, {} engine ({})",
        gait.name,
        formation.name,
        args.engine,
        match mode {
            Mode::Rapier => drive.name(),
            m => m.name(),
        }
    );
    let bodies: Vec<&str> = ["M11", "M13", "M31", "M33", "M22"]
        .into_iter()
        .filter(|b| sim.trajectory.bodies.iter().any(|n| n == b))
        .collect();
    plot::write(
        &out.join("paths"),
        &plot::paths(&title, &sim.trajectory, &bodies),
    )?;
    if args.json {
        println!("{}", serde_json::to_string(&value)?);
    } else {
        println!(
            "wormesh simulate: {} on {} ({}), {} engine, {}",
            gait.name,
            formation.name,
            gait.description,
            args.engine,
            match mode {
                Mode::Rapier => format!("{} drive", drive.name()),
                m => format!("{} mode", m.name()),
            }
        );
        println!(
            "  {:.1} s simulated ({:.2} cycles, dt {:.4} s) in {:.2} s wall: {:.0}x real time",
            sim_s,
            sim_s / gait.period(),
            sim.dt(),
            wall_s,
            sim_s / wall_s
        );
        println!(
            "  mean body velocity over {} cycles (gait frame: y along the active chains)",
            summary.cycles
        );
        println!(
            "    v_x {:>9.4} mm/s (transverse)   v_y {:>9.4} mm/s (along)",
            mm(summary.v_x),
            mm(summary.v_y)
        );
        println!(
            "    heading {:.4} deg/s, {:.4} deg per cycle; turning radius {}",
            summary.omega.to_degrees(),
            summary.heading_per_cycle.to_degrees(),
            summary
                .turning_radius
                .map(|r| format!("{:.0} mm", mm(r)))
                .unwrap_or_else(|| "none (straight)".into())
        );
        let d: Vec<String> = summary
            .per_cycle_displacement
            .iter()
            .filter(|(n, _)| bodies.contains(&n.as_str()))
            .map(|(n, d)| format!("{n} {:.2}", mm(*d)))
            .collect();
        println!("  travel per cycle (mm): {}", d.join(", "));
        println!(
            "  contacts: {}-{} loaded, normal force {:.3}-{:.2} N, sinkage up to {:.3} mm, slip {} of body speed",
            st.contacts_range.0, st.contacts_range.1, st.normal_range.0, st.normal_range.1, mm(st.max_depth), st.slip_ratio().map(|s| format!("{s:.3}")).unwrap_or_else(|| "- (no motion)".into())
        );
        if let Some(j) = &joints {
            println!(
                "  joints: tracking {:.3} deg RMS ({:.3} max) after the first cycle; loop welds gap {:.3} mm RMS ({:.3} max)",
                j.tracking_rms.to_degrees(),
                j.tracking_max.to_degrees(),
                mm(j.loop_gap_rms),
                mm(j.loop_gap_max)
            );
        }
        if interrupted {
            println!("  interrupted: the summary covers the finished cycles");
        }
        println!(
            "  wrote {}, {}, {}",
            csv_path.display(),
            out.join("summary.json").display(),
            png.display()
        );
    }
    if interrupted {
        bail!(
            "interrupted at t = {sim_s:.2} s; finished results kept in {}",
            out.display()
        );
    }
    Ok(())
}

/// Writes trajectory rows as they come (mm), so a stopped run keeps what it simulated.
struct TrajectoryWriter {
    w: csv::Writer<std::fs::File>,
}

impl TrajectoryWriter {
    fn create(path: &std::path::Path, bodies: &[String]) -> Result<Self> {
        let mut w =
            csv::Writer::from_path(path).with_context(|| format!("writing {}", path.display()))?;
        let mut header = vec!["t_s".to_string(), "heading_deg".to_string()];
        for b in bodies {
            header.push(format!("{b}_x_mm"));
            header.push(format!("{b}_y_mm"));
        }
        w.write_record(&header)?;
        Ok(Self { w })
    }

    fn write_from(&mut self, tr: &wormesh_core::trajectory::Trajectory, from: usize) -> Result<()> {
        for k in from..tr.len() {
            let mut record = vec![
                format!("{:.6}", tr.t[k]),
                format!("{:.6}", tr.heading[k].to_degrees()),
            ];
            for p in tr.row(k) {
                record.push(format!("{:.6}", p[0] * 1e3));
                record.push(format!("{:.6}", p[1] * 1e3));
            }
            self.w.write_record(&record)?;
        }
        Ok(())
    }

    fn flush(&mut self) -> Result<()> {
        self.w.flush()?;
        Ok(())
    }
}
