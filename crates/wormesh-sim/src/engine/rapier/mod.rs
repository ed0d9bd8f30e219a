//! The joint-level engine: every CM and JM link a rigid body in rapier3d, with the
//! universal joints (pitch, yaw) and passive spring roll hinges of the robot
//! (docs/model.md, "1. The robot"), servo or firmware-driven joints, and the terrain's
//! friction and contact compliance (docs/simulation.md, "The joint-level engine"); on
//! granular ground, forces at the elements in place of rigid contact (`granular.rs`).
//!
//! Solver: small multibodies (one per CM, [`mesh`]) closed by impulse welds; each step is
//! split into substeps of at most `substep` s, each with `iterations` Gauss-Seidel
//! iterations. The gait's amplitudes
//! ramp in over `ramp_cycles` from the flat mesh (servo drive; the firmware starts on its
//! own). Contacts are recomputed at every step (no recycling: the robot's motions are
//! millimetres, below rapier's recycling tolerance); speculative contacts within 2 mm,
//! no continuous collision detection.

mod actuation;
mod granular;
mod ground;
mod hinge;
mod mesh;
mod scene;

pub use actuation::Drive;

use crate::engine::Engine;
use crate::hardware::{BusConfig, MotorParams};
use crate::scene::Scene;
use crate::simulation::{ContactStats, Diagnostics, JointStats, SimError, StepStats};
use crate::terrain::Terrain;
use actuation::{Firmware, HingeState};
use mesh::Mesh;
use rapier3d_f64::prelude::*;
use wormesh_core::gait::JointTargets;
use wormesh_core::schedule::{GaitSchedule, Segment};
use wormesh_core::Formation;

/// Widest gap of a closing weld, as a fraction of the CM size, beyond which the mesh has
/// come apart and a run stops (the welds hold their loops within about a millimetre).
const TORN_GAP: f64 = 0.5;

/// Settings of the joint-level engine.
#[derive(Debug, Clone, PartialEq)]
pub struct RapierConfig {
    /// Servos or the firmware nodes.
    pub drive: Drive,
    /// Longest solver substep, s: each step is split into whole substeps no longer than
    /// this (1/240 s keeps the solver's drift of the mirror-symmetric mesh under 1 % of
    /// its speed: docs/simulation.md).
    pub substep: f64,
    /// Gauss-Seidel iterations per substep.
    pub iterations: usize,
    /// Stiffness of the servos (servo drive) or of the gear train (firmware drive),
    /// N m/rad.
    pub servo_stiffness: f64,
    /// Their damping, N m s/rad.
    pub servo_damping: f64,
    /// Damping of the roll springs and of the inactive JMs' soft yaw hold, N m s/rad.
    pub passive_damping: f64,
    /// Cycles over which the gait's amplitudes ramp in (servo drive).
    pub ramp_cycles: f64,
    /// The simulated CAN bus (firmware drive).
    pub bus: BusConfig,
    /// The DC motors (firmware drive).
    pub motor: MotorParams,
}

impl Default for RapierConfig {
    fn default() -> Self {
        Self {
            drive: Drive::Servo,
            substep: 1.0 / 240.0,
            iterations: 8,
            servo_stiffness: 300.0,
            servo_damping: 3.0,
            passive_damping: 0.15,
            ramp_cycles: 0.5,
            bus: BusConfig::default(),
            motor: MotorParams::default(),
        }
    }
}

impl RapierConfig {
    /// The default step for a gait of period `period` s: 1/60 s (servo) or 1/240 s
    /// (firmware: the gear train is explicit between steps), at most period / 240.
    pub fn default_dt(&self, period: f64) -> f64 {
        let dt = match self.drive {
            Drive::Servo => 1.0 / 60.0,
            Drive::Firmware => 1.0 / 240.0,
        };
        dt.min(period / 240.0)
    }

