//! Plots in PNG and SVG (plotters; DejaVu Sans embedded, so no system font is needed).

use crate::ExportError;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::Once;
use wormesh_core::trajectory::Trajectory;

static FONT: Once = Once::new();

fn register_font() {
    FONT.call_once(|| {
        // The font is valid TTF data shipped by the dejavu crate.
        let _ = plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            dejavu::sans::regular(),
        );
    });
}

const COLOURS: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(23, 23, 23),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
];

/// One line of a [`LinePlot`]; one with an empty name is drawn in the previous line's
/// colour and has no legend entry (several lines of one kind).
#[derive(Debug, Clone)]
pub struct Series {
    /// Legend text.
    pub name: String,
    /// Points in plot units.
    pub points: Vec<(f64, f64)>,
    /// Mark the first point with a dot.
    pub mark_start: bool,
}

/// Lines over x and y.
#[derive(Debug, Clone)]
pub struct LinePlot {
    /// Caption.
    pub title: String,
    /// x axis label.
    pub x_label: String,
    /// y axis label.
    pub y_label: String,
    /// The lines.
    pub series: Vec<Series>,
    /// Same scale on both axes (paths in the plane).
    pub equal_axes: bool,
}

/// An arrow of an [`ArrowMap`]: at (x, y) pointing along (dx, dy) (unit length or less).
#[derive(Debug, Clone, Copy)]
pub struct Arrow {
    /// Position.
    pub x: f64,
    /// Position.
    pub y: f64,
    /// Direction, x component (length at most 1).
    pub dx: f64,
    /// Direction, y component.
    pub dy: f64,
    /// The coloured value (speed).
    pub value: f64,
}

/// Direction arrows coloured by a value over two parameters (like the paper's Fig. 9f).
#[derive(Debug, Clone)]
pub struct ArrowMap {
    /// Caption.
    pub title: String,
    /// x axis label.
    pub x_label: String,
    /// y axis label.
    pub y_label: String,
    /// Label of the coloured value.
    pub value_label: String,
    /// The arrows, on a grid.
    pub arrows: Vec<Arrow>,
}

/// A plot to render.
#[derive(Debug, Clone)]
pub enum Plot {
    /// Lines.
    Lines(LinePlot),
    /// Arrows.
    Map(ArrowMap),
}

impl Plot {
    /// Its caption.
    pub fn title(&self) -> &str {
        match self {
            Self::Lines(l) => &l.title,
            Self::Map(m) => &m.title,
        }
    }
}

/// Writes `stem.png` and `stem.svg`; returns their paths.
pub fn write(stem: &Path, plot: &Plot) -> std::result::Result<[PathBuf; 2], ExportError> {
    register_font();
    let png = stem.with_extension("png");
    let svg = stem.with_extension("svg");
    let size = match plot {
        Plot::Lines(l) if l.equal_axes => (900, 900),
        _ => (1000, 700),
    };
    crate::create_parent(&png)?;
    let failed = |message: String| ExportError::Plot {
        title: plot.title().to_string(),
        message,
    };
    render(BitMapBackend::new(&png, size).into_drawing_area(), plot).map_err(failed)?;
    render(SVGBackend::new(&svg, size).into_drawing_area(), plot).map_err(failed)?;
    Ok([png, svg])
}

/// What the renderers return: the drawing backend's error as text.
type Result<T> = std::result::Result<T, String>;

fn err<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}

fn bounds(points: impl Iterator<Item = (f64, f64)>) -> Option<(f64, f64, f64, f64)> {
    let mut b: Option<(f64, f64, f64, f64)> = None;
    for (x, y) in points.filter(|p| p.0.is_finite() && p.1.is_finite()) {
        b = Some(match b {
            None => (x, x, y, y),
            Some((x0, x1, y0, y1)) => (x0.min(x), x1.max(x), y0.min(y), y1.max(y)),
        });
    }
    b
}

fn pad(lo: f64, hi: f64) -> (f64, f64) {
    let span = (hi - lo).abs().max(1e-9);
    (lo - 0.05 * span, hi + 0.05 * span)
}

