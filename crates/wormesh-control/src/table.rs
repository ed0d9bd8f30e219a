//! The velocity table a controller inverts: for every gait of a [`Lattice`], the motion
//! of one cycle ([`Stride`]), measured with an engine or computed by a kinematic model
//! (Eqs. 3-9 integrated by Eq. 2 over one period).
//!
//! The mesh frame: the mesh's heading is that of the least-squares fit of the flat layout
//! to the CM centres. A bent mesh fits the flat layout at a small angle, a different one
//! for each gait's shape (its `offset`, the fit at rest: up to 14 deg); through a gait
//! change the mesh keeps its fit heading better than its body frame's (docs/control.md).

use crate::error::ControlError;
use crate::lattice::{GaitParams, Lattice};
use serde::{Deserialize, Serialize};
use wormesh_core::angle::wrap_pi;
use wormesh_core::kinematics::{predict, Pose2, SideVelocityModel, Twist};
use wormesh_core::{Direction, Formation};

/// The motion of one gait cycle: the centre of mass's displacement, m, and the turn,
/// rad, in the mesh frame at the cycle's start (the fit of the flat layout's X_b and Y_b
/// to the CMs: not the gait frame).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Stride {
    /// Displacement along X_b, m.
    pub dx: f64,
    /// Displacement along Y_b, m.
    pub dy: f64,
    /// Heading change, rad (counter-clockwise).
    pub dtheta: f64,
}

impl Stride {
    /// The cycle of a constant gait-frame twist (Eq. 9) of the chains `active` over
    /// `period` s, integrated exactly (Eq. 2) and turned into the body frame.
    pub fn of_twist(twist: &Twist, active: Direction, period: f64) -> Self {
        let end = Pose2 {
            x: 0.0,
            y: 0.0,
            theta: 0.0,
        }
        .advanced(twist, period);
        let [dx, dy] = rotate([end.x, end.y], active.gait_angle());
        Self {
            dx,
            dy,
            dtheta: end.theta,
        }
    }

    /// The stride from ground-frame pose `start` to `end` (mesh headings); the turn is
    /// wrapped into [-pi, pi).
    pub fn between(start: &Pose2, end: &Pose2) -> Self {
        let [dx, dy] = rotate([end.x - start.x, end.y - start.y], -start.theta);
        Self {
            dx,
            dy,
            dtheta: wrap_pi(end.theta - start.theta),
        }
    }

    /// The stride of a ground-frame displacement and turn from heading `theta`.
    pub fn from_ground(displacement: [f64; 2], turn: f64, theta: f64) -> Self {
        let [dx, dy] = rotate(displacement, -theta);
        Self {
            dx,
            dy,
            dtheta: turn,
        }
    }

    /// The ground-frame displacement of this stride from heading `theta`, m.
    pub fn in_ground(&self, theta: f64) -> [f64; 2] {
        rotate([self.dx, self.dy], theta)
    }

    /// Length of the displacement, m.
    pub fn length(&self) -> f64 {
        self.dx.hypot(self.dy)
    }

    fn is_finite(&self) -> bool {
        self.dx.is_finite() && self.dy.is_finite() && self.dtheta.is_finite()
    }
}

/// `v` turned by `angle` rad counter-clockwise.
pub fn rotate(v: [f64; 2], angle: f64) -> [f64; 2] {
    let (s, c) = angle.sin_cos();
    [c * v[0] - s * v[1], s * v[0] + c * v[1]]
}

/// One gait of the table and its stride.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Entry {
    /// The gait.
    pub gait: GaitParams,
    /// Its motion over one cycle.
    pub stride: Stride,
    /// The mesh frame's heading of the gait's shape at rest (at the start of a run from
    /// the flat pose), rad.
    pub offset: f64,
}

/// Longest stride a table may hold, m (ten times the robot's).
pub const MAX_STRIDE: f64 = 1.0;

/// The built-in table's file in the repository.
pub const BUILTIN_FILE: &str = "crates/wormesh-control/tables/imc-shape.json";
const BUILTIN: &str = include_str!("../tables/imc-shape.json");

/// The format version of table files.
pub const TABLE_FORMAT: u32 = 2;

