//! Granular media by resistive force theory (RFT): Li, Zhang & Goldman, "A terradynamics
//! of legged locomotion on granular media", Science 339, 1408 (2013), and its
//! supplementary material.
//!
//! A small plate element of area A at depth |z| below the surface, moving through a dry
//! granular medium slowly enough that the force does not depend on speed, feels the
//! stress zeta alpha(beta, gamma) |z|: beta the plate's attack angle (0 horizontal, pi/2
//! vertical), gamma the angle of its velocity below the horizontal (pi/2 straight down,
//! into the medium; -pi/2 straight up, out of it). alpha_z is the medium's push up on the
//! plate, alpha_x its push against the horizontal part of the motion. alpha is the
//! generic Fourier fit of Li et al. ([`alpha_z`], [`alpha_x`]), normalised so that a
//! horizontal plate pressed straight down has alpha_z(0, pi/2) = A00 + A10 + B11 + B01 +
//! B-11 = 1: zeta, the scale of one medium, is that plate's stress per unit depth, N/m^3
//! (given in N/cm^3 at the edges, as in the papers).
//!
//! Sign convention, checked against the physics (intrusion must carry the load,
//! extraction must meet a small force): with gamma read as the angle below the
//! horizontal, intrusion gives alpha_z = +1 (push up), extraction alpha_z = -0.25 (a small
//! pull down), and a horizontal plate dragged sideways alpha_z = 0.375 (lift) and
//! alpha_x = 0.136 (drag against the motion). Reading gamma = -pi/2 as straight down, as
//! a z-up frame would suggest, would make intrusion pull the plate in with -0.25 and
//! extraction resist four times harder, against the experiments; the same fit in that
//! reading is alpha(beta, -gamma). This is also the convention of public 3D-RFT codes
//! (gamma = -atan2(v_z, v_horizontal), alpha_z up, alpha_x against).
//!
//! The mesh's elements are horizontal plates (CM bottoms, JM box bottoms: beta = 0, the
//! body's tilt of a degree or less neglected). For a horizontal plate the plate's normal,
//! gravity and the velocity always lie in one vertical plane, the plane of its motion;
//! there the 3D-RFT of Agarwal, Goldman & Kamrin (PNAS 2021) has no out-of-plane part and
//! is 2D-RFT, so 2D-RFT in the plane of each element's motion is used ([`plate_stress`]
//! with beta = 0).

use super::{ContactModel, Element};
use std::f64::consts::FRAC_PI_2;

/// Li et al. (2013) generic coefficient A00 (alpha_z), dimensionless (times zeta).
pub const A00: f64 = 0.206;
/// Generic coefficient A10 (alpha_z).
pub const A10: f64 = 0.169;
/// Generic coefficient B11 (alpha_z).
pub const B11: f64 = 0.212;
/// Generic coefficient B01 (alpha_z).
pub const B01: f64 = 0.358;
/// Generic coefficient B-1,1 (alpha_z).
pub const BM11: f64 = 0.055;
/// Generic coefficient C11 (alpha_x).
pub const C11: f64 = -0.124;
/// Generic coefficient C01 (alpha_x).
pub const C01: f64 = 0.253;
/// Generic coefficient C-1,1 (alpha_x).
pub const CM11: f64 = 0.007;
/// Generic coefficient D10 (alpha_x).
pub const D10: f64 = 0.088;

/// The generic vertical stress coefficient alpha_z(beta, gamma) of Li et al. (2013):
/// sum over m in {-1, 0, 1}, n in {0, 1} of A_mn cos(2 m beta + n gamma) + B_mn sin(2 m
/// beta + n gamma), the coefficients not listed zero. Angles in rad (beta, gamma in
/// [-pi/2, pi/2], the fit's range); times zeta, the upward stress per unit depth.
pub fn alpha_z(beta: f64, gamma: f64) -> f64 {
    A00 + A10 * (2.0 * beta).cos()
        + B11 * (2.0 * beta + gamma).sin()
        + B01 * gamma.sin()
        + BM11 * (-2.0 * beta + gamma).sin()
}

/// The generic horizontal stress coefficient alpha_x(beta, gamma) of Li et al. (2013):
/// sum of C_mn cos(2 m beta + n gamma) + D_mn sin(2 m beta + n gamma) over the same m, n.
/// Angles in rad; times zeta, the stress per unit depth against the horizontal motion.
pub fn alpha_x(beta: f64, gamma: f64) -> f64 {
    C11 * (2.0 * beta + gamma).cos()
        + C01 * gamma.cos()
        + CM11 * (-2.0 * beta + gamma).cos()
        + D10 * (2.0 * beta).sin()
}

