//! Contact with the ground: the force at one contact point ([`ContactModel`]), how the
//! mesh stands on its contacts ([`stance`]) and how friction sets its horizontal motion
//! ([`dissipation`]); granular media by resistive force theory ([`rft`]).
//!
//! Every engine that computes contact forces itself (the shape engine's quasi-static and
//! inertial modes) asks the terrain's contact model; the joint-level engine hands the
//! model's spring-damper and the terrain's friction coefficient to rapier's solver.

pub mod dissipation;
pub mod rft;
pub mod stance;

use nalgebra::{Matrix2, Vector2};
use std::fmt::Debug;

/// The kind of surface element a contact point stands for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ElementKind {
    /// A bottom corner of a CM (a quarter of its bottom face).
    CmBottom,
    /// A bottom end of a JM's box.
    JmBox,
}

/// The surface element a contact point stands for: its kind and the area of the body's
/// bottom it carries, m^2, taken from the morphology of the formation the run uses (a
/// law that scales with area, resistive force theory, reads it; Coulomb contact does not).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Element {
    /// What the point stands for.
    pub kind: ElementKind,
    /// The area it carries, m^2.
    pub area: f64,
}

impl Element {
    /// A CM's bottom corner on morphology `m`: a quarter of the bottom face, s^2 / 4.
    pub fn cm_bottom(m: &wormesh_core::formation::Morphology) -> Self {
        Self {
            kind: ElementKind::CmBottom,
            area: 0.25 * m.cm_size * m.cm_size,
        }
    }

    /// A JM box's bottom end on morphology `m`: half the box's bottom, its length by its
    /// height over 2 (the JM box's bottom taken as its length by its height).
    pub fn jm_box(m: &wormesh_core::formation::Morphology) -> Self {
        Self {
            kind: ElementKind::JmBox,
            area: 0.5 * m.jm_length * m.jm_height,
        }
    }
}

/// The force law of one contact point: normal force from its penetration, tangential
/// force from its slip.
pub trait ContactModel: Send + Sync + Debug {
    /// A name for reports.
    fn name(&self) -> String;

    /// Normal force at penetration `depth` m and penetration rate `depth_rate` m/s, N;
    /// zero when not touching, never pulling.
    fn normal_force(&self, element: Element, depth: f64, depth_rate: f64) -> f64;

    /// Energy stored by the normal compliance at `depth` m, J (zero when not touching):
    /// the potential whose minimum with gravity's is the quasi-static stance.
    fn normal_energy(&self, element: Element, depth: f64) -> f64;

    /// d(normal force)/d(depth) at `depth` m, N/m.
    fn normal_stiffness(&self, element: Element, depth: f64) -> f64;

    /// d(normal force)/d(depth rate) at `depth` m, N s/m.
    fn normal_damping(&self, element: Element, depth: f64) -> f64;

    /// The tangential force for slip velocity `u` m/s under a friction load `load` N (the
    /// friction coefficient times the normal force), regularised below the slip scale
    /// `eps` m/s, and its Jacobian d(force)/d(u), N s/m; by default the regularised
    /// Coulomb force ([`regularised_friction`]).
    fn tangential(
        &self,
        _element: Element,
        load: f64,
        u: Vector2<f64>,
        eps: f64,
    ) -> (Vector2<f64>, Matrix2<f64>) {
        regularised_friction(load, u, eps)
    }

    /// The dissipation rate of that force, W: the convex potential whose gradient in `u`
    /// is minus [`ContactModel::tangential`] (the quasi-static mode minimises its sum).
    fn dissipation(&self, _element: Element, load: f64, u: Vector2<f64>, eps: f64) -> f64 {
        regularised_dissipation(load, u, eps)
    }

    /// The slip scale of the tangential law for a point moving at `vertical_speed` m/s
    /// with regularisation `eps` m/s: `eps` for Coulomb friction (the vertical motion
    /// does not change it); for granular drag, which falls with the angle gamma of the
    /// motion below the horizontal as cos gamma, sqrt(eps^2 + v_z^2) ([`rft::Granular`]).
    fn slip_scale(&self, eps: f64, _vertical_speed: f64) -> f64 {
        eps
    }

    /// The normal law as a linear spring and damper (stiffness N/m, damping N s/m), for
    /// a rigid-body solver with soft contacts; None when the model is not one.
    fn linear_spring(&self) -> Option<(f64, f64)> {
        None
    }
}

