//! Dynamic similarity of the quasi-static mode (docs/simulation.md, "Friction level and
//! the gait's rate").
//!
//! The slow limit (`EngineConfig::slow_limit`) minimises the friction dissipation
//! D(nu) = sum mu N_i |u_i(nu)|: a uniform friction coefficient scales D and leaves its
//! minimiser, and so every gait's motion, unchanged. The default mode adds the body's
//! momentum, 1/2 (nu - nu*)^T K (nu - nu*) with K = diag(m, m, I_zz) / dt: friction
//! (mu N, against velocities of order w) then meets inertia (m w^2), and with dt a fixed
//! fraction of the period the motion per cycle depends on w and mu only through
//! w^2 / (mu g). The pedal wave, whose slow-limit balance is the least decided, feels it
//! most: at the paper's rate it runs faster on lower friction, and alike once w is scaled
//! by sqrt(mu' / mu).

mod common;

use common::{run_config, spec};
use wormesh_sim::{EngineConfig, RunConfig, TerrainSpec};

/// The paper's gait rate, rad/s.
const W: f64 = 0.5 * std::f64::consts::PI;

/// The default Coulomb coefficient and the drag ratio of the granular media (the
/// lowest friction the terrain study uses).
const MU: [f64; 2] = [0.5, 0.136];

/// The COM's travel per cycle, m, of `preset` at `w` rad/s on level ground of friction
/// `mu`, cycles 2-3.
fn travel(engine: &EngineConfig, preset: &str, w: f64, mu: f64) -> f64 {
    let gait = spec(preset, &[&format!("w={w}")]);
    let terrain = TerrainSpec::from_toml(&format!("friction = {mu}")).unwrap();
    let run = RunConfig {
        cycles: 3.0,
        dt: None,
    };
    run_config(&gait, engine, run, terrain)
        .0
        .travel("COM")
        .unwrap()
}

fn relative(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

#[test]
fn the_slow_limit_moves_alike_on_any_friction_level() {
    // Measured: 1e-12 (pedal), 1e-14 (fig9a).
    let engine = EngineConfig::slow_limit();
    for preset in ["pedal", "fig9a"] {
        let [a, b] = MU.map(|mu| travel(&engine, preset, W, mu));
        assert!(a > 1e-3, "{preset} moves: {a} m per cycle");
        assert!(
            relative(b, a) < 1e-8,
            "{preset}: {b} against {a} m per cycle"
        );
    }
}

#[test]
fn with_momentum_the_pedal_wave_moves_by_w_squared_over_mu() {
    let engine = EngineConfig::default();
    let [high, low] = MU.map(|mu| travel(&engine, "pedal", W, mu));
    // At the same rate the lower friction lets the body's momentum carry it further
    // (measured: 55 % further).
    assert!(low > 1.2 * high, "{low} against {high} m per cycle");
    // At w sqrt(mu' / mu) the ratio w^2 / mu is the paper's, and so is the motion per
    // cycle (measured: 2e-6 apart; the friction law's slip scale, a fixed speed, is what
    // the scaling leaves).
    let similar = travel(&engine, "pedal", W * (MU[1] / MU[0]).sqrt(), MU[1]);
    assert!(
        relative(similar, high) < 1e-4,
        "{similar} against {high} m per cycle"
    );
    // And the slower the gait, the nearer the slow limit, on any friction (measured:
    // 28 % above it at w on mu = 0.5, 2e-5 at w / 10 on mu = 0.136).
    let slow = EngineConfig::slow_limit();
    let limit = travel(&slow, "pedal", W, MU[0]);
    assert!(relative(high, limit) > 0.2, "{high} against {limit}");
    let tenth = travel(&engine, "pedal", 0.1 * W, MU[1]);
    assert!(
        relative(tenth, limit) < 1e-3,
        "{tenth} against {limit} m per cycle"
    );
}
