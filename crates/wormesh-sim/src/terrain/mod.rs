//! Terrain: the ground's geometry ([`Ground`]), its friction, and the contact model that
//! turns a contact point's penetration and slip into forces ([`ContactModel`]).
//!
//! The engines see the ground only through [`Terrain`]; the spec's `kind` picks the
//! geometry and the contact model ([`TerrainSpec`]), so a slope, a height field or a
//! granular medium is another [`Ground`] or [`ContactModel`], not a change to every engine.

mod spec;

pub use spec::TerrainSpec;

use crate::contact::ContactModel;
use std::fmt::Debug;

/// The ground's shape.
pub trait Ground: Send + Sync + Debug {
    /// A name for reports.
    fn name(&self) -> String;
    /// Ground height at (x, y), m.
    fn height(&self, x: f64, y: f64) -> f64;
    /// The height of the ground if it is one horizontal plane (what the joint-level
    /// engine can model so far), else None.
    fn plane_height(&self) -> Option<f64> {
        None
    }
}

/// The horizontal plane z = 0.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Flat;

impl Ground for Flat {
    fn name(&self) -> String {
        "flat".into()
    }
    fn height(&self, _x: f64, _y: f64) -> f64 {
        0.0
    }
    fn plane_height(&self) -> Option<f64> {
        Some(0.0)
    }
}

/// What an engine needs of the ground: geometry, friction, contact law.
#[derive(Debug)]
pub struct Terrain {
    ground: Box<dyn Ground>,
    friction: f64,
    contact: Box<dyn ContactModel>,
    slip_scale: f64,
}

impl Terrain {
    /// Ground `ground` with uniform Coulomb coefficient `friction`, contact model
    /// `contact`, and slip scale `slip_scale` m/s of regularised friction (inertial mode).
    pub fn new(
        ground: Box<dyn Ground>,
        friction: f64,
        contact: Box<dyn ContactModel>,
        slip_scale: f64,
    ) -> Self {
        Self {
            ground,
            friction,
            contact,
            slip_scale,
        }
    }

    /// A name for reports.
    pub fn name(&self) -> String {
        format!("{} (mu = {})", self.ground.name(), self.friction)
    }

    /// Ground height at (x, y), m.
    pub fn height(&self, x: f64, y: f64) -> f64 {
        self.ground.height(x, y)
    }

    /// Friction coefficient at (x, y).
    pub fn friction(&self, _x: f64, _y: f64) -> f64 {
        self.friction
    }

    /// The friction coefficient if it is the same everywhere.
    pub fn uniform_friction(&self) -> Option<f64> {
        Some(self.friction)
    }

    /// The ground's geometry.
    pub fn ground(&self) -> &dyn Ground {
        self.ground.as_ref()
    }

    /// The contact model.
    pub fn contact(&self) -> &dyn ContactModel {
        self.contact.as_ref()
    }

    /// Slip-velocity scale of regularised friction (inertial mode), m/s.
    pub fn slip_scale(&self) -> f64 {
        self.slip_scale
    }
}
