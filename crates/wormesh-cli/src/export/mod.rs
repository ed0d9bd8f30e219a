//! Exports of a formation (and gait) to other simulators: MuJoCo's MJCF and URDF.

pub mod mjcf;
pub mod urdf;

use wormesh_core::formation::{Direction, Formation};

/// A 3-vector as MJCF/URDF text.
pub(crate) fn v3(v: [f64; 3]) -> String {
    format!("{} {} {}", fmt(v[0]), fmt(v[1]), fmt(v[2]))
}

/// A number with enough digits and no noise.
pub(crate) fn fmt(x: f64) -> String {
    let r = (x * 1e9).round() / 1e9;
    let s = format!("{r}");
    if s == "-0" {
        "0".into()
    } else {
        s
    }
}

/// Unit vector along a JM's direction in the body frame.
pub(crate) fn along(d: Direction) -> [f64; 3] {
    match d {
        Direction::X => [1.0, 0.0, 0.0],
        Direction::Y => [0.0, 1.0, 0.0],
    }
}

/// z x d: the JM's local y axis.
pub(crate) fn side(d: Direction) -> [f64; 3] {
    match d {
        Direction::X => [0.0, 1.0, 0.0],
        Direction::Y => [-1.0, 0.0, 0.0],
    }
}

pub(crate) fn scale(v: [f64; 3], k: f64) -> [f64; 3] {
    [v[0] * k, v[1] * k, v[2] * k]
}

/// The spanning tree of the mesh from the CM nearest the centre: (jm, parent, child) in
/// breadth-first order, and the JMs that close loops.
pub(crate) fn spanning_tree(f: &Formation) -> (usize, Vec<(usize, usize, usize)>, Vec<usize>) {
    let n = f.cells().len();
    let root = (0..n)
        .min_by(|&a, &b| {
            let (p, q) = (f.flat_position(a), f.flat_position(b));
            p[0].hypot(p[1]).total_cmp(&q[0].hypot(q[1]))
        })
        .unwrap_or(0);
    let mut seen = vec![false; n];
    let mut used = vec![false; f.jms().len()];
    let mut tree = Vec::new();
    let mut queue = std::collections::VecDeque::from([root]);
    seen[root] = true;
    while let Some(c) = queue.pop_front() {
        for (k, m) in f.jms().iter().enumerate() {
            if m.from != c && m.to != c {
                continue;
            }
            let other = if m.from == c { m.to } else { m.from };
            if !seen[other] {
                seen[other] = true;
                used[k] = true;
                tree.push((k, c, other));
                queue.push_back(other);
            }
        }
    }
    let loops = (0..f.jms().len()).filter(|&k| !used[k]).collect();
    (root, tree, loops)
}