/// The regularised Coulomb force f = -load u / sqrt(|u|^2 + eps^2) against the slip `u`
/// (m/s), N, and its Jacobian df/du, N s/m.
pub(crate) fn regularised_friction(
    load: f64,
    u: Vector2<f64>,
    eps: f64,
) -> (Vector2<f64>, Matrix2<f64>) {
    let rho = (u.norm_squared() + eps * eps).sqrt();
    let scale = load / rho;
    let force = -u * scale;
    let jacobian = -(Matrix2::identity() - u * u.transpose() / (rho * rho)) * scale;
    (force, jacobian)
}

/// The dissipation of [`regularised_friction`], load sqrt(|u|^2 + eps^2), W.
pub(crate) fn regularised_dissipation(load: f64, u: Vector2<f64>, eps: f64) -> f64 {
    load * (u.norm_squared() + eps * eps).sqrt()
}

/// Compliant contact with Coulomb friction: N = k d + c d' for depth d > 0 (never
/// pulling), and a friction force of magnitude mu N against the slip, regularised as
/// f = -mu N u / sqrt(|u|^2 + eps^2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Coulomb {
    /// Stiffness per contact point, N/m.
    pub stiffness: f64,
    /// Damping per contact point, N s/m.
    pub damping: f64,
}

impl ContactModel for Coulomb {
    fn name(&self) -> String {
        format!(
            "Coulomb friction, spring-damper contacts ({:.1} N/mm, {:.1} N s/m)",
            self.stiffness * 1e-3,
            self.damping
        )
    }

    fn normal_force(&self, _: Element, depth: f64, depth_rate: f64) -> f64 {
        if depth <= 0.0 {
            0.0
        } else {
            (self.stiffness * depth + self.damping * depth_rate).max(0.0)
        }
    }

    fn normal_energy(&self, _: Element, depth: f64) -> f64 {
        if depth <= 0.0 {
            0.0
        } else {
            0.5 * self.stiffness * depth * depth
        }
    }

    fn normal_stiffness(&self, _: Element, _depth: f64) -> f64 {
        self.stiffness
    }

    fn normal_damping(&self, _: Element, _depth: f64) -> f64 {
        self.damping
    }

    fn linear_spring(&self) -> Option<(f64, f64)> {
        Some((self.stiffness, self.damping))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn coulomb_by_hand() {
        let c = Coulomb {
            stiffness: 2e4,
            damping: 40.0,
        };
        let m = wormesh_core::formation::Morphology::default();
        let (cm, jm) = (Element::cm_bottom(&m), Element::jm_box(&m));
        // 0.5 mm deep, sinking at 1 mm/s: 10 N + 0.04 N; lifting off fast: zero, not pulling.
        assert!((c.normal_force(cm, 5e-4, 1e-3) - 10.04).abs() < 1e-12);
        assert_eq!(c.normal_force(jm, 5e-4, -1.0), 0.0);
        assert_eq!(c.normal_force(jm, -1e-3, 0.0), 0.0);
        assert!((c.normal_energy(cm, 5e-4) - 2.5e-3).abs() < 1e-15);
        // Sliding at 3 mm/s along x (well above eps): the full mu N against the slip.
        let (f, j) = c.tangential(cm, 2.0, Vector2::new(3e-3, 0.0), 1e-9);
        assert!((f.x + 2.0).abs() < 1e-9 && f.y.abs() < 1e-15);
        // Sideways the force turns with the slip: d f_y / d u_y = -mu N / |u|.
        assert!((j[(1, 1)] + 2.0 / 3e-3).abs() < 1e-3 && j[(0, 0)].abs() < 1e-3);
        // The force is minus the gradient of the dissipation.
        let u = Vector2::new(1e-3, -2e-3);
        let h = 1e-9;
        let d = |u: Vector2<f64>| c.dissipation(jm, 2.0, u, 1e-4);
        let (f, _) = c.tangential(jm, 2.0, u, 1e-4);
        let gx = (d(u + Vector2::new(h, 0.0)) - d(u - Vector2::new(h, 0.0))) / (2.0 * h);
        assert!((gx + f.x).abs() < 1e-5, "{gx} vs {}", f.x);
    }
}
