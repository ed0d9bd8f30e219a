//! # wormesh-core
//!
//! The paper "Sidewinding locomotion of flatworm-like mesh robot WORMESH-II" as a library:
//! formations of control modules (CMs) and joint modules (JMs), gaits of synchronous
//! travelling waves (Eq. 1, Tables 1-4), the two-motor joint mechanism, the mesh shape with
//! its closed loops, and the locomotion kinematics (Eqs. 2-9).
//!
//! SI units inside (m, s, rad, kg); millimetres and degrees only in specs and reports.
//! No physics engine and no file or terminal I/O: specs are parsed from text.
//!
//! ```
//! use wormesh_core::kinematics::{predict, NoSlip};
//! use wormesh_core::{Formation, Gait};
//!
//! let imc = Formation::imc();
//! let table2 = Gait::preset("table2", &imc).unwrap();
//! let p = predict(&imc, &table2, &NoSlip, 3.0, 10);
//! // Table 2 (beta = pi) moves only across the chains (claim C2), towards x < 0.
//! assert_eq!(p.twist.v_y, 0.0);
//! assert!(p.twist.v_x < 0.0);
//! ```
#![warn(missing_docs)]

pub mod analysis;
pub mod angle;
pub mod error;
pub mod formation;
pub mod gait;
pub mod kinematics;
pub mod schedule;
pub mod shape;
pub mod trajectory;

pub use error::SpecError;
pub use formation::{Direction, Formation};
pub use gait::{Gait, GaitSpec};
pub use schedule::{GaitSchedule, GaitSequence};

/// Standard gravity, m/s^2: the one value every engine uses.
pub const GRAVITY: f64 = 9.81;
