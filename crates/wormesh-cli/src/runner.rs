//! One gait through one source of motion (the kinematic model or an engine), summarised
//! the same way: what `reproduce`, `sweep` and `calibrate` compare.

use anyhow::{anyhow, Result};
use wormesh_core::analysis::summarize;
use wormesh_core::formation::ChainEnd;
use wormesh_core::kinematics::{predict, SideVelocityModel};
use wormesh_core::trajectory::Trajectory;
use wormesh_core::{Formation, Gait};
use wormesh_sim::engine::rapier::{Drive, RapierConfig};
use wormesh_sim::{Mode, SimConfig, Simulation, Terrain};

/// A source of motion.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Source {
    /// The kinematic model (Eqs. 2-9) with the analytic side velocities.
    Kinematics,
    /// The shape-driven engine in one of its modes.
    Shape(Mode),
    /// The joint-level engine (rapier3d) with servos or the firmware drive.
    Rapier(Drive),
}

impl Source {
    /// A label for reports.
    pub fn label(self) -> &'static str {
        match self {
            Self::Kinematics => "kinematic model",
            Self::Shape(Mode::QuasiStatic) => "shape engine, quasi-static",
            Self::Shape(Mode::Inertial) => "shape engine, inertial",
            Self::Shape(Mode::Rapier) | Self::Rapier(Drive::Servo) => "rapier engine, servos",
            Self::Rapier(Drive::Firmware) => "rapier engine, firmware",
        }
    }

    /// Parses `shape` / `shape-inertial` / `rapier` / `rapier-firmware` / `kinematics`.
    pub fn parse(s: &str) -> Result<Self> {
        match s {
            "shape" | "shape-quasi-static" => Ok(Self::Shape(Mode::QuasiStatic)),
            "shape-inertial" => Ok(Self::Shape(Mode::Inertial)),
            "rapier" => Ok(Self::Rapier(Drive::Servo)),
            "rapier-firmware" => Ok(Self::Rapier(Drive::Firmware)),
            "kinematics" => Ok(Self::Kinematics),
            other => Err(anyhow!(
                "`--engine {other}` is unknown: allowed `shape` (quasi-static), `shape-inertial`, `rapier`, `rapier-firmware` or `kinematics`"
            )),
        }
    }

    /// The simulation settings of an engine source for `cycles` cycles (None: the
    /// kinematic model).
    pub fn config(self, cycles: f64) -> Option<SimConfig> {
        let (mode, drive) = match self {
            Self::Kinematics => return None,
            Self::Shape(mode) => (mode, Drive::Servo),
            Self::Rapier(drive) => (Mode::Rapier, drive),
        };
        Some(SimConfig {
            mode,
            cycles,
            rapier: RapierConfig {
                drive,
                ..RapierConfig::default()
            },
            ..SimConfig::default()
        })
    }
}

/// The summary of one run, SI.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// v_x, v_y in the gait frame, m/s.
    pub v: [f64; 2],
    /// Heading change per cycle, rad.
    pub heading_per_cycle: f64,
    /// Turning radius, m.
    pub turning_radius: Option<f64>,
    /// Mean per-cycle travel of the first and of the last chain ends, m.
    pub ends: [f64; 2],
    /// Contact slip relative to the body speed (engines only).
    pub slip: Option<f64>,
    /// Ground-frame trajectory of the centre of mass and the CMs.
    pub trajectory: Trajectory,
}

impl Outcome {
    /// Speed, m/s.
    pub fn speed(&self) -> f64 {
        self.v[0].hypot(self.v[1])
    }

    /// Direction of motion in the gait frame, degrees from +x.
    pub fn direction_deg(&self) -> f64 {
        (self.v[1] + 0.0).atan2(self.v[0] + 0.0).to_degrees()
    }
}

/// Runs `gait` on `formation` through `source` for `cycles` cycles (the first
/// `skip` left out of the averages).
pub fn run(
    formation: &Formation,
    gait: &Gait,
    terrain: &dyn Terrain,
    source: Source,
    model: &dyn SideVelocityModel,
    cycles: f64,
    skip: usize,
) -> Result<Outcome> {
    let grounding = formation.grounding(gait.active);
    let ends = |per_cycle: &[(String, f64)]| -> [f64; 2] {
        let mean = |end: ChainEnd| {
            let v: Vec<f64> = grounding
                .points
                .iter()
                .filter(|p| p.end == end)
                .filter_map(|p| {
                    let name = formation.cells()[p.cell].name();
                    per_cycle.iter().find(|(n, _)| *n == name).map(|(_, d)| *d)
                })
                .collect();
            v.iter().sum::<f64>() / v.len().max(1) as f64
        };
        [mean(ChainEnd::First), mean(ChainEnd::Last)]
    };
    match source {
        Source::Kinematics => {
            let p = predict(formation, gait, model, cycles, 20);
            Ok(Outcome {
                v: [p.twist.v_x, p.twist.v_y],
                heading_per_cycle: p.heading_per_cycle(),
                turning_radius: p.turning_radius(),
                ends: [p.sides.v_l.abs() * p.period, p.sides.v_r.abs() * p.period],
                slip: None,
                trajectory: p.trajectory,
            })
        }
        Source::Shape(_) | Source::Rapier(_) => {
            let config = source.config(cycles).unwrap_or_default();
            let body = config.body_model(formation, gait);
            let mut sim = Simulation::with(formation, gait, terrain, body.as_ref(), config)?;
            while !sim.done() {
                sim.step()?;
            }
            let s = summarize(&sim.trajectory, gait.period(), skip)
                .or_else(|| summarize(&sim.trajectory, gait.period(), 0))
                .ok_or_else(|| anyhow!("less than one cycle simulated"))?;
            Ok(Outcome {
                v: [s.v_x, s.v_y],
                heading_per_cycle: s.heading_per_cycle,
                turning_radius: s.turning_radius,
                ends: ends(&s.per_cycle_displacement),
                slip: sim.stats.slip_ratio(),
                trajectory: sim.trajectory,
            })
        }
    }
}
