//! Terrain: the ground's geometry ([`Ground`]), its friction, and the contact model that
//! turns a contact point's penetration and slip into forces ([`ContactModel`]).
//!
//! The engines see the ground only through [`Terrain`]; the spec's `kind` picks the
//! geometry and the contact model ([`TerrainSpec`]), so a slope, a height field or a
//! granular medium is another [`Ground`] or [`ContactModel`], not a change to every engine.

mod heightfield;
mod mask;
mod spec;

pub use heightfield::HeightField;
pub use mask::PatchMask;
pub use spec::TerrainSpec;

use crate::contact::rft::Granular;
use crate::contact::{ContactModel, Coulomb};
use nalgebra::Vector3;
use std::fmt::Debug;
use wormesh_core::GRAVITY;

/// The ground's shape.
pub trait Ground: Send + Sync + Debug {
    /// A name for reports.
    fn name(&self) -> String;
    /// Ground height at (x, y), m.
    fn height(&self, x: f64, y: f64) -> f64;
    /// The height's gradient (dh/dx, dh/dy) at (x, y).
    fn gradient(&self, _x: f64, _y: f64) -> [f64; 2] {
        [0.0, 0.0]
    }
    /// The grid, if the ground is a height field (the joint-level engine builds its
    /// collider from it).
    fn height_field(&self) -> Option<&HeightField> {
        None
    }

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

/// A plane slope: its angle to the horizontal and the uphill direction in its plane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Slope {
    /// Angle to the horizontal, rad.
    pub angle: f64,
    /// Uphill direction in the slope's plane, from +X_g counter-clockwise, rad.
    pub uphill: f64,
}

/// A region of the ground with its own friction coefficient, or its own granular medium:
/// a rectangle, or the cells of a mask ([`PatchMask`]) within it.
#[derive(Debug, Clone, PartialEq)]
pub struct FrictionPatch {
    /// X_g range, m (from, to): the rectangle, or the mask's extent.
    pub x: [f64; 2],
    /// Y_g range, m (from, to).
    pub y: [f64; 2],
    /// Coulomb coefficient on it; on a medium patch the medium's drag ratio
    /// ([`Granular::drag_ratio`]).
    pub friction: f64,
    /// The cells of the rectangle that belong (None: all of it).
    pub mask: Option<PatchMask>,
    /// The granular medium of the patch (resistive force theory), None for a rigid
    /// Coulomb patch.
    pub medium: Option<Granular>,
}

impl FrictionPatch {
    /// Whether (x, y) m lies on the patch.
    pub fn contains(&self, x: f64, y: f64) -> bool {
        (self.x[0]..=self.x[1]).contains(&x)
            && (self.y[0]..=self.y[1]).contains(&y)
            && self.mask.as_ref().is_none_or(|m| m.contains(x, y))
    }
}

