//! The ground under a paths figure ([`GroundLayer`]): a height field's (or gravel's)
//! heights as a light grey image with a scale below the plot, friction patches as tinted
//! areas labelled with their coefficient, a slope's uphill direction in the legend, and
//! a line of the caption naming the ground (docs/figures.md, "Terrain in the figure").

use super::layout::{Frame, Rect};
use super::{err, font, text_pos, Result, FONT_PT};
use plotters::coord::Shift;
use plotters::element::BitMapElement;
use plotters::prelude::*;
use wormesh_sim::Terrain;

/// Values on a grid of square cells in the ground frame (heights mm, or 1 in a mask's
/// cells and 0 outside).
#[derive(Debug, Clone, PartialEq)]
pub struct Raster {
    /// Centre of cell (0, 0), mm (ground frame).
    pub origin: [f64; 2],
    /// Side of a cell, mm.
    pub cell: f64,
    /// Cells along X_g.
    pub nx: usize,
    /// Cells along Y_g.
    pub ny: usize,
    /// The values, row by row from the smallest Y_g up.
    pub values: Vec<f64>,
}

impl Raster {
    /// The value at ground point (x, y) mm: bilinear between cell centres, None outside.
    pub fn bilinear(&self, x: f64, y: f64) -> Option<f64> {
        let u = (x - self.origin[0]) / self.cell;
        let v = (y - self.origin[1]) / self.cell;
        let (nx, ny) = (self.nx as f64, self.ny as f64);
        if !(u >= -0.5 && u <= nx - 0.5 && v >= -0.5 && v <= ny - 0.5) {
            return None;
        }
        let (u, v) = (u.clamp(0.0, nx - 1.0), v.clamp(0.0, ny - 1.0));
        let (i, j) = (
            (u.floor() as usize).min(self.nx.saturating_sub(2)),
            (v.floor() as usize).min(self.ny.saturating_sub(2)),
        );
        let (fx, fy) = (u - i as f64, v - j as f64);
        let at =
            |c: usize, r: usize| self.values[r.min(self.ny - 1) * self.nx + c.min(self.nx - 1)];
        Some(
            at(i, j) * (1.0 - fx) * (1.0 - fy)
                + at(i + 1, j) * fx * (1.0 - fy)
                + at(i, j + 1) * (1.0 - fx) * fy
                + at(i + 1, j + 1) * fx * fy,
        )
    }

    /// The value of the cell holding ground point (x, y) mm, None outside.
    pub fn nearest(&self, x: f64, y: f64) -> Option<f64> {
        let u = ((x - self.origin[0]) / self.cell + 0.5).floor();
        let v = ((y - self.origin[1]) / self.cell + 0.5).floor();
        (u >= 0.0 && v >= 0.0 && u < self.nx as f64 && v < self.ny as f64)
            .then(|| self.values[v as usize * self.nx + u as usize])
    }

    /// The smallest and largest value.
    pub fn range(&self) -> (f64, f64) {
        self.values
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
                (lo.min(v), hi.max(v))
            })
    }
}

/// Where a friction patch lies, in the ground frame, mm.
#[derive(Debug, Clone, PartialEq)]
pub enum PatchArea {
    /// A rectangle: X_g and Y_g ranges (from, to).
    Rect {
        /// X_g range, mm.
        x: [f64; 2],
        /// Y_g range, mm.
        y: [f64; 2],
    },
    /// A mask's cells, sampled: 1 in the patch, 0 outside.
    Cells(Raster),
}

impl PatchArea {
    /// Whether ground point (x, y) mm is on the patch.
    pub fn contains(&self, x: f64, y: f64) -> bool {
        match self {
            Self::Rect { x: rx, y: ry } => {
                (rx[0]..=rx[1]).contains(&x) && (ry[0]..=ry[1]).contains(&y)
            }
            Self::Cells(r) => r.nearest(x, y).is_some_and(|v| v >= 0.5),
        }
    }
}

/// A friction patch as drawn.
#[derive(Debug, Clone, PartialEq)]
pub struct PatchShade {
    /// Where it lies.
    pub area: PatchArea,
    /// The label drawn on it (`μ = 0.8`).
    pub label: String,
    /// Its legend entry.
    pub legend: String,
}

/// The ground under a paths figure.
#[derive(Debug, Clone, PartialEq)]
pub struct GroundLayer {
    /// The map from plot units to the ground frame, mm: X_g = a x + b y + c, Y_g = d x +
    /// e y + f for `[a, b, c, d, e, f]`.
    pub to_ground: [f64; 6],
    /// Heights, mm (a height field or gravel), shaded light (low) to darker grey (high).
    pub heights: Option<Raster>,
    /// The friction patches, in the terrain's order (the last drawn over the others).
    pub patches: Vec<PatchShade>,
    /// The uphill direction in plot units (a unit vector) and its legend entry.
    pub uphill: Option<((f64, f64), String)>,
}

