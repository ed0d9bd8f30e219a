//! Options shared by the commands: the gait, the formation, the engine.

use anyhow::{bail, Result};
use std::path::PathBuf;
use wormesh_core::{Formation, Gait};
use wormesh_sim::EngineConfig;
use wormesh_study::{inputs, Source};

/// Refuses to replace the file `path` unless `force`: a file of the user's, or of another
/// run (a file has no run record to compare), is never overwritten silently. `flag` is
/// the option that named it.
pub fn refuse_existing(path: &std::path::Path, flag: &str, force: bool) -> Result<()> {
    if path.exists() && !force {
        bail!(
            "{} exists: choose another {flag}, or add --force to replace it",
            path.display()
        );
    }
    Ok(())
}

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
    /// The shape-driven engine, quasi-static stance with the body's planar momentum
    /// (friction balance at every step, backward Euler in the planar motion).
    Shape,
    /// The shape-driven engine's slow limit: quasi-static without momentum, the same
    /// path per cycle at any w.
    ShapeSlow,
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
#[derive(Debug, Clone, clap::Args)]
pub struct EngineArgs {
    /// The engine [default: shape; for `calibrate model`, shape-slow].
    #[arg(long, value_enum)]
    pub engine: Option<EngineName>,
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
        match self.engine.unwrap_or(EngineName::Shape) {
            EngineName::Shape => "shape",
            EngineName::ShapeSlow => "shape-slow",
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

/// The replay of a run (docs/replay.md): a rerun recording and an animated GIF.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct ReplayArgs {
    /// Write a recording for the rerun viewer (`rerun FILE.rrd`; needs the `rerun` cargo
    /// feature).
    #[arg(long, value_name = "FILE.rrd")]
    pub rerun: Option<PathBuf>,
    /// Write an animated GIF of the mesh in 3D.
    #[arg(long, value_name = "FILE.gif")]
    pub gif: Option<PathBuf>,
    /// Cycles the GIF shows from the start [default: the whole run].
    #[arg(long, requires = "gif")]
    pub gif_cycles: Option<f64>,
    /// GIF frames per wave cycle (2-120).
    #[arg(long, default_value_t = 20, requires = "gif")]
    pub gif_frames: usize,
    /// GIF width, px (120-1920; the height is 3/4 of it).
    #[arg(long, default_value_t = 480, requires = "gif")]
    pub gif_size: u32,
    /// The GIF's camera: AZIMUTH,ELEVATION in degrees (from +X counter-clockwise; above the
    /// ground).
    #[arg(
        long,
        value_name = "AZ,EL",
        default_value = "-135,35",
        requires = "gif"
    )]
    pub gif_view: String,
}

impl ReplayArgs {
    /// The replay's settings (checked by the job before it runs).
    pub fn options(&self) -> Result<wormesh_export::replay::ReplayOptions> {
        use wormesh_export::replay::{GifOptions, ReplayOptions, View};
        let gif = match &self.gif {
            None => None,
            Some(path) => {
                let parts: Vec<f64> = self
                    .gif_view
                    .split(',')
                    .map(|s| s.trim().parse::<f64>())
                    .collect::<Result<_, _>>()
                    .unwrap_or_default();
                let [az, el] = parts[..] else {
                    bail!(
                        "`--gif-view` = {} is not understood: allowed AZIMUTH,ELEVATION in degrees (e.g. -135,35)",
                        self.gif_view
                    );
                };
                Some(GifOptions {
                    path: path.clone(),
                    cycles: self.gif_cycles,
                    frames_per_cycle: self.gif_frames,
                    width: self.gif_size,
                    view: View {
                        azimuth: az.to_radians(),
                        elevation: el.to_radians(),
                    },
                })
            }
        };
        Ok(ReplayOptions {
            rerun: self.rerun.clone(),
            gif,
        })
    }
}

/// Prints what a replay wrote.
pub fn say_replay(written: &wormesh_export::replay::ReplayWritten) -> Result<()> {
    if let Some((path, frames)) = &written.rerun {
        crate::say::say!(
            "  rerun recording: {} ({frames} frames; open with `rerun {}`)",
            path.display(),
            path.display()
        );
    }
    if let Some((path, frames, bytes)) = &written.gif {
        crate::say::say!(
            "  animation: {} ({frames} frames, {:.0} kB)",
            path.display(),
            *bytes as f64 / 1e3
        );
    }
    Ok(())
}
