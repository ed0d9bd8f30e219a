//! A gait on the 3x3 composition through the joint-level (rapier) engine, with the
//! servo or the firmware drive:
//!
//!     cargo run --release -p wormesh-sim --example joint_level -- fig9a [servo|firmware] [NAME=VALUE ...]
//!
//! Solver studies (docs/simulation.md) through the environment: `WM_SUBSTEP` (s),
//! `WM_ITERATIONS`, `WM_DT` (s), `WM_DAMPING` (N s/m), `WM_STIFFNESS` (N/mm),
//! `WM_PASSIVE_DAMPING` (N m s/rad), `WM_SERVO_STIFFNESS` (N m/rad), `WM_SERVO_DAMPING`
//! (N m s/rad), `WM_CYCLES`; `WM_FORMATION` and `WM_TERRAIN`, TOML files read in place
//! of the IMC and the flat default ground (`WM_DAMPING`, `WM_STIFFNESS` override the
//! terrain file's). It prints the chain ends' travel per cycle (Fig. 9b: the first and
//! the last ends of the active chains, and M12 and M32) beside the velocities.

use wormesh_core::analysis::summarize;
use wormesh_core::{Formation, Gait};
use wormesh_sim::engine::rapier::{Drive, RapierConfig};
use wormesh_sim::{EngineConfig, RunConfig, Simulation, TerrainSpec};

/// A number from the environment (solver studies).
fn env(name: &str) -> Option<f64> {
    std::env::var(name).ok()?.parse().ok()
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let name = args.get(1).map(String::as_str).unwrap_or("fig9a");
    let drive = match args.get(2).map(String::as_str) {
        None | Some("servo") => Drive::Servo,
        Some("firmware") => Drive::Firmware,
        Some(other) => return Err(format!("drive `{other}`: allowed `servo` or `firmware`").into()),
    };
    let imc = match std::env::var("WM_FORMATION") {
        Ok(path) => Formation::from_toml(&std::fs::read_to_string(path)?)?,
        Err(_) => Formation::imc(),
    };
    let terrain = match std::env::var("WM_TERRAIN") {
        Ok(path) => TerrainSpec::from_toml(&std::fs::read_to_string(path)?)?,
        Err(_) => TerrainSpec::default(),
    };
    let mut spec = wormesh_core::gait::presets::spec("gait", name)?;
    for set in args.iter().skip(3) {
        spec.set(set)?;
    }
    let gait = Gait::resolve(&spec, &imc)?;
    let ground = TerrainSpec {
        damping_n_s_per_m: env("WM_DAMPING").or(terrain.damping_n_s_per_m),
        stiffness_n_per_mm: env("WM_STIFFNESS").or(terrain.stiffness_n_per_mm),
        ..terrain
    }
    .build()?;
    let defaults = RapierConfig::default();
    let engine = EngineConfig::Rapier(RapierConfig {
        drive,
        substep: env("WM_SUBSTEP").unwrap_or(defaults.substep),
        iterations: env("WM_ITERATIONS").map_or(defaults.iterations, |v| v as usize),
        passive_damping: env("WM_PASSIVE_DAMPING").unwrap_or(defaults.passive_damping),
        servo_stiffness: env("WM_SERVO_STIFFNESS").unwrap_or(defaults.servo_stiffness),
        servo_damping: env("WM_SERVO_DAMPING").unwrap_or(defaults.servo_damping),
        ..defaults
    });
    let run = RunConfig {
        cycles: env("WM_CYCLES").unwrap_or(3.0),
        dt: env("WM_DT"),
    };
    let period = gait.period();
    let active = gait.active;
    let wall = std::time::Instant::now();
    let mut sim = Simulation::new(&imc, Box::new(gait), &ground, &engine, run)?;
    sim.run(|_| true)?;
    let wall = wall.elapsed().as_secs_f64();
    let s = summarize(&sim.trajectory, period, 1).ok_or("too short")?;
    let j = sim.diagnostics().joints.unwrap_or_default();
    let tracking = j
        .tracking_rms
        .zip(j.tracking_max)
        .ok_or("no tracking measured")?;
    let [first, last] = s.chain_end_travel(&imc, active);
    println!(
        "{name} ({}): v_x {:.3} mm/s, v_y {:.3} mm/s, heading {:.4} deg/cycle; chain ends {:.2} / {:.2} mm per cycle (M12 {:.2}, M32 {:.2}); tracking {:.3} deg RMS ({:.3} max); loop gap {:.4} mm RMS ({:.4} max); slip {:?}; {:.1}x real time",
        drive.name(),
        s.v_x * 1e3,
        s.v_y * 1e3,
        s.heading_per_cycle.to_degrees(),
        first * 1e3,
        last * 1e3,
        s.travel("M12").unwrap_or(f64::NAN) * 1e3,
        s.travel("M32").unwrap_or(f64::NAN) * 1e3,
        tracking.0.to_degrees(),
        tracking.1.to_degrees(),
        j.loop_gap_rms * 1e3,
        j.loop_gap_max * 1e3,
        sim.stats.slip_ratio(),
        sim.time() / wall
    );
    Ok(())
}