/// The label of the height scale below the plot.
pub const HEIGHT_LABEL: &str = "ground height (mm)";

/// Cells of the sampled grid across its side.
const GRID_CELLS: usize = 400;

/// The patches' tints (light, drawn at [`TINT_ALPHA`] over the ground).
pub const TINTS: [RGBColor; 4] = [
    RGBColor(255, 140, 0),
    RGBColor(30, 120, 230),
    RGBColor(40, 170, 60),
    RGBColor(160, 60, 200),
];
/// The opacity of a patch's tint.
pub const TINT_ALPHA: f64 = 0.22;

/// The shade of a height at fraction `t` of the shown range: 248 (lowest) to 178 grey.
pub fn height_shade(t: f64) -> RGBColor {
    let g = (248.0 - 70.0 * t.clamp(0.0, 1.0)).round() as u8;
    RGBColor(g, g, g)
}

/// A number as written, without needless decimals.
fn num(v: f64) -> String {
    super::ticks::tidy_numbers(&format!("{:.3}", v))
}

/// The caption line naming `terrain` (kind, friction or medium, slope, height field).
pub fn terrain_line(terrain: &Terrain) -> String {
    let mu = format!("μ = {}", num(terrain.base_friction()));
    let ground = match (
        terrain.medium(),
        terrain.slope(),
        terrain.ground().height_field(),
    ) {
        (Some((medium, zeta)), None, _) => format!(
            "granular ground, {medium} (ζ = {} N/cm³, RFT)",
            num(zeta * 1e-6)
        ),
        (Some((medium, zeta)), Some(s), _) => format!(
            "granular slope of {}°, uphill towards {}°, {medium} (ζ = {} N/cm³, RFT)",
            num(s.angle.to_degrees()),
            num(s.uphill.to_degrees()),
            num(zeta * 1e-6)
        ),
        (None, Some(s), _) => format!(
            "slope of {}°, uphill towards {}°, {mu}",
            num(s.angle.to_degrees()),
            num(s.uphill.to_degrees())
        ),
        (None, None, Some(f)) => {
            let (nx, ny) = f.size();
            let what = if terrain.kind() == "gravel" {
                f.source().to_string()
            } else {
                format!("height field {}", f.source())
            };
            format!(
                "{what}, {nx} × {ny} nodes {} mm apart, {mu}",
                num(f.cell() * 1e3)
            )
        }
        (None, None, None) => format!("flat ground, {mu}"),
    };
    let media = terrain
        .patches()
        .iter()
        .filter(|p| p.medium.is_some())
        .count();
    let rigid = terrain.patches().len() - media;
    let mut line = match rigid {
        0 => format!("terrain: {ground}"),
        1 => format!("terrain: {ground}, a friction patch"),
        n => format!("terrain: {ground}, {n} friction patches"),
    };
    match media {
        0 => {}
        1 => line.push_str(", a granular patch"),
        n => line.push_str(&format!(", {n} granular patches")),
    }
    line
}

/// How patch `p` is labelled on the ground: its coefficient, or its medium and zeta.
fn patch_label(p: &wormesh_sim::terrain::FrictionPatch) -> String {
    match &p.medium {
        Some(g) => format!("{} (ζ = {} N/cm³)", g.medium, num(g.zeta * 1e-6)),
        None => format!("μ = {}", num(p.friction)),
    }
}

/// Most patches with an entry of their own in the legend.
const LEGEND_PATCHES: usize = 6;

