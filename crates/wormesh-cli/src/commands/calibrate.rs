//! `wormesh calibrate`: fit the kinematic model's side velocities to an engine (`model`),
//! and the unknown physical parameters to the prototype's figures (`prototype`).

use crate::args::{EngineArgs, EngineName};
use crate::progress::{cancel, Bar};
use crate::say::say;
use anyhow::Result;
use std::path::PathBuf;
use wormesh_export::summary::Provenance;
use wormesh_study::calibrate::{
    calibrate_model, calibrate_prototype, Errors, Grid, ModelJob, ModelOptions, BOUNDS, MOVING,
};
use wormesh_study::claims::PROTOTYPE;

/// The `calibrate` subcommands.
#[derive(Debug, clap::Subcommand)]
pub enum CalibrateCommand {
    /// Fit f1, f2 (Eqs. 3-4) to a grid of gaits run on an engine; save the fit with its
    /// domain for `wormesh predict --model FILE`; report the error per region on
    /// held-out gaits and on gaits drawn at random over the domain.
    Model(ModelArgs),
    /// Fit CM spacing and contact compliance so that the engine reproduces the
    /// prototype's figures (C7); save the formation preset `wormesh2-prototype`.
    Prototype(PrototypeArgs),
}

/// The grid of gaits `wormesh calibrate model` fits.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum GridName {
    /// A_v 0.015-0.26 pi per JM in 6 steps, A_h 0-0.26 pi in 9, beta in 24 steps
    /// (1296 gaits).
    Standard,
    /// The same domain, 4 A_v, 6 A_h, 12 betas (288 gaits): quicker, less exact.
    Reduced,
}

/// Options of `wormesh calibrate model`.
#[derive(Debug, clap::Args)]
pub struct ModelArgs {
    /// A formation: `imc` (default), `wormesh2-prototype` or a TOML file.
    #[arg(long, short = 'f')]
    pub formation: Option<String>,
    #[command(flatten)]
    pub engine: EngineArgs,
    /// The grid of gaits fitted (the model's domain is the grid's ranges).
    #[arg(long, value_enum, default_value_t = GridName::Standard)]
    pub grid: GridName,
    /// Cycles per gait, 2-100 (the first left out).
    #[arg(long, default_value_t = 2.0)]
    pub cycles: f64,
    /// Gaits drawn at random over the domain to check the saved model on (0: none).
    #[arg(long, default_value_t = 64)]
    pub random_gaits: usize,
    /// Seed of the random gaits.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Where to save the fit (JSON); its folder gets `run.json` and `calibration.json`
    /// (the fit's figures).
    #[arg(long, short = 'o', default_value = "out/calibrate/model/model.json")]
    pub output: PathBuf,
    /// Replace a folder that holds another run's results.
    #[arg(long)]
    pub force: bool,
    /// Print one JSON object (the fit's figures, as `calibration.json`) instead of the
    /// text.
    #[arg(long)]
    pub json: bool,
}

fn percent(e: &Errors) -> String {
    if e.compared == 0 {
        format!("no moving gait of {}", e.gaits)
    } else {
        format!(
            "mean {:.1} %, max {:.1} % ({} of {} gaits)",
            100.0 * e.mean,
            100.0 * e.max,
            e.compared,
            e.gaits
        )
    }
}

fn run_model(a: &ModelArgs) -> Result<()> {
    let start = std::time::Instant::now();
    let formation = wormesh_study::inputs::formation(a.formation.as_deref())?;
    // Eqs. 3-4 are linear in w: by default the model is fitted to the slow limit, which
    // is too, so that it holds at any w.
    let mut engine = a.engine.clone();
    engine.engine.get_or_insert(EngineName::ShapeSlow);
    let source = engine.source()?;
    let job = ModelJob {
        formation,
        source: source.clone(),
        options: ModelOptions {
            grid: match a.grid {
                GridName::Standard => Grid::standard(),
                GridName::Reduced => Grid::reduced(),
            },
            cycles: a.cycles,
            random_gaits: a.random_gaits,
            seed: a.seed,
        },
        output: a.output.clone(),
        force: a.force,
        provenance: Provenance::of_this_process(),
    };
    let fit = calibrate_model(&job, &Bar::new(a.json), &cancel())?;
    if a.json {
        say!("{}", serde_json::to_string(&fit)?);
        return Ok(());
    }
    say!(
        "calibrate model: {} gaits ({} held out) with the {} in {:.1} s",
        fit.gaits,
        fit.held_out,
        source.label(),
        start.elapsed().as_secs_f64()
    );
    if let Some(d) = &fit.model.domain {
        say!("  domain: {}", d.summary());
    }
    say!(
        "  held-out error relative to the speed (gaits faster than {:.0} % of the fastest):",
        100.0 * MOVING
    );
    say!("    calibrated       {}", percent(&fit.held_out_error));
    for r in &fit.held_out_regions {
        say!("      {:<22} {}", r.region, percent(&r.errors));
    }
    say!("    analytic no-slip {}", percent(&fit.analytic_error));
    if let Some(c) = &fit.random {
        say!(
            "  random gaits over the domain (seed {}), the saved model against the engine:",
            c.seed
        );
        say!("    all              {}", percent(&c.all));
        say!("    fig9a-like       {}", percent(&c.fig9a_like));
        say!("    anywhere         {}", percent(&c.anywhere));
        for r in &c.regions {
            say!("      {:<22} {}", r.region, percent(&r.errors));
        }
    }
    say!(
        "  wrote {} (use: wormesh predict --gait G --model {})",
        a.output.display(),
        a.output.display()
    );
    Ok(())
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
    /// Replace an existing file.
    #[arg(long)]
    pub force: bool,
}

/// Runs a `calibrate` subcommand.
pub fn run(cmd: &CalibrateCommand) -> Result<()> {
    let start = std::time::Instant::now();
    match cmd {
        CalibrateCommand::Model(a) => return run_model(a),
        CalibrateCommand::Prototype(a) => {
            crate::args::refuse_existing(&a.output, "--output", a.force)?;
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
            let u = &fit.uncertainty;
            for (k, (name, lo, hi)) in BOUNDS.iter().enumerate() {
                let error = match (u.at_bound[k], u.standard_errors[k]) {
                    (true, _) => " (on a bound)".to_string(),
                    (false, Some(e)) if e <= hi - lo => format!(" +- {e:.2}"),
                    (false, Some(e)) => {
                        format!(
                            " (not pinned down: one standard error {e:.3e}, wider than the bounds)"
                        )
                    }
                    (false, None) => " (not pinned down by the figures)".to_string(),
                };
                say!(
                    "  {name} = {:.2}{error} (bounds {lo}-{hi})",
                    fit.parameters[k]
                );
            }
            say!(
                "  (one standard error from the fit's own misfit, s = {:.2}: the prototype's figures have no error bars)",
                u.misfit
            );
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
