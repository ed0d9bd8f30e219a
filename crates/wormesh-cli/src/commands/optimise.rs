//! `wormesh optimise`: CMA-ES over chosen gait parameters within bounds, for an objective,
//! on any engine; the best gait as a gait TOML, the convergence history and a summary.

use crate::args::EngineArgs;
use crate::progress::{cancel, Bar};
use crate::say::say;
use anyhow::Result;
use std::path::PathBuf;
use wormesh_export::summary::Provenance;
use wormesh_study::optimise::{optimise, parse_bound, Objective, Optimise};
use wormesh_study::StudyError;

/// Options of `wormesh optimise`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// An optimised parameter and its bounds: NAME=FROM..TO (e.g. beta=0..2pi,
    /// A_h=0..pi/30); names as `sweep --param`.
    #[arg(long = "param", value_name = "NAME=FROM..TO", required = true)]
    pub params: Vec<String>,
    /// A fixed value for every gait: NAME=VALUE (as `--set`).
    #[arg(long = "fixed", value_name = "NAME=VALUE")]
    pub fixed: Vec<String>,
    /// What is maximised: speed, speed-along=DEG (gait frame, from +x), slip (minimised)
    /// or turn-rate.
    #[arg(long, default_value = "speed")]
    pub objective: String,
    /// The base gait: a preset or a TOML file.
    #[arg(long, short = 'g', default_value = "fig9a")]
    pub gait: String,
    /// A formation: `imc` (default), `wormesh2-prototype` or a TOML file.
    #[arg(long, short = 'f')]
    pub formation: Option<String>,
    #[command(flatten)]
    pub engine: EngineArgs,
    /// Wave cycles per gait (the first left out of the averages when there are more).
    #[arg(long, default_value_t = 3.0)]
    pub cycles: f64,
    /// The budget of evaluations; a rerun with a larger one goes on from the last.
    #[arg(long, default_value_t = 200)]
    pub evaluations: usize,
    /// Candidates per generation [default: CMA-ES's, 4 + 3 ln(parameters)].
    #[arg(long)]
    pub population: Option<usize>,
    /// The search's seed (the same seed, the same search).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Output directory: best.toml, evaluations.csv, history.csv, history.png / .svg,
    /// summary.json and run.json.
    #[arg(long, default_value = "out/optimise")]
    pub out: PathBuf,
    /// Replace the results of another run in the output directory.
    #[arg(long)]
    pub force: bool,
    /// Print the summary (JSON) instead of the text.
    #[arg(long)]
    pub json: bool,
}

/// Runs `wormesh optimise`.
pub fn run(args: &Args) -> Result<()> {
    let bounds = args
        .params
        .iter()
        .map(|p| parse_bound(p))
        .collect::<Result<Vec<_>, _>>()?;
    let job = Optimise {
        bounds,
        fixed: args.fixed.clone(),
        gait: args.gait.clone(),
        formation: wormesh_study::inputs::formation(args.formation.as_deref())?,
        source: args.engine.source()?,
        cycles: args.cycles,
        objective: Objective::parse(&args.objective)?,
        evaluations: args.evaluations,
        population: args.population,
        seed: args.seed,
        out: args.out.clone(),
        force: args.force,
        provenance: Provenance::of_this_process(),
    };
    let r = optimise(&job, &Bar::new(args.json), &cancel())?;
    eprintln!(
        "optimise: {} evaluations ({} done before), {} generations, stopped: {}",
        r.evaluations,
        r.done_before,
        r.search.history.len(),
        r.search.stopped
    );
    let summary = r.out.join("summary.json");
    if args.json {
        say!(
            "{}",
            std::fs::read_to_string(&summary).map_err(|error| StudyError::Read {
                path: summary.clone(),
                error,
            })?
        );
    } else {
        match (&r.search.best, &r.best_gait) {
            (Some((x, value)), Some(gait)) => {
                let at: Vec<String> = job
                    .bounds
                    .iter()
                    .zip(x)
                    .map(|(b, v)| format!("{} = {v:.6}", b.name))
                    .collect();
                say!(
                    "best {} = {value:.6} at {}; wrote {} and {}",
                    job.objective.describe(),
                    at.join(", "),
                    gait.display(),
                    summary.display()
                );
            }
            _ => say!("no candidate was evaluated; wrote {}", summary.display()),
        }
    }
    if r.interrupted {
        return Err(StudyError::Interrupted(format!(
            "{} evaluations kept in {}: rerun to go on",
            r.evaluations,
            r.out.join("evaluations.csv").display()
        ))
        .into());
    }
    Ok(())
}
