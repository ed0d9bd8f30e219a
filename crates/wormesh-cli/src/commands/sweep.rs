//! `wormesh sweep`: a grid of gaits through one engine, in parallel, one CSV row per gait,
//! and a Fig. 9f-style map (direction of motion as arrows, speed as colour).

use crate::args::EngineArgs;
use crate::progress::{cancel, Bar};
use anyhow::{bail, Result};
use std::path::PathBuf;
use wormesh_study::sweep::{parse_param, sweep, Sweep};

/// Options of `wormesh sweep`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// A swept parameter: NAME=FROM..TO:STEPS (e.g. beta=0..2pi:37, A_h=0..pi/30:16).
    /// Names: every `--set` name (beta, sigma, A_v, A_h, A_h1, A_h2, w, Delta, ...) and
    /// `friction`.
    #[arg(long = "param", value_name = "NAME=FROM..TO:STEPS", required = true)]
    pub params: Vec<String>,
    /// A fixed value for every gait: NAME=VALUE (as `--set`).
    #[arg(long = "fixed", value_name = "NAME=VALUE")]
    pub fixed: Vec<String>,
    /// The base gait: a preset or a TOML file.
    #[arg(long, short = 'g', default_value = "fig9a")]
    pub gait: String,
    /// A formation: `imc` (default), `wormesh2-prototype` or a TOML file.
    #[arg(long, short = 'f')]
    pub formation: Option<String>,
    #[command(flatten)]
    pub engine: EngineArgs,
    /// Wave cycles per gait (the first left out of the averages when there are more).
    #[arg(long, default_value_t = 5.0)]
    pub cycles: f64,
    /// Output directory: sweep.csv and map.png / map.svg.
    #[arg(long, default_value = "out/sweep")]
    pub out: PathBuf,
}

/// Runs `wormesh sweep`.
pub fn run(args: &Args) -> Result<()> {
    let start = std::time::Instant::now();
    let params = args
        .params
        .iter()
        .map(|p| parse_param(p))
        .collect::<Result<Vec<_>, _>>()?;
    let job = Sweep {
        params,
        fixed: args.fixed.clone(),
        gait: args.gait.clone(),
        formation: wormesh_study::inputs::formation(args.formation.as_deref())?,
        source: args.engine.source()?,
        cycles: args.cycles,
        out: args.out.clone(),
    };
    let total: usize = job.params.iter().map(|p| p.values.len()).product();
    eprintln!(
        "sweep: {total} gaits with the {} (the finished rows of an earlier run are kept)",
        job.source.label(),
    );
    let r = sweep(&job, &Bar::new(false), &cancel())?;
    eprintln!(
        "sweep: {} done before, {} to run",
        r.done_before,
        r.total - r.done_before
    );
    println!(
        "wrote {} ({} of {} gaits{}{}){} in {:.1} s",
        r.csv.display(),
        r.rows.len(),
        r.total,
        if r.failed > 0 {
            format!(", {} failed", r.failed)
        } else {
            String::new()
        },
        if r.interrupted {
            ", interrupted: rerun to finish"
        } else {
            ""
        },
        r.plot
            .as_ref()
            .map(|p| format!(" and {}.png/.svg", p.display()))
            .unwrap_or_default(),
        start.elapsed().as_secs_f64()
    );
    if r.interrupted {
        bail!(
            "interrupted; {} finished rows kept in {}",
            r.rows.len(),
            r.csv.display()
        );
    }
    Ok(())
}
