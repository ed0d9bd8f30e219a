//! Granular ground on the joint-level engine: no rigid ground contact; the terrain's
//! contact law ([`ContactModel`], resistive force theory for `kind = "granular"`) at the
//! shape engine's elements, CM bottom corners and JM box ends, applied to the bodies as
//! forces at every solver substep (docs/simulation.md, "Granular media").
//!
//! Each element's force is the law at its depth d = max(0, ground height - z) and its
//! velocity: support `normal_force` (zeta alpha_z A d plus the contact damping, never
//! pulling) and drag `tangential` (friction load mu N, slip scale `slip_scale`), as the
//! shape engine's inertial mode applies them. The support's spring is explicit; the
//! velocity-dependent parts (drag, damping) are linearly implicit per body, as in the
//! inertial mode: each body's velocity change over the substep is predicted with its own
//! mass and inertia, the law's Jacobian, and its other forces (gravity, joints) taken
//! from its velocity change over the two substeps before. Explicit drag would chatter at
//! any practical substep (its slip scale is 0.01 mm/s); implicit without the other
//! forces would damp the support at rest (a resting mesh 2.5 times too deep) and the
//! steady drag. The applied force never pulls and its drag never exceeds the friction
//! load.

use super::mesh::Mesh;
use crate::contact::Element;
use crate::terrain::Terrain;
use nalgebra::{Matrix3, Matrix6, SMatrix, Vector2, Vector3, Vector6};
use rapier3d_f64::prelude::*;
use wormesh_core::formation::Direction;
use wormesh_core::Formation;

fn v3(v: Vector) -> Vector3<f64> {
    Vector3::new(v.x, v.y, v.z)
}

fn skew(a: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -a.z, a.y, a.z, 0.0, -a.x, -a.y, a.x, 0.0)
}

/// One body's elements and what its last substep did.
#[derive(Debug, Clone)]
struct Body {
    handle: RigidBodyHandle,
    /// Each element and its point in the body's frame, m.
    points: Vec<(Element, Vector)>,
    /// Linear and angular velocity before the last substep, m/s and rad/s.
    last_velocity: Vector6<f64>,
    /// Force and torque (about the centre of mass) applied over the last substep, N, N m.
    last_force: Vector6<f64>,
    /// The velocity change its other forces gave it over the last substep.
    last_other: Vector6<f64>,
}

/// An element touching the ground: where, the force on the body there, how fast it
/// slides and how deep it is.
#[derive(Debug, Clone, Copy)]
pub(super) struct ElementContact {
    /// The element's point, world frame, m.
    pub point: Vector3<f64>,
    /// The ground's force on the body there, N.
    pub force: Vector3<f64>,
    /// Horizontal slip speed, m/s.
    pub slip: f64,
    /// Depth below the surface, m.
    pub depth: f64,
    /// The CM it belongs to (formation order), None for a JM's.
    pub cm: Option<usize>,
}

/// The mesh's elements on granular ground and the forces of the last substep.
#[derive(Debug, Clone)]
pub(super) struct ForceGround {
    bodies: Vec<Body>,
    /// How many of `bodies` are CMs (the first ones).
    cms: usize,
    /// Elements below the surface at the last substep and their forces.
    pub contacts: Vec<ElementContact>,
    started: bool,
}

/// One element below the surface in a body's solve.
#[derive(Debug, Clone, Copy)]
struct Part {
    /// Offset from the body's centre of mass, m.
    offset: Vector3<f64>,
    /// The law's force at the element's state now, N.
    force: Vector3<f64>,
    /// d(force)/d(element velocity), N s/m.
    jacobian: Matrix3<f64>,
    /// Friction load mu N, N.
    load: f64,
    /// Horizontal slip speed, m/s.
    slip: f64,
    /// The element's point, m.
    point: Vector3<f64>,
    /// Depth, m.
    depth: f64,
}

