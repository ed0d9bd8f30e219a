//! `wormesh follow`, `wormesh goto` and `wormesh control table`: the closed loop of the
//! gait controller, the path follower and the pose feedback (docs/control.md).

use crate::args::{say_replay, stem, EngineArgs, ReplayArgs};
use crate::progress::{cancel, Bar};
use crate::say::say;
use anyhow::{bail, Result};
use std::path::PathBuf;
use wormesh_control::{
    ControllerSettings, GaitController, HeadingMode, Lattice, MocapConfig, Path, VelocityTable,
};
use wormesh_core::Formation;
use wormesh_export::summary::Provenance;
use wormesh_sim::{EngineConfig, Terrain};
use wormesh_study::control_table::measure_table;
use wormesh_study::follow::{default_folder, follow_replayed, Follow};
use wormesh_study::open_loop::{open_loop, OpenLoopRow};
use wormesh_study::{inputs, StudyError};

/// The formation, the ground and the engine of a run.
#[derive(Debug, clap::Args)]
pub struct WorldArgs {
    /// A formation: `imc` (default), `wormesh2-prototype` or a TOML file.
    #[arg(long, short = 'f')]
    pub formation: Option<String>,
    /// A terrain TOML file [default: flat ground, mu = 0.5].
    #[arg(long, short = 't')]
    pub terrain: Option<String>,
    #[command(flatten)]
    pub engine: EngineArgs,
}

impl WorldArgs {
    /// The engine, the formation and the terrain, read and checked.
    fn load(&self) -> Result<(EngineConfig, Formation, Terrain)> {
        Ok((
            self.engine.engine()?,
            inputs::formation(self.formation.as_deref())?,
            inputs::terrain(self.terrain.as_deref())?,
        ))
    }
}

/// Options shared by `follow` and `goto`.
#[derive(Debug, clap::Args)]
pub struct SteerArgs {
    #[command(flatten)]
    pub world: WorldArgs,
    /// The velocity table the controller inverts: `builtin` (measured with the shape
    /// engine on the imc formation, flat ground), `table:FILE` (from `wormesh control
    /// table`), `calibrated:FILE` (a model from `wormesh calibrate model`) or `kinematic`
    /// (the analytic no-slip model).
    #[arg(long, default_value = "builtin")]
    pub controller: String,
    /// Pose feedback: samples per second, Hz (0.1 to one a time step of the engine).
    #[arg(long, default_value_t = 10.0, allow_negative_numbers = true)]
    pub mocap_rate: f64,
    /// Pose feedback: delay of each sample, s (0 to less than a gait cycle).
    #[arg(long, default_value_t = 0.05, allow_negative_numbers = true)]
    pub mocap_latency: f64,
    /// Pose feedback: standard deviation of each coordinate, mm (0 to 1000).
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    pub mocap_noise_mm: f64,
    /// Pose feedback: standard deviation of the heading, deg (0 to 180).
    #[arg(long, default_value_t = 0.5, allow_negative_numbers = true)]
    pub mocap_noise_deg: f64,
    /// Seed of the pose feedback's noise.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Pose feedback: the source goes silent from this instant on, s (to try the safe
    /// state) [default: never].
    #[arg(long, allow_negative_numbers = true)]
    pub mocap_dropout: Option<f64>,
    /// Longest silence of the pose feedback, s, after which the mesh is brought to its
    /// safe state (waves stopped, joints held; on the firmware drive the nodes brake) and
    /// the run ends with an error (0.05..=60, more than the latency plus a sample
    /// interval).
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    pub pose_timeout: f64,
    /// Most gait cycles before giving up (1..=100000, and at most 1e7 time steps).
    #[arg(long, default_value_t = 400)]
    pub max_cycles: usize,
    /// Window of a gait change, as a fraction of a cycle (0.05..=1).
    #[arg(long, default_value_t = 0.1, allow_negative_numbers = true)]
    pub blend: f64,
    /// Output directory [default: out/follow/<path> or out/goto/<x>_<y>, with the engine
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

/// What the heading does along a path.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum HeadingArg {
    /// Held at the start's heading.
    Hold,
    /// Kept tangent to the path.
    Tangent,
    /// As the path file's waypoints give it.
    Waypoints,
    /// Not controlled.
    Free,
}

