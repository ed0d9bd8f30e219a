//! Terrain: the ground's geometry, friction and contact compliance.
//!
//! The engines see terrain only through [`Terrain`], so a height field or granular
//! (resistive-force) ground can be added as another implementation without touching them.

mod spec;

pub use spec::TerrainSpec;

/// Compliant normal contact of one contact point: N = k d + c d' for depth d > 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactLaw {
    /// Stiffness per contact point, N/m.
    pub stiffness: f64,
    /// Damping per contact point, N s/m (inertial mode).
    pub damping: f64,
}

impl ContactLaw {
    /// Normal force for depth `d` m and depth rate `d_dot` m/s, N (never pulling).
    pub fn normal_force(&self, d: f64, d_dot: f64) -> f64 {
        if d <= 0.0 {
            0.0
        } else {
            (self.stiffness * d + self.damping * d_dot).max(0.0)
        }
    }
}

/// What an engine needs of the ground.
pub trait Terrain: Send + Sync + std::fmt::Debug {
    /// A name for reports.
    fn name(&self) -> String;
    /// Ground height at (x, y), m.
    fn height(&self, x: f64, y: f64) -> f64;
    /// Coulomb friction coefficient at (x, y).
    fn friction(&self, x: f64, y: f64) -> f64;
    /// The normal contact law.
    fn contact(&self) -> ContactLaw;
    /// Slip-velocity scale of regularised friction (inertial mode), m/s.
    fn slip_scale(&self) -> f64;
    /// Whether the ground is the plane z = 0 with uniform friction (what the joint-level
    /// engine can model so far).
    fn is_flat(&self) -> bool {
        false
    }
}

/// Flat, uniform ground at z = 0.
#[derive(Debug, Clone, PartialEq)]
pub struct Flat {
    /// Coulomb friction coefficient.
    pub friction: f64,
    /// Normal contact law.
    pub contact: ContactLaw,
    /// Regularisation of friction in the inertial mode, m/s.
    pub slip_scale: f64,
}

impl Terrain for Flat {
    fn name(&self) -> String {
        format!("flat (mu = {})", self.friction)
    }
    fn height(&self, _x: f64, _y: f64) -> f64 {
        0.0
    }
    fn friction(&self, _x: f64, _y: f64) -> f64 {
        self.friction
    }
    fn contact(&self) -> ContactLaw {
        self.contact
    }
    fn slip_scale(&self) -> f64 {
        self.slip_scale
    }
    fn is_flat(&self) -> bool {
        true
    }
}