    /// The settings' ranges, checked before any work.
    pub(crate) fn check(&self) -> Result<(), SimError> {
        let range = |field: &str, v: f64, lo: f64, hi: f64, unit: &str| {
            if v.is_finite() && v >= lo && v <= hi {
                Ok(())
            } else {
                Err(SimError::Config {
                    field: field.into(),
                    value: format!("{v}{unit}"),
                    allowed: format!("[{lo:e}, {hi:e}]{unit}"),
                })
            }
        };
        range("substep", self.substep, 1e-5, 0.1, " s")?;
        range("iterations", self.iterations as f64, 1.0, 256.0, "")?;
        range(
            "servo_stiffness",
            self.servo_stiffness,
            1e-3,
            1e6,
            " N m/rad",
        )?;
        range("servo_damping", self.servo_damping, 0.0, 1e4, " N m s/rad")?;
        range(
            "passive_damping",
            self.passive_damping,
            0.0,
            1e4,
            " N m s/rad",
        )?;
        range("ramp_cycles", self.ramp_cycles, 0.0, 100.0, "")
    }
}

/// Running sums of a squared error.
#[derive(Debug, Clone, Copy, Default)]
struct Rms {
    sum: f64,
    n: usize,
    max: f64,
}

impl Rms {
    fn add(&mut self, e: f64) {
        self.sum += e * e;
        self.n += 1;
        self.max = self.max.max(e.abs());
    }

    fn rms(&self) -> f64 {
        (self.sum / self.n.max(1) as f64).sqrt()
    }
}

/// The joint-level engine.
pub struct Rapier<'a> {
    formation: &'a Formation,
    config: RapierConfig,
    world: PhysicsWorld,
    mesh: Mesh,
    firmware: Option<Firmware>,
    /// The first gait's period, s (the ramp and the tracking start count in it).
    period: f64,
    /// CM positions of the flat mesh relative to their centroid, m.
    flat: Vec<[f64; 2]>,
    tracking: Rms,
    gap: Rms,
    hinge_states: Vec<HingeState>,
    last_com: Option<Vector>,
    /// Where the height field ends ([x_min, x_max], [y_min, y_max]), m: the mesh stops
    /// there (no ground beyond it).
    extent: Option<([f64; 2], [f64; 2])>,
    /// The ground, for the friction patches' contact hook.
    terrain: &'a Terrain,
    /// Ground by forces at the elements in place of rigid contact (a contact law that is
    /// no spring-damper: granular ground).
    forces: Option<granular::ForceGround>,
    /// Solver steps per engine step with forces at the elements (each one substep).
    substeps: usize,
}

