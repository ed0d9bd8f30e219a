//! `wormesh presets`, `wormesh gait show` and `wormesh gait targets`.

use crate::args::GaitArgs;
use anyhow::Result;
use wormesh_core::gait::presets as gait_presets;

/// The `gait` subcommands.
#[derive(Debug, clap::Subcommand)]
pub enum GaitCommand {
    /// Print the per-JM table (like Tables 2-4): chain, JM, A_v, i*beta, Delta, A_h,
    /// per-joint angles and the motor level side by side.
    Show(GaitArgs),
    /// Write the joint targets (Eq. 1, every joint of Table 1) and motor targets
    /// (phi_1, phi_2 of every JM) over one cycle as CSV, in degrees.
    Targets(TargetsArgs),
}

/// Options of `wormesh gait targets`.
#[derive(Debug, clap::Args)]
pub struct TargetsArgs {
    #[command(flatten)]
    pub gait: GaitArgs,
    /// Instants per cycle.
    #[arg(long, default_value_t = 64)]
    pub samples: usize,
    /// Output CSV [default: out/targets/<gait>.csv].
    #[arg(long, short = 'o')]
    pub output: Option<std::path::PathBuf>,
}

/// Runs a `gait` subcommand.
pub fn run(cmd: &GaitCommand) -> Result<()> {
    match cmd {
        GaitCommand::Show(args) => {
            let (formation, gait) = args.load()?;
            print!("{}", wormesh_export::table::gait_table(&formation, &gait));
        }
        GaitCommand::Targets(args) => {
            let (formation, gait) = args.gait.load()?;
            let path = args.output.clone().unwrap_or_else(|| {
                std::path::PathBuf::from(format!("out/targets/{}.csv", gait.name))
            });
            let active = wormesh_study::jobs::targets(&formation, &gait, args.samples, &path)?;
            println!(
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
pub fn presets() -> Result<()> {
    for (name, _) in gait_presets::PRESETS {
        let spec = gait_presets::spec("preset", name)?;
        println!("{name:<8} {}", spec.description.unwrap_or_default());
    }
    Ok(())
}
