//! MuJoCo MJCF of a formation: CMs and JM links as boxes, every JM's universal joints
//! (pitch and yaw hinges at both ends) and passive roll springs, position servos, the mesh
//! loops closed by welding split JMs at their middle, a ground plane.
//!
//! Servo gains (documented assumptions): active pitch and yaw and the inactive pitch hold
//! kp = 30 N m/rad, kv = 1 N m s/rad; the inactive yaw hold kp = the formation's
//! `yaw_hold_stiffness` (0.5 N m/rad, DESIGN.md section 1), kv = 0.05; roll hinges
//! passive springs of `roll_stiffness`. Robot geoms collide with the ground only.

use super::{along, fmt, scale, spanning_tree, v3};
use std::fmt::Write as _;
use wormesh_core::formation::Formation;
use wormesh_core::gait::{Gait, JointTargets};

/// Servo stiffness of the driven joints, N m/rad.
pub const SERVO_KP: f64 = 30.0;
/// Servo damping of the driven joints, N m s/rad.
pub const SERVO_KV: f64 = 1.0;

use wormesh_core::formation::{EndHinge as Hinge, HingeKind as Kind};

/// The hinges at one end of JM `k`, in the order they act leaving the CM: roll, yaw,
/// pitch; `reversed` when the chain runs from the JM's CM B towards A.
fn end_hinges(f: &Formation, k: usize, end: usize, reversed: bool) -> Vec<Hinge> {
    f.jms()[k].end_hinges(end, reversed).to_vec()
}

/// One hinge: passive spring for rolls, servo-driven (range from the formation) else.
fn joint_xml(out: &mut String, f: &Formation, h: &Hinge, indent: &str) {
    let m = &f.morphology;
    match h.kind {
        Kind::Roll => {
            let _ = writeln!(
                out,
                r#"{indent}<joint name="{}" type="hinge" axis="{}" stiffness="{}" damping="0.05" range="{} {}"/>"#,
                h.name,
                v3(h.axis),
                fmt(m.roll_stiffness),
                fmt(-m.roll_limit),
                fmt(m.roll_limit)
            );
        }
        Kind::Yaw | Kind::Pitch => {
            let lim = if h.kind == Kind::Yaw {
                m.yaw_limit
            } else {
                m.pitch_limit
            };
            let _ = writeln!(
                out,
                r#"{indent}<joint name="{}" type="hinge" axis="{}" damping="0.02" range="{} {}"/>"#,
                h.name,
                v3(h.axis),
                fmt(-lim),
                fmt(lim)
            );
        }
    }
}