impl ForceGround {
    /// The elements of `formation` on the bodies of `mesh`: each CM's four bottom corners
    /// (its centre +-h/2 in x and y, -h/2 in z) and each JM half's box end at its CM (the
    /// shape engine's box ends, +-l/2 along the JM from its middle, -h_JM/2).
    pub fn new(formation: &Formation, mesh: &Mesh) -> Self {
        let m = &formation.morphology;
        let h = 0.5 * m.cm_size;
        let corners = [(-h, -h), (h, -h), (h, h), (-h, h)]
            .map(|(x, y)| (Element::cm_bottom(m), Vector::new(x, y, -h)));
        let mut bodies: Vec<Body> = mesh
            .cms
            .iter()
            .map(|&handle| Body::new(handle, corners.to_vec()))
            .collect();
        let e = 0.25 * m.jm_length;
        for w in &mesh.welds {
            let unit = match formation.jms()[w.jm].direction {
                Direction::X => Vector::X,
                Direction::Y => Vector::Y,
            };
            for (end, &handle) in w.bodies.iter().enumerate() {
                // The half's centre lies e from its CM's face along d (towards the JM's
                // middle); its end at the face is -d e.
                let d = if end == 0 { unit } else { -unit };
                let local = -d * e - Vector::Z * (0.5 * m.jm_height);
                bodies.push(Body::new(handle, vec![(Element::jm_box(m), local)]));
            }
        }
        Self {
            cms: mesh.cms.len(),
            bodies,
            contacts: Vec::new(),
            started: false,
        }
    }

    /// The largest substep, s, at which the elements' explicit support springs are
    /// stable on `terrain`: 2 / omega with omega^2 an upper bound of each body's
    /// stiffest mode on its elements fully in contact, sum of k (1 / m + |o|^2 / I_min)
    /// (k the support's stiffness at its element, o the element's offset from the centre
    /// of mass, I_min the body's smallest principal inertia): the limit of the
    /// symplectic Euler step the solver takes.
    pub fn stable_substep(&self, world: &PhysicsWorld, terrain: &Terrain) -> f64 {
        // The stiffest of the ground's media (the base's or a patch's).
        let media: Vec<_> = terrain
            .laws()
            .filter(|l| l.linear_spring().is_none())
            .collect();
        let mut omega2: f64 = 0.0;
        for b in &self.bodies {
            let body = &world.bodies[b.handle];
            let props = &body.mass_properties().local_mprops;
            let inertia = props.principal_inertia();
            let i_min = inertia.x.min(inertia.y).min(inertia.z);
            let com = body.local_center_of_mass();
            let w: f64 = b
                .points
                .iter()
                .map(|&(e, p)| {
                    let k = media
                        .iter()
                        .map(|l| l.normal_stiffness(e, 0.0))
                        .fold(0.0, f64::max);
                    let o = (p - com).length_squared();
                    k * (1.0 / body.mass() + o / i_min)
                })
                .sum();
            omega2 = omega2.max(w);
        }
        if omega2 > 0.0 {
            2.0 / omega2.sqrt()
        } else {
            f64::INFINITY
        }
    }

