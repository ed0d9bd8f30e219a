//! One module per subcommand.

pub mod gait;
pub mod predict;
pub mod presets;
pub mod shape;
pub mod simulate;