/// The ground layer of `terrain` under paths whose points span `extent` (ground frame,
/// mm: [x_min, x_max], [y_min, y_max]), with `to_ground` the map from plot units to the
/// ground frame and `heading` the plot frame's heading in the ground frame, rad.
pub fn ground_layer(
    terrain: &Terrain,
    extent: ([f64; 2], [f64; 2]),
    to_ground: [f64; 6],
    heading: f64,
) -> GroundLayer {
    // The shown area lies within 1.6 spans of the paths' centre (the equal-axes layout
    // widens the narrow side to at most about twice the span): the grid covers it.
    let ([x0, x1], [y0, y1]) = extent;
    let span = (x1 - x0).max(y1 - y0).max(50.0);
    let half = 1.6 * span + 50.0;
    let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
    let cell = 2.0 * half / GRID_CELLS as f64;
    let origin = [cx - half + 0.5 * cell, cy - half + 0.5 * cell];
    let grid = |f: &dyn Fn(f64, f64) -> f64| Raster {
        origin,
        cell,
        nx: GRID_CELLS,
        ny: GRID_CELLS,
        values: (0..GRID_CELLS * GRID_CELLS)
            .map(|k| {
                let (c, r) = (k % GRID_CELLS, k / GRID_CELLS);
                f(origin[0] + c as f64 * cell, origin[1] + r as f64 * cell)
            })
            .collect(),
    };
    let heights = terrain
        .ground()
        .height_field()
        .map(|_| grid(&|x: f64, y: f64| terrain.height(x * 1e-3, y * 1e-3) * 1e3));
    let heights = heights.filter(|h| {
        let (lo, hi) = h.range();
        hi - lo > 1e-6
    });
    // What the ground is where no patch lies.
    let base = match terrain.medium() {
        Some((name, _)) => format!("{name} elsewhere"),
        None => format!("μ = {} elsewhere", num(terrain.base_friction())),
    };
    let count = terrain.patches().len();
    let patches = terrain
        .patches()
        .iter()
        .enumerate()
        .map(|(k, p)| {
            let label = patch_label(p);
            let what = if p.medium.is_some() {
                "granular"
            } else {
                "friction"
            };
            let (area, from) = match &p.mask {
                None => (
                    PatchArea::Rect {
                        x: [p.x[0] * 1e3, p.x[1] * 1e3],
                        y: [p.y[0] * 1e3, p.y[1] * 1e3],
                    },
                    String::new(),
                ),
                Some(m) => (
                    PatchArea::Cells(grid(&|x: f64, y: f64| {
                        f64::from(u8::from(p.contains(x * 1e-3, y * 1e-3)))
                    })),
                    format!(", mask {}", m.name()),
                ),
            };
            let legend = if k < LEGEND_PATCHES || count == LEGEND_PATCHES + 1 {
                format!("{what} patch {}: {label} ({base}){from}", k + 1)
            } else if k == LEGEND_PATCHES {
                format!("{} more patches", count - LEGEND_PATCHES)
            } else {
                String::new()
            };
            PatchShade {
                area,
                label,
                legend,
            }
        })
        .collect();
    let uphill = terrain.slope().map(|s| {
        let a = s.uphill - heading;
        (
            (a.cos(), a.sin()),
            format!("uphill, slope of {}°", num(s.angle.to_degrees())),
        )
    });
    GroundLayer {
        to_ground,
        heights,
        patches,
        uphill,
    }
}

/// The ground frame point of plot point (x, y).
fn ground_of(g: &GroundLayer, (x, y): (f64, f64)) -> (f64, f64) {
    let [a, b, c, d, e, f] = g.to_ground;
    (a * x + b * y + c, d * x + e * y + f)
}

/// The plot point of ground point (x, y) (the inverse of [`GroundLayer::to_ground`]).
fn plot_of(g: &GroundLayer, (x, y): (f64, f64)) -> (f64, f64) {
    let [a, b, c, d, e, f] = g.to_ground;
    let det = a * e - b * d;
    let (u, v) = (x - c, y - f);
    ((e * u - b * v) / det, (-d * u + a * v) / det)
}

/// The plot point at the centre of pixel (px, py) of frame `f`.
fn pixel_point(f: &Frame, px: i32, py: i32) -> (f64, f64) {
    let r = &f.plot;
    let u = (px as f64 + 0.5 - r.x0 as f64) / (r.x1 - r.x0) as f64;
    let v = (r.y1 as f64 - py as f64 - 0.5) / (r.y1 - r.y0) as f64;
    (
        f.xr.0 + u * (f.xr.1 - f.xr.0),
        f.yr.0 + v * (f.yr.1 - f.yr.0),
    )
}

/// Colour `base` with `tint` laid over it at opacity `alpha`.
fn blend(base: RGBColor, tint: RGBColor, alpha: f64) -> RGBColor {
    let mix = |a: u8, b: u8| (a as f64 * (1.0 - alpha) + b as f64 * alpha).round() as u8;
    RGBColor(
        mix(base.0, tint.0),
        mix(base.1, tint.1),
        mix(base.2, tint.2),
    )
}

/// Heights pixel by pixel (mm; None off the grid) and their range (mm).
pub type ShownHeights = (Vec<Option<f64>>, (f64, f64));

/// The heights under the plotting rectangle of `f`, mm, pixel by pixel (rows from the
/// top; None off the sampled grid), and their range; None without a height field.
pub fn shown_heights(g: &GroundLayer, f: &Frame) -> Option<ShownHeights> {
    let h = g.heights.as_ref()?;
    let r = f.plot;
    let mut values = Vec::with_capacity(((r.x1 - r.x0) * (r.y1 - r.y0)).max(0) as usize);
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for py in r.y0..r.y1 {
        for px in r.x0..r.x1 {
            let (x, y) = ground_of(g, pixel_point(f, px, py));
            let v = h.bilinear(x, y);
            if let Some(v) = v {
                (lo, hi) = (lo.min(v), hi.max(v));
            }
            values.push(v);
        }
    }
    (hi > lo).then_some((values, (lo, hi)))
}

