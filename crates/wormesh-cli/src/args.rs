//! Options shared by the commands: the gait, the formation, the engine.

use anyhow::Result;
use std::path::PathBuf;
use wormesh_core::{Formation, Gait};
use wormesh_sim::EngineConfig;
use wormesh_study::{inputs, Source};

/// A gait, its formation and overrides.
#[derive(Debug, clap::Args)]
pub struct GaitArgs {
    /// A preset name (see `wormesh presets`) or a gait TOML file.
    #[arg(long, short = 'g', required_unless_present = "name")]
    pub gait: Option<String>,
    /// The gait, as `--gait` (`wormesh gait show table4`).
    #[arg(value_name = "GAIT", conflicts_with = "gait")]
    pub name: Option<String>,
    /// A formation: `imc` (default), `wormesh2-prototype` or a TOML file.
    #[arg(long, short = 'f')]
    pub formation: Option<String>,
    /// Override a gait value: NAME=VALUE (e.g. sigma=1.5pi, A_h=pi/60, A_h2=pi/64, Mjy3.Delta=0.1pi).
    #[arg(long = "set", value_name = "NAME=VALUE")]
    pub set: Vec<String>,
}

impl GaitArgs {
    /// A gait given as `--gait`.
    pub fn of(gait: &str, formation: Option<String>, set: Vec<String>) -> Self {
        Self {
            gait: Some(gait.to_string()),
            name: None,
            formation,
            set,
        }
    }

    /// The gait's preset name or file, as given.
    pub fn gait(&self) -> &str {
        self.gait.as_deref().or(self.name.as_deref()).unwrap_or("")
    }

    /// The formation and the resolved gait.
    pub fn load(&self) -> Result<(Formation, Gait)> {
        Ok(inputs::formation_and_gait(
            self.formation.as_deref(),
            self.gait(),
            &self.set,
        )?)
    }
}

/// The sources of motion, one vocabulary for every command.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum EngineName {
    /// The shape-driven engine, quasi-static (force balance at every step).
    Shape,
    /// The shape-driven engine, inertial (Newton-Euler of the composite body).
    ShapeInertial,
    /// The joint-level engine on rapier3d, position servos.
    Rapier,
    /// The joint-level engine, the firmware nodes on a simulated CAN bus driving DC motors.
    RapierFirmware,
    /// The kinematic model (Eqs. 2-9; `predict` runs it on its own).
    Kinematics,
}

/// The engine and its solver settings.
#[derive(Debug, clap::Args)]
pub struct EngineArgs {
    /// The engine.
    #[arg(long, value_enum, default_value_t = EngineName::Shape)]
    pub engine: EngineName,
    /// Rapier engines: the longest solver substep, s [default: 1/240].
    #[arg(long)]
    pub substep: Option<f64>,
    /// Rapier engines: Gauss-Seidel iterations per substep [default: 8].
    #[arg(long)]
    pub iterations: Option<usize>,
}

impl EngineArgs {
    /// The source with the settings applied.
    pub fn source(&self) -> Result<Source> {
        Ok(Source::with_solver(
            self.name(),
            self.substep,
            self.iterations,
        )?)
    }

    /// The engine (not the kinematic model), with the settings applied.
    pub fn engine(&self) -> Result<EngineConfig> {
        Ok(Source::engine_with_solver(
            self.name(),
            self.substep,
            self.iterations,
        )?)
    }
}

/// The file name of a path without folder and extension (`examples/2x4.toml` -> `2x4`),
/// the part of a default output folder's name it gives.
pub fn stem(path: &str) -> &str {
    let name = path.rsplit(['/', '\\']).next().unwrap_or(path);
    name.split_once('.').map_or(name, |(s, _)| s)
}

impl EngineArgs {
    /// The engine's name, as `--engine` takes it.
    pub fn name(&self) -> &'static str {
        match self.engine {
            EngineName::Shape => "shape",
            EngineName::ShapeInertial => "shape-inertial",
            EngineName::Rapier => "rapier",
            EngineName::RapierFirmware => "rapier-firmware",
            EngineName::Kinematics => "kinematics",
        }
    }
}

/// Options of `wormesh sweep merge` and `wormesh optimise merge`.
#[derive(Debug, clap::Args)]
pub struct MergeArgs {
    /// The folder holding the shards (shard-K-of-N/): the sharded run's `--out`.
    #[arg(value_name = "DIR")]
    pub dir: PathBuf,
    /// Where the merged files and run.json go [default: DIR].
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Replace the results of another run in the output directory.
    #[arg(long)]
    pub force: bool,
    /// Print one JSON object instead of the text.
    #[arg(long)]
    pub json: bool,
}

impl MergeArgs {
    /// The merge they ask for.
    pub fn merge(&self) -> wormesh_study::shard::Merge {
        wormesh_study::shard::Merge {
            dir: self.dir.clone(),
            out: self.out.clone().unwrap_or_else(|| self.dir.clone()),
            force: self.force,
            provenance: wormesh_export::summary::Provenance::of_this_process(),
        }
    }
}
