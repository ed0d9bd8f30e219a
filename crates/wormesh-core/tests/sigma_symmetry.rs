//! The sigma = pi/2 symmetry (docs/model.md, "The sigma = pi/2 symmetry"; the proof in
//! docs/simulation.md, "The sigma = pi/2 symmetry (tests)") on the kinematic model.
//!
//! Turning the mirror-symmetric 3x3 mesh by 180 deg and reversing time maps the wave of
//! Eq. 1 with phase difference sigma onto the wave with pi - sigma, the same beta and the
//! amplitudes of each chain read backwards (position k takes the amplitudes of position
//! n + 1 - k). The rotation keeps a cycle's heading change, the time reversal negates it,
//! and a constant twist (v_x, v_y, omega), the kinematic model's, becomes
//! (v_x, v_y, -omega). So any rate-independent model gives opposite turns for
//! (sigma, A_h profile) and (pi - sigma, profile reversed), and no turn at all for
//! sigma = pi/2 and a profile that reads the same both ways (fig9a: equal A_h).
//!
//! What the analytic no-slip model does: its turn is (V_L - V_R) / (a + b), V_L and V_R
//! the same expression of the first and last ends' A_h, so a gait of equal amplitudes
//! gives omega = 0 exactly for every sigma, not only at pi/2 (the quasi-static engine turns
//! it by 0.36 deg per cycle at sigma = 0.3 pi: crates/wormesh-sim/tests/sigma_symmetry.rs).
//! That is checked first, as exact zeros. What can fail the symmetry is a gait of unequal
//! A_h: fig9d (pi/60 on the first JMs, pi/64 on the second). Its turn is proportional to
//! sin(sigma), so fig9d itself turns alike at 0.5 pi - x and 0.5 pi + x; the symmetry
//! pairs it instead with the reversed gradient at pi - sigma, and that is checked.

use wormesh_core::kinematics::{predict, NoSlip, Prediction};
use wormesh_core::{Formation, Gait};

/// `preset` with `NAME=VALUE` settings predicted by the no-slip model on the 3x3 mesh.
fn no_slip(preset: &str, sets: &[&str]) -> Prediction {
    let imc = Formation::imc();
    let mut spec = wormesh_core::gait::presets::spec("gait", preset).unwrap();
    for s in sets {
        spec.set(s).unwrap();
    }
    let gait = Gait::resolve(&spec, &imc).unwrap();
    predict(&imc, &gait, &NoSlip, 2.0, 8)
}

/// sigma = k pi / 20 for k = 0..39: the whole circle in steps of 9 deg.
fn sigmas() -> impl Iterator<Item = String> {
    (0..40).map(|k| format!("sigma={}pi", k as f64 / 20.0))
}

#[test]
fn no_slip_never_turns_equal_amplitudes_at_any_sigma() {
    for sigma in sigmas() {
        for preset in ["fig9a", "table3"] {
            let p = no_slip(preset, &[&sigma]);
            assert_eq!(p.twist.omega, 0.0, "{preset} {sigma}");
            assert_eq!(p.sides.v_l, p.sides.v_r, "{preset} {sigma}");
        }
    }
    // Not for want of a transverse motion: fig9a at sigma = 0.3 pi moves across the chains.
    assert!(no_slip("fig9a", &["sigma=0.3pi"]).twist.v_x.abs() > 1e-3);
}

/// The pairs of the symmetry: fig9d at sigma = 0.5 pi - x against its gradient reversed
/// (A_h pi/64 on the first JMs, pi/60 on the second) at 0.5 pi + x.
const PAIRS: [(&str, &str); 4] = [
    ("0.5pi", "0.5pi"),
    ("0.4pi", "0.6pi"),
    ("0.3pi", "0.7pi"),
    ("0.1pi", "0.9pi"),
];

#[test]
fn no_slip_turns_a_gradient_and_its_reverse_exactly_opposite_at_sigma_and_pi_minus_sigma() {
    let reversed = ["A_h1=pi/64", "A_h2=pi/60"];
    for (minus, plus) in PAIRS {
        let a = no_slip("fig9d", &[&format!("sigma={minus}")]);
        let b = no_slip(
            "fig9d",
            &[&format!("sigma={plus}"), reversed[0], reversed[1]],
        );
        let (ta, tb) = (a.heading_per_cycle(), b.heading_per_cycle());
        // A clear turn: fig9d turns by -0.375 deg per cycle at sigma = 0.5 pi.
        assert!(
            ta.abs() > 1e-3 && tb.abs() > 1e-3,
            "{minus}: {ta}, {plus}: {tb}"
        );
        // Exactly opposite, up to the rounding of sin(0.5 pi -+ x) (1e-16 relative).
        assert!(
            (ta + tb).abs() < 1e-12 * ta.abs(),
            "{minus}: {ta} rad, {plus}: {tb} rad per cycle"
        );
        // The rotation with time reversal keeps the velocities in the gait frame.
        for (va, vb) in [(a.twist.v_x, b.twist.v_x), (a.twist.v_y, b.twist.v_y)] {
            assert!(
                (va - vb).abs() < 1e-12 * va.abs().max(1e-6),
                "{minus}: {va} vs {vb}"
            );
        }
    }
}
