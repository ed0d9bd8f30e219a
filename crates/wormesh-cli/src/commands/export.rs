//! `wormesh export`: MJCF (MuJoCo) and URDF.

use crate::args::{refuse_existing, GaitArgs};
use crate::say::say;
use anyhow::{ensure, Result};
use std::path::PathBuf;
use wormesh_export::{mjcf, urdf, write_file};
use wormesh_study::inputs;

/// The `export` subcommands.
#[derive(Debug, clap::Subcommand)]
pub enum ExportCommand {
    /// A MuJoCo model of the formation; with `--gait`, the actuator targets over one
    /// cycle beside it (`<output>.targets.csv`).
    Mjcf(MjcfArgs),
    /// A URDF of a tree-shaped formation (a single chain).
    Urdf(UrdfArgs),
}

/// Options of `wormesh export mjcf`.
#[derive(Debug, clap::Args)]
pub struct MjcfArgs {
    /// A formation: `imc` (default), `wormesh2-prototype` or a TOML file.
    #[arg(long, short = 'f')]
    pub formation: Option<String>,
    /// A gait (preset or TOML file): servo roles and the targets file.
    #[arg(long, short = 'g')]
    pub gait: Option<String>,
    /// Override a gait value: NAME=VALUE (with `--gait` only).
    #[arg(long = "set", value_name = "NAME=VALUE", requires = "gait")]
    pub set: Vec<String>,
    /// A terrain TOML file (ground friction; a slope's gravity, in its frame).
    #[arg(long, short = 't')]
    pub terrain: Option<String>,
    /// Target instants per cycle in the targets file.
    #[arg(long, default_value_t = 200)]
    pub samples: usize,
    /// Output file.
    #[arg(long, short = 'o', default_value = "robot.xml")]
    pub output: PathBuf,
    /// Print one JSON object (the files written) instead of the text.
    #[arg(long)]
    pub json: bool,
    /// Replace existing files.
    #[arg(long)]
    pub force: bool,
}

/// Options of `wormesh export urdf`.
#[derive(Debug, clap::Args)]
pub struct UrdfArgs {
    /// A formation TOML file (a single chain, e.g. `rows = 1` and `columns = 3`).
    #[arg(long, short = 'f')]
    pub formation: Option<String>,
    /// Output file.
    #[arg(long, short = 'o', default_value = "robot.urdf")]
    pub output: PathBuf,
    /// Print one JSON object (the file written) instead of the text.
    #[arg(long)]
    pub json: bool,
    /// Replace an existing file.
    #[arg(long)]
    pub force: bool,
}

/// Runs an `export` subcommand.
pub fn run(cmd: &ExportCommand) -> Result<()> {
    match cmd {
        ExportCommand::Mjcf(a) => {
            ensure!(
                (8..=100_000).contains(&a.samples),
                "`--samples` = {} is out of range: allowed 8..=100000",
                a.samples
            );
            refuse_existing(&a.output, "--output", a.force)?;
            if a.gait.is_some() {
                refuse_existing(&a.output.with_extension("targets.csv"), "--output", a.force)?;
            }
            let (formation, gait) = match &a.gait {
                Some(g) => {
                    let args = GaitArgs::of(g, a.formation.clone(), a.set.clone());
                    let (f, g) = args.load()?;
                    (f, Some(g))
                }
                None => (inputs::formation(a.formation.as_deref())?, None),
            };
            let terrain = inputs::terrain(a.terrain.as_deref())?;
            let g = terrain.gravity();
            let xml = mjcf::mjcf_with_gravity(
                &formation,
                gait.as_ref(),
                terrain.friction(0.0, 0.0),
                [g.x, g.y, g.z],
            )?;
            write_file(&a.output, &xml)?;
            let targets = match &gait {
                Some(g) => {
                    let csv = a.output.with_extension("targets.csv");
                    write_file(&csv, &mjcf::targets_csv(&formation, g, a.samples))?;
                    Some((csv, g))
                }
                None => None,
            };
            if a.json {
                say!(
                    "{}",
                    serde_json::json!({
                        "mjcf": a.output.display().to_string(),
                        "targets_csv": targets.as_ref().map(|t| t.0.display().to_string()),
                    })
                );
                return Ok(());
            }
            say!(
                "wrote {} ({} CMs, {} JMs)",
                a.output.display(),
                formation.cells().len(),
                formation.jms().len()
            );
            if let Some((csv, g)) = &targets {
                say!(
                    "wrote {} (actuator targets of {} over one {:.3} s cycle, rad)",
                    csv.display(),
                    g.name,
                    g.period()
                );
            }
        }
        ExportCommand::Urdf(a) => {
            refuse_existing(&a.output, "--output", a.force)?;
            let formation = inputs::formation(a.formation.as_deref())?;
            write_file(&a.output, &urdf::urdf(&formation)?)?;
            if a.json {
                say!(
                    "{}",
                    serde_json::json!({"urdf": a.output.display().to_string()})
                );
            } else {
                say!("wrote {}", a.output.display());
            }
        }
    }
    Ok(())
}
