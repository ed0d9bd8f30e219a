//! `wormesh presets`, `wormesh gait show` and `wormesh gait targets`.

use crate::args::GaitArgs;
use crate::say::say;
use anyhow::Result;
use wormesh_core::gait::presets as gait_presets;
use wormesh_export::summary::GaitRecord;

/// The `gait` subcommands.
#[derive(Debug, clap::Subcommand)]
pub enum GaitCommand {
    /// Print the per-JM table (like Tables 2-4): chain, JM, A_v, i*beta, Delta, A_h,
    /// per-joint angles and the motor level side by side.
    Show(ShowArgs),
    /// Write the joint targets (Eq. 1, every joint of Table 1) and motor targets
    /// (phi_1, phi_2 of every JM) over one cycle as CSV, in degrees.
    Targets(TargetsArgs),
}

/// Options of `wormesh gait show`.
#[derive(Debug, clap::Args)]
pub struct ShowArgs {
    #[command(flatten)]
    pub gait: GaitArgs,
    /// Print the resolved gait as one JSON object instead of the table.
    #[arg(long)]
    pub json: bool,
}

/// Options of `wormesh presets`.
#[derive(Debug, clap::Args)]
pub struct PresetsArgs {
    /// Print one JSON array of `{name, description}` instead of the list.
    #[arg(long)]
    pub json: bool,
}

/// Options of `wormesh gait targets`.
#[derive(Debug, clap::Args)]
pub struct TargetsArgs {
    #[command(flatten)]
    pub gait: GaitArgs,
    /// Instants per cycle.
    #[arg(long, default_value_t = 64)]
    pub samples: usize,
    /// Output CSV, `-` for standard output [default: out/targets/<gait>.csv].
    #[arg(long, short = 'o')]
    pub output: Option<std::path::PathBuf>,
    /// Print one JSON object (the file, instants, period, active JMs) instead of the text.
    #[arg(long)]
    pub json: bool,
    /// Replace an existing file.
    #[arg(long)]
    pub force: bool,
}

/// Runs a `gait` subcommand.
pub fn run(cmd: &GaitCommand) -> Result<()> {
    match cmd {
        GaitCommand::Show(args) => {
            let (formation, gait) = args.gait.load()?;
            if args.json {
                let record = GaitRecord::of(&formation, &gait);
                say!("{}", serde_json::to_string(&record)?);
            } else {
                say!(
                    "{}",
                    wormesh_export::table::gait_table(&formation, &gait).trim_end()
                );
            }
        }
        GaitCommand::Targets(args) => {
            let (formation, gait) = args.gait.load()?;
            let to_stdout = args.output.as_deref() == Some(std::path::Path::new("-"));
            let path = args.output.clone().unwrap_or_else(|| {
                let name = wormesh_study::outputs::safe_name(&gait.name);
                std::path::PathBuf::from(format!("out/targets/{name}.csv"))
            });
            if !to_stdout {
                crate::args::refuse_existing(&path, "--output", args.force)?;
            }
            let (csv, active) = wormesh_study::jobs::targets(&formation, &gait, args.samples)?;
            if to_stdout {
                say!("{}", csv.trim_end());
                return Ok(());
            }
            wormesh_export::write_file(&path, &csv)?;
            if args.json {
                say!(
                    "{}",
                    serde_json::json!({
                        "csv": path.display().to_string(),
                        "instants": args.samples,
                        "period_s": gait.period(),
                        "active_jms": active,
                    })
                );
                return Ok(());
            }
            say!(
                "wrote {} ({} instants of one {:.3} s cycle; {active} active JMs; inactive JMs hold pitch 0 and yaw softly)",
                path.display(),
                args.samples,
                gait.period(),
            );
        }
    }
    Ok(())
}

/// Lists the presets, one line each.
pub fn presets(args: &PresetsArgs) -> Result<()> {
    if args.json {
        let list = gait_presets::PRESETS
            .iter()
            .map(|(name, _)| {
                let spec = gait_presets::spec("preset", name)?;
                Ok(serde_json::json!({"name": name, "description": spec.description}))
            })
            .collect::<Result<Vec<_>>>()?;
        say!("{}", serde_json::Value::Array(list));
        return Ok(());
    }
    for (name, _) in gait_presets::PRESETS {
        let spec = gait_presets::spec("preset", name)?;
        say!("{name:<8} {}", spec.description.unwrap_or_default());
    }
    Ok(())
}