/// The MJCF document of `f` (with `gait`'s servo roles when given) on ground of friction `mu`.
pub fn mjcf(f: &Formation, gait: Option<&Gait>, mu: f64) -> String {
    let m = &f.morphology;
    let (root, tree, loops) = spanning_tree(f);
    let (hc, l, hj) = (0.5 * m.cm_size, m.jm_length, 0.5 * m.jm_height);
    let mut children: Vec<Vec<(usize, usize)>> = vec![Vec::new(); f.cells().len()];
    for &(k, parent, child) in &tree {
        children[parent].push((k, child));
    }
    let mut loop_at: Vec<Vec<(usize, bool)>> = vec![Vec::new(); f.cells().len()];
    for &k in &loops {
        loop_at[f.jms()[k].from].push((k, false));
        loop_at[f.jms()[k].to].push((k, true));
    }
    let mut out = String::new();
    let _ = writeln!(out, r#"<mujoco model="wormesh {}">"#, f.name);
    let _ = writeln!(
        out,
        "  <!-- Exported by `wormesh export mjcf`: CMs {} mm, JMs {} mm x {} mm, spacing {} mm. \
         Joint names of Table 1 (PY/YY pitch and yaw, RY/RX passive roll). -->",
        fmt(m.cm_size * 1e3),
        fmt(m.jm_length * 1e3),
        fmt(m.jm_height * 1e3),
        fmt(m.spacing() * 1e3)
    );
    let _ = writeln!(out, r#"  <compiler angle="radian" autolimits="true"/>"#);
    let _ = writeln!(
        out,
        r#"  <option timestep="0.001" integrator="implicitfast" cone="elliptic" gravity="0 0 -9.81"/>"#
    );
    let _ = writeln!(out, "  <default>");
    let _ = writeln!(
        out,
        r#"    <geom contype="1" conaffinity="0" condim="3" friction="{} 0.005 0.0001" solref="0.004 1" solimp="0.95 0.99 0.001"/>"#,
        fmt(mu)
    );
    let _ = writeln!(out, r#"    <joint armature="0.001"/>"#);
    let _ = writeln!(out, "  </default>");
    let _ = writeln!(out, "  <worldbody>");
    let _ = writeln!(
        out,
        r#"    <geom name="ground" type="plane" size="10 10 0.1" contype="0" conaffinity="1" friction="{} 0.005 0.0001"/>"#,
        fmt(mu)
    );
    let jm_box = |d: [f64; 3], half: f64| -> String {
        let size = if d[0] != 0.0 {
            [half, hj, hj]
        } else {
            [hj, half, hj]
        };
        v3(size)
    };
    // Recursive body writer.
    fn cm_body(out: &mut String, cx: &Ctx, c: usize, pos: [f64; 3], depth: usize, root: bool) {
        let (f, children, loop_at) = (cx.f, cx.children, cx.loop_at);
        let m = &f.morphology;
        let (hc, l) = (0.5 * m.cm_size, m.jm_length);
        let ind = "  ".repeat(depth);
        let name = f.cells()[c].name();
        let _ = writeln!(out, r#"{ind}<body name="{name}" pos="{}">"#, v3(pos));
        if root {
            let _ = writeln!(out, r#"{ind}  <freejoint name="root"/>"#);
        }
        let _ = writeln!(
            out,
            r#"{ind}  <geom name="{name}" type="box" size="{}" mass="{}" rgba="0.9 0.8 0.2 1"/>"#,
            v3([hc, hc, hc]),
            fmt(m.cm_mass)
        );
        for &(k, child) in &children[c] {
            let jm = &f.jms()[k];
            let reversed = jm.from != c;
            let d = scale(along(jm.direction), if reversed { -1.0 } else { 1.0 });
            let (first_end, second_end) = if reversed { (1, 0) } else { (0, 1) };
            let body = format!("{}_{}", jm.name, first_end + 1);
            let hinges = end_hinges(f, k, first_end, reversed);
            let link = Link {
                name: &jm.name,
                d,
                half: 0.5 * l,
                mass: m.jm_mass,
            };
            end_body(out, cx, &ind, &body, scale(d, hc), &hinges, &link);
            let _ = writeln!(
                out,
                r#"{ind}    <body name="{}_{}" pos="{}">"#,
                jm.name,
                second_end + 1,
                v3(scale(d, l))
            );
            let _ = writeln!(
                out,
                r#"{ind}      <inertial pos="0 0 0" mass="0.001" diaginertia="1e-6 1e-6 1e-6"/>"#
            );
            let mut hinges = end_hinges(f, k, second_end, !reversed);
            hinges.reverse();
            // Leaving the link towards the child: pitch, yaw, roll, each the inverse of the
            // child side's own hinge seen from the child, so the axes flip back.
            for mut h in hinges {
                h.axis = scale(h.axis, -1.0);
                joint_xml(out, f, &h, &format!("{ind}      "));
            }
            cm_body(out, cx, child, scale(d, hc), depth + 3, false);
            let _ = writeln!(out, "{ind}    </body>");
            let _ = writeln!(out, "{ind}  </body>");
        }
        // Halves of loop-closing JMs: the half next to this CM, welded to the other later.
        for &(k, is_b) in &loop_at[c] {
            let jm = &f.jms()[k];
            let d = scale(along(jm.direction), if is_b { -1.0 } else { 1.0 });
            let end = if is_b { 1 } else { 0 };
            let body = format!("{}_half{}", jm.name, end + 1);
            let hinges = end_hinges(f, k, end, is_b);
            let link = Link {
                name: &body,
                d,
                half: 0.25 * l,
                mass: 0.5 * m.jm_mass,
            };
            end_body(out, cx, &ind, &body, scale(d, hc), &hinges, &link);
            let _ = writeln!(out, "{ind}  </body>");
        }
        let _ = writeln!(out, "{ind}</body>");
    }
    let cx = Ctx {
        f,
        children: &children,
        loop_at: &loop_at,
        jm_box: &jm_box,
    };
    cm_body(&mut out, &cx, root, [0.0, 0.0, hc + 0.001], 2, true);
    let _ = writeln!(out, "  </worldbody>");
    if !loops.is_empty() {
        let _ = writeln!(out, "  <equality>");
        for &k in &loops {
            let jm = &f.jms()[k];
            let d = along(jm.direction);
            let _ = writeln!(
                out,
                r#"    <weld name="close_{}" body1="{}_half1" body2="{}_half2" relpose="{} 1 0 0 0" solref="0.002 1"/>"#,
                jm.name,
                jm.name,
                jm.name,
                v3(scale(d, l))
            );
        }
        let _ = writeln!(out, "  </equality>");
    }
    let _ = writeln!(out, "  <actuator>");
    for (k, jm) in f.jms().iter().enumerate() {
        let names = jm.joint_names();
        let active = gait.map(|g| g.wave(k).is_some()).unwrap_or(true);
        for (j, name) in names[..4].iter().enumerate() {
            let yaw = j >= 2;
            let (kp, kv) = if active || !yaw {
                (SERVO_KP, SERVO_KV)
            } else {
                (m.yaw_hold_stiffness, 0.05)
            };
            let _ = writeln!(
                out,
                r#"    <position name="{name}" joint="{name}" kp="{}" kv="{}" forcerange="-10 10"/>"#,
                fmt(kp),
                fmt(kv)
            );
        }
    }
    let _ = writeln!(out, "  </actuator>");
    let _ = writeln!(out, "</mujoco>");
    let _ = (hj, jm_box);
    out
}

/// A JM link's box: along `d`, `half` its half length.
struct Link<'a> {
    name: &'a str,
    d: [f64; 3],
    half: f64,
    mass: f64,
}

/// Opens the body of a JM end at `pos` in its CM: the hinges leaving the CM, and the link
/// box (or half of it) from the joint outwards. The caller closes the body.
fn end_body(
    out: &mut String,
    cx: &Ctx,
    ind: &str,
    body: &str,
    pos: [f64; 3],
    hinges: &[Hinge],
    link: &Link,
) {
    let _ = writeln!(out, r#"{ind}  <body name="{body}" pos="{}">"#, v3(pos));
    for h in hinges {
        joint_xml(out, cx.f, h, &format!("{ind}    "));
    }
    let _ = writeln!(
        out,
        r#"{ind}    <geom name="{}" type="box" pos="{}" size="{}" mass="{}" rgba="0.3 0.7 0.3 1"/>"#,
        link.name,
        v3(scale(link.d, link.half)),
        (cx.jm_box)(link.d, link.half),
        fmt(link.mass)
    );
}

/// What the body writer needs of the whole model.
struct Ctx<'a> {
    f: &'a Formation,
    children: &'a [Vec<(usize, usize)>],
    loop_at: &'a [Vec<(usize, bool)>],
    jm_box: &'a dyn Fn([f64; 3], f64) -> String,
}

/// Actuator targets over one cycle as CSV (`t_s`, then one column per actuator, rad):
/// active JMs follow Eq. 1 (both universal joints alike), inactive ones hold 0.
pub fn targets_csv(f: &Formation, gait: &Gait, samples: usize) -> String {
    let mut out = String::from("t_s");
    for jm in f.jms() {
        for n in &jm.joint_names()[..4] {
            out.push(',');
            out.push_str(n);
        }
    }
    out.push('\n');
    for i in 0..samples {
        let t = gait.period() * i as f64 / samples as f64;
        out.push_str(&fmt(t));
        for k in 0..f.jms().len() {
            let (p, y) = match gait.targets(k, t) {
                JointTargets::Active { pitch, yaw } => (pitch, yaw),
                JointTargets::Inactive => (0.0, 0.0),
            };
            for v in [p, p, y, y] {
                out.push(',');
                out.push_str(&fmt(v));
            }
        }
        out.push('\n');
    }
    out
}