/// Strides over a lattice of gaits on one formation and ground.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VelocityTable {
    /// The file format ([`TABLE_FORMAT`]).
    pub format: u32,
    /// What measured or computed the strides (an engine and its settings, or a model).
    pub source: String,
    /// The formation's name.
    pub formation: String,
    /// The formation's digest ([`formation_digest`]): a table is for one formation.
    pub formation_digest: String,
    /// The ground the strides were measured on (its name and settings).
    pub terrain: String,
    /// The gaits.
    pub lattice: Lattice,
    /// Every lattice gait and its stride, in the lattice's order.
    pub entries: Vec<Entry>,
    /// Version and command that made it.
    #[serde(default)]
    pub provenance: serde_json::Value,
}

/// FNV-1a over text, as 16 hex digits.
pub fn digest(text: &str) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in text.bytes() {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    format!("{h:016x}")
}

/// A digest of everything about a formation (cells, JMs, morphology).
pub fn formation_digest(formation: &Formation) -> String {
    digest(&format!("{formation:?}"))
}

impl VelocityTable {
    /// The table of `lattice` on `formation` computed by the kinematic `model` (the
    /// analytic no-slip model or a calibrated one): no engine, instant.
    pub fn of_model(
        formation: &Formation,
        lattice: &Lattice,
        model: &dyn SideVelocityModel,
        terrain: &str,
    ) -> Result<Self, ControlError> {
        lattice.check()?;
        let mut entries = Vec::new();
        for params in lattice.params(formation) {
            let gait = params.gait(formation, lattice.w)?;
            let twist = predict(formation, &gait, model, 0.0, 1).twist;
            entries.push(Entry {
                gait: params,
                stride: Stride::of_twist(&twist, gait.active, gait.period()),
                // The kinematic model moves the flat mesh.
                offset: 0.0,
            });
        }
        Ok(Self {
            format: TABLE_FORMAT,
            source: format!("kinematic model: {}", model.name()),
            formation: formation.name.clone(),
            formation_digest: formation_digest(formation),
            terrain: terrain.to_string(),
            lattice: lattice.clone(),
            entries,
            provenance: serde_json::Value::Null,
        })
    }

    /// The table shipped with the toolkit: the standard lattice measured with the
    /// quasi-static shape engine on the `imc` formation over flat ground (made by
    /// `wormesh control table -o crates/wormesh-control/tables/imc-shape.json`; a test
    /// re-measures some of its gaits, so it cannot go stale unnoticed).
    pub fn builtin() -> Result<Self, ControlError> {
        Self::from_json(BUILTIN_FILE, BUILTIN)
    }

    /// Reads a table file's text (`file` names it in errors) and checks it.
    pub fn from_json(file: &str, text: &str) -> Result<Self, ControlError> {
        let table: Self = serde_json::from_str(text)
            .map_err(|e| ControlError::file(file, format!("not a velocity table: {e}")))?;
        table
            .check()
            .map_err(|e| ControlError::file(file, e.to_string()))?;
        Ok(table)
    }

    /// The table as JSON text.
    pub fn to_json(&self) -> String {
        // Plain data (numbers, strings): serialising cannot fail.
        serde_json::to_string_pretty(self).unwrap_or_default() + "\n"
    }

    /// Checks the format, the lattice and that every stride is finite.
    pub fn check(&self) -> Result<(), ControlError> {
        if self.format != TABLE_FORMAT {
            return Err(ControlError::invalid(
                "format",
                self.format,
                &format!("{TABLE_FORMAT} (this version's table format)"),
            ));
        }
        self.lattice.check()?;
        if self.entries.is_empty() {
            return Err(ControlError::invalid("entries", "[]", "at least one gait"));
        }
        for (k, e) in self.entries.iter().enumerate() {
            e.gait.direction()?;
            let s = &e.stride;
            let bounded = s.is_finite()
                && s.dx.abs() <= MAX_STRIDE
                && s.dy.abs() <= MAX_STRIDE
                && s.dtheta.abs() <= std::f64::consts::PI;
            if !bounded {
                return Err(ControlError::invalid(
                    &format!("entries[{k}].stride"),
                    format!("{s:?}"),
                    &format!("|dx|, |dy| <= {MAX_STRIDE} m and |dtheta| <= pi rad"),
                ));
            }
            if !(e.offset.is_finite() && e.offset.abs() <= std::f64::consts::PI) {
                return Err(ControlError::invalid(
                    &format!("entries[{k}].offset"),
                    e.offset,
                    "an angle in [-pi, pi] rad",
                ));
            }
        }
        Ok(())
    }

