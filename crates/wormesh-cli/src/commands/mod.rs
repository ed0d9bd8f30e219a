//! One module per subcommand: its options and its printing.

pub mod calibrate;
pub mod export;
pub mod gait;
pub mod optimise;
pub mod predict;
pub mod reproduce;
pub mod robot;
pub mod shape;
pub mod simulate;
pub mod steer;
pub mod sweep;
