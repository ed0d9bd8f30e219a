//! `wormesh optimise`: CMA-ES over chosen gait parameters within bounds, for an objective,
//! on any engine; the best gait as a gait TOML, the convergence history and a summary,
//! the best gait confirmed on a second engine; `--shard K/N` runs one of N independent
//! restarts, `wormesh optimise merge DIR` picks the best of them (docs/cluster.md).

use crate::args::{EngineArgs, MergeArgs};
use crate::progress::{cancel, Bar};
use crate::say::say;
use anyhow::Result;
use std::path::PathBuf;
use wormesh_export::summary::Provenance;
use wormesh_study::optimise::{
    merge, optimise, parse_bound, parse_confirm, Constraint, Objective, Optimise,
};
use wormesh_study::shard::Shard;
use wormesh_study::StudyError;

/// Options of `wormesh optimise`.
#[derive(Debug, clap::Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct Args {
    // `wormesh optimise merge DIR`; without it, the search.
    #[command(subcommand)]
    pub command: Option<OptimiseCommand>,
    /// An optimised parameter and its bounds: NAME=FROM..TO (e.g. beta=0..2pi,
    /// A_h=0..pi/30); names as `sweep --param`.
    #[arg(long = "param", value_name = "NAME=FROM..TO", required = true)]
    pub params: Vec<String>,
    /// A fixed value for every gait: NAME=VALUE (as `--set`).
    #[arg(long = "fixed", value_name = "NAME=VALUE")]
    pub fixed: Vec<String>,
    /// What is maximised: speed, speed-along=DEG (gait frame, from +x), slip (minimised),
    /// turn-rate, cost-of-transport (minimised: ground power over m g v), or a weighted
    /// sum such as `speed-along=90 + 2*slip`.
    #[arg(long, default_value = "speed")]
    pub objective: String,
    /// A limit on the candidates, checked before each runs: max-amplitude=ANGLE (the
    /// largest pitch or yaw amplitude of a universal joint; a bare number is degrees) or
    /// min-clearance=MM (how high the lifted CMs rise above the lowest one over a cycle).
    #[arg(long = "constraint", value_name = "NAME=VALUE")]
    pub constraints: Vec<String>,
    /// The base gait: a preset or a TOML file.
    #[arg(long, short = 'g', default_value = "fig9a")]
    pub gait: String,
    /// A formation: `imc` (default), `wormesh2-prototype` or a TOML file.
    #[arg(long, short = 'f')]
    pub formation: Option<String>,
    /// A terrain TOML file for every gait [default: flat ground, mu = 0.5]; a swept or
    /// fixed `friction` overrides its coefficient.
    #[arg(long)]
    pub terrain: Option<String>,
    #[command(flatten)]
    pub engine: EngineArgs,
    /// Wave cycles per gait (the first left out of the averages when there are more).
    #[arg(long, default_value_t = 3.0)]
    pub cycles: f64,
    /// The budget of evaluations, checked between generations (so rounded up to whole
    /// generations); a rerun with a larger one goes on from the last, a smaller one is
    /// refused.
    #[arg(long, default_value_t = 200)]
    pub evaluations: usize,
    /// Candidates per generation [default: CMA-ES's, 4 + 3 ln(parameters)].
    #[arg(long)]
    pub population: Option<usize>,
    /// The search's seed (the same seed, the same search).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// The engine that re-simulates the best gait to confirm it (within 25 %), or `none`
    /// [default: rapier for a search on kinematics, shape or shape-inertial; shape for
    /// one on rapier or rapier-firmware].
    #[arg(long, value_name = "ENGINE|none")]
    pub confirm_engine: Option<String>,
    /// Output directory: best.toml, evaluations.csv, history.csv, history.png / .svg,
    /// summary.json and run.json.
    #[arg(long, default_value = "out/optimise")]
    pub out: PathBuf,
    /// Replace the results of another run in the output directory.
    #[arg(long)]
    pub force: bool,
    /// Run one restart: K/N (the K-th of N independent restarts, from 1, seeded
    /// SEED + (K-1) * 0x9E3779B97F4A7C15) into OUT/shard-K-of-N/, or VAR/N and VAR+1/N to
    /// take K from the environment variable VAR (e.g. SLURM_ARRAY_TASK_ID).
    #[arg(long, value_name = "K/N")]
    pub shard: Option<String>,
    /// Print the summary (JSON) instead of the text.
    #[arg(long)]
    pub json: bool,
}

/// The subcommands of `wormesh optimise`.
#[derive(Debug, clap::Subcommand)]
pub enum OptimiseCommand {
    /// Merge the restarts (OUT/shard-K-of-N/) of a sharded optimisation: the best of them.
    Merge(MergeArgs),
}

/// Runs `wormesh optimise`.
pub fn run(args: &Args) -> Result<()> {
    if let Some(OptimiseCommand::Merge(m)) = &args.command {
        return run_merge(m);
    }
    let shard = args.shard.as_deref().map(Shard::parse_env).transpose()?;
    let bounds = args
        .params
        .iter()
        .map(|p| parse_bound(p))
        .collect::<Result<Vec<_>, _>>()?;
    let source = args.engine.source()?;
    let job = Optimise {
        confirm: parse_confirm(args.confirm_engine.as_deref(), &source)?,
        source,
        bounds,
        fixed: args.fixed.clone(),
        gait: args.gait.clone(),
        formation: wormesh_study::inputs::formation(args.formation.as_deref())?,
        terrain: wormesh_study::inputs::terrain_spec(args.terrain.as_deref())?,
        cycles: args.cycles,
        objective: Objective::parse(&args.objective)?,
        constraints: args
            .constraints
            .iter()
            .map(|c| Constraint::parse(c))
            .collect::<Result<Vec<_>, _>>()?,
        evaluations: args.evaluations,
        population: args.population,
        seed: args.seed,
        shard,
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
        if let Some(c) = &r.confirmation {
            say!("{}", c.line());
        }
    }
    // The warning on standard error too, where a script's log keeps it.
    if let Some(c) = r.confirmation.as_ref().filter(|c| !c.confirmed) {
        eprintln!("optimise: {}", c.line());
    }
    if let (Some(s), false) = (shard, r.interrupted || args.json) {
        eprintln!(
            "optimise: restart {s} done; once all {} are, merge them with `wormesh optimise merge {}`",
            s.count(),
            args.out.display()
        );
    }
    let status = r.best_row.as_ref().and_then(|row| row.last());
    if let Some(why) = status.filter(|s| s.starts_with("infeasible")) {
        return Err(StudyError::Invalid(format!(
            "no candidate kept the constraints; the best ({}) is {why}: widen the bounds or \
             loosen the constraints",
            r.out.join("best.toml").display()
        ))
        .into());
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

/// Runs `wormesh optimise merge`.
fn run_merge(args: &MergeArgs) -> Result<()> {
    let m = merge(&args.merge())?;
    if args.json {
        say!("{}", serde_json::to_string_pretty(&m.summary)?);
    } else {
        say!(
            "merged {} restarts: the best is restart {} with {} = {:.6}; wrote {}",
            m.shards,
            m.best,
            m.summary["objective"].as_str().unwrap_or("the objective"),
            m.best_value,
            m.out.join("best.toml").display()
        );
        let second = m.summary["confirm_engine"]
            .as_str()
            .unwrap_or("the second engine");
        match m.summary["confirmed"].as_bool() {
            Some(true) => say!("its best is confirmed on {second}"),
            Some(false) => {
                say!("warning: its best is not confirmed on {second} (see summary.json)")
            }
            None => {}
        }
    }
    Ok(())
}
