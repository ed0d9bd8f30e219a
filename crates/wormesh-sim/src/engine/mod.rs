//! The engines behind [`crate::Simulation`] (docs/simulation.md): one [`Engine`] trait,
//! and the configuration of each engine the toolkit ships ([`EngineConfig`]).
//!
//! The shape-driven engine ([`shape`]) moves the body from its prescribed shape and the
//! ground forces alone, quasi-static (force and moment balance at every step) or inertial
//! (Newton-Euler of the composite body). The joint-level engine ([`rapier`]) simulates
//! every module as a rigid body with servo or firmware-driven joints in rapier3d.

pub mod rapier;
pub mod shape;

use crate::scene::Scene;
use crate::simulation::{ContactStats, Diagnostics, SimError};
use crate::terrain::Terrain;
use wormesh_core::schedule::GaitSchedule;
use wormesh_core::Formation;

/// Speed above which a run has run away (a simulation stops there, a prediction is
/// refused), m/s: thousands of times the robot's.
pub const RUNAWAY_SPEED: f64 = 10.0;

/// Most CMs a formation may have on the rapier engine (10x10), checked before any work.
pub const MAX_RAPIER_CMS: usize = 100;
/// Turning rate above which a run has run away, rad/s.
pub const RUNAWAY_SPIN: f64 = 100.0;

/// One engine's state, advanced step by step by [`crate::Simulation`].
///
/// An engine is built for a formation on a terrain; the schedule (the joint targets over
/// time) comes with every call, so that a controller may change the gait during a run.
pub trait Engine {
    /// A name for reports (`shape engine, quasi-static`).
    fn name(&self) -> String;

    /// The time step for a gait of period `period` s when the run does not set one, s.
    fn default_dt(&self, period: f64) -> f64 {
        period / 200.0
    }

    /// Sets up the state at t = 0 for steps of `dt` s.
    fn start(&mut self, schedule: &dyn GaitSchedule, dt: f64) -> Result<(), SimError>;

    /// Advances by `dt` s from time `t` s, recording the contacts in `stats`.
    fn step(
        &mut self,
        schedule: &dyn GaitSchedule,
        t: f64,
        dt: f64,
        stats: &mut ContactStats,
    ) -> Result<(), SimError>;

    /// The trajectory sample at time `t`: fills `points` with the ground positions (X, Y)
    /// of the centre of mass then of every CM (in the formation's order), m, and returns
    /// the heading of the body frame, rad.
    fn sample(&mut self, schedule: &dyn GaitSchedule, t: f64, points: &mut Vec<[f64; 2]>) -> f64;

    /// The mesh in 3D at time `t` (the last step's end): fills `scene` and returns true,
    /// or returns false when the engine cannot tell (the default).
    fn scene(&mut self, _schedule: &dyn GaitSchedule, _t: f64, _scene: &mut Scene) -> bool {
        false
    }

    /// What the engine knows of its own accuracy (loop closure, joint tracking).
    fn diagnostics(&self) -> Diagnostics {
        Diagnostics::default()
    }
}

/// The engines of the toolkit and their settings.
#[derive(Debug, Clone, PartialEq)]
pub enum EngineConfig {
    /// The shape engine, quasi-static stance: the vertical balance at every step, the
    /// planar friction balance with the body's momentum (or without: the slow limit).
    QuasiStatic(shape::QuasiStaticConfig),
    /// The shape engine, inertial: Newton-Euler of the composite body.
    Inertial(shape::ShapeConfig),
    /// The joint-level engine on rapier3d, servo or firmware drive.
    Rapier(rapier::RapierConfig),
}

impl Default for EngineConfig {
    fn default() -> Self {
        Self::QuasiStatic(shape::QuasiStaticConfig::default())
    }
}