/// What an engine needs of the ground: geometry, friction, contact law, and gravity in
/// the terrain's frame (on a slope the frame lies in the slope's plane, so the ground
/// is z = 0 and gravity leans downhill: exact for a plane).
#[derive(Debug)]
pub struct Terrain {
    ground: Box<dyn Ground>,
    friction: f64,
    contact: Box<dyn ContactModel>,
    slip_scale: f64,
    slope: Option<Slope>,
    patches: Vec<FrictionPatch>,
    /// The contact law of rigid patches on a granular base (None: the base's law).
    slab: Option<Coulomb>,
    /// Whether the contact law depends on position (medium patches, or rigid patches on
    /// a granular base).
    varies: bool,
    label: Option<String>,
    kind: String,
    medium: Option<(String, f64)>,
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
            slope: None,
            patches: Vec::new(),
            slab: None,
            varies: false,
            label: None,
            kind: String::new(),
            medium: None,
        }
    }

    /// The same ground called `kind` in reports (the spec's `kind`).
    pub fn of_kind(self, kind: &str) -> Self {
        Self {
            kind: kind.to_string(),
            ..self
        }
    }

    /// The spec's kind (`flat`, `slope`, `heightfield`, `gravel`, `granular`); for a
    /// terrain built in code, `flat` on a plane and `heightfield` on a grid unless
    /// [`Terrain::of_kind`] says otherwise.
    pub fn kind(&self) -> &str {
        match (self.kind.as_str(), self.slope, self.ground.height_field()) {
            ("", Some(_), _) => "slope",
            ("", None, Some(_)) => "heightfield",
            ("", None, None) => "flat",
            (k, _, _) => k,
        }
    }

    /// The same ground of a granular medium called `name`, of RFT scale `zeta` N/m^3.
    pub fn with_medium(self, name: &str, zeta: f64) -> Self {
        Self {
            medium: Some((name.to_string(), zeta)),
            ..self
        }
    }

    /// The granular medium (its name and RFT scale zeta, N/m^3), if the ground is one.
    pub fn medium(&self) -> Option<(&str, f64)> {
        self.medium.as_ref().map(|(n, z)| (n.as_str(), *z))
    }

    /// The same ground named `label` in reports (a granular medium).
    pub fn named(self, label: String) -> Self {
        Self {
            label: Some(label),
            ..self
        }
    }

    /// The same ground with friction `patches` over its coefficient (where patches
    /// overlap, the last one listed); a patch with a medium brings its own contact law
    /// (resistive force theory) and its drag ratio.
    pub fn with_patches(self, patches: Vec<FrictionPatch>) -> Self {
        let varies = patches.iter().any(|p| p.medium.is_some())
            || (self.slab.is_some() && !patches.is_empty());
        Self {
            patches,
            varies,
            ..self
        }
    }

    /// The same ground whose rigid (friction) patches take contact law `slab`: on a
    /// granular base, a rigid slab's spring-damper (set before [`Terrain::with_patches`]).
    pub fn with_slab(self, slab: Coulomb) -> Self {
        Self {
            slab: Some(slab),
            ..self
        }
    }

    /// The last patch holding (x, y), if any.
    fn patch_at(&self, x: f64, y: f64) -> Option<&FrictionPatch> {
        self.patches.iter().rev().find(|p| p.contains(x, y))
    }

    /// The contact law at (x, y): the last patch's holding the point (its medium's, or a
    /// rigid patch's: the slab's on a granular base, else the base's), else the base's.
    pub fn contact_at(&self, x: f64, y: f64) -> &dyn ContactModel {
        if !self.varies {
            return self.contact.as_ref();
        }
        match self.patch_at(x, y) {
            Some(FrictionPatch {
                medium: Some(g), ..
            }) => g,
            Some(_) => match &self.slab {
                Some(c) => c,
                None => self.contact.as_ref(),
            },
            None => self.contact.as_ref(),
        }
    }

    /// Whether the contact law is the same everywhere ([`Terrain::contact`]).
    pub fn uniform_contact(&self) -> bool {
        !self.varies
    }

    /// Whether the ground is granular (resistive force theory) at (x, y).
    pub fn granular_at(&self, x: f64, y: f64) -> bool {
        self.contact_at(x, y).linear_spring().is_none()
    }

    /// Every contact law the ground has: the base's, then each medium patch's and the
    /// rigid patches' slab (if any).
    pub fn laws(&self) -> impl Iterator<Item = &dyn ContactModel> + '_ {
        let slab = self
            .slab
            .as_ref()
            .filter(|_| self.patches.iter().any(|p| p.medium.is_none()))
            .map(|c| c as &dyn ContactModel);
        let media = self
            .patches
            .iter()
            .filter_map(|p| p.medium.as_ref().map(|g| g as &dyn ContactModel));
        std::iter::once(self.contact.as_ref())
            .chain(slab)
            .chain(media)
    }

    /// The rigid contact's spring-damper (stiffness N/m, damping N s/m), where the ground
    /// has rigid contact anywhere: the base's, or on a granular base its rigid patches'.
    pub fn rigid_spring(&self) -> Option<(f64, f64)> {
        self.laws().find_map(|l| l.linear_spring())
    }

    /// Whether the ground is granular anywhere (the base or a patch).
    pub fn has_medium(&self) -> bool {
        self.laws().any(|l| l.linear_spring().is_none())
    }

    /// The friction patches.
    pub fn patches(&self) -> &[FrictionPatch] {
        &self.patches
    }

    /// The same ground laid on a plane `slope` (its own frame: the ground's z = 0 is the
    /// slope's plane).
    pub fn on_slope(self, slope: Slope) -> Self {
        Self {
            slope: Some(slope),
            ..self
        }
    }

    /// The slope, if the ground is laid on one.
    pub fn slope(&self) -> Option<Slope> {
        self.slope
    }

    /// Gravity in the terrain's frame, m/s^2: (0, 0, -g) on level ground; on a slope of
    /// angle a with uphill direction u, g (-sin a cos u, -sin a sin u, -cos a).
    pub fn gravity(&self) -> Vector3<f64> {
        match self.slope {
            None => Vector3::new(0.0, 0.0, -GRAVITY),
            Some(s) => {
                let (sa, ca) = s.angle.sin_cos();
                let (su, cu) = s.uphill.sin_cos();
                GRAVITY * Vector3::new(-sa * cu, -sa * su, -ca)
            }
        }
    }

    /// A name for reports.
    pub fn name(&self) -> String {
        let name = self.ground_name();
        let masks = self.patches.iter().filter(|p| p.mask.is_some()).count();
        let of_masks = match masks {
            0 => String::new(),
            n if n == self.patches.len() => " from masks".into(),
            n => format!(" ({n} from masks)"),
        };
        let media: Vec<&str> = self
            .patches
            .iter()
            .filter_map(|p| p.medium.as_ref().map(|g| g.medium))
            .collect();
        let rigid = self.patches.len() - media.len();
        let mut name = match rigid {
            0 => name,
            n => format!(
                "{name}, {n} friction patch{}{of_masks}",
                if n == 1 { "" } else { "es" }
            ),
        };
        if !media.is_empty() {
            let mut kinds = media.clone();
            kinds.sort_unstable();
            kinds.dedup();
            name = format!(
                "{name}, {} granular patch{} ({})",
                media.len(),
                if media.len() == 1 { "" } else { "es" },
                kinds.join(", ")
            );
        }
        name
    }

    fn ground_name(&self) -> String {
        // Degrees as written (no 29.999999999999996 from the round trip).
        let deg = |r: f64| (r.to_degrees() * 1e9).round() / 1e9;
        if let Some(label) = &self.label {
            return match self.slope {
                None => format!("{}, {label}", self.ground.name()),
                Some(s) => format!(
                    "slope of {} deg, uphill towards {} deg, {label}",
                    deg(s.angle),
                    deg(s.uphill)
                ),
            };
        }
        match self.slope {
            None => format!("{} (mu = {})", self.ground.name(), self.friction),
            Some(s) => {
                format!(
                    "slope of {} deg, uphill towards {} deg (mu = {})",
                    deg(s.angle),
                    deg(s.uphill),
                    self.friction
                )
            }
        }
    }

    /// Ground height at (x, y), m.
    pub fn height(&self, x: f64, y: f64) -> f64 {
        self.ground.height(x, y)
    }

    /// The ground's gradient (dh/dx, dh/dy) at (x, y).
    pub fn gradient(&self, x: f64, y: f64) -> [f64; 2] {
        self.ground.gradient(x, y)
    }

    /// The horizontal force of a normal force `normal` N at (x, y), N: on ground that is
    /// not one plane the contact pushes along the surface's normal, (-dh/dx, -dh/dy, 1)
    /// per unit of its vertical part (small slopes: friction stays horizontal).
    pub fn normal_push(&self, x: f64, y: f64, normal: f64) -> [f64; 2] {
        let g = self.gradient(x, y);
        [-normal * g[0], -normal * g[1]]
    }

    /// Friction coefficient at (x, y): the last patch holding the point, else the
    /// ground's.
    pub fn friction(&self, x: f64, y: f64) -> f64 {
        self.patch_at(x, y).map_or(self.friction, |p| p.friction)
    }

    /// The friction coefficient outside every patch.
    pub fn base_friction(&self) -> f64 {
        self.friction
    }

    /// The friction coefficient if it is the same everywhere.
    pub fn uniform_friction(&self) -> Option<f64> {
        self.patches.is_empty().then_some(self.friction)
    }

    /// The largest friction coefficient anywhere.
    pub fn max_friction(&self) -> f64 {
        self.patches
            .iter()
            .map(|p| p.friction)
            .fold(self.friction, f64::max)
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