/// The colour of the ground at pixel (px, py) of frame `f` of height `height` (mm) in
/// the shown range `range`: the height's shade, each patch holding the point tinted
/// over it.
pub fn ground_colour(
    g: &GroundLayer,
    f: &Frame,
    (px, py): (i32, i32),
    height: Option<f64>,
    (lo, hi): (f64, f64),
) -> RGBColor {
    let mut colour = match height {
        Some(v) => height_shade((v - lo) / (hi - lo)),
        None => WHITE,
    };
    if !g.patches.is_empty() {
        let (x, y) = ground_of(g, pixel_point(f, px, py));
        for (k, p) in g.patches.iter().enumerate() {
            if p.area.contains(x, y) {
                colour = blend(colour, TINTS[k % TINTS.len()], TINT_ALPHA);
            }
        }
    }
    colour
}

/// The ground under the plotting rectangle of `f`: an image of the heights and the
/// patches, drawn before the grid and the paths; returns the range of the heights
/// shown (mm), for their scale.
pub fn draw_under<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    g: &GroundLayer,
    f: &Frame,
) -> Result<Option<(f64, f64)>> {
    let heights = shown_heights(g, f);
    if heights.is_none() && g.patches.is_empty() {
        return Ok(None);
    }
    let r = f.plot;
    let (w, h) = ((r.x1 - r.x0) as u32, (r.y1 - r.y0) as u32);
    let mut buf = Vec::with_capacity((w * h * 3) as usize);
    let range = heights.as_ref().map_or((0.0, 1.0), |h| h.1);
    let mut k = 0;
    for py in r.y0..r.y1 {
        for px in r.x0..r.x1 {
            let v = heights.as_ref().and_then(|h| h.0[k]);
            let c = ground_colour(g, f, (px, py), v, range);
            buf.extend_from_slice(&[c.0, c.1, c.2]);
            k += 1;
        }
    }
    let image = BitMapElement::with_owned_buffer((r.x0, r.y0), (w, h), buf)
        .ok_or("the ground image's buffer does not fit its size")?;
    root.draw(&image).map_err(err)?;
    // The rectangles' edges, in the patch's tint.
    for (k, p) in g.patches.iter().enumerate() {
        if let PatchArea::Rect { x, y } = &p.area {
            let corners = [(x[0], y[0]), (x[1], y[0]), (x[1], y[1]), (x[0], y[1])]
                .map(|c| f.to_px(plot_of(g, c)));
            let clipped = clip(&corners, &r);
            if clipped.len() > 2 {
                let mut px: Vec<(i32, i32)> = clipped
                    .iter()
                    .map(|p| (p.0.round() as i32, p.1.round() as i32))
                    .collect();
                px.push(px[0]);
                root.draw(&PathElement::new(
                    px,
                    TINTS[k % TINTS.len()].mix(0.7).stroke_width(1),
                ))
                .map_err(err)?;
            }
        }
    }
    Ok(heights.map(|h| h.1))
}

/// Where patch `k`'s label goes, in pixels: of the points of its visible part, the one
/// whose label box (about `half` pixels either side) keeps furthest from the paths'
/// points `avoid` (pixels), the nearest to the visible part's centroid among equals;
/// None when none of it shows.
pub fn label_at(
    g: &GroundLayer,
    f: &Frame,
    k: usize,
    avoid: &[(i32, i32)],
    half: (f64, f64),
) -> Option<(i32, i32)> {
    let p = &g.patches[k];
    let r = f.plot;
    let n = 48;
    let mut inside = Vec::new();
    for i in 0..n {
        for j in 0..n {
            let px = r.x0 + ((i as f64 + 0.5) / n as f64 * (r.x1 - r.x0) as f64) as i32;
            let py = r.y0 + ((j as f64 + 0.5) / n as f64 * (r.y1 - r.y0) as f64) as i32;
            let (x, y) = ground_of(g, pixel_point(f, px, py));
            // The whole label box within the plot.
            let fits = f64::from(px - r.x0) > half.0
                && f64::from(r.x1 - px) > half.0
                && f64::from(py - r.y0) > half.1
                && f64::from(r.y1 - py) > half.1;
            if fits && p.area.contains(x, y) {
                inside.push((px, py));
            }
        }
    }
    if inside.is_empty() {
        return None;
    }
    let m = inside.len() as f64;
    let (sx, sy) = inside
        .iter()
        .fold((0.0, 0.0), |(a, b), &(x, y)| (a + x as f64, b + y as f64));
    let c = (sx / m, sy / m);
    // A label box's clearance: how many box half-sizes the nearest path point is away
    // (at most 1: clear is clear).
    let clearance = |&(x, y): &(i32, i32)| {
        avoid
            .iter()
            .map(|&(ax, ay)| {
                (f64::from(ax - x).abs() / half.0).max(f64::from(ay - y).abs() / half.1)
            })
            .fold(f64::INFINITY, f64::min)
            .min(1.0)
    };
    let off_centre = |&(x, y): &(i32, i32)| (f64::from(x) - c.0).hypot(f64::from(y) - c.1);
    inside.into_iter().min_by(|a, b| {
        clearance(b)
            .total_cmp(&clearance(a))
            .then(off_centre(a).total_cmp(&off_centre(b)))
    })
}

