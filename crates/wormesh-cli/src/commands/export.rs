//! `wormesh export`: MJCF (MuJoCo) and URDF.

use crate::export::{mjcf, urdf};
use crate::input::{load_formation, GaitArgs};
use anyhow::{Context, Result};
use std::path::PathBuf;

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
    /// Override a gait value: NAME=VALUE.
    #[arg(long = "set", value_name = "NAME=VALUE")]
    pub set: Vec<String>,
    /// A terrain TOML file (ground friction).
    #[arg(long, short = 't')]
    pub terrain: Option<String>,
    /// Target instants per cycle in the targets file.
    #[arg(long, default_value_t = 200)]
    pub samples: usize,
    /// Output file.
    #[arg(long, short = 'o', default_value = "robot.xml")]
    pub output: PathBuf,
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
}

/// Runs an `export` subcommand.
pub fn run(cmd: &ExportCommand) -> Result<()> {
    match cmd {
        ExportCommand::Mjcf(a) => {
            anyhow::ensure!(
                (8..=100_000).contains(&a.samples),
                "`--samples` = {} is out of range: allowed 8..=100000",
                a.samples
            );
            let gait = match &a.gait {
                Some(g) => Some(
                    GaitArgs {
                        gait: g.clone(),
                        formation: a.formation.clone(),
                        set: a.set.clone(),
                    }
                    .load()?,
                ),
                None => None,
            };
            let formation = match &gait {
                Some((f, _)) => f.clone(),
                None => load_formation(a.formation.as_deref())?,
            };
            let terrain = crate::input::load_terrain(a.terrain.as_deref())?;
            let mu = terrain.build()?.friction(0.0, 0.0);
            let xml = mjcf::mjcf(&formation, gait.as_ref().map(|g| &g.1), mu);
            write(&a.output, &xml)?;
            println!(
                "wrote {} ({} CMs, {} JMs)",
                a.output.display(),
                formation.cells().len(),
                formation.jms().len()
            );
            if let Some((f, g)) = &gait {
                let csv = a.output.with_extension("targets.csv");
                write(&csv, &mjcf::targets_csv(f, g, a.samples))?;
                println!(
                    "wrote {} (actuator targets of {} over one {:.3} s cycle, rad)",
                    csv.display(),
                    g.name,
                    g.period()
                );
            }
            Ok(())
        }
        ExportCommand::Urdf(a) => {
            let formation = load_formation(a.formation.as_deref())?;
            let doc = urdf::urdf(&formation)?;
            write(&a.output, &doc)?;
            println!("wrote {}", a.output.display());
            Ok(())
        }
    }
}

fn write(path: &std::path::Path, text: &str) -> Result<()> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)?;
    }
    std::fs::write(path, text).with_context(|| format!("writing {}", path.display()))
}