fn render<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, plot: &Plot) -> Result<()> {
    root.fill(&WHITE).map_err(err)?;
    match plot {
        Plot::Lines(l) => render_lines(&root, l)?,
        Plot::Map(m) => render_map(&root, m)?,
    }
    root.present().map_err(err)?;
    Ok(())
}

fn render_lines<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, l: &LinePlot) -> Result<()> {
    let (x0, x1, y0, y1) = bounds(l.series.iter().flat_map(|s| s.points.iter().copied()))
        .ok_or_else(|| "nothing to plot".to_string())?;
    let ((x0, x1), (y0, y1)) = if l.equal_axes {
        let span = (x1 - x0).max(y1 - y0).max(1e-9) * 1.1;
        let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
        (
            (cx - span / 2.0, cx + span / 2.0),
            (cy - span / 2.0, cy + span / 2.0),
        )
    } else {
        (pad(x0, x1), pad(y0, y1))
    };
    let mut chart = ChartBuilder::on(root)
        .caption(&l.title, ("sans-serif", 22))
        .margin(20)
        .x_label_area_size(50)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc(&l.x_label)
        .y_desc(&l.y_label)
        .label_style(("sans-serif", 15))
        .draw()
        .map_err(err)?;
    // A series without a name continues the previous one's colour, with no legend entry.
    let mut style = 0;
    for (k, s) in l.series.iter().enumerate() {
        if k > 0 && !s.name.is_empty() {
            style += 1;
        }
        let colour = COLOURS[style % COLOURS.len()];
        let drawn = chart
            .draw_series(LineSeries::new(
                s.points.iter().copied(),
                colour.stroke_width(2),
            ))
            .map_err(err)?;
        if !s.name.is_empty() {
            drawn.label(s.name.clone()).legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(3))
            });
        }
        if s.mark_start {
            if let Some(&p) = s.points.first() {
                chart
                    .draw_series(std::iter::once(Circle::new(p, 4, colour.filled())))
                    .map_err(err)?;
            }
        }
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .label_font(("sans-serif", 15))
        .draw()
        .map_err(err)?;
    Ok(())
}

fn render_map<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, m: &ArrowMap) -> Result<()> {
    let (x0, x1, y0, y1) =
        bounds(m.arrows.iter().map(|a| (a.x, a.y))).ok_or_else(|| "nothing to plot".to_string())?;
    let xs = distinct(m.arrows.iter().map(|a| a.x));
    let ys = distinct(m.arrows.iter().map(|a| a.y));
    // Arrow length: half a grid cell.
    let cell_x = if xs.len() > 1 {
        (x1 - x0) / (xs.len() - 1) as f64
    } else {
        1.0
    };
    let cell_y = if ys.len() > 1 {
        (y1 - y0) / (ys.len() - 1) as f64
    } else {
        1.0
    };
    let (vmin, vmax) = m
        .arrows
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), a| {
            (lo.min(a.value), hi.max(a.value))
        });
    let (main, legend) = root.split_horizontally(880);
    let mut chart = ChartBuilder::on(&main)
        .caption(&m.title, ("sans-serif", 22))
        .margin(20)
        .x_label_area_size(50)
        .y_label_area_size(70)
        .build_cartesian_2d(
            (x0 - 0.6 * cell_x)..(x1 + 0.6 * cell_x),
            (y0 - 0.6 * cell_y)..(y1 + 0.6 * cell_y),
        )
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc(&m.x_label)
        .y_desc(&m.y_label)
        .label_style(("sans-serif", 15))
        .draw()
        .map_err(err)?;
    let colour = |v: f64| {
        let f = if vmax > vmin {
            (v - vmin) / (vmax - vmin)
        } else {
            0.5
        };
        ViridisRGB::get_color(f)
    };
    for a in &m.arrows {
        let c = colour(a.value);
        let (ex, ey) = (a.x + 0.45 * cell_x * a.dx, a.y + 0.45 * cell_y * a.dy);
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![(a.x, a.y), (ex, ey)],
                c.stroke_width(3),
            )))
            .map_err(err)?;
        chart
            .draw_series(std::iter::once(Circle::new((ex, ey), 3, c.filled())))
            .map_err(err)?;
        chart
            .draw_series(std::iter::once(Circle::new((a.x, a.y), 2, BLACK.filled())))
            .map_err(err)?;
    }
    // Colour bar.
    let (w, h) = legend.dim_in_pixel();
    let bar_top = 80i32;
    let bar_bottom = h as i32 - 80;
    for k in 0..100 {
        let f = k as f64 / 99.0;
        let y = bar_bottom - ((bar_bottom - bar_top) as f64 * f) as i32;
        legend
            .draw(&Rectangle::new(
                [(20, y - 3), (50, y + 3)],
                ViridisRGB::get_color(f).filled(),
            ))
            .map_err(err)?;
    }
    let style = ("sans-serif", 14).into_font();
    legend
        .draw_text(
            &format!("{vmax:.2}"),
            &style.color(&BLACK),
            (55, bar_top - 6),
        )
        .map_err(err)?;
    legend
        .draw_text(
            &format!("{vmin:.2}"),
            &style.color(&BLACK),
            (55, bar_bottom - 6),
        )
        .map_err(err)?;
    legend
        .draw_text(&m.value_label, &style.color(&BLACK), (5, bar_top - 40))
        .map_err(err)?;
    let _ = w;
    Ok(())
}