impl EngineConfig {
    /// The shape engine's quasi-static mode without the body's momentum: the gait's slow
    /// limit, the same path per cycle at any w.
    pub fn slow_limit() -> Self {
        Self::QuasiStatic(shape::QuasiStaticConfig {
            momentum: false,
            ..shape::QuasiStaticConfig::default()
        })
    }

    /// The shape engine's inertial mode with default settings.
    pub fn inertial() -> Self {
        Self::Inertial(shape::ShapeConfig::default())
    }

    /// The rapier engine with default settings and `drive`.
    pub fn rapier(drive: rapier::Drive) -> Self {
        Self::Rapier(rapier::RapierConfig {
            drive,
            ..rapier::RapierConfig::default()
        })
    }

    /// A label for reports.
    pub fn label(&self) -> &'static str {
        match self {
            Self::QuasiStatic(c) => shape::QuasiStatic::label(c.momentum),
            Self::Inertial(_) => "shape engine, inertial",
            Self::Rapier(c) => match c.drive {
                rapier::Drive::Servo => "rapier engine, servos",
                rapier::Drive::Firmware => "rapier engine, firmware",
            },
        }
    }

    /// The engine for `formation` on `terrain` ([`EngineConfig::check`] first).
    pub fn build<'a>(
        &self,
        formation: &'a Formation,
        terrain: &'a Terrain,
    ) -> Result<Box<dyn Engine + 'a>, SimError> {
        self.check(formation)?;
        Ok(match self {
            Self::QuasiStatic(c) => Box::new(shape::QuasiStatic::new(formation, terrain, c)),
            Self::Inertial(c) => Box::new(shape::Inertial::new(formation, terrain, c)),
            Self::Rapier(c) => Box::new(rapier::Rapier::new(formation, terrain, c)?),
        })
    }

    /// Whether these settings can run `formation`, checked before any work: the
    /// settings' ranges, and the formation's size for the shape engine.
    pub fn check(&self, formation: &Formation) -> Result<(), SimError> {
        if let Self::Rapier(c) = self {
            c.check()?;
        }
        let cms = formation.cells().len();
        let too_large = |allowed: String| SimError::Config {
            field: "formation".into(),
            value: format!("`{}` with {cms} CMs", formation.name),
            allowed,
        };
        if !matches!(self, Self::Rapier(_)) && cms > wormesh_core::shape::MAX_SHAPE_CMS {
            return Err(too_large(format!(
                "at most {} CMs (6x6) for the shape engine, whose shape solver slows as the \
                 sixth power of the mesh's side; the rapier engine takes larger meshes",
                wormesh_core::shape::MAX_SHAPE_CMS
            )));
        }
        if matches!(self, Self::Rapier(_)) && cms > MAX_RAPIER_CMS {
            return Err(too_large(format!(
                "at most {MAX_RAPIER_CMS} CMs (10x10) for the rapier engine, whose cost per \
                 step grows with the links of each CM's multibody and the contacts (the 3x3 \
                 mesh runs about 17x real time on one core; docs/PERFORMANCE.md)"
            )));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_engine_refuses_a_formation_beyond_its_size_before_any_work() {
        // A 64x64 mesh used to start on rapier at about one step a minute.
        let rapier = EngineConfig::rapier(rapier::Drive::Servo);
        for (side, shape_ok, rapier_ok) in [(6, true, true), (7, false, true), (11, false, false)] {
            let f = Formation::from_toml(&format!("rows = {side}\ncolumns = {side}\n")).unwrap();
            let shape = EngineConfig::default().check(&f);
            assert_eq!(shape.is_ok(), shape_ok, "{side}x{side}: {shape:?}");
            let joint = rapier.check(&f);
            assert_eq!(joint.is_ok(), rapier_ok, "{side}x{side}: {joint:?}");
            for e in [shape, joint].into_iter().filter_map(Result::err) {
                let text = e.to_string();
                assert!(
                    text.contains("`formation`") && text.contains(&format!("{} CMs", side * side))
                );
                assert!(!text.contains("  "), "{text}");
            }
        }
    }
}