    /// Sets every body's force for the next substep of `h` s: the law at each element
    /// now, its velocity-dependent part implicit (see the module's notes). Forces persist
    /// in rapier until reset: each body's are reset first.
    pub fn apply(&mut self, world: &mut PhysicsWorld, terrain: &Terrain, h: f64) {
        let eps = terrain.slip_scale();
        let gravity = v3(world.gravity);
        self.contacts.clear();
        let mut parts: Vec<Part> = Vec::with_capacity(4);
        for (k, b) in self.bodies.iter_mut().enumerate() {
            // The CMs' bodies come first, in formation order.
            let cm = (k < self.cms).then_some(k);
            let Some(body) = world.bodies.get_mut(b.handle) else {
                continue;
            };
            let (lin, ang) = (v3(body.linvel()), v3(body.angvel()));
            let velocity = Vector6::new(lin.x, lin.y, lin.z, ang.x, ang.y, ang.z);
            let minv = inverse_mass(body);
            // The velocity change the body's other forces (gravity, joints) gave it over
            // the last substep (gravity alone at the start); the mean of the last two
            // (one alone lets the sticking drag and the joints chatter at the substep).
            let other = if self.started {
                velocity - b.last_velocity - minv * b.last_force * h
            } else {
                let g = gravity * h;
                Vector6::new(g.x, g.y, g.z, 0.0, 0.0, 0.0)
            };
            let predicted = if self.started {
                0.5 * (other + b.last_other)
            } else {
                other
            };
            b.last_other = other;
            let com = v3(body.center_of_mass());
            parts.clear();
            let mut q = Vector6::zeros();
            let mut dq = Matrix6::zeros();
            for &(e, local) in &b.points {
                let at = body.position() * local;
                let p = v3(at);
                let depth = terrain.height(p.x, p.y) - p.z;
                if depth <= 0.0 {
                    continue;
                }
                // Only over granular ground: rigid contact carries the rest.
                let law = terrain.contact_at(p.x, p.y);
                if law.linear_spring().is_some() {
                    continue;
                }
                let vel = v3(body.velocity_at_point(at));
                let n = law.normal_force(e, depth, -vel.z);
                let load = terrain.friction(p.x, p.y) * n;
                let u = Vector2::new(vel.x, vel.y);
                let (ft, dfu) = law.tangential(e, load, u, law.slip_scale(eps, vel.z));
                let f = Vector3::new(ft.x, ft.y, n);
                let mut df = Matrix3::zeros();
                df.fixed_view_mut::<2, 2>(0, 0).copy_from(&dfu);
                if n > 0.0 {
                    df[(2, 2)] = -law.normal_damping(e, depth);
                }
                let o = p - com;
                let j = jacobian(&o);
                q += j.transpose() * f;
                dq += j.transpose() * df * j;
                parts.push(Part {
                    offset: o,
                    force: f,
                    jacobian: df,
                    load,
                    slip: u.norm(),
                    point: p,
                    depth,
                });
            }
            // Linearly implicit: (1 - h M^-1 dQ) delta = other + h M^-1 Q.
            let rhs = predicted + minv * q * h;
            let delta = (Matrix6::identity() - minv * dq * h)
                .lu()
                .solve(&rhs)
                .filter(|d| d.iter().all(|x| x.is_finite()))
                .unwrap_or_else(Vector6::zeros);
            body.reset_forces(false);
            body.reset_torques(false);
            let mut applied = Vector6::zeros();
            for part in &parts {
                let j = jacobian(&part.offset);
                let mut force = part.force + part.jacobian * (j * delta);
                let load = part.load;
                // The law never pulls, and its drag never exceeds the friction load.
                force.z = force.z.max(0.0);
                let t = force.xy().norm();
                if t > load {
                    let s = load / t;
                    force.x *= s;
                    force.y *= s;
                }
                applied += j.transpose() * force;
                let p = part.point;
                body.add_force_at_point(
                    Vector::new(force.x, force.y, force.z),
                    Vector::new(p.x, p.y, p.z),
                    false,
                );
                self.contacts.push(ElementContact {
                    point: p,
                    force,
                    slip: part.slip,
                    depth: part.depth,
                    cm,
                });
            }
            b.last_velocity = velocity;
            b.last_force = applied;
        }
        self.started = true;
    }

    /// The elements' normal forces (N) and slip speeds (m/s) at the last substep, the
    /// deepest element (m) and the power their drag dissipates (W).
    pub fn stats(
        &self,
        normals: &mut Vec<f64>,
        slips: &mut Vec<f64>,
        cm_depths: &mut Vec<f64>,
    ) -> (f64, f64) {
        normals.clear();
        slips.clear();
        cm_depths.clear();
        cm_depths.resize(self.cms, 0.0);
        let (mut depth, mut power): (f64, f64) = (0.0, 0.0);
        for c in &self.contacts {
            normals.push(c.force.z);
            slips.push(c.slip);
            depth = depth.max(c.depth);
            if let Some(k) = c.cm {
                cm_depths[k] = cm_depths[k].max(c.depth);
            }
            power += c.force.xy().norm() * c.slip;
        }
        (depth, power)
    }
}

impl Body {
    fn new(handle: RigidBodyHandle, points: Vec<(Element, Vector)>) -> Self {
        Self {
            handle,
            points,
            last_velocity: Vector6::zeros(),
            last_force: Vector6::zeros(),
            last_other: Vector6::zeros(),
        }
    }
}

/// d(point velocity)/d(v, omega) for a point at offset `o` from the centre of mass:
/// [1, -[o]x].
fn jacobian(o: &Vector3<f64>) -> SMatrix<f64, 3, 6> {
    let mut j = SMatrix::<f64, 3, 6>::zeros();
    j.fixed_view_mut::<3, 3>(0, 0)
        .copy_from(&Matrix3::identity());
    j.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-skew(o)));
    j
}

/// The body's inverse mass matrix (world frame; about its centre of mass).
fn inverse_mass(body: &RigidBody) -> Matrix6<f64> {
    let props = body.mass_properties();
    let im = props.effective_inv_mass;
    let ii = props.effective_world_inv_inertia;
    let mut m = Matrix6::zeros();
    m[(0, 0)] = im.x;
    m[(1, 1)] = im.y;
    m[(2, 2)] = im.z;
    let inertia = Matrix3::new(
        ii.m11, ii.m12, ii.m13, ii.m12, ii.m22, ii.m23, ii.m13, ii.m23, ii.m33,
    );
    m.fixed_view_mut::<3, 3>(3, 3).copy_from(&inertia);
    m
}