/// The patches' labels over the ground (drawn before the paths, which pass over them),
/// each where it keeps clear of the paths' points `avoid` (pixels) if it can.
pub fn draw_labels<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    g: &GroundLayer,
    f: &Frame,
    avoid: &[(i32, i32)],
) -> Result<()> {
    for (k, p) in g.patches.iter().enumerate() {
        let style = font(FONT_PT.tick);
        let (w, h) = root
            .estimate_text_size(&p.label, &TextStyle::from(style.clone()))
            .map_err(err)?;
        // Half the box and a margin of a few pixels.
        let half = (0.5 * f64::from(w) + 4.0, 0.5 * f64::from(h) + 3.0);
        if let Some(at) = label_at(g, f, k, avoid, half) {
            let t = TINTS[k % TINTS.len()];
            let dark = |v: u8| (f64::from(v) * 0.55).round() as u8;
            let style = style
                .color(&RGBColor(dark(t.0), dark(t.1), dark(t.2)))
                .pos(text_pos("center", "center"));
            root.draw_text(&p.label, &style, at).map_err(err)?;
        }
    }
    Ok(())
}

/// The height scale in `bar`: the shades from the lowest to the highest height shown
/// (`lo`, `hi` mm), ticked in mm, its label on the left.
pub fn draw_bar<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    (lo, hi): (f64, f64),
    bar: &Rect,
) -> Result<()> {
    super::draw_colour_bar(root, bar, (lo, hi), &height_shade, HEIGHT_LABEL)
}

/// The uphill arrow of the legend, from (x, y) px (its glyph's left middle) along the
/// plot direction `u`.
pub fn draw_uphill_glyph<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    (x, mid): (i32, i32),
    u: (f64, f64),
) -> Result<()> {
    let c = (x as f64 + 14.0, mid as f64);
    let half = 11.0;
    // Screen y grows downwards.
    let (ux, uy) = (u.0, -u.1);
    let tail = (c.0 - half * ux, c.1 - half * uy);
    let tip = (c.0 + half * ux, c.1 + half * uy);
    let r = |p: (f64, f64)| (p.0.round() as i32, p.1.round() as i32);
    let wing = |angle: f64| {
        let (s, cs) = angle.sin_cos();
        let (bx, by) = (-ux, -uy);
        r((
            tip.0 + 7.0 * (cs * bx - s * by),
            tip.1 + 7.0 * (s * bx + cs * by),
        ))
    };
    root.draw(&PathElement::new(
        vec![r(tail), r(tip)],
        BLACK.stroke_width(2),
    ))
    .map_err(err)?;
    root.draw(&Polygon::new(
        vec![r(tip), wing(0.5), wing(-0.5)],
        BLACK.filled(),
    ))
    .map_err(err)
}