impl<'a> Rapier<'a> {
    /// The engine for `formation` on `terrain`: the flat mesh standing on the ground.
    pub fn new(
        formation: &'a Formation,
        terrain: &'a Terrain,
        config: &RapierConfig,
    ) -> Result<Self, SimError> {
        config.check()?;
        let unsupported = |allowed: &str| SimError::Config {
            field: "terrain".into(),
            value: terrain.name(),
            allowed: allowed.into(),
        };
        // The mesh's half size about its centre, for where it starts on a height field.
        let flat: Vec<[f64; 2]> = (0..formation.cells().len())
            .map(|c| formation.flat_position(c))
            .collect();
        let half = formation.morphology.cm_size;
        let footprint = [0, 1].map(|k| {
            let (lo, hi) = flat
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                    (lo.min(p[k]), hi.max(p[k]))
                });
            0.5 * (hi - lo) + half
        });
        let ground = ground::collider(terrain, footprint)
            .ok_or_else(|| unsupported("level ground or a height field (a plane at z = 0)"))?;
        // Under patches the colliders carry the base coefficient and the contact hook
        // gives each contact the patch's.
        let friction = terrain.base_friction();
        // The rigid contact's spring (None: granular everywhere); granular anywhere (the
        // base or a patch) brings forces at the elements.
        let spring = terrain.rigid_spring();
        let granular = terrain.has_medium();
        // On a slope, the world is the slope's frame: ground z = 0, gravity leaning downhill.
        let g = terrain.gravity();
        let mut world = PhysicsWorld {
            gravity: Vector::new(g.x, g.y, g.z),
            ..PhysicsWorld::default()
        };
        let p = &mut world.integration_parameters;
        p.num_internal_pgs_iterations = config.iterations;
        p.contact_recycling = false;
        // The robot moves well under a millimetre per step: speculative contacts within
        // 2 mm (rapier's 2 cm default makes every JM link a contact candidate) and no
        // continuous collision detection.
        p.normalized_prediction_distance = 0.002;
        p.max_ccd_substeps = 0;
        if let Some((stiffness, damping)) = spring {
            // The terrain's contact law as the ground contact's spring: natural frequency
            // and damping ratio of the robot's weight shared by the CMs' bottom corners.
            let per_point = formation.mass() / (4 * formation.cells().len()) as f64;
            let omega = (stiffness / per_point).sqrt();
            let zeta = damping / (2.0 * (stiffness * per_point).sqrt());
            p.static_contact_softness =
                SpringCoefficients::new(omega / std::f64::consts::TAU, zeta.max(0.05));
        }
        if granular && terrain.ground().plane_height() != Some(0.0) {
            return Err(unsupported(
                "level ground (z = 0) with a contact law that is no spring-damper (granular \
                 ground)",
            ));
        }
        let extent = ground.extent;
        let mesh = mesh::build(
            &mut world,
            formation,
            (ground.collider, ground.lift),
            friction,
            config,
        );
        // Without a spring-damper law (granular ground everywhere) the ground collider
        // touches nothing; granular ground anywhere is forces at the elements over it (the
        // contact hook drops the rigid contacts there).
        if spring.is_none() {
            world.colliders[mesh.ground].set_collision_groups(InteractionGroups::none());
        }
        let forces = if granular {
            let forces = granular::ForceGround::new(formation, &mesh);
            let stable = forces.stable_substep(&world, terrain);
            if config.substep > stable {
                return Err(SimError::Config {
                    field: "substep".into(),
                    value: format!("{} s", config.substep),
                    allowed: format!(
                        "at most {stable:.3e} s on {} (the elements' support springs are \
                         explicit between substeps)",
                        terrain.name()
                    ),
                });
            }
            Some(forces)
        } else {
            None
        };
        let centroid = |c: &[[f64; 2]]| {
            let n = c.len().max(1) as f64;
            let s = c.iter().fold([0.0, 0.0], |a, p| [a[0] + p[0], a[1] + p[1]]);
            [s[0] / n, s[1] / n]
        };
        let o = centroid(&flat);
        let flat = flat.iter().map(|p| [p[0] - o[0], p[1] - o[1]]).collect();
        Ok(Self {
            formation,
            config: config.clone(),
            world,
            mesh,
            firmware: None,
            period: 1.0,
            flat,
            tracking: Rms::default(),
            gap: Rms::default(),
            hinge_states: Vec::new(),
            last_com: None,
            extent,
            terrain,
            forces,
            substeps: 1,
        })
    }

    fn centre_of_mass(&self) -> Vector {
        let (mut sum, mut mass) = (Vector::ZERO, 0.0);
        for (_, b) in self.world.bodies.iter().filter(|(_, b)| b.is_dynamic()) {
            sum += b.center_of_mass() * b.mass();
            mass += b.mass();
        }
        sum / mass.max(f64::MIN_POSITIVE)
    }

    /// Sets every hinge motor for the step from `t` to `t1`.
    fn drive(&mut self, schedule: &dyn GaitSchedule, t: f64, t1: f64) {
        let period = self.period;
        let ramp = |t: f64| {
            if self.config.ramp_cycles <= 0.0 {
                1.0
            } else {
                (t / (self.config.ramp_cycles * period)).min(1.0)
            }
        };
        if let Some(fw) = &mut self.firmware {
            self.hinge_states.clear();
            for h in self
                .mesh
                .hinges
                .iter()
                .filter(|h| h.driven && fw.drives(h.jm))
            {
                if let Some((q, rate)) = h.state(&self.world) {
                    self.hinge_states.push(HingeState {
                        jm: h.jm,
                        kind: h.kind,
                        q,
                        rate,
                    });
                }
            }
            fw.advance(t1 - t, &self.hinge_states);
        }
        for h in &self.mesh.hinges {
            let (target, rate) = match &self.firmware {
                Some(fw) if h.driven && fw.drives(h.jm) => {
                    fw.command(h.jm, h.kind).unwrap_or((0.0, 0.0))
                }
                _ if h.driven => {
                    let a = h.target(schedule, t) * ramp(t);
                    let b = h.target(schedule, t1) * ramp(t1);
                    (b, (b - a) / (t1 - t))
                }
                _ => (0.0, 0.0),
            };
            h.set_motor(&mut self.world, target, rate);
        }
    }

    /// Tracking of the driven hinges of the active JMs against Eq. 1 (firmware drive: the
    /// mechanism's angles of the gait's motor wave) and the welds' gaps; returns the
    /// largest gap now, m.
    fn measure(&mut self, schedule: &dyn GaitSchedule, t: f64) -> f64 {
        if t > self.period * self.config.ramp_cycles.max(1.0) {
            for h in &self.mesh.hinges {
                let active = matches!(schedule.targets(h.jm, t), JointTargets::Active { .. });
                if !(h.driven && active) {
                    continue;
                }
                let target = match (&self.firmware, schedule.segment(t)) {
                    (Some(fw), Segment::Steady { gait, phase }) if fw.drives(h.jm) => {
                        // At the schedule's phase (w t for a fixed gait).
                        Firmware::mechanism_target(gait, h.jm, h.kind, phase / gait.w)
                    }
                    // The nodes blend a change by their own clock: not tracking error.
                    (Some(fw), Segment::Blend { .. }) if fw.drives(h.jm) => continue,
                    _ => h.target(schedule, t),
                };
                if let Some((q, _)) = h.state(&self.world) {
                    self.tracking.add(q - target);
                }
            }
        }
        let mut widest: f64 = 0.0;
        for w in &self.mesh.welds {
            let at = |i: usize| self.world.bodies[w.bodies[i]].position() * w.anchors[i];
            let gap = (at(0) - at(1)).length();
            self.gap.add(gap);
            widest = widest.max(gap);
        }
        widest
    }

    /// Loaded contacts of the robot on the ground: normal forces, slip speeds, depth.
    /// The loaded contacts' normal forces (N) and slip speeds (m/s); the deepest
    /// penetration (m) and the power friction dissipates (W).
    /// `cm_depths` gets each CM's deepest loaded contact (m, formation order; 0 when none).
    fn contacts(
        &self,
        dt: f64,
        normals: &mut Vec<f64>,
        slips: &mut Vec<f64>,
        cm_depths: &mut Vec<f64>,
    ) -> (f64, f64) {
        // The elements' on granular ground, then the rigid contacts'.
        let (mut depth, mut power) = match &self.forces {
            Some(forces) => forces.stats(normals, slips, cm_depths),
            None => {
                normals.clear();
                slips.clear();
                cm_depths.clear();
                cm_depths.resize(self.mesh.cms.len(), 0.0);
                (0.0_f64, 0.0)
            }
        };
        if self.terrain.rigid_spring().is_none() {
            return (depth, power);
        }
        for pair in self.world.narrow_phase.contact_pairs_with(self.mesh.ground) {
            let PairContacts::Rigid(rc) = &pair.contacts else {
                continue;
            };
            let robot = if pair.collider1 == self.mesh.ground {
                pair.collider2
            } else {
                pair.collider1
            };
            let Some(collider) = self.world.colliders.get(robot) else {
                continue;
            };
            let Some(handle) = collider.parent() else {
                continue;
            };
            let Some(body) = self.world.bodies.get(handle) else {
                continue;
            };
            let cm = self.mesh.cms.iter().position(|&b| b == handle);
            let robot_is_1 = pair.collider1 == robot;
            for manifold in rc.solver_manifolds() {
                for p in &manifold.points {
                    if p.data.impulse <= 0.0 {
                        continue;
                    }
                    let local = if robot_is_1 { p.local_p1 } else { p.local_p2 };
                    let at = collider.position() * local;
                    let v = body.velocity_at_point(at);
                    let slip = v.x.hypot(v.y);
                    normals.push(p.data.impulse / dt);
                    slips.push(slip);
                    power += p.data.tangent_impulse.norm() / dt * slip;
                    depth = depth.max(-p.dist);
                    if let Some(c) = cm {
                        cm_depths[c] = cm_depths[c].max(-p.dist);
                    }
                }
            }
        }
        (depth, power)
    }
}

