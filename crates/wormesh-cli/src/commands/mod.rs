//! One module per subcommand.

pub mod calibrate;
pub mod export;
pub mod gait;
pub mod predict;
pub mod presets;
pub mod reproduce;
pub mod robot;
pub mod shape;
pub mod simulate;
pub mod sweep;