/// Polygon `poly` (px) clipped to rectangle `r` (Sutherland-Hodgman).
fn clip(poly: &[(f64, f64)], r: &Rect) -> Vec<(f64, f64)> {
    let edges: [(usize, f64, bool); 4] = [
        (0, r.x0 as f64, true),
        (0, r.x1 as f64, false),
        (1, r.y0 as f64, true),
        (1, r.y1 as f64, false),
    ];
    let mut out = poly.to_vec();
    for (axis, at, low) in edges {
        let inside = |p: &(f64, f64)| {
            let v = if axis == 0 { p.0 } else { p.1 };
            if low {
                v >= at
            } else {
                v <= at
            }
        };
        let input = std::mem::take(&mut out);
        for (k, p) in input.iter().enumerate() {
            let q = input[(k + 1) % input.len()];
            let (pi, qi) = (inside(p), inside(&q));
            if pi {
                out.push(*p);
            }
            if pi != qi {
                let (pv, qv) = if axis == 0 { (p.0, q.0) } else { (p.1, q.1) };
                let t = (at - pv) / (qv - pv);
                out.push((p.0 + t * (q.0 - p.0), p.1 + t * (q.1 - p.1)));
            }
        }
        if out.is_empty() {
            break;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plot::{self, Layout, PathsFigure, Plot};
    use wormesh_core::trajectory::Trajectory;
    use wormesh_sim::TerrainSpec;

    /// A run of the COM and one CM from the origin 100 mm along +Y_g over 2 s.
    fn straight_run() -> Trajectory {
        let mut tr = Trajectory::new(vec!["COM".into(), "M11".into()]);
        for k in 0..=20 {
            let y = 0.005 * k as f64;
            tr.push(0.1 * k as f64, 0.0, &[[0.0, y], [-0.02, y]]);
        }
        tr
    }

    /// The paths figure of [`straight_run`] over `terrain` in the gait frame at `heading`
    /// rad, rendered: the plot, its layout and the PNG's pixels (RGB rows).
    fn rendered(name: &str, terrain: &Terrain, heading: f64) -> (Plot, Layout, Vec<u8>, u32) {
        let tr = straight_run();
        let plot = plot::paths(&PathsFigure {
            title: "test".into(),
            subtitle: "ground".into(),
            trajectory: &tr,
            bodies: vec!["M11".into()],
            links: Vec::new(),
            frame: Some(heading),
            period: 1.0,
            terrain: Some(terrain),
        });
        let dir =
            std::env::temp_dir().join(format!("wormesh-ground-{name}-{}", std::process::id()));
        let [png, svg] = plot::write(&dir.join("paths"), &plot).unwrap();
        let layout = Layout::of(&plot).unwrap();
        let decoder = png::Decoder::new(std::fs::File::open(&png).unwrap());
        let mut reader = decoder.read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size()];
        let info = reader.next_frame(&mut buf).unwrap();
        assert_eq!(info.color_type, png::ColorType::Rgb);
        let svg = std::fs::read_to_string(svg).unwrap();
        // The ground image is embedded once, as a PNG, not drawn pixel by pixel.
        assert!(svg.len() < 600_000, "{} bytes", svg.len());
        if std::env::var_os("KEEP").is_none() {
            std::fs::remove_dir_all(&dir).unwrap();
        }
        (plot, layout, buf, info.width)
    }

    /// The colours of the 5 x 5 pixels around ground point `p` (mm) in a rendering.
    fn around(plot: &Plot, layout: &Layout, px: &[u8], width: u32, p: (f64, f64)) -> Vec<[u8; 3]> {
        let Plot::Lines(l) = plot else {
            panic!("a line plot")
        };
        let g = l.ground.as_ref().unwrap();
        let (x, y) = layout.panels[0].to_px(plot_of(g, p));
        let (x, y) = (x.round() as i64, y.round() as i64);
        let mut out = Vec::new();
        for dy in -2..=2 {
            for dx in -2..=2 {
                let k = (((y + dy) * width as i64 + x + dx) * 3) as usize;
                out.push([px[k], px[k + 1], px[k + 2]]);
            }
        }
        out
    }

    /// Whether most of `pixels` carry the first tint (orange: red well above blue).
    fn tinted(pixels: &[[u8; 3]]) -> bool {
        pixels
            .iter()
            .filter(|c| c[0] as i32 - c[2] as i32 > 30)
            .count()
            > pixels.len() / 2
    }

    #[test]
    fn a_friction_patch_is_tinted_where_it_lies_and_labelled() {
        // A patch X_g 15..200 mm, all Y_g, right of the paths along +Y_g (X_g = 0 and
        // -20 mm); the plot frame turned by 0.3 rad, so the patch is a turned rectangle
        // on the plot.
        let t = TerrainSpec::from_toml(
            "friction = 0.3\n[[patch]]\nx_mm = [15, 200]\ny_mm = [-400, 400]\nfriction = 0.8",
        )
        .unwrap()
        .build()
        .unwrap();
        let (plot, layout, px, w) = rendered("rect", &t, 0.3);
        assert!(tinted(&around(&plot, &layout, &px, w, (27.5, 29.4))));
        // Between the two paths, off the patch.
        assert!(!tinted(&around(&plot, &layout, &px, w, (-10.0, 60.0))));
        let Plot::Lines(l) = &plot else { panic!() };
        let g = l.ground.as_ref().unwrap();
        assert_eq!(g.patches[0].label, "μ = 0.8");
        // The label lies on the patch; the legend names it and the ground's coefficient.
        let at = label_at(g, &layout.panels[0], 0, &[], (1.0, 1.0)).expect("the patch shows");
        let f = &layout.panels[0];
        let (x, _) = ground_of(g, pixel_point(f, at.0, at.1));
        assert!(x > 15.0 && x < 200.0, "{x}");
        let texts: Vec<&str> = f.legend.items.iter().map(|i| i.text.as_str()).collect();
        assert!(
            texts
                .iter()
                .any(|t| t.contains("μ = 0.8 (μ = 0.3 elsewhere)")),
            "{texts:?}"
        );
        assert!(
            l.subtitle
                .contains("flat ground, μ = 0.3, a friction patch"),
            "{}",
            l.subtitle
        );
    }

    #[test]
    fn a_granular_patch_is_tinted_and_named_by_its_medium() {
        // Poppy seeds X_g 15..200 mm on a floor of mu = 0.5, and a rigid patch listed after.
        let t = TerrainSpec::from_toml(
            "[[patch]]\nx_mm = [15, 200]\ny_mm = [-400, 400]\nmedium = \"poppy_seeds\"\n\
             [[patch]]\nx_mm = [-400, -300]\ny_mm = [-400, 400]\nfriction = 0.8",
        )
        .unwrap()
        .build()
        .unwrap();
        let (plot, layout, px, w) = rendered("medium", &t, 0.0);
        assert!(tinted(&around(&plot, &layout, &px, w, (27.5, 29.4))));
        let Plot::Lines(l) = &plot else { panic!() };
        let g = l.ground.as_ref().unwrap();
        assert_eq!(g.patches[0].label, "poppy_seeds (ζ = 0.4 N/cm³)");
        assert_eq!(g.patches[1].label, "μ = 0.8");
        let texts: Vec<&str> = layout.panels[0]
            .legend
            .items
            .iter()
            .map(|i| i.text.as_str())
            .collect();
        // The legend wraps the entry: its lines read together.
        assert!(
            texts
                .join(" ")
                .contains("granular patch 1: poppy_seeds (ζ = 0.4 N/cm³) (μ = 0.5 elsewhere)"),
            "{texts:?}"
        );
        assert!(
            l.subtitle
                .contains("flat ground, μ = 0.5, a friction patch, a granular patch"),
            "{}",
            l.subtitle
        );
        // The summary records the patch's medium.
        let r = crate::summary::TerrainRecord::of(&t);
        assert_eq!(r.patches[0].medium.as_deref(), Some("poppy_seeds"));
        assert_eq!(r.patches[0].zeta_n_per_m3, Some(0.4e6));
        assert_eq!(
            (r.patches[1].medium.as_deref(), r.patches[1].friction),
            (None, 0.8)
        );
    }

    #[test]
    fn a_mask_is_drawn_north_up() {
        // 2 x 2 pixels of 40 mm from (-50, 10) mm: only the top left (north-west) pixel
        // white, X_g -50..-10, Y_g 50..90 mm.
        let dir = std::env::temp_dir().join(format!("wormesh-ground-mask-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let mut bytes = Vec::new();
        {
            let mut enc = png::Encoder::new(&mut bytes, 2, 2);
            enc.set_color(png::ColorType::Grayscale);
            enc.set_depth(png::BitDepth::Eight);
            let mut writer = enc.write_header().unwrap();
            writer.write_image_data(&[255, 0, 0, 0]).unwrap();
        }
        std::fs::write(dir.join("m.png"), bytes).unwrap();
        let mut spec = TerrainSpec::from_toml(
            "[[patch]]\nmask = \"m.png\"\ncell_mm = 40\norigin_mm = [-50, 10]\nfriction = 0.9",
        )
        .unwrap();
        spec.dir = Some(dir.clone());
        let t = spec.build().unwrap();
        std::fs::remove_dir_all(&dir).unwrap();
        let (plot, layout, px, w) = rendered("mask", &t, 0.0);
        assert!(tinted(&around(&plot, &layout, &px, w, (-40.0, 70.0))));
        // The south-west pixel, where a mask read upside down would lie.
        assert!(!tinted(&around(&plot, &layout, &px, w, (-40.0, 30.0))));
    }

    #[test]
    fn a_height_field_shades_higher_ground_darker_with_a_scale() {
        // Heights rising 10 mm per 100 mm along +X_g, no slope along Y_g.
        let field = wormesh_sim::HeightField::new(
            "ramp",
            [-1.0, -1.0],
            0.1,
            (21, 21),
            (0..21 * 21).map(|k| 0.01 * (k % 21) as f64 - 0.1).collect(),
        )
        .unwrap();
        let t = Terrain::new(
            Box::new(field),
            0.5,
            Box::new(wormesh_sim::contact::Coulomb {
                stiffness: 2e4,
                damping: 40.0,
            }),
            1e-5,
        );
        let (plot, layout, px, w) = rendered("heights", &t, 0.0);
        let grey = |p| {
            let mut v: Vec<u32> = around(&plot, &layout, &px, w, p)
                .iter()
                .map(|c| u32::from(c[1]))
                .collect();
            v.sort();
            v[v.len() / 2]
        };
        let (low, high) = (grey((-45.0, 60.0)), grey((25.0, 60.0)));
        assert!(high + 10 < low, "grey {high} at +X_g against {low} at -X_g");
        let f = &layout.panels[0];
        let bar = f.colour_bar.expect("a height scale");
        assert!(bar.y0 >= f.plot.y1 && f.legend.rect.y0 >= bar.y1, "{bar:?}");
        let Plot::Lines(l) = &plot else { panic!() };
        assert!(
            l.subtitle
                .contains("height field ramp, 21 × 21 nodes 100 mm apart"),
            "{}",
            l.subtitle
        );
    }

    #[test]
    fn a_slope_has_an_uphill_arrow_in_the_legend_and_granular_ground_is_named() {
        let t = TerrainSpec::from_toml("kind = \"slope\"\nangle_deg = 5\nuphill_deg = 90")
            .unwrap()
            .build()
            .unwrap();
        let (plot, layout, _, _) = rendered("slope", &t, 0.5);
        let Plot::Lines(l) = &plot else { panic!() };
        // Uphill along +Y_g, seen from a frame turned by 0.5 rad: 90 deg - 0.5 rad.
        let (u, text) = l.ground.as_ref().unwrap().uphill.clone().unwrap();
        let a = std::f64::consts::FRAC_PI_2 - 0.5;
        assert!((u.0 - a.cos()).abs() < 1e-12 && (u.1 - a.sin()).abs() < 1e-12);
        assert_eq!(text, "uphill, slope of 5°");
        let items = &layout.panels[0].legend.items;
        assert!(items
            .iter()
            .any(|i| i.glyph == crate::plot::layout::Glyph::Uphill && i.text == text));
        assert!(
            l.subtitle.contains("slope of 5°, uphill towards 90°"),
            "{}",
            l.subtitle
        );
        let sand = TerrainSpec::from_toml("kind = \"granular\"\nmedium = \"poppy_seeds\"")
            .unwrap()
            .build()
            .unwrap();
        let (plot, _, _, _) = rendered("sand", &sand, 0.0);
        let Plot::Lines(l) = &plot else { panic!() };
        assert!(
            l.subtitle
                .contains("granular ground, poppy_seeds (ζ = 0.4 N/cm³"),
            "{}",
            l.subtitle
        );
    }

    #[test]
    fn a_rotated_frame_maps_there_and_back() {
        // Plot frame at heading 30 deg, origin (100, -50) mm.
        let (s, c) = 30f64.to_radians().sin_cos();
        let g = GroundLayer {
            to_ground: [c, -s, 100.0, s, c, -50.0],
            heights: None,
            patches: Vec::new(),
            uphill: None,
        };
        let p = (12.0, -7.0);
        let q = plot_of(&g, ground_of(&g, p));
        assert!(
            (q.0 - p.0).abs() < 1e-12 && (q.1 - p.1).abs() < 1e-12,
            "{q:?}"
        );
        // Plot +x is the ground direction 30 deg.
        let (x, y) = ground_of(&g, (1.0, 0.0));
        assert!((x - 100.0 - c).abs() < 1e-12 && (y + 50.0 - s).abs() < 1e-12);
    }

    #[test]
    fn a_square_clipped_to_a_rectangle_keeps_the_overlap() {
        let r = Rect {
            x0: 0,
            y0: 0,
            x1: 10,
            y1: 10,
        };
        let poly = [(5.0, 5.0), (15.0, 5.0), (15.0, 15.0), (5.0, 15.0)];
        let out = clip(&poly, &r);
        let area = |p: &[(f64, f64)]| {
            0.5 * (0..p.len())
                .map(|k| {
                    let (a, b) = (p[k], p[(k + 1) % p.len()]);
                    a.0 * b.1 - b.0 * a.1
                })
                .sum::<f64>()
                .abs()
        };
        assert!((area(&out) - 25.0).abs() < 1e-9, "{out:?}");
    }

    #[test]
    fn rasters_interpolate_between_cell_centres() {
        let r = Raster {
            origin: [0.0, 0.0],
            cell: 10.0,
            nx: 2,
            ny: 2,
            values: vec![0.0, 1.0, 2.0, 3.0],
        };
        assert_eq!(r.bilinear(5.0, 0.0), Some(0.5));
        assert_eq!(r.bilinear(0.0, 5.0), Some(1.0));
        assert_eq!(r.nearest(12.0, 1.0), Some(1.0));
        assert_eq!(r.nearest(-6.0, 1.0), None);
        assert_eq!(r.bilinear(20.0, 0.0), None);
    }
}
