//! The mesh shape: forward kinematics of the whole formation at time t for a gait, with
//! every closed loop of the mesh closed (docs/model.md, "1. The robot").
//!
//! The active chains bend as commanded (Eq. 1; both universal joints of a JM turn the
//! same way). The free angles are the passive roll hinges of every JM (two each) and the
//! softly held yaws of the inactive JMs (two each). A spanning tree of the mesh gives the
//! CM poses; every JM off the tree closes a loop and adds six equations (24 for the 3x3
//! composition, 36 free angles). Of the many closed shapes we take the one of least
//! spring energy E = 1/2 sum k q^2 (roll springs, soft yaw holds), warm-started from the
//! previous instant, and report the closure residual: zero where a closed shape exists,
//! the best fit's where none does.

mod closure;
mod joint_module;

pub use closure::{MeshShape, ShapeSolver};
pub use joint_module::{hinge_axes, local_frame, transforms, JmAngles};
