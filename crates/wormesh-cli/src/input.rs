//! Reading formation and gait specs from the command line: presets, files, `--set`.

use anyhow::{Context, Result};
use std::path::Path;
use wormesh_core::gait::{inherit, presets};
use wormesh_core::{Formation, Gait, GaitSpec};
use wormesh_sim::TerrainSpec;

/// Common options of every command that takes a gait.
#[derive(Debug, clap::Args)]
pub struct GaitArgs {
    /// A preset name (see `wormesh presets`) or a gait TOML file.
    #[arg(long, short = 'g')]
    pub gait: String,
    /// A formation: `imc` (default), `wormesh2-prototype` or a TOML file.
    #[arg(long, short = 'f')]
    pub formation: Option<String>,
    /// Override a gait value: NAME=VALUE (e.g. sigma=1.5pi, A_h=pi/60, A_h2=pi/64, Mjy3.Delta=0.1pi).
    #[arg(long = "set", value_name = "NAME=VALUE")]
    pub set: Vec<String>,
}

impl GaitArgs {
    /// The formation and the resolved gait.
    pub fn load(&self) -> Result<(Formation, Gait)> {
        let formation = load_formation(self.formation.as_deref())?;
        let spec = self.spec()?;
        let gait =
            Gait::resolve(&spec, &formation).with_context(|| format!("gait `{}`", self.gait))?;
        Ok((formation, gait))
    }

    /// The gait spec with preset inheritance and `--set` applied.
    pub fn spec(&self) -> Result<GaitSpec> {
        let mut spec = if let Some(text) = presets::text(&self.gait) {
            GaitSpec::from_toml(text)?
        } else if Path::new(&self.gait).is_file() {
            let text = std::fs::read_to_string(&self.gait)
                .with_context(|| format!("reading gait file {}", self.gait))?;
            GaitSpec::from_toml(&text).with_context(|| format!("gait file {}", self.gait))?
        } else {
            anyhow::bail!(
                "`--gait {}` is neither a preset ({}) nor a gait file that exists",
                self.gait,
                presets::names().join(", ")
            );
        };
        spec = inherit(&spec)?;
        for s in &self.set {
            spec.set(s)?;
        }
        Ok(spec)
    }
}

/// The formation of a preset name (`imc`, `wormesh2-prototype`) or a TOML file, or the
/// 3x3 isotropic composition.
pub fn load_formation(path: Option<&str>) -> Result<Formation> {
    match path {
        None => Ok(Formation::imc()),
        Some(name) if Formation::preset(name).is_some() && !Path::new(name).is_file() => {
            Ok(Formation::preset(name).expect("checked above")?)
        }
        Some(p) => {
            let text = std::fs::read_to_string(p)
                .with_context(|| format!("reading formation file {p}"))?;
            Formation::from_toml(&text).with_context(|| format!("formation file {p}"))
        }
    }
}

/// The terrain spec of a TOML file, or the default flat ground.
pub fn load_terrain(path: Option<&str>) -> Result<TerrainSpec> {
    match path {
        None => Ok(TerrainSpec::default()),
        Some(p) => {
            let text =
                std::fs::read_to_string(p).with_context(|| format!("reading terrain file {p}"))?;
            TerrainSpec::from_toml(&text).with_context(|| format!("terrain file {p}"))
        }
    }
}