/// Options of `wormesh follow`.
#[derive(Debug, clap::Args)]
pub struct FollowArgs {
    /// The path: `square` (1 m sides), `circle` (radius 500 mm), `figure8`, `slalom`, or a
    /// TOML file of `[[waypoint]]` tables (`x_mm`, `y_mm`, optional `heading_deg`).
    #[arg(long)]
    pub path: String,
    /// What the heading does [default: waypoints for a file with headings, else hold].
    #[arg(long, value_enum)]
    pub heading: Option<HeadingArg>,
    #[command(flatten)]
    pub steer: SteerArgs,
}

/// Options of `wormesh goto`.
#[derive(Debug, clap::Args)]
pub struct GotoArgs {
    /// Goal X_g, mm (ground frame: origin at the start COM, axes as the body frame).
    #[arg(allow_negative_numbers = true)]
    pub x_mm: f64,
    /// Goal Y_g, mm.
    #[arg(allow_negative_numbers = true)]
    pub y_mm: f64,
    /// Heading at the goal, deg [default: not controlled].
    #[arg(long, allow_negative_numbers = true)]
    pub heading: Option<f64>,
    #[command(flatten)]
    pub steer: SteerArgs,
}

/// `wormesh control ...`.
#[derive(Debug, clap::Subcommand)]
pub enum ControlCommand {
    /// Measure the controller's velocity table with an engine (every lattice gait).
    Table(TableArgs),
    /// The controller's open-loop accuracy: wanted strides against what its gaits make
    /// on an engine.
    Check(CheckArgs),
}

/// Options of `wormesh control check`.
#[derive(Debug, clap::Args)]
pub struct CheckArgs {
    #[command(flatten)]
    pub world: WorldArgs,
    /// The controller's table (as `follow --controller`).
    #[arg(long, default_value = "builtin")]
    pub controller: String,
    /// Print one JSON object instead of the table.
    #[arg(long)]
    pub json: bool,
}

/// Options of `wormesh control table`.
#[derive(Debug, clap::Args)]
pub struct TableArgs {
    #[command(flatten)]
    pub world: WorldArgs,
    /// The gaits: `standard` or `coarse`.
    #[arg(long, default_value = "standard")]
    pub lattice: String,
    /// The table file to write (JSON).
    #[arg(long, short = 'o')]
    pub output: PathBuf,
    /// Replace an existing file.
    #[arg(long)]
    pub force: bool,
    /// Print one JSON object instead of the text.
    #[arg(long)]
    pub json: bool,
}

/// The velocity table of `--controller`.
pub fn controller_table(name: &str, formation: &Formation) -> Result<VelocityTable> {
    Ok(wormesh_study::follow::controller_table(name, formation)?)
}

fn job(
    command: &str,
    path: Path,
    heading: HeadingMode,
    label: &str,
    s: &SteerArgs,
) -> Result<Follow> {
    let (engine, formation, terrain) = s.world.load()?;
    let table = controller_table(&s.controller, &formation)?;
    let engine_name = s.world.engine.name();
    let out = s.out.clone().unwrap_or_else(|| {
        let mut folder = default_folder(
            command,
            label,
            if engine_name == "shape" {
                ""
            } else {
                engine_name
            },
        );
        for extra in [&s.world.formation, &s.world.terrain].into_iter().flatten() {
            let name = folder.file_name().map(|n| n.to_string_lossy().to_string());
            folder.set_file_name(format!("{}-{}", name.unwrap_or_default(), stem(extra)));
        }
        folder
    });
    Ok(Follow {
        formation,
        terrain,
        engine,
        table,
        controller: s.controller.clone(),
        path,
        heading,
        mocap: MocapConfig {
            rate: s.mocap_rate,
            latency: s.mocap_latency,
            position_noise: s.mocap_noise_mm * 1e-3,
            heading_noise: s.mocap_noise_deg.to_radians(),
            seed: s.seed,
            dropout: s.mocap_dropout,
        },
        pose_timeout: s.pose_timeout,
        max_cycles: s.max_cycles,
        blend: s.blend,
        command: command.to_string(),
        out,
        force: s.force,
        provenance: Provenance::of_this_process(),
    })
}

