//! `wormesh predict`: the kinematic prediction of a gait (Eqs. 2-9).

use crate::input::GaitArgs;
use crate::output::{mm, motion_json, write_trajectory_csv, Motion};
use anyhow::{ensure, Context, Result};
use serde_json::json;
use std::path::PathBuf;
use wormesh_core::kinematics::{predict, Calibrated, NoSlip, Prediction, SideVelocityModel};
use wormesh_core::{Formation, Gait};

/// Options of `wormesh predict`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub gait: GaitArgs,
    /// Wave cycles to predict.
    #[arg(long, default_value_t = 10.0)]
    pub cycles: f64,
    /// Trajectory samples per cycle.
    #[arg(long, default_value_t = 20)]
    pub samples_per_cycle: usize,
    /// Output directory for trajectory.csv [default: out/predict/<gait>].
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// A calibrated side-velocity model (JSON from `wormesh calibrate model`) instead of
    /// the analytic no-slip one.
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// Print one JSON object instead of the text summary.
    #[arg(long)]
    pub json: bool,
}

/// Runs `wormesh predict`.
pub fn run(args: &Args) -> Result<()> {
    ensure!(
        args.cycles.is_finite() && args.cycles > 0.0 && args.cycles <= 1e6,
        "`--cycles` = {} is out of range: allowed a number in (0, 1e6]",
        args.cycles
    );
    ensure!(
        (1..=10_000).contains(&args.samples_per_cycle),
        "`--samples-per-cycle` = {} is out of range: allowed 1..=10000",
        args.samples_per_cycle
    );
    let (formation, gait) = args.gait.load()?;
    let calibrated = match &args.model {
        None => None,
        Some(path) => {
            let text = std::fs::read_to_string(path)
                .with_context(|| format!("reading model {}", path.display()))?;
            let m: Calibrated = serde_json::from_str(&text).with_context(|| {
                format!(
                    "model file {}: not a calibrated model (from `wormesh calibrate model`)",
                    path.display()
                )
            })?;
            ensure!(
                m.is_compatible(),
                "model file {}: {} f1 and {} f2 coefficients, this build expects {} and {}",
                path.display(),
                m.f1.len(),
                m.f2.len(),
                wormesh_core::kinematics::calibrated::F1_FEATURES,
                wormesh_core::kinematics::calibrated::F2_FEATURES
            );
            Some(m)
        }
    };
    let model: &dyn SideVelocityModel = match &calibrated {
        Some(m) => m,
        None => &NoSlip,
    };
    let p = predict(
        &formation,
        &gait,
        model,
        args.cycles,
        args.samples_per_cycle,
    );
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("out/predict").join(&gait.name));
    let csv = out.join("trajectory.csv");
    write_trajectory_csv(&csv, &p.trajectory)?;
    let summary = summary_json(&formation, &gait, &p, &csv);
    std::fs::write(
        out.join("summary.json"),
        serde_json::to_string_pretty(&summary)? + "\n",
    )?;
    if args.json {
        println!("{}", serde_json::to_string(&summary)?);
    } else {
        print_summary(&formation, &gait, &p, &csv);
    }
    Ok(())
}

/// The JSON summary (keys shared with the engines' summaries).
pub fn summary_json(
    formation: &Formation,
    gait: &Gait,
    p: &Prediction,
    csv: &std::path::Path,
) -> serde_json::Value {
    let motion = Motion {
        v: [p.twist.v_x, p.twist.v_y],
        omega: p.twist.omega,
        heading_per_cycle: p.heading_per_cycle(),
        turning_radius: p.turning_radius(),
        cycles: p.cycles,
        period: p.period,
    };
    let mut map = motion_json(formation, gait, &motion);
    let extra = json!({
        "model": p.model,
        "icr_mm": p.icr().map(|c| [mm(c[0]), mm(c[1])]),
        "V_L_mm_s": mm(p.sides.v_l),
        "V_R_mm_s": mm(p.sides.v_r),
        "V_chains_mm_s": p.sides.v_chains.iter().map(|v| mm(*v)).collect::<Vec<_>>(),
        "first_ends_mm_per_cycle": mm(p.sides.v_l.abs() * p.period),
        "last_ends_mm_per_cycle": mm(p.sides.v_r.abs() * p.period),
        "a_mm": mm(p.geometry.a),
        "b_mm": mm(p.geometry.b),
        "c_mm": mm(p.geometry.c),
        "trajectory_csv": csv.display().to_string(),
    });
    if let serde_json::Value::Object(e) = extra {
        map.extend(e);
    }
    serde_json::Value::Object(map)
}

fn print_summary(formation: &Formation, gait: &Gait, p: &Prediction, csv: &std::path::Path) {
    let t = &p.twist;
    println!(
        "wormesh predict: {} on {} ({})",
        gait.name, formation.name, gait.description
    );
    println!(
        "  model {}, {} mechanism; period {:.3} s, {} cycles",
        p.model,
        gait.mechanism.name(),
        p.period,
        p.cycles
    );
    println!(
        "  body velocity (gait frame: y along the active {:?}-chains)",
        gait.active
    );
    println!("    v_x   {:>9.4} mm/s   (transverse)", mm(t.v_x));
    println!("    v_y   {:>9.4} mm/s   (along the chains)", mm(t.v_y));
    println!(
        "    speed {:>9.4} mm/s, direction {:.1} deg from x",
        mm(t.v_x.hypot(t.v_y)),
        t.v_y.atan2(t.v_x).to_degrees()
    );
    println!(
        "    omega {:>9.5} deg/s, {:.4} deg per cycle",
        t.omega.to_degrees(),
        p.heading_per_cycle().to_degrees()
    );
    match p.turning_radius() {
        Some(r) => println!("    turning radius {:.1} mm", mm(r)),
        None => println!("    turning radius: none (straight)"),
    }
    let chains: Vec<String> = p
        .sides
        .v_chains
        .iter()
        .map(|v| format!("{:.4}", mm(*v)))
        .collect();
    println!(
        "  side velocities (Eqs. 6-7): V_L {:.4}, V_R {:.4}, V_F/M/B [{}] mm/s",
        mm(p.sides.v_l),
        mm(p.sides.v_r),
        chains.join(", ")
    );
    println!(
        "  wrote {} ({} samples, ground frame, mm)",
        csv.display(),
        p.trajectory.len()
    );
}
