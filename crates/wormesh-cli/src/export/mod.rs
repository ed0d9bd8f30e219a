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
    d.unit()
}

/// z x d: the JM's local y axis.
pub(crate) fn side(d: Direction) -> [f64; 3] {
    d.side()
}

pub(crate) fn scale(v: [f64; 3], k: f64) -> [f64; 3] {
    [v[0] * k, v[1] * k, v[2] * k]
}

/// The spanning tree of the mesh: (root, tree edges, loop-closing JMs).
pub(crate) fn spanning_tree(f: &Formation) -> (usize, Vec<(usize, usize, usize)>, Vec<usize>) {
    let t = f.spanning_tree();
    (t.root, t.edges, t.loops)
}
