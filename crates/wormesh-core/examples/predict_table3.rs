//! The library from Rust: resolve a preset gait on the IMC, print its per-JM waves and
//! the kinematic prediction. Run: `cargo run -p wormesh-core --example predict_table3`.

use wormesh_core::kinematics::{predict, NoSlip};
use wormesh_core::shape::ShapeSolver;
use wormesh_core::{Formation, Gait, SpecError};

fn main() -> Result<(), SpecError> {
    let formation = Formation::imc();
    let gait = Gait::preset("table3", &formation)?;
    for (k, jm) in formation.jms().iter().enumerate() {
        if let Some(w) = gait.wave(k) {
            println!(
                "{}: pitch {:.2} deg, yaw {:.2} deg per joint, phase {:.3} rad",
                jm.name,
                w.a_v.to_degrees(),
                w.a_h.to_degrees(),
                w.phase
            );
        }
    }
    let p = predict(&formation, &gait, &NoSlip, 5.0, 10);
    println!(
        "v_x = {:.4} mm/s, v_y = {:.4} mm/s, omega = {:.4} deg/s",
        p.twist.v_x * 1e3,
        p.twist.v_y * 1e3,
        p.twist.omega.to_degrees()
    );
    let shape = ShapeSolver::new(&formation, &gait).solve(10.0);
    println!(
        "mesh shape at t = 10 s: closure residual {:.2e} m, spring energy {:.4} J",
        shape.residual_m, shape.energy
    );
    Ok(())
}