fn distinct(values: impl Iterator<Item = f64>) -> Vec<f64> {
    let mut v: Vec<f64> = values.collect();
    v.sort_by(f64::total_cmp);
    v.dedup_by(|a, b| (*a - *b).abs() < 1e-12);
    v
}

/// Most points a plotted line keeps: a path of 20,000 samples draws the same at this
/// resolution, and the SVG stays small.
pub const MAX_LINE_POINTS: usize = 2000;

/// Every `k`-th point of `points` (the last one kept), at most [`MAX_LINE_POINTS`].
pub fn decimate(points: &[(f64, f64)]) -> Vec<(f64, f64)> {
    if points.len() <= MAX_LINE_POINTS {
        return points.to_vec();
    }
    let k = points.len().div_ceil(MAX_LINE_POINTS - 1);
    let mut out: Vec<(f64, f64)> = points.iter().step_by(k).copied().collect();
    if let Some(&last) = points.last() {
        if out.last() != Some(&last) {
            out.push(last);
        }
    }
    out
}

/// Paths of the named bodies in the plane (like the paper's Figs. 12, 14, 16), mm: in
/// the ground frame, or with `frame` = Some(heading) in the gait frame at that heading
/// (the mean frame the summary's velocities are in), origin at the centre of mass's start.
pub fn paths(title: &str, tr: &Trajectory, bodies: &[&str], frame: Option<f64>) -> Plot {
    let origin = tr
        .path("COM")
        .and_then(|p| p.first().copied())
        .unwrap_or([0.0; 2]);
    let (s, c) = frame.unwrap_or(0.0).sin_cos();
    let place = |q: &[f64; 2]| -> (f64, f64) {
        match frame {
            None => (q[0] * 1e3, q[1] * 1e3),
            Some(_) => {
                let (x, y) = (q[0] - origin[0], q[1] - origin[1]);
                ((c * x + s * y) * 1e3, (-s * x + c * y) * 1e3)
            }
        }
    };
    let (x_label, y_label) = match frame {
        None => ("X_g (mm)", "Y_g (mm)"),
        Some(_) => (
            "x (mm), across the chains (mean gait frame)",
            "y (mm), along the chains",
        ),
    };
    Plot::Lines(LinePlot {
        title: title.to_string(),
        x_label: x_label.into(),
        y_label: y_label.into(),
        series: bodies
            .iter()
            .filter_map(|b| {
                tr.path(b).map(|p| {
                    let mm: Vec<(f64, f64)> = p.iter().map(place).collect();
                    Series {
                        name: b.to_string(),
                        points: decimate(&mm),
                        mark_start: true,
                    }
                })
            })
            .collect(),
        equal_axes: true,
    })
}
