//! Reading the inputs of a study: gaits, formations and terrains from preset names or
//! TOML files, with `NAME=VALUE` overrides; every error names the file.

use crate::error::{Context, StudyError};
use std::path::Path;
use wormesh_core::gait::{inherit, presets};
use wormesh_core::kinematics::Calibrated;
use wormesh_core::{Formation, Gait, GaitSpec};
use wormesh_sim::{Terrain, TerrainSpec};

fn read(path: &str) -> Result<String, StudyError> {
    std::fs::read_to_string(path).map_err(|error| StudyError::Read {
        path: path.into(),
        error,
    })
}

/// The gait spec of a preset name or a gait TOML file, with `preset` inheritance and the
/// `NAME=VALUE` overrides `sets` applied in order. A gait changed by overrides is named
/// after them (`table4 (sigma=1.5pi)`) unless they set its `name`: its results never pass
/// for the preset's.
pub fn gait_spec(gait: &str, sets: &[String]) -> Result<GaitSpec, StudyError> {
    let spec = if let Some(text) = presets::text(gait) {
        GaitSpec::from_toml(text)?
    } else if Path::new(gait).is_file() {
        let mut spec = GaitSpec::from_toml(&read(gait)?).context(|| format!("gait file {gait}"))?;
        // A file that does not name its gait names it (not the preset it starts from).
        if spec.name.is_none() {
            let file = Path::new(gait).file_stem().and_then(|s| s.to_str());
            spec.name = file.map(String::from);
        }
        spec
    } else {
        return Err(StudyError::Invalid(format!(
            "`--gait {gait}` is neither a preset ({}) nor a gait file that exists",
            presets::names().join(", ")
        )));
    };
    with_sets(spec, sets)
}

/// The gait spec of gait TOML `text` (errors say they are in `what`), with `preset`
/// inheritance and the `NAME=VALUE` overrides `sets` applied in order, as [`gait_spec`].
pub fn gait_spec_of_text(text: &str, what: &str, sets: &[String]) -> Result<GaitSpec, StudyError> {
    let spec = GaitSpec::from_toml(text).context(|| what.to_string())?;
    with_sets(spec, sets)
}

fn with_sets(spec: GaitSpec, sets: &[String]) -> Result<GaitSpec, StudyError> {
    let mut spec = inherit(&spec)?;
    for s in sets {
        spec.set(s)?;
    }
    let named = sets.iter().any(|s| s.trim_start().starts_with("name="));
    if !sets.is_empty() && !named {
        let base = spec.name.clone().unwrap_or_else(|| "custom".into());
        spec.name = Some(format!("{base} ({})", sets.join(", ")));
    }
    Ok(spec)
}

/// The formation of a preset name (`imc`, `wormesh2-prototype`) or a TOML file; None:
/// the 3x3 isotropic composition.
pub fn formation(name: Option<&str>) -> Result<Formation, StudyError> {
    match name {
        None => Ok(Formation::imc()),
        Some(name) if Formation::is_preset(name) && !Path::new(name).is_file() => {
            Ok(Formation::preset(name)?)
        }
        Some(name) if !Path::new(name).is_file() => {
            Err(Formation::neither_preset_nor_file(name).into())
        }
        Some(path) => {
            Formation::from_toml(&read(path)?).context(|| format!("formation file {path}"))
        }
    }
}

/// The formation and the resolved gait (preset or file, overrides applied).
pub fn formation_and_gait(
    formation_name: Option<&str>,
    gait: &str,
    sets: &[String],
) -> Result<(Formation, Gait), StudyError> {
    let f = formation(formation_name)?;
    let spec = gait_spec(gait, sets)?;
    let g = Gait::resolve(&spec, &f).context(|| format!("gait `{gait}`"))?;
    Ok((f, g))
}

/// The terrain spec of a TOML file; None: flat ground with the defaults.
pub fn terrain_spec(path: Option<&str>) -> Result<TerrainSpec, StudyError> {
    match path {
        None => Ok(TerrainSpec::default()),
        Some(p) => {
            // A height field's file is found beside the terrain file.
            let dir = std::path::Path::new(p).parent();
            terrain_spec_of_text(&read(p)?, &format!("terrain file {p}"), dir)
        }
    }
}

/// The terrain spec of TOML `text` (errors say they are in `what`); a height field's
/// file is found in `dir`.
pub fn terrain_spec_of_text(
    text: &str,
    what: &str,
    dir: Option<&Path>,
) -> Result<TerrainSpec, StudyError> {
    let mut spec = TerrainSpec::from_toml(text).context(|| what.to_string())?;
    spec.dir = dir.map(Path::to_path_buf);
    Ok(spec)
}

/// The terrain of TOML `text`, validated (errors say they are in `what`).
pub fn terrain_of_text(text: &str, what: &str, dir: Option<&Path>) -> Result<Terrain, StudyError> {
    terrain_spec_of_text(text, what, dir)?
        .build()
        .context(|| what.to_string())
}

/// A calibrated side-velocity model: the JSON file of `wormesh calibrate model`.
pub fn model(path: &Path) -> Result<Calibrated, StudyError> {
    let text = std::fs::read_to_string(path).map_err(|error| StudyError::Read {
        path: path.to_path_buf(),
        error,
    })?;
    let m: Calibrated = serde_json::from_str(&text).map_err(|e| {
        StudyError::Invalid(format!(
            "model file {}: not a calibrated model (from `wormesh calibrate model`): {e}",
            path.display()
        ))
    })?;
    if let Some(why) = m.incompatibility() {
        return Err(StudyError::Invalid(format!(
            "model file {}: {why} (make it anew with `wormesh calibrate model`)",
            path.display()
        )));
    }
    Ok(m)
}

/// The terrain of a TOML file (or the default flat ground), validated.
pub fn terrain(path: Option<&str>) -> Result<Terrain, StudyError> {
    let spec = terrain_spec(path)?;
    match path {
        Some(p) => spec.build().context(|| format!("terrain file {p}")),
        None => Ok(spec.build()?),
    }
}
