//! The terrain spec (TOML).

use super::{Flat, Slope, Terrain};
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
    /// `flat` (the default: the plane z = 0) or `slope` (a plane at `angle_deg` to the
    /// horizontal, rising towards `uphill_deg`); Coulomb friction, spring-damper
    /// contacts.
    pub kind: Option<String>,
    /// A slope's angle to the horizontal, deg (`kind = "slope"`), in [0, 45].
    pub angle_deg: Option<f64>,
    /// A slope's uphill direction in its plane, deg from +X_g counter-clockwise
    /// (`kind = "slope"`; default 0, uphill along +X_g), in [-360, 360].
    pub uphill_deg: Option<f64>,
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
        if !["flat", "slope"].contains(&kind) {
            return Err(SpecError::unknown(
                "terrain kind",
                "kind",
                kind,
                &["flat", "slope"],
            ));
        }
        let slope = match kind {
            "slope" => Some(Slope {
                angle: check_range(
                    "angle_deg",
                    self.angle_deg.ok_or_else(|| {
                        SpecError::invalid(
                            "angle_deg",
                            "missing",
                            "a slope's angle in [0, 45] deg (kind = \"slope\")",
                        )
                    })?,
                    0.0,
                    45.0,
                    "deg",
                )?
                .to_radians(),
                uphill: check_range(
                    "uphill_deg",
                    self.uphill_deg.unwrap_or(0.0),
                    -360.0,
                    360.0,
                    "deg",
                )?
                .to_radians(),
            }),
            _ => {
                for (field, v) in [
                    ("angle_deg", self.angle_deg),
                    ("uphill_deg", self.uphill_deg),
                ] {
                    if let Some(v) = v {
                        return Err(SpecError::invalid(
                            field,
                            v.to_string(),
                            "only with kind = \"slope\"",
                        ));
                    }
                }
                None
            }
        };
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
        let terrain = Terrain::new(
            Box::new(Flat),
            friction,
            Box::new(Coulomb {
                stiffness: stiffness * 1e3,
                damping,
            }),
            slip * 1e-3,
        );
        Ok(match slope {
            Some(s) => terrain.on_slope(s),
            None => terrain,
        })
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
        for (text, field) in [
            ("kind = \"slope\"", "angle_deg"),
            ("kind = \"slope\"\nangle_deg = 50", "angle_deg"),
            (
                "kind = \"slope\"\nangle_deg = 5\nuphill_deg = nan",
                "uphill_deg",
            ),
            ("angle_deg = 5", "angle_deg"),
        ] {
            let err = TerrainSpec::from_toml(text)
                .unwrap()
                .build()
                .unwrap_err()
                .to_string();
            assert!(err.contains(field), "{text}: {err}");
        }
    }

    #[test]
    fn gravity_leans_downhill_on_a_slope_and_keeps_its_size() {
        let t = TerrainSpec::from_toml("kind = \"slope\"\nangle_deg = 30\nuphill_deg = 90")
            .unwrap()
            .build()
            .unwrap();
        let g = t.gravity();
        let gravity = wormesh_core::GRAVITY;
        // Uphill along +Y_g: the pull is g sin 30 deg towards -Y_g, the normal part g cos 30.
        assert!(g.x.abs() < 1e-12 && (g.y + 0.5 * gravity).abs() < 1e-12);
        assert!((g.z + gravity * 30f64.to_radians().cos()).abs() < 1e-12);
        assert!((g.norm() - gravity).abs() < 1e-12);
        assert!(t.name().contains("slope of 30"), "{}", t.name());
        let flat = TerrainSpec::default().build().unwrap();
        assert_eq!(flat.gravity(), nalgebra::Vector3::new(0.0, 0.0, -gravity));
    }
}