/// The force on a plate element of attack angle `beta` rad moving at `gamma` rad below
/// the horizontal, area `area` m^2 at depth `depth` m in a medium of scale `zeta` N/m^3:
/// (against the horizontal motion, up), N; zero above the surface.
pub fn plate_stress(zeta: f64, beta: f64, gamma: f64, area: f64, depth: f64) -> (f64, f64) {
    if depth <= 0.0 {
        return (0.0, 0.0);
    }
    let scale = zeta * area * depth;
    (scale * alpha_x(beta, gamma), scale * alpha_z(beta, gamma))
}

/// A granular medium: its name, its RFT scale and where the number comes from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Medium {
    /// The spec's name for it.
    pub name: &'static str,
    /// zeta, the vertical intrusion stress of a horizontal plate per unit depth, N/m^3.
    pub zeta: f64,
    /// Where zeta comes from.
    pub source: &'static str,
}

/// The media presets (`medium = "..."` in a terrain spec).
pub const MEDIA: [Medium; 2] = [
    Medium {
        name: "poppy_seeds",
        zeta: 0.4e6,
        source: "assumption of the order of the poppy seeds of Li et al. (2013); not yet \
                 checked against the paper's table of scaling factors",
    },
    Medium {
        name: "glass_beads",
        zeta: 1.0e6,
        source: "assumption of the order of the glass beads of the RFT papers (Li et al. \
                 2013; Agarwal et al. 2021), stronger than poppy seeds in the ratio of \
                 their bulk densities; not yet checked against the papers",
    },
];

/// The preset named `name`, if any.
pub fn medium(name: &str) -> Option<Medium> {
    MEDIA.iter().copied().find(|m| m.name == name)
}

/// Granular ground by 2D-RFT on horizontal plate elements: each contact point stands for
/// an area A of the body's bottom, carried by its [`Element`] from the formation the run
/// uses (a CM's bottom corner a quarter of its bottom face, a JM box end half its box's
/// bottom), so one medium fits every morphology.
///
/// Support: the loading branch of vertical intrusion, N = zeta alpha_z(0, pi/2) A d, a
/// spring of stiffness zeta alpha_z(0, pi/2) A (plus the inertial mode's contact damping,
/// never pulling); reversible (no memory of the deepest sinkage). Horizontal resistance:
/// zeta alpha_x(0, gamma) A d against the horizontal slip, rate-independent like Coulomb:
/// the engines pass it as the friction load mu N with mu = alpha_x(0, 0) /
/// alpha_z(0, pi/2) ([`Granular::drag_ratio`]), and the direction gamma of the point's
/// motion in its vertical plane enters as the factor cos gamma = |u| / sqrt(|u|^2 +
/// v_z^2) ([`ContactModel::slip_scale`]: the vertical speed widens the regularisation).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Granular {
    /// The medium's scale zeta, N/m^3.
    pub zeta: f64,
    /// Contact damping per point (inertial mode), N s/m.
    pub damping: f64,
    /// The medium's name for reports.
    pub medium: &'static str,
}

impl Granular {
    /// The ratio of the horizontal drag of a horizontal plate dragged at fixed depth to
    /// its support pressed down, alpha_x(0, 0) / alpha_z(0, pi/2) (0.136 for the generic
    /// fit): the friction coefficient the engines use on granular ground.
    pub fn drag_ratio() -> f64 {
        alpha_x(0.0, 0.0) / alpha_z(0.0, FRAC_PI_2)
    }

    /// The support's stiffness at element `e`, zeta alpha_z(0, pi/2) A, N/m.
    fn stiffness(&self, e: Element) -> f64 {
        self.zeta * alpha_z(0.0, FRAC_PI_2) * e.area
    }
}

impl ContactModel for Granular {
    fn name(&self) -> String {
        format!(
            "granular RFT ({}, zeta = {:.3} N/cm^3)",
            self.medium,
            self.zeta * 1e-6
        )
    }

    fn normal_force(&self, e: Element, depth: f64, depth_rate: f64) -> f64 {
        if depth <= 0.0 {
            0.0
        } else {
            (self.stiffness(e) * depth + self.damping * depth_rate).max(0.0)
        }
    }

    fn normal_energy(&self, e: Element, depth: f64) -> f64 {
        if depth <= 0.0 {
            0.0
        } else {
            0.5 * self.stiffness(e) * depth * depth
        }
    }

    fn normal_stiffness(&self, e: Element, _depth: f64) -> f64 {
        self.stiffness(e)
    }

    fn normal_damping(&self, _: Element, _depth: f64) -> f64 {
        self.damping
    }

    // The tangential law is the trait's regularised Coulomb form: zeta alpha_x(0, gamma)
    // A d = load cos gamma, cos gamma = |u| / sqrt(|u|^2 + eps^2) with the vertical speed
    // in eps (`slip_scale`).

    fn slip_scale(&self, eps: f64, vertical_speed: f64) -> f64 {
        (eps * eps + vertical_speed * vertical_speed).sqrt()
    }
}
