//! `wormesh shape`: the mesh shape of a gait over one cycle, loops closed.

use crate::args::{say_replay, stem, GaitArgs, ReplayArgs};
use crate::progress::Bar;
use crate::say::say;
use anyhow::Result;
use std::path::PathBuf;
use wormesh_export::summary::Provenance;
use wormesh_study::jobs;

/// Options of `wormesh shape`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub gait: GaitArgs,
    /// Instants per cycle.
    #[arg(long, default_value_t = 32)]
    pub samples: usize,
    /// Output directory for shape.csv [default: out/shape/<gait>, with the formation
    /// when it is not the default].
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Replace the results of another run in the output directory.
    #[arg(long)]
    pub force: bool,
    /// Print one JSON object instead of the text summary.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub replay: ReplayArgs,
}

/// Runs `wormesh shape`.
pub fn run(args: &Args) -> Result<()> {
    let (formation, gait) = args.gait.load()?;
    let out = args.out.clone().unwrap_or_else(|| {
        let formation = args.gait.formation.as_deref().map(stem).unwrap_or("");
        jobs::default_folder("shape", &[&gait.name, formation])
    });
    let (s, _, written) = jobs::shape(
        &formation,
        &gait,
        args.samples,
        (Some(&out), args.force),
        Provenance::of_this_process(),
        &Bar::new(args.json),
        &args.replay.options()?,
    )?;
    if args.json {
        say!("{}", serde_json::to_string(&s)?);
        return Ok(());
    }
    say!(
        "wormesh shape: {} on {}, {} instants of one cycle",
        s.gait,
        s.formation,
        s.samples
    );
    say!(
        "  {} closure equations, {} free angles (passive rolls, soft yaw holds); least spring energy",
        s.closure_equations, s.free_angles
    );
    say!(
        "  largest closure residual {:.3e} mm, {:.3e} deg ({})",
        s.residual_mm,
        s.residual_deg,
        if s.closed {
            "closed"
        } else {
            "no closed shape: best fit"
        }
    );
    say!(
        "  largest passive hinge angle {:.3} deg, largest spring energy {:.4} mJ, up to {} iterations",
        s.max_passive_angle_deg, s.max_energy_mj, s.max_iterations
    );
    if s.max_passive_angle_deg > s.passive_range_deg {
        say!(
            "  note: passive hinges reach {:.1} deg, beyond the formation's roll range of +/-{:.1} deg",
            s.max_passive_angle_deg, s.passive_range_deg
        );
    }
    say!("  wrote {}", s.shape_csv);
    say_replay(&written)?;
    Ok(())
}
