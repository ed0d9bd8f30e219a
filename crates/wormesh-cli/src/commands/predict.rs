//! `wormesh predict`: the kinematic prediction of a gait (Eqs. 2-9).

use crate::args::{stem, GaitArgs};
use crate::say::say;
use anyhow::{bail, Result};
use std::path::PathBuf;
use wormesh_core::kinematics::calibrated::OutsideDomain;
use wormesh_core::kinematics::{Calibrated, NoSlip, SideVelocityModel};
use wormesh_export::mm;
use wormesh_export::summary::Provenance;
use wormesh_study::jobs;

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
    /// Output directory for trajectory.csv and summary.json [default: out/predict/<gait>,
    /// with the formation when it is not the default].
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Replace the results of another run in the output directory.
    #[arg(long)]
    pub force: bool,
    /// A calibrated side-velocity model (JSON from `wormesh calibrate model`) instead of
    /// the analytic no-slip one.
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// With `--model`: refuse (exit non-zero) a gait outside the gaits the model was
    /// fitted on, or a model that records none, instead of warning.
    #[arg(long, requires = "model")]
    pub strict: bool,
    /// Print one JSON object instead of the text summary.
    #[arg(long)]
    pub json: bool,
}

pub(crate) fn load_model(path: &std::path::Path) -> Result<Calibrated> {
    Ok(wormesh_study::inputs::model(path)?)
}

/// Runs `wormesh predict`.
pub fn run(args: &Args) -> Result<()> {
    let (formation, gait) = args.gait.load()?;
    let calibrated = args.model.as_deref().map(load_model).transpose()?;
    if let (Some(m), Some(path)) = (&calibrated, &args.model) {
        if let Err(outside) = m.domain_check(&formation, &gait) {
            let what = format!("model {}: {outside}", path.display());
            if args.strict {
                bail!("{what} (--strict)");
            }
            let then = match outside {
                OutsideDomain::Unknown => " (--strict refuses such a model)",
                OutsideDomain::Outside(_) => {
                    "; the prediction extrapolates the fit (--strict refuses it)"
                }
            };
            eprintln!("warning: {what}{then}");
        }
    }
    let model: &dyn SideVelocityModel = match &calibrated {
        Some(m) => m,
        None => &NoSlip,
    };
    let out = args.out.clone().unwrap_or_else(|| {
        let formation = args.gait.formation.as_deref().map(stem).unwrap_or("");
        let model = args
            .model
            .as_deref()
            .and_then(|m| m.to_str())
            .map(stem)
            .unwrap_or("");
        jobs::default_folder("predict", &[&gait.name, formation, model])
    });
    let (p, summary) = jobs::predict(
        &formation,
        &gait,
        model,
        (args.cycles, args.samples_per_cycle),
        (Some(&out), args.force),
        Provenance::of_this_process(),
    )?;
    if args.json {
        say!("{}", serde_json::to_string(&summary)?);
        return Ok(());
    }
    let t = &p.twist;
    say!("wormesh predict: {} on {}", gait.name, formation.name);
    say!("  {}", wormesh_export::table::gait_line(&formation, &gait));
    say!(
        "  model {}, {} mechanism; period {:.3} s, {} cycles",
        p.model,
        gait.mechanism.name(),
        p.period,
        p.cycles
    );
    say!(
        "  body velocity (gait frame: y along the active {:?}-chains)",
        gait.active
    );
    say!("    v_x   {:>9.4} mm/s   (transverse)", mm(t.v_x));
    say!("    v_y   {:>9.4} mm/s   (along the chains)", mm(t.v_y));
    let m = &summary.motion;
    say!(
        "    speed {:>9.4} mm/s, direction {:.1} deg from x",
        m.speed_mm_s,
        m.direction_deg
    );
    say!(
        "    omega {:>9.5} deg/s, {:.4} deg per cycle",
        m.omega_deg_s,
        m.heading_deg_per_cycle
    );
    match m.turning_radius_mm {
        Some(r) => say!("    turning radius {r:.1} mm"),
        None => say!("    turning radius: none (straight)"),
    }
    let chains: Vec<String> = summary
        .v_chains_mm_s
        .iter()
        .map(|v| format!("{v:.4}"))
        .collect();
    say!(
        "  side velocities (Eqs. 6-7): V_L {:.4}, V_R {:.4}, V_F/M/B [{}] mm/s",
        summary.v_l_mm_s,
        summary.v_r_mm_s,
        chains.join(", ")
    );
    say!(
        "  wrote {} ({} samples, ground frame, mm)",
        summary.trajectory_csv,
        p.trajectory.len()
    );
    Ok(())
}
