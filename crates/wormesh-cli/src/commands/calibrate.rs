//! `wormesh calibrate`: fit the kinematic model's side velocities to an engine (`model`),
//! and the unknown physical parameters to the prototype's figures (`prototype`).

use crate::args::EngineArgs;
use crate::progress::{cancel, Bar};
use crate::say::say;
use anyhow::Result;
use std::path::PathBuf;
use wormesh_study::calibrate::{calibrate_model, calibrate_prototype, BOUNDS};
use wormesh_study::claims::PROTOTYPE;

/// The `calibrate` subcommands.
#[derive(Debug, clap::Subcommand)]
pub enum CalibrateCommand {
    /// Fit f1, f2 (Eqs. 3-4) to a grid of gaits run on an engine; save the fit for
    /// `wormesh predict --model FILE`; report the error on held-out gaits.
    Model(ModelArgs),
    /// Fit CM spacing and contact compliance so that the engine reproduces the
    /// prototype's figures (C7); save the formation preset `wormesh2-prototype`.
    Prototype(PrototypeArgs),
}

/// Options of `wormesh calibrate model`.
#[derive(Debug, clap::Args)]
pub struct ModelArgs {
    /// A formation: `imc` (default), `wormesh2-prototype` or a TOML file.
    #[arg(long, short = 'f')]
    pub formation: Option<String>,
    #[command(flatten)]
    pub engine: EngineArgs,
    /// Cycles per gait (the first left out).
    #[arg(long, default_value_t = 3.0)]
    pub cycles: f64,
    /// Where to save the fit (JSON).
    #[arg(long, short = 'o', default_value = "out/calibrate/model.json")]
    pub output: PathBuf,
    /// Print one JSON object (the fit's figures) instead of the text.
    #[arg(long)]
    pub json: bool,
}

/// Options of `wormesh calibrate prototype`.
#[derive(Debug, clap::Args)]
pub struct PrototypeArgs {
    /// Where to save the formation preset (TOML).
    #[arg(
        long,
        short = 'o',
        default_value = "out/calibrate/wormesh2-prototype.toml"
    )]
    pub output: PathBuf,
    /// Objective evaluations of the search.
    #[arg(long, default_value_t = 120)]
    pub evaluations: usize,
    /// Print one JSON object (parameters, figures) instead of the text.
    #[arg(long)]
    pub json: bool,
}

/// Runs a `calibrate` subcommand.
pub fn run(cmd: &CalibrateCommand) -> Result<()> {
    let start = std::time::Instant::now();
    match cmd {
        CalibrateCommand::Model(a) => {
            let formation = wormesh_study::inputs::formation(a.formation.as_deref())?;
            let source = a.engine.source()?;
            let fit = calibrate_model(
                &formation,
                &source,
                a.cycles,
                &a.output,
                &Bar::new(a.json),
                &cancel(),
            )?;
            if a.json {
                say!(
                    "{}",
                    serde_json::json!({
                        "output": a.output.display().to_string(),
                        "source": fit.model.source,
                        "gaits": fit.gaits,
                        "fitted": fit.fitted,
                        "held_out": fit.held_out,
                        "compared": fit.compared,
                        "held_out_mean_error": fit.model.held_out_mean_error,
                        "held_out_max_error": fit.model.held_out_max_error,
                        "analytic_mean_error": fit.analytic_error.0,
                        "analytic_max_error": fit.analytic_error.1,
                    })
                );
                return Ok(());
            }
            say!(
                "calibrate model: {} gaits ({} fitted, {} held out, {} of them moving faster than 5 % of the fastest) with the {} in {:.1} s",
                fit.gaits,
                fit.fitted,
                fit.held_out,
                fit.compared,
                source.label(),
                start.elapsed().as_secs_f64()
            );
            say!(
                "  held-out error relative to the speed: calibrated mean {:.1} %, max {:.1} %; analytic no-slip mean {:.0} %, max {:.0} %",
                100.0 * fit.model.held_out_mean_error.unwrap_or(f64::NAN),
                100.0 * fit.model.held_out_max_error.unwrap_or(f64::NAN),
                100.0 * fit.analytic_error.0,
                100.0 * fit.analytic_error.1
            );
            say!(
                "  wrote {} (use: wormesh predict --gait G --model {})",
                a.output.display(),
                a.output.display()
            );
        }
        CalibrateCommand::Prototype(a) => {
            let fit = calibrate_prototype(&a.output, a.evaluations, &Bar::new(a.json), &cancel())?;
            if a.json {
                say!("{}", serde_json::to_string(&fit)?);
                return Ok(());
            }
            say!(
                "calibrate prototype: {} evaluations in {:.1} s",
                fit.evaluations,
                start.elapsed().as_secs_f64()
            );
            for (k, (name, lo, hi)) in BOUNDS.iter().enumerate() {
                say!("  {name} = {:.2} (bounds {lo}-{hi})", fit.parameters[k]);
            }
            for (k, (name, target)) in PROTOTYPE.iter().enumerate() {
                say!(
                    "  {name}: prototype {target}, default {:.2}, calibrated {:.2} ({:+.0} %)",
                    fit.default_figures[k],
                    fit.figures[k],
                    100.0 * (fit.figures[k] - target) / target
                );
            }
            say!(
                "  C7 within 25 %: {}",
                if fit.within_25_percent {
                    "yes"
                } else {
                    "no: see docs/calibration.md for why"
                }
            );
            say!(
                "  wrote {} and {}",
                fit.formation_file.display(),
                fit.terrain_file.display()
            );
        }
    }
    Ok(())
}