fn report(job: &Follow, s: &SteerArgs) -> Result<()> {
    if job.out.is_file() {
        bail!(
            "`--out` = {} is a file: give a folder for the run's outputs",
            job.out.display()
        );
    }
    let replay = s.replay.options()?;
    let done = follow_replayed(job, &replay, &Bar::new(s.json), &cancel())?;
    let r = &done.summary;
    if s.json {
        say!("{}", serde_json::to_string(r)?);
    } else {
        say!(
            "wormesh {}: {} ({:.0} mm) on {}, {}, controller {}",
            job.command,
            r.path,
            r.path_length_mm,
            job.formation.name,
            r.engine,
            r.controller
        );
        say!(
            "  {}: {:.1} s simulated ({} cycles, {} gait changes, {} of the active chains, {} cycles saturated) in {:.2} s wall",
            if r.reached { "reached" } else { "not reached" },
            r.time_s,
            r.cycles,
            r.gait_changes,
            r.chain_switches,
            r.saturated_cycles,
            r.wall_s
        );
        say!(
            "  end {:.1} mm from the goal{}; cross-track {:.1} mm RMS, {:.1} mm max; mean speed {:.2} mm/s",
            r.final_error_mm,
            r.final_heading_error_deg
                .map(|h| format!(", heading {h:+.1} deg off"))
                .unwrap_or_default(),
            r.cross_track_rms_mm,
            r.cross_track_max_mm,
            r.mean_speed_mm_s
        );
        if let Some(h) = r.heading_rms_deg {
            say!("  heading ({}) error {h:.1} deg RMS", r.heading);
        }
        say!("  (errors of the COM sampled once a gait cycle at the same phase)");
        if r.controller_other_terrain {
            say!("  note: the controller's table was measured on other ground than this run's");
        }
        say!(
            "  wrote {}, {}, {}, {}",
            r.trajectory_csv,
            r.cycles_csv,
            done.summary_json.display(),
            done.plot.display()
        );
        say_replay(&done.replay)?;
    }
    if r.interrupted {
        return Err(StudyError::Interrupted(format!(
            "stopped at t = {:.2} s; results so far kept in {}",
            r.time_s,
            job.out.display()
        ))
        .into());
    }
    if let Some(why) = &r.halted {
        bail!(
            "{why}; it moved {:.1} mm after; results so far kept in {}",
            r.halt_drift_mm.unwrap_or(0.0),
            job.out.display()
        );
    }
    Ok(())
}

/// The path of `--path`: a preset or a TOML file of waypoints.
pub fn load_path(arg: &str) -> Result<Path> {
    Ok(wormesh_study::follow::path(arg)?)
}

/// What the heading does along `path` (named `name`) for `--heading`.
pub fn heading_mode(arg: Option<HeadingArg>, path: &Path, name: &str) -> Result<HeadingMode> {
    let arg = arg.map(|a| match a {
        HeadingArg::Hold => "hold",
        HeadingArg::Tangent => "tangent",
        HeadingArg::Waypoints => "waypoints",
        HeadingArg::Free => "free",
    });
    Ok(wormesh_study::follow::heading_mode(arg, path, name)?)
}

/// The straight path to the goal (`X_MM`, `Y_MM`, optional heading in deg), checked.
pub fn goal_path(x_mm: f64, y_mm: f64, heading_deg: Option<f64>) -> Result<(Path, HeadingMode)> {
    Ok(wormesh_study::follow::goal_path(x_mm, y_mm, heading_deg)?)
}

/// Runs `wormesh follow`.
pub fn run_follow(args: &FollowArgs) -> Result<()> {
    let path = load_path(&args.path)?;
    let heading = heading_mode(args.heading, &path, &args.path)?;
    let label = stem(&args.path).to_string();
    let job = job("follow", path, heading, &label, &args.steer)?;
    report(&job, &args.steer)
}