impl Engine for Rapier<'_> {
    fn name(&self) -> String {
        format!("rapier engine, {}", self.config.drive.name())
    }

    fn default_dt(&self, period: f64) -> f64 {
        self.config.default_dt(period)
    }

    fn start(&mut self, schedule: &dyn GaitSchedule, dt: f64) -> Result<(), SimError> {
        let gait = schedule.first();
        self.period = gait.period();
        let p = &mut self.world.integration_parameters;
        let substeps = (dt / self.config.substep).ceil().max(1.0) as usize;
        if self.forces.is_some() {
            // Forces at the elements are set between solver steps: one substep each.
            self.substeps = substeps;
            p.dt = dt / substeps as f64;
            p.num_solver_iterations = 1;
        } else {
            p.dt = dt;
            p.num_solver_iterations = substeps;
        }
        self.mesh
            .set_active(&mut self.world, self.formation, gait.active, &self.config);
        self.firmware = match self.config.drive {
            Drive::Servo => None,
            Drive::Firmware => Some(Firmware::new(
                self.formation,
                gait,
                self.config.bus.clone(),
                self.config.motor,
                self.config.servo_stiffness,
                self.config.servo_damping,
            )?),
        };
        self.last_com = Some(self.centre_of_mass());
        Ok(())
    }

    fn step(
        &mut self,
        schedule: &dyn GaitSchedule,
        t: f64,
        dt: f64,
        stats: &mut ContactStats,
    ) -> Result<(), SimError> {
        let segment = schedule.segment(t);
        if let Some(fw) = self.firmware.as_mut().filter(|_| schedule.halted(t)) {
            // The safe state: the master halts the nodes (waves stopped, motors braked).
            fw.halt();
        } else if let Some(fw) = &mut self.firmware {
            // A change of the schedule goes to the nodes as a change frame, blended over
            // what is left of its window.
            let (lead, blend, flat) = match segment {
                Segment::Steady { gait, .. } => (gait, 0.0, false),
                Segment::Blend {
                    from, to, change, ..
                } => (to, change.end() - t, from.active != to.active),
            };
            if !lead.same_motion(fw.sent()) {
                fw.change_to(self.formation, lead, blend, flat)?;
            }
        }
        let active = segment.direction();
        if active != self.mesh.active {
            self.mesh
                .set_active(&mut self.world, self.formation, active, &self.config);
            if let Some(fw) = &mut self.firmware {
                fw.drive_active_of(segment.gait());
            }
        }
        self.drive(schedule, t, t + dt);
        if let Some(forces) = &mut self.forces {
            let h = self.world.integration_parameters.dt;
            let hooks = ground::PatchFriction {
                terrain: self.terrain,
            };
            for _ in 0..self.substeps {
                forces.apply(&mut self.world, self.terrain, h);
                if self.terrain.patches().is_empty() {
                    self.world.step();
                } else {
                    self.world.step_with_events(&hooks, &());
                }
            }
        } else if self.terrain.patches().is_empty() {
            self.world.step();
        } else {
            let hooks = ground::PatchFriction {
                terrain: self.terrain,
            };
            self.world.step_with_events(&hooks, &());
        }
        let com = self.centre_of_mass();
        let runaway = self.mesh.cms.iter().any(|&b| {
            let body = &self.world.bodies[b];
            !body.translation().is_finite() || body.linvel().length() > super::RUNAWAY_SPEED
        });
        if runaway || !com.is_finite() {
            return Err(SimError::unstable(
                t + dt,
                "a module's position is not finite or it moves faster than 10 m/s",
            ));
        }
        if let Some(([x0, x1], [y0, y1])) = self.extent {
            let off = self.mesh.cms.iter().any(|&b| {
                let p = self.world.bodies[b].translation();
                !(x0..=x1).contains(&p.x) || !(y0..=y1).contains(&p.y)
            });
            if off {
                return Err(SimError::unstable(
                    t + dt,
                    format!(
                        "the mesh reached the edge of the height field (x {:.0}..{:.0} mm, y \
                         {:.0}..{:.0} mm): the joint-level engine has no ground beyond it; \
                         make the field larger",
                        x0 * 1e3,
                        x1 * 1e3,
                        y0 * 1e3,
                        y1 * 1e3
                    ),
                ));
            }
        }
        let widest = self.measure(schedule, t + dt);
        let cm_size = self.formation.morphology.cm_size;
        if widest > TORN_GAP * cm_size {
            return Err(SimError::unstable(
                t + dt,
                format!(
                    "the mesh came apart: a closing weld's ends are {:.0} mm apart (more than \
                     {TORN_GAP} of a CM, {:.0} mm); a smaller --substep, more --iterations or \
                     a softer ground may hold it",
                    widest * 1e3,
                    TORN_GAP * cm_size * 1e3
                ),
            ));
        }
        let (mut normals, mut slips, mut cm_depths) = (Vec::new(), Vec::new(), Vec::new());
        let (depth, power) = self.contacts(dt, &mut normals, &mut slips, &mut cm_depths);
        let last = self.last_com.replace(com).unwrap_or(com);
        let speed = (com - last).truncate().length() / dt;
        stats.record_step(
            &StepStats::of(&normals, &slips, speed, depth)
                .with_power(power)
                .with_cm_depths(cm_depths),
        );
        Ok(())
    }

    fn sample(&mut self, _: &dyn GaitSchedule, _t: f64, points: &mut Vec<[f64; 2]>) -> f64 {
        let com = self.centre_of_mass();
        points.clear();
        points.push([com.x, com.y]);
        let cms: Vec<[f64; 2]> = self
            .mesh
            .cms
            .iter()
            .map(|&b| {
                let p = self.world.bodies[b].translation();
                [p.x, p.y]
            })
            .collect();
        points.extend_from_slice(&cms);
        // Heading: the rotation that best maps the flat mesh onto the CM centres
        // (two-dimensional Procrustes).
        let n = cms.len().max(1) as f64;
        let c = cms
            .iter()
            .fold([0.0, 0.0], |a, p| [a[0] + p[0] / n, a[1] + p[1] / n]);
        let (mut cross, mut dot) = (0.0, 0.0);
        for (r0, p) in self.flat.iter().zip(&cms) {
            let r = [p[0] - c[0], p[1] - c[1]];
            cross += r0[0] * r[1] - r0[1] * r[0];
            dot += r0[0] * r[0] + r0[1] * r[1];
        }
        cross.atan2(dot)
    }

    fn scene(&mut self, _: &dyn GaitSchedule, t: f64, scene: &mut Scene) -> bool {
        self.fill_scene(t, scene);
        true
    }

    fn diagnostics(&self) -> Diagnostics {
        Diagnostics {
            closure_residual: Some(self.gap.max),
            joints: Some(JointStats {
                // Nothing measured within the ramp: no figure, not a zero.
                tracking_rms: (self.tracking.n > 0).then(|| self.tracking.rms()),
                tracking_max: (self.tracking.n > 0).then_some(self.tracking.max),
                loop_gap_rms: self.gap.rms(),
                loop_gap_max: self.gap.max,
            }),
            reused_steps: None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::TerrainSpec;
    use wormesh_core::formation::HingeKind;
    use wormesh_core::Gait;

    /// The largest roll angle over `steps` steps of table4 (the most loaded gait), rad.
    fn largest_roll(formation: &Formation, steps: usize) -> f64 {
        let gait = Gait::preset("table4", formation).unwrap();
        let ground = TerrainSpec::default().build().unwrap();
        let config = RapierConfig::default();
        let dt = config.default_dt(gait.period());
        let mut engine = Rapier::new(formation, &ground, &config).unwrap();
        engine.start(&gait, dt).unwrap();
        let mut stats = ContactStats::default();
        let mut largest: f64 = 0.0;
        for i in 0..steps {
            engine.step(&gait, i as f64 * dt, dt, &mut stats).unwrap();
            for h in engine
                .mesh
                .hinges
                .iter()
                .filter(|h| h.kind == HingeKind::Roll)
            {
                largest = largest.max(h.state(&engine.world).unwrap().0.abs());
            }
        }
        largest
    }

    #[test]
    fn roll_stops_hold_the_passive_rolls() {
        // The stops are stiff springs met once passed (checked at every step): a stop at
        // a third of the free roll holds the rolls within a degree past it.
        let mut formation = Formation::imc();
        let steps = 240;
        let free = largest_roll(&formation, steps);
        assert!(free > 0.05, "free roll {free} rad");
        let stop = free / 3.0;
        formation.morphology.roll_limit = stop;
        let held = largest_roll(&formation, steps);
        assert!(
            held > stop && held < stop + 1f64.to_radians(),
            "held {held} rad, stop {stop} rad"
        );
    }
}