    /// Refuses a table made for another formation, or whose gaits are not its lattice's.
    pub fn check_formation(&self, formation: &Formation) -> Result<(), ControlError> {
        if self.formation_digest != formation_digest(formation) {
            return Err(ControlError::invalid(
                "formation",
                format!("`{}`", formation.name),
                &format!(
                    "the formation the table was made for (`{}`, digest {}); make a table \
                     for this one with `wormesh control table --formation ...`",
                    self.formation, self.formation_digest
                ),
            ));
        }
        let params = self.lattice.params(formation);
        if params.len() != self.entries.len() {
            return Err(ControlError::invalid(
                "entries",
                format!("{} gaits", self.entries.len()),
                &format!("the lattice's {} gaits, in its order", params.len()),
            ));
        }
        for (k, (p, e)) in params.iter().zip(&self.entries).enumerate() {
            if *p != e.gait {
                return Err(ControlError::invalid(
                    &format!("entries[{k}].gait"),
                    e.gait.label(),
                    &format!("the lattice's gait {k}: {}", p.label()),
                ));
            }
        }
        Ok(())
    }

    /// A digest of the whole table (its source, lattice and strides).
    pub fn fingerprint(&self) -> String {
        let mut t = self.clone();
        t.provenance = serde_json::Value::Null;
        digest(&serde_json::to_string(&t).unwrap_or_default())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;
    use wormesh_core::kinematics::NoSlip;

    #[test]
    fn a_stride_is_the_twist_integrated_and_turned_into_the_body_frame() {
        // Straight: v_x of the gait frame over 4 s. For X-chains the gait frame is the
        // body frame turned by -90 deg: gait x is -Y_b.
        let t = Twist {
            v_x: 0.01,
            v_y: 0.0,
            omega: 0.0,
        };
        let y = Stride::of_twist(&t, Direction::Y, 4.0);
        assert!((y.dx - 0.04).abs() < 1e-15 && y.dy.abs() < 1e-15);
        let x = Stride::of_twist(&t, Direction::X, 4.0);
        assert!(x.dx.abs() < 1e-15 && (x.dy + 0.04).abs() < 1e-15);
        // A quarter turn on a circle of radius 1 m: from (0, 0) to (1, 1) heading pi/2.
        let arc = Twist {
            v_x: 0.0,
            v_y: 1.0,
            omega: 1.0,
        };
        let s = Stride::of_twist(&arc, Direction::Y, 0.5 * PI);
        assert!((s.dx + 1.0).abs() < 1e-12 && (s.dy - 1.0).abs() < 1e-12);
        assert!((s.dtheta - 0.5 * PI).abs() < 1e-12);
        // Between two poses, and back to the ground frame.
        let a = Pose2 {
            x: 1.0,
            y: 2.0,
            theta: 0.3,
        };
        let b = a.advanced(&arc, 0.7);
        let between = Stride::between(&a, &b);
        let g = between.in_ground(a.theta);
        assert!((a.x + g[0] - b.x).abs() < 1e-12 && (a.y + g[1] - b.y).abs() < 1e-12);
        let direct = Stride::of_twist(&arc, Direction::Y, 0.7);
        assert!((between.dx - direct.dx).abs() < 1e-12);
        assert!((between.dy - direct.dy).abs() < 1e-12);
    }

    #[test]
    fn a_model_table_round_trips_and_refuses_another_formation() {
        let f = Formation::imc();
        let t = VelocityTable::of_model(&f, &Lattice::coarse(), &NoSlip, "flat").unwrap();
        assert_eq!(t.entries.len(), 2 * Lattice::coarse().size());
        let back = VelocityTable::from_json("t.json", &t.to_json()).unwrap();
        assert_eq!(back, t);
        assert_eq!(back.fingerprint(), t.fingerprint());
        t.check_formation(&f).unwrap();
        let other = Formation::preset("wormesh2-prototype").unwrap();
        let e = t.check_formation(&other).unwrap_err().to_string();
        assert!(
            e.contains("formation") && e.contains("wormesh2-prototype"),
            "{e}"
        );
        let mut bad = t.clone();
        bad.entries[3].stride.dx = f64::NAN;
        let e = VelocityTable::from_json("bad.json", &bad.to_json().replace("NaN", "null"))
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("bad.json"), "{e}");
    }
}
