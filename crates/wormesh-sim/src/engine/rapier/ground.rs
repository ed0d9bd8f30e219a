//! The ground as a rapier collider: the plane z = 0, or a height field's grid.
//!
//! rapier's (parry's) height field lies in its own x-z plane with heights along its y
//! axis; turned by +90 degrees about x, its y is the world's z (up) and its z the world's
//! -y, so the grid's rows run along -y. The toolkit's field interpolates bilinearly within
//! a cell and parry's splits each cell into two triangles: the two agree at the nodes and
//! along the cell edges, and differ inside a cell by at most a quarter of the cell's twist
//! (|h00 - h10 - h01 + h11| / 4). Friction patches reach rapier through a contact hook
//! ([`PatchFriction`]).

use crate::terrain::{HeightField, Terrain};
use rapier3d_f64::prelude::*;

/// Friction patches as rapier sees them: a contact-modification hook that gives each
/// module's contact manifold with the ground the terrain's friction at its contact
/// points (their mean: rapier holds one coefficient per manifold, so a CM that straddles
/// a patch's edge gets the average of its corners, where the shape engine gives each
/// corner its own), and drops the contact points that lie over granular ground (a
/// medium patch, or a granular base outside its rigid patches), where resistive force
/// theory acts at the elements instead.
pub(super) struct PatchFriction<'a> {
    /// The terrain whose friction the contacts take.
    pub terrain: &'a Terrain,
}

impl PhysicsHooks for PatchFriction<'_> {
    fn modify_solver_contacts(&self, context: &mut ContactModificationContext) {
        let ModifiableContacts::Rigid(manifold) = &mut context.contacts else {
            return;
        };
        let terrain = self.terrain;
        manifold.solver_contacts.retain(|c| {
            let p = 0.5 * (c.anchor1 + c.anchor2);
            !terrain.granular_at(p.x, p.y)
        });
        let points = manifold.solver_contacts.len();
        if points == 0 {
            return;
        }
        let sum: f64 = manifold
            .solver_contacts
            .iter()
            .map(|c| {
                let p = 0.5 * (c.anchor1 + c.anchor2);
                self.terrain.friction(p.x, p.y)
            })
            .sum();
        *manifold.friction = sum / points as f64;
    }
}

/// The ground's collider, the height (m) the mesh starts above z = 0 so that it stands
/// clear of the ground, and the ground's extent in x and y (m) where it ends.
pub(super) struct GroundCollider {
    /// The collider, before friction and groups.
    pub collider: ColliderBuilder,
    /// Height of the highest node under the mesh's footprint, m (0 for the plane).
    pub lift: f64,
    /// The height field's extent ([x_min, x_max], [y_min, y_max]), m; None for the plane.
    pub extent: Option<([f64; 2], [f64; 2])>,
}

/// The collider of `terrain`'s ground: None when it is neither the plane z = 0 nor a height
/// field. `footprint` is the mesh's half size (m) about the origin.
pub(super) fn collider(terrain: &Terrain, footprint: [f64; 2]) -> Option<GroundCollider> {
    let ground = terrain.ground();
    let mut built = if ground.plane_height() == Some(0.0) {
        GroundCollider {
            collider: ColliderBuilder::halfspace(nalgebra::Unit::new_unchecked(Vector::Z)),
            lift: 0.0,
            extent: None,
        }
    } else {
        field_collider(ground.height_field()?, footprint)
    };
    if !terrain.patches().is_empty() {
        built.collider = built
            .collider
            .active_hooks(ActiveHooks::MODIFY_SOLVER_CONTACTS);
    }
    Some(built)
}

