//! `wormesh presets`: one line per preset.

use anyhow::Result;
use wormesh_core::gait::presets;

/// Lists the presets.
pub fn run() -> Result<()> {
    for (name, _) in presets::PRESETS {
        let spec = presets::spec("preset", name)?;
        println!("{name:<8} {}", spec.description.unwrap_or_default());
    }
    Ok(())
}
