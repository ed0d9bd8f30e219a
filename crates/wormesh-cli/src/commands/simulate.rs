//! `wormesh simulate`: the contact simulation of a gait (the shape-driven engine or the
//! joint-level rapier engine).

use crate::args::stem;
use crate::args::{say_replay, EngineArgs, GaitArgs, ReplayArgs};
use crate::progress::{cancel, Bar};
use crate::say::say;
use anyhow::Result;
use std::path::PathBuf;
use wormesh_export::summary::Provenance;
use wormesh_study::jobs::{default_folder, simulate, Simulate};
use wormesh_study::StudyError;

/// Options of `wormesh simulate`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub gait: GaitArgs,
    /// A terrain TOML file [default: flat ground, mu = 0.5].
    #[arg(long, short = 't')]
    pub terrain: Option<String>,
    #[command(flatten)]
    pub engine: EngineArgs,
    /// Wave cycles to simulate.
    #[arg(long, default_value_t = 5.0)]
    pub cycles: f64,
    /// Cycles left out of the averages at the start, fewer than --cycles [default: 1, or
    /// 0 for a run shorter than 2 cycles].
    #[arg(long)]
    pub skip_cycles: Option<usize>,
    /// Time step, s [default: period/200 shape, 0.5 ms shape-inertial, 1/60 s rapier,
    /// 1/240 s rapier-firmware].
    #[arg(long)]
    pub dt: Option<f64>,
    /// Output directory [default: out/simulate/<gait>, with the engine, formation and
    /// terrain when they are not the defaults].
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Replace the results of another run in the output directory.
    #[arg(long)]
    pub force: bool,
    /// Print one JSON object instead of the text summary.
    #[arg(long)]
    pub json: bool,
    /// Draw every CM's path in paths.png, not only the corners and the centre.
    #[arg(long)]
    pub all_cms: bool,
    #[command(flatten)]
    pub replay: ReplayArgs,
}

/// Runs `wormesh simulate`.
pub fn run(args: &Args) -> Result<()> {
    let engine = args.engine.engine()?;
    let (formation, gait) = args.gait.load()?;
    let terrain = wormesh_study::inputs::terrain(args.terrain.as_deref())?;
    let out = args.out.clone().unwrap_or_else(|| {
        let engine = args.engine.name();
        default_folder(
            "simulate",
            &[
                &gait.name,
                if engine == "shape" { "" } else { engine },
                args.gait.formation.as_deref().map(stem).unwrap_or(""),
                args.terrain.as_deref().map(stem).unwrap_or(""),
            ],
        )
    });
    let job = Simulate {
        formation,
        gait,
        terrain,
        engine,
        cycles: args.cycles,
        skip_cycles: args.skip_cycles,
        dt: args.dt,
        out: Some(out.clone()),
        force: args.force,
        all_cms: args.all_cms,
        replay: args.replay.options()?,
        provenance: Provenance::of_this_process(),
    };
    let done = simulate(&job, &Bar::new(args.json), &cancel())?;
    let s = &done.summary;
    let m = &s.motion;
    if args.json {
        say!("{}", serde_json::to_string(s)?);
    } else {
        let (formation, gait) = (&job.formation, &job.gait);
        say!(
            "wormesh simulate: {} on {}, {}",
            gait.name,
            formation.name,
            s.engine_label
        );
        say!("  {}", wormesh_export::table::gait_line(formation, gait));
        say!("  terrain: {}", s.terrain);
        say!(
            "  {:.1} s simulated ({:.2} cycles, dt {:.4} s) in {:.2} s wall: {:.0}x real time",
            s.sim_s,
            s.cycles_simulated,
            s.dt_s,
            s.wall_s,
            s.real_time_factor
        );
        say!(
            "  mean body velocity over {} cycles (gait frame: y along the active chains)",
            m.cycles
        );
        say!(
            "    v_x {:>9.4} mm/s (transverse)   v_y {:>9.4} mm/s (along)",
            m.v_x_mm_s,
            m.v_y_mm_s
        );
        say!(
            "    heading {:.4} deg/s, {:.4} deg per cycle; turning radius {}",
            m.omega_deg_s,
            m.heading_deg_per_cycle,
            m.turning_radius_mm
                .map(|r| format!("{r:.0} mm"))
                .unwrap_or_else(|| "none (straight)".into())
        );
        let travel: Vec<String> = done
            .shown
            .iter()
            .filter_map(|n| Some(format!("{n} {:.2}", s.per_cycle_displacement_mm.get(n)?)))
            .collect();
        say!("  travel per cycle (mm): {}", travel.join(", "));
        say!(
            "  contacts: {}-{} loaded, normal force {:.3}-{:.2} N, sinkage up to {:.3} mm, slip {} of body speed, friction power {}",
            s.loaded_contacts_range[0],
            s.loaded_contacts_range[1],
            s.normal_force_range_n[0],
            s.normal_force_range_n[1],
            s.max_sinkage_mm,
            s.slip
                .map(|v| format!("{v:.3}"))
                .unwrap_or_else(|| "- (no motion)".into()),
            s.ground_power_mw
                .map(|p| format!("{p:.3} mW"))
                .unwrap_or_else(|| "-".into())
        );
        let cms = &s.sinkage_per_cm_mm;
        let deepest = cms.iter().max_by(|a, b| a.1.max.total_cmp(&b.1.max));
        if let Some((name, d)) = deepest {
            let (lo, hi) = cms.values().fold((f64::INFINITY, 0.0_f64), |(lo, hi), c| {
                (lo.min(c.mean), hi.max(c.mean))
            });
            say!(
                "  sinkage per CM: mean {lo:.3}-{hi:.3} mm, deepest {name} {:.3} mm",
                d.max
            );
        }
        if let (Some(gap_rms), Some(gap_max)) = (s.loop_gap_rms_mm, s.loop_gap_max_mm) {
            let tracking = match (s.joint_tracking_rms_deg, s.joint_tracking_max_deg) {
                (Some(rms), Some(max)) => {
                    format!("tracking {rms:.3} deg RMS ({max:.3} max) after the first cycle")
                }
                _ => {
                    "tracking not measured (the run ended within the first cycle, the servos' ramp)"
                        .into()
                }
            };
            say!("  joints: {tracking}; loop welds gap {gap_rms:.3} mm RMS ({gap_max:.3} max)");
        }
        if s.interrupted {
            say!("  interrupted: the summary covers the finished cycles");
        }
        let shown = |p: &Option<PathBuf>| p.as_ref().map(|p| p.display().to_string());
        say!(
            "  wrote {}, {}, {}",
            s.trajectory_csv,
            shown(&done.summary_json).unwrap_or_default(),
            shown(&done.plot).unwrap_or_default()
        );
        say_replay(&done.replay)?;
    }
    if s.interrupted {
        return Err(StudyError::Interrupted(format!(
            "stopped at t = {:.2} s; finished results kept in {}",
            s.sim_s,
            out.display()
        ))
        .into());
    }
    Ok(())
}