fn field_collider(field: &HeightField, footprint: [f64; 2]) -> GroundCollider {
    let (nx, ny) = field.size();
    let cell = field.cell();
    let [ox, oy] = field.origin();
    let heights = field.heights();
    let (lx, ly) = ((nx - 1) as f64 * cell, (ny - 1) as f64 * cell);
    // Column-major, rows along parry's z (the world's -y): row i is the field's row ny-1-i.
    let mut data = Vec::with_capacity(nx * ny);
    for j in 0..nx {
        for i in 0..ny {
            data.push(heights[(ny - 1 - i) * nx + j]);
        }
    }
    let grid = Array2::new(ny, nx, data);
    let turn = Rotation::from_rotation_x(std::f64::consts::FRAC_PI_2);
    // Without the internal-edge fix a box sliding over the grid catches on the edges
    // between triangles.
    let flags = HeightFieldFlags::FIX_INTERNAL_EDGES;
    let collider =
        ColliderBuilder::heightfield_with_flags(grid, Vector::new(lx, 1.0, ly), flags).position(
            Pose::from_parts(Vector::new(ox + 0.5 * lx, oy + 0.5 * ly, 0.0), turn),
        );
    let mut lift = f64::NEG_INFINITY;
    for r in 0..ny {
        for c in 0..nx {
            let (x, y) = (ox + c as f64 * cell, oy + r as f64 * cell);
            if x.abs() <= footprint[0] + cell && y.abs() <= footprint[1] + cell {
                lift = lift.max(heights[r * nx + c]);
            }
        }
    }
    GroundCollider {
        collider,
        lift: if lift.is_finite() { lift } else { 0.0 },
        extent: Some(([ox, ox + lx], [oy, oy + ly])),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::terrain::Ground;
    use rapier3d_f64::parry::query::Ray;

    /// The collider's height at (x, y) by a ray cast straight down, m.
    fn height_at(collider: &Collider, x: f64, y: f64) -> f64 {
        let ray = Ray::new(Vector::new(x, y, 1.0), Vector::new(0.0, 0.0, -1.0));
        let toi = collider
            .shape()
            .cast_ray(collider.position(), &ray, 10.0, true)
            .expect("the ray hits the field");
        1.0 - toi
    }

    #[test]
    fn the_collider_has_the_fields_heights_at_nodes_and_along_cell_edges() {
        // An uneven field, 7 x 5 nodes 20 mm apart, not centred on the origin.
        let (nx, ny, cell, origin) = (7, 5, 0.02, [-0.05, 0.03]);
        let h = |c: usize, r: usize| {
            1e-3 * ((c * c) as f64 * 0.3 - (r as f64) * 1.7 + (c * r) as f64 * 0.2)
        };
        let heights = (0..nx * ny).map(|k| h(k % nx, k / nx)).collect();
        let field = HeightField::new("t", origin, cell, (nx, ny), heights).unwrap();
        let collider = field_collider(&field, [0.0, 0.0]).collider.build();
        for r in 0..ny {
            for c in 0..nx {
                let (x, y) = (origin[0] + c as f64 * cell, origin[1] + r as f64 * cell);
                // Nudged inside the grid so that the ray meets a triangle.
                let (xi, yi) = (
                    x.clamp(origin[0] + 1e-9, origin[0] + 0.12 - 1e-9),
                    y.clamp(origin[1] + 1e-9, origin[1] + 0.08 - 1e-9),
                );
                let want = field.height(xi, yi);
                let got = height_at(&collider, xi, yi);
                assert!(
                    (got - want).abs() < 1e-9,
                    "node ({c}, {r}): {got} vs {want}"
                );
                if c + 1 < nx {
                    // Halfway along the cell edge to the next node in x: linear in both.
                    let xm = x + 0.5 * cell;
                    let ym = yi;
                    let (got, want) = (height_at(&collider, xm, ym), field.height(xm, ym));
                    assert!(
                        (got - want).abs() < 1e-9,
                        "edge ({c}, {r}): {got} vs {want}"
                    );
                }
            }
        }
    }

    #[test]
    fn the_mesh_starts_above_the_highest_node_under_it() {
        let (n, cell) = (11, 0.05);
        let mut heights = vec![0.0; n * n];
        heights[5 * n + 5] = 0.004; // under the mesh
        heights[0] = 0.02; // far from it
        let field = HeightField::new("t", [-0.25, -0.25], cell, (n, n), heights).unwrap();
        let g = field_collider(&field, [0.1, 0.1]);
        assert_eq!(g.lift, 0.004);
        assert_eq!(g.extent, Some(([-0.25, 0.25], [-0.25, 0.25])));
    }
}
