//! The terrain spec (TOML).

use super::{Flat, Terrain};
use crate::contact::Coulomb;
use serde::Deserialize;
use wormesh_core::error::{check_range, SpecError};

/// Default Coulomb friction coefficient (assumption: plastic on a hard floor).
pub const DEFAULT_FRICTION: f64 = 0.5;
/// Default contact stiffness per contact point, N/mm (assumption; see docs/simulation.md).
pub const DEFAULT_STIFFNESS_N_PER_MM: f64 = 20.0;
/// Default contact damping per contact point, N s/m (inertial mode).
pub const DEFAULT_DAMPING_N_S_PER_M: f64 = 40.0;
/// Default slip-velocity scale of the inertial mode's regularised friction, mm/s.
pub const DEFAULT_SLIP_SCALE_MM_S: f64 = 0.01;

/// The terrain spec as written in TOML; every field optional.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TerrainSpec {
    /// `flat` (the only kind so far): the plane z = 0, Coulomb friction, spring-damper
    /// contacts.
    pub kind: Option<String>,
    /// Coulomb friction coefficient.
    pub friction: Option<f64>,
    /// Contact stiffness per contact point, N/mm.
    pub stiffness_n_per_mm: Option<f64>,
    /// Contact damping per contact point, N s/m.
    pub damping_n_s_per_m: Option<f64>,
    /// Slip-velocity scale of regularised friction (inertial mode), mm/s.
    pub slip_scale_mm_s: Option<f64>,
}

impl TerrainSpec {
    /// Parses a terrain spec from TOML text.
    pub fn from_toml(text: &str) -> Result<Self, SpecError> {
        toml::from_str(text).map_err(|e| SpecError::Toml {
            what: "terrain spec".into(),
            message: e.to_string(),
        })
    }

    /// The validated terrain.
    pub fn build(&self) -> Result<Terrain, SpecError> {
        let kind = self.kind.as_deref().unwrap_or("flat");
        if kind != "flat" {
            return Err(SpecError::unknown("terrain kind", "kind", kind, &["flat"]));
        }
        let friction = check_range(
            "friction",
            self.friction.unwrap_or(DEFAULT_FRICTION),
            1e-3,
            10.0,
            "",
        )?;
        let stiffness = check_range(
            "stiffness_n_per_mm",
            self.stiffness_n_per_mm
                .unwrap_or(DEFAULT_STIFFNESS_N_PER_MM),
            0.01,
            1e5,
            "N/mm",
        )?;
        let damping = check_range(
            "damping_n_s_per_m",
            self.damping_n_s_per_m.unwrap_or(DEFAULT_DAMPING_N_S_PER_M),
            0.0,
            1e6,
            "N s/m",
        )?;
        let slip = check_range(
            "slip_scale_mm_s",
            self.slip_scale_mm_s.unwrap_or(DEFAULT_SLIP_SCALE_MM_S),
            1e-6,
            100.0,
            "mm/s",
        )?;
        Ok(Terrain::new(
            Box::new(Flat),
            friction,
            Box::new(Coulomb {
                stiffness: stiffness * 1e3,
                damping,
            }),
            slip * 1e-3,
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_and_errors() {
        let t = TerrainSpec::default().build().unwrap();
        assert_eq!(t.friction(1.0, 2.0), DEFAULT_FRICTION);
        assert_eq!(t.contact().linear_spring(), Some((2e4, 40.0)));
        let err = TerrainSpec::from_toml("friction = -1.0")
            .unwrap()
            .build()
            .unwrap_err()
            .to_string();
        assert!(err.contains("friction") && err.contains("-1"), "{err}");
        let err = TerrainSpec::from_toml("kind = \"sand\"")
            .unwrap()
            .build()
            .unwrap_err()
            .to_string();
        assert!(err.contains("sand") && err.contains("flat"), "{err}");
        assert!(TerrainSpec::from_toml("frction = 1").is_err());
    }
}