/// Runs `wormesh goto`.
pub fn run_goto(args: &GotoArgs) -> Result<()> {
    let (path, heading) = goal_path(args.x_mm, args.y_mm, args.heading)?;
    let label = format!("{}_{}", args.x_mm, args.y_mm);
    let job = job("goto", path, heading, &label, &args.steer)?;
    report(&job, &args.steer)
}

/// Runs `wormesh control ...`.
pub fn run_control(cmd: &ControlCommand) -> Result<()> {
    match cmd {
        ControlCommand::Table(args) => run_table(args),
        ControlCommand::Check(args) => run_check(args),
    }
}

fn run_check(args: &CheckArgs) -> Result<()> {
    let (engine, formation, terrain) = args.world.load()?;
    let table = controller_table(&args.controller, &formation)?;
    let controller = GaitController::new(&formation, table, ControllerSettings::default())?;
    let rows = open_loop(
        &formation,
        &terrain,
        &engine,
        &controller,
        &Bar::new(args.json),
        &cancel(),
    )?;
    let mean = |f: &dyn Fn(&OpenLoopRow) -> f64| {
        rows.iter().map(f).sum::<f64>() / rows.len().max(1) as f64
    };
    let direction = mean(&|r| r.direction_error_deg.abs());
    let length = mean(&|r| (r.length_ratio - 1.0).abs());
    let turn = mean(&|r| (r.achieved_turn_deg - r.turn_deg).abs());
    if args.json {
        say!(
            "{}",
            serde_json::json!({
                "engine": engine.label(),
                "controller": args.controller,
                "mean_direction_error_deg": direction,
                "mean_length_error": length,
                "mean_turn_error_deg": turn,
                "rows": rows,
            })
        );
        return Ok(());
    }
    say!(
        "wormesh control check: controller {} on {}, {} (per cycle, body frame)",
        args.controller,
        formation.name,
        engine.label()
    );
    say!("| wanted: direction, length, turn | achieved: direction, length, turn | gait |");
    say!("|---|---|---|");
    for r in &rows {
        say!(
            "| {:.0} deg, {:.0} mm, {:+.1} deg | {:.1} deg, {:.1} mm, {:+.2} deg | {}{} |",
            r.direction_deg,
            r.length_mm,
            r.turn_deg,
            r.achieved_direction_deg,
            r.achieved_length_mm,
            r.achieved_turn_deg,
            r.gait,
            if r.saturated { " (saturated)" } else { "" }
        );
    }
    say!(
        "mean |direction error| {direction:.1} deg, |length error| {:.0} %, |turn error| {turn:.2} deg per cycle",
        100.0 * length
    );
    Ok(())
}

fn run_table(args: &TableArgs) -> Result<()> {
    if args.output.is_dir()
        || args
            .output
            .as_os_str()
            .to_string_lossy()
            .ends_with(std::path::is_separator)
    {
        bail!(
            "`--output` = {} is a folder: give the table file's name",
            args.output.display()
        );
    }
    crate::args::refuse_existing(&args.output, "--output", args.force)?;
    let (engine, formation, terrain) = args.world.load()?;
    let lattice = Lattice::named(&args.lattice)?;
    let start = std::time::Instant::now();
    let table = measure_table(
        &formation,
        &terrain,
        &engine,
        &lattice,
        &Provenance::of_this_process(),
        &Bar::new(args.json),
        &cancel(),
    )?;
    wormesh_export::write_file(&args.output, &table.to_json())?;
    if args.json {
        say!(
            "{}",
            serde_json::json!({
                "table": args.output.display().to_string(),
                "gaits": table.entries.len(),
                "fingerprint": table.fingerprint(),
                "source": table.source,
                "wall_s": start.elapsed().as_secs_f64(),
            })
        );
    } else {
        say!(
            "wormesh control table: {} gaits on {} measured with the {} in {:.1} s",
            table.entries.len(),
            formation.name,
            engine.label(),
            start.elapsed().as_secs_f64()
        );
        say!(
            "  wrote {} (use it with --controller table:{})",
            args.output.display(),
            args.output.display()
        );
    }
    Ok(())
}
