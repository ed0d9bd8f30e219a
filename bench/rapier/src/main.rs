use rapier3d_f64::prelude::*;
use wormesh_core::analysis::summarize;
use wormesh_core::formation::Direction;
use wormesh_core::gait::JointTargets;
use wormesh_core::trajectory::Trajectory;
use wormesh_core::{Formation, Gait};

#[derive(Clone, Copy, PartialEq)]
enum Kind { Roll, Yaw, Pitch }

struct Servo { handle: MultibodyJointHandle, jm: usize, kind: Kind }

fn along(d: Direction) -> Vector { match d { Direction::X => Vector::new(1.0, 0.0, 0.0), Direction::Y => Vector::new(0.0, 1.0, 0.0) } }
fn side(d: Direction) -> Vector { match d { Direction::X => Vector::new(0.0, 1.0, 0.0), Direction::Y => Vector::new(-1.0, 0.0, 0.0) } }

/// Hinges leaving the CM at end `end` of the JM: (kind, axis) in order roll, yaw, pitch.
fn end_hinges(d: Direction, reversed: bool) -> [(Kind, Vector); 3] {
    let s = if reversed { -1.0 } else { 1.0 };
    [(Kind::Roll, along(d) * s), (Kind::Yaw, Vector::new(0.0, 0.0, -s)), (Kind::Pitch, side(d) * -s)]
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let gait_name = args.get(1).cloned().unwrap_or("fig9a".into());
    let hz: f64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(240.0);
    let iters: usize = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(4);
    let cycles: f64 = args.get(4).and_then(|s| s.parse().ok()).unwrap_or(3.0);
    let chains_mode = args.get(5).map(|s| s == "chains").unwrap_or(false);
    let f = Formation::imc();
    let g = Gait::preset(&gait_name, &f).unwrap();
    let m = &f.morphology;
    let (h, l, hj) = (m.cm_size, m.jm_length, m.jm_height);
    let mu = 0.5;
    let mut w = PhysicsWorld::default();
    w.gravity = Vector::new(0.0, 0.0, -9.81);
    w.integration_parameters.dt = 1.0 / hz;
    w.integration_parameters.num_solver_iterations = iters;
    let robot = InteractionGroups::new(Group::GROUP_1, Group::GROUP_2, InteractionTestMode::And);
    let ground_g = InteractionGroups::new(Group::GROUP_2, Group::GROUP_1, InteractionTestMode::And);
    let none = InteractionGroups::new(Group::NONE, Group::NONE, InteractionTestMode::And);
    let ground = w.bodies.insert(RigidBodyBuilder::fixed().translation(Vector::new(0.0, 0.0, -0.05)));
    w.colliders.insert_with_parent(ColliderBuilder::cuboid(10.0, 10.0, 0.05).friction(mu).collision_groups(ground_g), ground, &mut w.bodies);
    let z0 = 0.5 * h + 0.0005;
    let mut cm_body = vec![None; f.cells().len()];
    let pos = |c: usize| { let p = f.flat_position(c); Vector::new(p[0], p[1], z0) };
    let mut add_body = |w: &mut PhysicsWorld, at: Vector, collider: ColliderBuilder| {
        let b = w.bodies.insert(RigidBodyBuilder::dynamic().translation(at).can_sleep(false));
        w.colliders.insert_with_parent(collider, b, &mut w.bodies);
        b
    };
    let tiny = || ColliderBuilder::ball(0.005).mass(0.005).collision_groups(none);
    let mut tree = f.spanning_tree();
    if chains_mode {
        // One multibody per active chain; the inactive JMs hang off their `from` CM and
        // close on their `to` CM with an impulse roll hinge.
        let mut edges = Vec::new();
        for ch in f.chains_along(g.active) {
            for (n, &k) in ch.jms.iter().enumerate() {
                edges.push((k, ch.cells[n], ch.cells[n + 1]));
            }
        }
        let loops: Vec<usize> = (0..f.jms().len()).filter(|&k| g.wave(k).is_none()).collect();
        tree.edges = edges;
        tree.loops = loops;
        tree.root = f.chains_along(g.active).find(|c| c.cells.contains(&tree.root)).map(|c| c.cells[1]).unwrap_or(tree.root);
    }
    let root = tree.root;
    if chains_mode {
        for ch in f.chains_along(g.active) {
            let c = ch.cells[0];
            cm_body[c] = Some(add_body(&mut w, pos(c), ColliderBuilder::cuboid(h / 2.0, h / 2.0, h / 2.0).mass(m.cm_mass).friction(mu).collision_groups(robot)));
        }
    } else {
        cm_body[root] = Some(add_body(&mut w, pos(root), ColliderBuilder::cuboid(h / 2.0, h / 2.0, h / 2.0).mass(m.cm_mass).friction(mu).collision_groups(robot)));
    }
    let mut servos = Vec::new();
    let link_box = |d: Direction, half: f64| match d { Direction::X => ColliderBuilder::cuboid(half, hj / 2.0, hj / 2.0), Direction::Y => ColliderBuilder::cuboid(hj / 2.0, half, hj / 2.0) };
    let motor = |kind: Kind, active: bool| -> (f64, f64) {
        match kind { Kind::Roll => (m.roll_stiffness, 0.05), Kind::Yaw if !active => (m.yaw_hold_stiffness, 0.05), _ => (30.0, 1.0) }
    };
    let mut impulse_springs = 0usize;
    let mut joint = |w: &mut PhysicsWorld, a: RigidBodyHandle, b: RigidBodyHandle, axis: Vector, anchor1: Vector, anchor2: Vector, kind: Kind, jm: usize, impulse: bool| {
        let active = g.wave(jm).is_some();
        let (k, c) = motor(kind, active);
        let j = RevoluteJointBuilder::new(axis).local_anchor1(anchor1).local_anchor2(anchor2).motor_model(MotorModel::ForceBased).motor_position(0.0, k, c);
        let inserted = if impulse { None } else { w.multibody_joints.insert(a, b, j, true) };
        match inserted {
            Some(hnd) => servos.push(Servo { handle: hnd, jm, kind }),
            None => {
                // b already belongs to a multibody: close with an impulse joint (a passive
                // spring hinge, target fixed at 0).
                assert!(kind == Kind::Roll, "only passive rolls close loops");
                w.impulse_joints.insert(a, b, j, true);
                impulse_springs += 1;
            }
        }
    };
    for &(k, parent, child) in &tree.edges {
        let jm = &f.jms()[k];
        let reversed = jm.from != parent;
        let d = along(jm.direction) * if reversed { -1.0 } else { 1.0 };
        let p = cm_body[parent].unwrap();
        let hinge1 = pos(parent) + d * (h / 2.0);
        let [r1, y1, p1] = end_hinges(jm.direction, reversed);
        let b1 = add_body(&mut w, hinge1, tiny());
        let b2 = add_body(&mut w, hinge1, tiny());
        let link = add_body(&mut w, hinge1 + d * (l / 2.0), link_box(jm.direction, l / 2.0).mass(m.jm_mass).friction(mu).collision_groups(robot));
        joint(&mut w, p, b1, r1.1, d * (h / 2.0), Vector::ZERO, r1.0, k, false);
        joint(&mut w, b1, b2, y1.1, Vector::ZERO, Vector::ZERO, y1.0, k, false);
        joint(&mut w, b2, link, p1.1, Vector::ZERO, -d * (l / 2.0), p1.0, k, false);
        let hinge2 = hinge1 + d * l;
        let b3 = add_body(&mut w, hinge2, tiny());
        let b4 = add_body(&mut w, hinge2, tiny());
        let cb = add_body(&mut w, pos(child), ColliderBuilder::cuboid(h / 2.0, h / 2.0, h / 2.0).mass(m.cm_mass).friction(mu).collision_groups(robot));
        cm_body[child] = Some(cb);
        let [r2, y2, p2] = end_hinges(jm.direction, !reversed);
        joint(&mut w, link, b3, -p2.1, d * (l / 2.0), Vector::ZERO, p2.0, k, false);
        joint(&mut w, b3, b4, -y2.1, Vector::ZERO, Vector::ZERO, y2.0, k, false);
        joint(&mut w, b4, cb, -r2.1, Vector::ZERO, -d * (h / 2.0), r2.0, k, false);
    }
    for &k in tree.loops.iter().filter(|_| chains_mode) {
        let jm = &f.jms()[k];
        let d = along(jm.direction);
        let a = cm_body[jm.from].unwrap();
        let bcm = cm_body[jm.to].unwrap();
        let hinge1 = pos(jm.from) + d * (h / 2.0);
        let [r1, y1, p1] = end_hinges(jm.direction, false);
        let b1 = add_body(&mut w, hinge1, tiny());
        let b2 = add_body(&mut w, hinge1, tiny());
        let link = add_body(&mut w, hinge1 + d * (l / 2.0), link_box(jm.direction, l / 2.0).mass(m.jm_mass).friction(mu).collision_groups(robot));
        joint(&mut w, a, b1, r1.1, d * (h / 2.0), Vector::ZERO, r1.0, k, false);
        joint(&mut w, b1, b2, y1.1, Vector::ZERO, Vector::ZERO, y1.0, k, false);
        joint(&mut w, b2, link, p1.1, Vector::ZERO, -d * (l / 2.0), p1.0, k, false);
        let hinge2 = hinge1 + d * l;
        let b3 = add_body(&mut w, hinge2, tiny());
        let b4 = add_body(&mut w, hinge2, tiny());
        let [r2, y2, p2] = end_hinges(jm.direction, true);
        joint(&mut w, link, b3, -p2.1, d * (l / 2.0), Vector::ZERO, p2.0, k, false);
        joint(&mut w, b3, b4, -y2.1, Vector::ZERO, Vector::ZERO, y2.0, k, false);
        joint(&mut w, b4, bcm, -r2.1, Vector::ZERO, -d * (h / 2.0), r2.0, k, true);
    }
    for &k in tree.loops.iter().filter(|_| !chains_mode) {
        let jm = &f.jms()[k];
        let mut halves = Vec::new();
        for (cell, is_b) in [(jm.from, false), (jm.to, true)] {
            let d = along(jm.direction) * if is_b { -1.0 } else { 1.0 };
            let c = cm_body[cell].unwrap();
            let hinge = pos(cell) + d * (h / 2.0);
            let [r, y, p] = end_hinges(jm.direction, is_b);
            let b1 = add_body(&mut w, hinge, tiny());
            let b2 = add_body(&mut w, hinge, tiny());
            let half = add_body(&mut w, hinge + d * (l / 4.0), link_box(jm.direction, l / 4.0).mass(m.jm_mass / 2.0).friction(mu).collision_groups(robot));
            joint(&mut w, c, b1, r.1, d * (h / 2.0), Vector::ZERO, r.0, k, false);
            joint(&mut w, b1, b2, y.1, Vector::ZERO, Vector::ZERO, y.0, k, false);
            joint(&mut w, b2, half, p.1, Vector::ZERO, -d * (l / 4.0), p.0, k, false);
            halves.push((half, d));
        }
        let weld = FixedJointBuilder::new().local_anchor1(halves[0].1 * (l / 4.0)).local_anchor2(halves[1].1 * (l / 4.0));
        w.impulse_joints.insert(halves[0].0, halves[1].0, weld, true);
    }
    let cms: Vec<RigidBodyHandle> = cm_body.iter().map(|b| b.unwrap()).collect();
    let root_h = cms[root];
    let mut bodies = vec!["COM".to_string()];
    bodies.extend(f.cells().iter().map(|c| c.name()));
    let mut tr = Trajectory::new(bodies);
    let steps = (cycles * g.period() * hz).round() as usize;
    let start = std::time::Instant::now();
    let mut err2 = 0.0; let mut nerr = 0usize;
    for step in 0..=steps {
        let t = step as f64 / hz;
        let ramp = (t / (0.5 * g.period())).min(1.0);
        for s in &servos {
            let target = match (g.targets(s.jm, t), s.kind) {
                (JointTargets::Active { pitch, .. }, Kind::Pitch) => pitch * ramp,
                (JointTargets::Active { yaw, .. }, Kind::Yaw) => yaw * ramp,
                _ => 0.0,
            };
            let active = g.wave(s.jm).is_some();
            let (k, c) = motor(s.kind, active);
            if let Some((mb, link)) = w.multibody_joints.get_mut(s.handle) {
                let lk = mb.link_mut(link).unwrap();
                if t > g.period() && active && s.kind != Kind::Roll {
                    let q = lk.joint.coords()[3];
                    err2 += (q - target) * (q - target); nerr += 1;
                }
                lk.joint.data.set_motor_position(JointAxis::AngX, target, k, c);
            }
        }
        if step % 8 == 0 {
            let mut com = Vector::ZERO; let mut mass = 0.0;
            for (_, b) in w.bodies.iter() { if b.is_dynamic() { com += b.center_of_mass() * b.mass(); mass += b.mass(); } }
            com /= mass;
            let rot = w.bodies[root_h].rotation();
            let (yaw, _, _) = rot.to_euler(glamx::EulerRot::ZYX);
            let mut pts = vec![[com.x, com.y]];
            for &c in &cms { let p = w.bodies[c].translation(); pts.push([p.x, p.y]); }
            tr.push(t, yaw + g.active.gait_angle(), &pts);
        }
        w.step();
    }
    let wall = start.elapsed().as_secs_f64();
    let s = summarize(&tr, g.period(), 1).unwrap();
    println!("impulse springs {impulse_springs}");
    println!("{gait_name} at {hz} Hz, {iters} iters: v_x {:.3} v_y {:.3} mm/s, heading {:.4} deg/cycle; tracking RMS {:.3} deg; RTF {:.2}x",
        s.v_x * 1e3, s.v_y * 1e3, s.heading_per_cycle.to_degrees(), (err2 / nerr.max(1) as f64).sqrt().to_degrees(), steps as f64 / hz / wall);
}
