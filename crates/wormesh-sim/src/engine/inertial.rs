//! Inertial mode (not yet written): Newton-Euler of the composite body.

use super::{ContactStats, Engine, SimError};
use crate::body_model::BodyModel;
use crate::terrain::Terrain;
use nalgebra::Rotation3;
use wormesh_core::kinematics::Pose2;

pub(super) struct Inertial;

impl Inertial {
    pub(super) fn new(_model: &BodyModel, _terrain: &dyn Terrain) -> Self {
        Self
    }
}

impl Engine for Inertial {
    fn start(&mut self) -> Result<(), SimError> {
        Err(SimError::Config {
            field: "mode".into(),
            value: "inertial".into(),
            allowed: "quasi-static (the inertial mode is not implemented yet)".into(),
        })
    }
    fn pose(&self) -> (Pose2, Rotation3<f64>) {
        (Pose2::default(), Rotation3::identity())
    }
    fn step(&mut self, t: f64, _dt: f64, _stats: &mut ContactStats) -> Result<(), SimError> {
        Err(SimError::Unstable { t, reason: "inertial mode not implemented".into() })
    }
}
