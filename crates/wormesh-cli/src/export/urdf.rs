//! URDF of a tree-shaped formation (one chain). URDF cannot express closed loops, so a
//! looped mesh is an error. Each universal joint and roll hinge is a revolute joint;
//! joints at one point are chained through massless links.

use super::{along, fmt, scale, side, spanning_tree, v3};
use anyhow::{bail, Result};
use std::fmt::Write as _;
use wormesh_core::formation::Formation;

fn link(out: &mut String, name: &str, mass: f64, size: Option<([f64; 3], [f64; 3])>) {
    let _ = writeln!(out, r#"  <link name="{name}">"#);
    let m = mass.max(1e-4);
    let _ = writeln!(
        out,
        r#"    <inertial><mass value="{}"/><inertia ixx="{i}" ixy="0" ixz="0" iyy="{i}" iyz="0" izz="{i}"/></inertial>"#,
        fmt(m),
        i = fmt(1e-6_f64.max(m * 1e-4))
    );
    if let Some((xyz, box_size)) = size {
        let _ = writeln!(
            out,
            r#"    <visual><origin xyz="{}"/><geometry><box size="{}"/></geometry></visual>"#,
            v3(xyz),
            v3(box_size)
        );
        let _ = writeln!(
            out,
            r#"    <collision><origin xyz="{}"/><geometry><box size="{}"/></geometry></collision>"#,
            v3(xyz),
            v3(box_size)
        );
    }
    let _ = writeln!(out, "  </link>");
}

fn joint(
    out: &mut String,
    name: &str,
    parent: &str,
    child: &str,
    xyz: [f64; 3],
    axis: [f64; 3],
    limit: f64,
) {
    let _ = writeln!(
        out,
        r#"  <joint name="{name}" type="revolute"><parent link="{parent}"/><child link="{child}"/><origin xyz="{}"/><axis xyz="{}"/><limit lower="{}" upper="{}" effort="10" velocity="5"/></joint>"#,
        v3(xyz),
        v3(axis),
        fmt(-limit),
        fmt(limit)
    );
}

/// The URDF document of a tree-shaped formation.
pub fn urdf(f: &Formation) -> Result<String> {
    let (root, tree, loops) = spanning_tree(f);
    if !loops.is_empty() {
        bail!(
            "formation `{}` has {} closed loop(s) (JMs {}): URDF describes trees only; export a single chain \
             (rows = 1 or columns = 1) or use `wormesh export mjcf`",
            f.name,
            loops.len(),
            loops.iter().map(|&k| f.jms()[k].name.clone()).collect::<Vec<_>>().join(", ")
        );
    }
    let m = &f.morphology;
    let (h, l, hj) = (m.cm_size, m.jm_length, m.jm_height);
    let mut out = String::new();
    let _ = writeln!(out, r#"<?xml version="1.0"?>"#);
    let _ = writeln!(
        out,
        r#"<robot name="wormesh_{}">"#,
        f.name.replace(' ', "_")
    );
    link(
        &mut out,
        &f.cells()[root].name(),
        m.cm_mass,
        Some(([0.0; 3], [h, h, h])),
    );
    for &(k, parent, child) in &tree {
        let jm = &f.jms()[k];
        let names = jm.joint_names();
        let reversed = jm.from != parent;
        let s = if reversed { -1.0 } else { 1.0 };
        let d = scale(along(jm.direction), s);
        let y = scale(side(jm.direction), s);
        let (e1, e2) = if reversed { (1, 0) } else { (0, 1) };
        let p = f.cells()[parent].name();
        let c = f.cells()[child].name();
        let link_box = if jm.direction == wormesh_core::formation::Direction::X {
            [l, hj, hj]
        } else {
            [hj, l, hj]
        };
        // Leaving the parent: roll, yaw, pitch at its face.
        let (r1, y1) = (
            format!("{}_roll{}", jm.name, e1 + 1),
            format!("{}_yaw{}", jm.name, e1 + 1),
        );
        link(&mut out, &r1, 0.0, None);
        link(&mut out, &y1, 0.0, None);
        link(
            &mut out,
            &jm.name,
            m.jm_mass,
            Some((scale(d, 0.5 * l), link_box)),
        );
        joint(
            &mut out,
            &names[4 + e1],
            &p,
            &r1,
            scale(d, 0.5 * h),
            d,
            m.roll_limit,
        );
        joint(
            &mut out,
            &names[2 + e1],
            &r1,
            &y1,
            [0.0; 3],
            [0.0, 0.0, -s],
            m.yaw_limit,
        );
        joint(
            &mut out,
            &names[e1],
            &y1,
            &jm.name,
            [0.0; 3],
            scale(y, -1.0),
            m.pitch_limit,
        );
        // Reaching the child: pitch, yaw, roll at its face.
        let (p2, y2) = (
            format!("{}_pitch{}", jm.name, e2 + 1),
            format!("{}_yaw{}", jm.name, e2 + 1),
        );
        link(&mut out, &p2, 0.0, None);
        link(&mut out, &y2, 0.0, None);
        link(&mut out, &c, m.cm_mass, Some(([0.0; 3], [h, h, h])));
        joint(
            &mut out,
            &names[e2],
            &jm.name,
            &p2,
            scale(d, l),
            scale(y, -1.0),
            m.pitch_limit,
        );
        joint(
            &mut out,
            &names[2 + e2],
            &p2,
            &y2,
            [0.0; 3],
            [0.0, 0.0, -s],
            m.yaw_limit,
        );
        joint(
            &mut out,
            &names[4 + e2],
            &y2,
            &c,
            scale(d, 0.5 * h),
            d,
            m.roll_limit,
        );
    }
    let _ = writeln!(out, "</robot>");
    Ok(out)
}
