//! A gait on the 3x3 composition through the joint-level (rapier) engine, with the
//! servo or the firmware drive:
//!
//!     cargo run --release -p wormesh-sim --example joint_level -- fig9a [servo|firmware] [NAME=VALUE ...]
//!
//! Solver studies (docs/simulation.md) through the environment: `WM_SUBSTEP` (s),
//! `WM_ITERATIONS`, `WM_DT` (s), `WM_DAMPING` (N s/m), `WM_STIFFNESS` (N/mm),
//! `WM_PASSIVE_DAMPING` (N m s/rad), `WM_SERVO_STIFFNESS` (N m/rad), `WM_SERVO_DAMPING`
//! (N m s/rad), `WM_CYCLES`. It prints the chain ends' travel per cycle (Fig. 9b: the
//! first and the last ends of the active chains) beside the velocities.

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
    let imc = Formation::imc();
    let mut spec = wormesh_core::gait::presets::spec("gait", name)?;
    for set in args.iter().skip(3) {
        spec.set(set)?;
    }
    let gait = Gait::resolve(&spec, &imc)?;
    let ground = TerrainSpec {
        damping_n_s_per_m: env("WM_DAMPING"),
        stiffness_n_per_mm: env("WM_STIFFNESS"),
        ..TerrainSpec::default()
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
    let [first, last] = s.chain_end_travel(&imc, active);
    println!(
        "{name} ({}): v_x {:.3} mm/s, v_y {:.3} mm/s, heading {:.4} deg/cycle; chain ends {:.2} / {:.2} mm per cycle; tracking {:.3} deg RMS ({:.3} max); loop gap {:.4} mm RMS ({:.4} max); slip {:?}; {:.1}x real time",
        drive.name(),
        s.v_x * 1e3,
        s.v_y * 1e3,
        s.heading_per_cycle.to_degrees(),
        first * 1e3,
        last * 1e3,
        j.tracking_rms.to_degrees(),
        j.tracking_max.to_degrees(),
        j.loop_gap_rms * 1e3,
        j.loop_gap_max * 1e3,
        sim.stats.slip_ratio(),
        sim.time() / wall
    );
    Ok(())
}
