//! `wormesh shape`: the mesh shape of a gait over one cycle, loops closed.

use crate::input::GaitArgs;
use anyhow::{ensure, Context, Result};
use serde_json::json;
use std::path::PathBuf;
use wormesh_core::shape::ShapeSolver;

/// Options of `wormesh shape`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub gait: GaitArgs,
    /// Instants per cycle.
    #[arg(long, default_value_t = 32)]
    pub samples: usize,
    /// Output directory for shape.csv [default: out/shape/<gait>].
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Print one JSON object instead of the text summary.
    #[arg(long)]
    pub json: bool,
}

/// Runs `wormesh shape`.
pub fn run(args: &Args) -> Result<()> {
    ensure!(
        (1..=100_000).contains(&args.samples),
        "`--samples` = {} is out of range: allowed 1..=100000",
        args.samples
    );
    let (formation, gait) = args.gait.load()?;
    let mut solver = ShapeSolver::new(&formation, &gait);
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("out/shape").join(&gait.name));
    std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
    let path = out.join("shape.csv");
    let mut w =
        csv::Writer::from_path(&path).with_context(|| format!("writing {}", path.display()))?;
    let mut header = vec![
        "t_s".to_string(),
        "residual_mm".into(),
        "residual_deg".into(),
        "energy_mJ".into(),
    ];
    for c in formation.cells() {
        for q in ["x_mm", "y_mm", "z_mm", "roll_deg", "pitch_deg", "yaw_deg"] {
            header.push(format!("{}_{q}", c.name()));
        }
    }
    w.write_record(&header)?;
    let (mut res_m, mut res_rad, mut max_angle, mut max_energy, mut iters) =
        (0.0f64, 0.0f64, 0.0f64, 0.0f64, 0);
    for k in 0..args.samples {
        let t = gait.period() * k as f64 / args.samples as f64;
        let s = solver.solve(t);
        res_m = res_m.max(s.residual_m);
        res_rad = res_rad.max(s.residual_rad);
        max_angle = max_angle.max(s.max_passive_angle(&formation, &gait));
        max_energy = max_energy.max(s.energy);
        iters = iters.max(s.iterations);
        let mut row = vec![
            format!("{t:.6}"),
            format!("{:.3e}", s.residual_m * 1e3),
            format!("{:.3e}", s.residual_rad.to_degrees()),
            format!("{:.6}", s.energy * 1e3),
        ];
        for p in &s.cms {
            let v = p.translation.vector * 1e3;
            let (r, pi, y) = p.rotation.euler_angles();
            for x in [
                v.x,
                v.y,
                v.z,
                r.to_degrees(),
                pi.to_degrees(),
                y.to_degrees(),
            ] {
                row.push(format!("{x:.6}"));
            }
        }
        w.write_record(&row)?;
    }
    w.flush()?;
    let closed = res_m < 1e-9 && res_rad < 1e-9;
    if args.json {
        let j = json!({
            "gait": gait.name,
            "formation": formation.name,
            "closure_equations": solver.equations(),
            "free_angles": solver.unknowns(),
            "residual_mm": res_m * 1e3,
            "residual_deg": res_rad.to_degrees(),
            "closed": closed,
            "max_passive_angle_deg": max_angle.to_degrees(),
            "passive_range_deg": formation.morphology.roll_limit.to_degrees(),
            "max_energy_mJ": max_energy * 1e3,
            "max_iterations": iters,
            "samples": args.samples,
            "shape_csv": path.display().to_string(),
        });
        println!("{}", serde_json::to_string(&j)?);
    } else {
        println!(
            "wormesh shape: {} on {}, {} instants of one cycle",
            gait.name, formation.name, args.samples
        );
        println!(
            "  {} closure equations, {} free angles (passive rolls, soft yaw holds); least spring energy",
            solver.equations(),
            solver.unknowns()
        );
        println!(
            "  largest closure residual {:.3e} mm, {:.3e} deg ({})",
            res_m * 1e3,
            res_rad.to_degrees(),
            if closed {
                "closed"
            } else {
                "no closed shape: best fit"
            }
        );
        println!(
            "  largest passive hinge angle {:.3} deg, largest spring energy {:.4} mJ, up to {} iterations",
            max_angle.to_degrees(),
            max_energy * 1e3,
            iters
        );
        if max_angle > formation.morphology.roll_limit {
            println!(
                "  note: passive hinges reach {:.1} deg, beyond the formation's roll range of +/-{:.1} deg",
                max_angle.to_degrees(),
                formation.morphology.roll_limit.to_degrees()
            );
        }
        println!("  wrote {}", path.display());
    }
    Ok(())
}
