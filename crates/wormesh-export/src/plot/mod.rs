//! Figures in PNG and SVG (plotters; DejaVu Sans embedded, so no system font is needed),
//! laid out for print: [`WIDTH_PX`] wide is one 85 mm column, every font at least
//! [`MIN_FONT_PT`] there; legends below the data, never on it; angles ticked in
//! multiples of π ([`Scale::Pi`]); lines thinned to what the resolution shows
//! ([`simplify`]).

pub mod ground;
mod layout;
pub mod simplify;
pub mod ticks;

use crate::ExportError;
pub use ground::GroundLayer;
pub use layout::{Layout, Rect};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::Once;
pub use ticks::{Scale, Ticks};
use wormesh_core::trajectory::Trajectory;

static FONT: Once = Once::new();

/// Registers the plots' font (DejaVu Sans) with plotters, once.
pub(crate) fn register_font() {
    FONT.call_once(|| {
        // The font is valid TTF data shipped by the dejavu crate.
        let _ = plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            dejavu::sans::regular(),
        );
    });
}

/// The figure's width, px: one 85 mm column of a journal page.
pub const WIDTH_PX: u32 = 720;
/// The printed width [`WIDTH_PX`] stands for, mm.
pub const PRINT_WIDTH_MM: f64 = 85.0;
/// The smallest font in a figure printed [`PRINT_WIDTH_MM`] wide, pt.
pub const MIN_FONT_PT: f64 = 8.0;

/// The fonts of a figure, pt at [`PRINT_WIDTH_MM`]: ticks and legend, axis labels,
/// title.
pub const FONT_PT: Fonts = Fonts {
    tick: 8.0,
    label: 8.5,
    title: 9.5,
};

/// Font sizes, pt.
#[derive(Debug, Clone, Copy)]
pub struct Fonts {
    /// Tick labels, the legend and notes.
    pub tick: f64,
    /// Axis labels.
    pub label: f64,
    /// The title (its first line; the rest at `label`).
    pub title: f64,
}

/// Pixels of a font of `pt` points when the figure is printed [`PRINT_WIDTH_MM`] wide.
pub fn font_px(pt: f64) -> f64 {
    (pt / 72.0 * 25.4 / PRINT_WIDTH_MM * WIDTH_PX as f64).ceil()
}

/// The line colours (tab10 without its grey, then its grey): a path per CM.
const COLOURS: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
    RGBColor(127, 127, 127),
];

/// How a [`Series`] is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Pen {
    /// The next colour of the palette.
    #[default]
    Auto,
    /// The previous series' colour and look (several lines of one kind; give it an empty
    /// name for no legend entry).
    Same,
    /// The centre of mass: black, thick.
    Com,
    /// A reference (a commanded path): dark grey, dashed.
    Reference,
    /// The robot's outline: thin grey.
    Outline,
    /// Values the paper gives: black crosses, no line.
    Paper,
}

/// A time mark on a path, optionally labelled.
#[derive(Debug, Clone, PartialEq)]
pub struct Tick {
    /// Where, in plot units.
    pub at: (f64, f64),
    /// Its label (the time), if any.
    pub label: Option<String>,
}

/// One line of a [`LinePlot`].
#[derive(Debug, Clone, Default)]
pub struct Series {
    /// Legend text; empty for no entry.
    pub name: String,
    /// Points in plot units.
    pub points: Vec<(f64, f64)>,
    /// How it is drawn.
    pub pen: Pen,
    /// Dashed.
    pub dashed: bool,
    /// A dot at every point (sampled values).
    pub markers: bool,
    /// A ring at the first point (start) and a square at the last (end).
    pub ends: bool,
    /// Time marks along it.
    pub ticks: Vec<Tick>,
}

impl Series {
    /// A line named `name` through `points`, in the next colour.
    pub fn line(name: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Self {
            name: name.into(),
            points,
            ..Self::default()
        }
    }

    /// The same with `pen`.
    pub fn pen(mut self, pen: Pen) -> Self {
        self.pen = pen;
        self
    }

    /// The same, dashed.
    pub fn dashed(mut self) -> Self {
        self.dashed = true;
        self
    }

    /// The same with a dot at every point.
    pub fn markers(mut self) -> Self {
        self.markers = true;
        self
    }

    /// The same with its start and end marked.
    pub fn ends(mut self) -> Self {
        self.ends = true;
        self
    }
}

/// An axis: its label (with the unit and, for positions, the frame) and its scale.
#[derive(Debug, Clone, Default)]
pub struct Axis {
    /// The label.
    pub label: String,
    /// Decimal or multiples of π.
    pub scale: Scale,
}

impl Axis {
    /// A decimal axis.
    pub fn linear(label: impl Into<String>) -> Self {
        Self {
            label: label.into(),
            scale: Scale::Linear,
        }
    }

    /// An angle axis (rad) ticked in multiples of π.
    pub fn pi(label: impl Into<String>) -> Self {
        Self {
            label: label.into(),
            scale: Scale::Pi,
        }
    }
}

/// What the start, end and time marks of a plot mean (legend text); empty: not shown.
#[derive(Debug, Clone, Default)]
pub struct Marks {
    /// The ring at a path's start (e.g. `start, t = 0 s`).
    pub start: String,
    /// The dot at its end.
    pub end: String,
    /// The time marks (e.g. `every cycle (4 s)`).
    pub tick: String,
}

/// Lines over x and y.
#[derive(Debug, Clone, Default)]
pub struct LinePlot {
    /// Caption: its first line in the paper's words.
    pub title: String,
    /// The caption's further lines (`\n` breaks them): source, formation, settings.
    pub subtitle: String,
    /// The horizontal axis.
    pub x: Axis,
    /// The vertical axis.
    pub y: Axis,
    /// The lines.
    pub series: Vec<Series>,
    /// Same scale on both axes (paths in the plane).
    pub equal_axes: bool,
    /// What the marks mean.
    pub marks: Marks,
    /// A line of text under the legend.
    pub note: String,
    /// The ground under the lines (a paths figure's terrain).
    pub ground: Option<Box<GroundLayer>>,
}

/// A cell of an [`ArrowMap`]: at (x, y), the direction (dx, dy) of motion (unit length, or
/// zero for none) and the coloured value (speed).
#[derive(Debug, Clone, Copy)]
pub struct Arrow {
    /// Position.
    pub x: f64,
    /// Position.
    pub y: f64,
    /// Direction, x component (length 1, or 0 for no motion).
    pub dx: f64,
    /// Direction, y component.
    pub dy: f64,
    /// The coloured value (speed).
    pub value: f64,
}

/// A heat map of a value over two parameters with the direction of motion as arrows in
/// its cells (the paper's Fig. 9f).
#[derive(Debug, Clone, Default)]
pub struct ArrowMap {
    /// Caption.
    pub title: String,
    /// Second caption line.
    pub subtitle: String,
    /// The first parameter.
    pub x: Axis,
    /// The second parameter.
    pub y: Axis,
    /// Label of the coloured value, with its unit.
    pub value_label: String,
    /// The cells, on a grid.
    pub arrows: Vec<Arrow>,
    /// What the arrows show (their frame).
    pub note: String,
}

/// Line plots stacked in panels under one caption (joint angles over motor angles).
#[derive(Debug, Clone, Default)]
pub struct Panels {
    /// Caption.
    pub title: String,
    /// Second caption line.
    pub subtitle: String,
    /// The panels, top to bottom; each one's title is its heading (`(a) joint angles`).
    pub panels: Vec<LinePlot>,
}

/// A plot to render.
#[derive(Debug, Clone)]
pub enum Plot {
    /// Lines.
    Lines(LinePlot),
    /// A heat map with arrows.
    Map(ArrowMap),
    /// Stacked line plots.
    Panels(Panels),
}

impl Plot {
    /// Its caption.
    pub fn title(&self) -> &str {
        match self {
            Self::Lines(l) => &l.title,
            Self::Map(m) => &m.title,
            Self::Panels(p) => &p.title,
        }
    }
}

/// Writes `stem.png` and `stem.svg`; returns their paths.
pub fn write(stem: &Path, plot: &Plot) -> std::result::Result<[PathBuf; 2], ExportError> {
    register_font();
    let png = stem.with_extension("png");
    let svg = stem.with_extension("svg");
    crate::create_parent(&png)?;
    let failed = |message: String| ExportError::Plot {
        title: plot.title().to_string(),
        message,
    };
    let layout = Layout::of(plot).map_err(failed)?;
    let size = (layout.width, layout.height);
    render(
        BitMapBackend::new(&png, size).into_drawing_area(),
        plot,
        &layout,
    )
    .map_err(failed)?;
    render(
        SVGBackend::new(&svg, size).into_drawing_area(),
        plot,
        &layout,
    )
    .map_err(failed)?;
    Ok([png, svg])
}

/// The SVG of `plot` as text (for size checks).
pub fn svg_text(plot: &Plot) -> std::result::Result<String, ExportError> {
    register_font();
    let failed = |message: String| ExportError::Plot {
        title: plot.title().to_string(),
        message,
    };
    let layout = Layout::of(plot).map_err(failed)?;
    let mut text = String::new();
    render(
        SVGBackend::with_string(&mut text, (layout.width, layout.height)).into_drawing_area(),
        plot,
        &layout,
    )
    .map_err(failed)?;
    Ok(text)
}

/// What the renderers return: the drawing backend's error as text.
type Result<T> = std::result::Result<T, String>;

fn err<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}

fn font(pt: f64) -> FontDesc<'static> {
    ("sans-serif", font_px(pt)).into_font()
}

const MAJOR_GRID: RGBColor = RGBColor(205, 205, 205);
const MINOR_GRID: RGBColor = RGBColor(240, 240, 240);
const GREY: RGBColor = RGBColor(90, 90, 90);
const OUTLINE: RGBColor = RGBColor(150, 150, 150);

fn render<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    plot: &Plot,
    layout: &Layout,
) -> Result<()> {
    root.fill(&WHITE).map_err(err)?;
    draw_caption(&root, layout)?;
    match plot {
        Plot::Lines(l) => draw_lines(&root, l, &layout.panels[0])?,
        Plot::Panels(p) => {
            for (l, frame) in p.panels.iter().zip(&layout.panels) {
                draw_lines(&root, l, frame)?;
            }
        }
        Plot::Map(m) => draw_map(&root, m, &layout.panels[0])?,
    }
    root.present().map_err(err)?;
    Ok(())
}

fn draw_caption<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, l: &Layout) -> Result<()> {
    for line in &l.caption {
        let style = font(line.pt)
            .color(&BLACK)
            .pos(plotters::style::text_anchor::Pos::new(
                plotters::style::text_anchor::HPos::Center,
                plotters::style::text_anchor::VPos::Top,
            ));
        root.draw_text(&line.text, &style, (l.width as i32 / 2, line.y))
            .map_err(err)?;
    }
    Ok(())
}

/// The colour and look of every series, in order.
fn pens(series: &[Series]) -> Vec<(RGBColor, u32)> {
    let mut out = Vec::with_capacity(series.len());
    let mut next = 0;
    let mut last = (COLOURS[0], 2);
    for s in series {
        let pen = match s.pen {
            Pen::Auto => {
                let c = COLOURS[next % COLOURS.len()];
                next += 1;
                (c, 2)
            }
            Pen::Same => last,
            Pen::Com => (BLACK, 3),
            Pen::Reference => (GREY, 2),
            Pen::Outline => (OUTLINE, 1),
            Pen::Paper => (BLACK, 2),
        };
        last = pen;
        out.push(pen);
    }
    out
}

/// A polyline in pixels, dashed or not.
fn stroke<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    px: &[(i32, i32)],
    style: ShapeStyle,
    dashed: bool,
) -> Result<()> {
    if !dashed {
        return area
            .draw(&PathElement::new(px.to_vec(), style))
            .map_err(err);
    }
    // Dashes of 9 px with gaps of 6, along the polyline's length.
    let (dash, gap) = (9.0, 6.0);
    let mut on = true;
    let mut left = dash;
    let mut current: Vec<(i32, i32)> = px.first().copied().into_iter().collect();
    for w in px.windows(2) {
        let (a, b) = (
            (w[0].0 as f64, w[0].1 as f64),
            (w[1].0 as f64, w[1].1 as f64),
        );
        let len = (b.0 - a.0).hypot(b.1 - a.1);
        let mut at = 0.0;
        while len - at > left {
            at += left;
            let p = (a.0 + (b.0 - a.0) * at / len, a.1 + (b.1 - a.1) * at / len);
            let p = (p.0.round() as i32, p.1.round() as i32);
            if on {
                current.push(p);
                area.draw(&PathElement::new(std::mem::take(&mut current), style))
                    .map_err(err)?;
            } else {
                current = vec![p];
            }
            on = !on;
            left = if on { dash } else { gap };
        }
        left -= len - at;
        if on {
            current.push(w[1]);
        }
    }
    if on && current.len() > 1 {
        area.draw(&PathElement::new(current, style)).map_err(err)?;
    }
    Ok(())
}

fn draw_lines<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    l: &LinePlot,
    f: &layout::Frame,
) -> Result<()> {
    let shown = match &l.ground {
        Some(g) => ground::draw_under(root, g, f)?,
        None => None,
    };
    draw_axes(root, f, &l.x.label, &l.y.label, true)?;
    if let Some(g) = &l.ground {
        // Every path point the labels should keep clear of, in pixels (one per 3 px
        // square: a long run has thousands per path).
        let mut avoid: Vec<(i32, i32)> = l
            .series
            .iter()
            .flat_map(|s| s.points.iter().copied())
            .filter(|p| p.0.is_finite() && p.1.is_finite())
            .map(|p| {
                let (x, y) = f.to_px(p);
                ((x / 3.0).round() as i32 * 3, (y / 3.0).round() as i32 * 3)
            })
            .collect();
        avoid.sort_unstable();
        avoid.dedup();
        ground::draw_labels(root, g, f, &avoid)?;
        if let (Some(range), Some(bar)) = (shown, &f.colour_bar) {
            ground::draw_bar(root, range, bar)?;
        }
    }
    if !f.heading.is_empty() {
        root.draw_text(
            &f.heading,
            &font(FONT_PT.label).color(&BLACK),
            (f.plot.x0, f.heading_y),
        )
        .map_err(err)?;
    }
    let pens = pens(&l.series);
    // Drawn inside the plotting rectangle only.
    let inner = root.clone().shrink(
        (f.plot.x0, f.plot.y0),
        (
            (f.plot.x1 - f.plot.x0) as u32,
            (f.plot.y1 - f.plot.y0) as u32,
        ),
    );
    let local = |p: (f64, f64)| {
        let (x, y) = f.to_px(p);
        (x - f.plot.x0 as f64, y - f.plot.y0 as f64)
    };
    let round = |p: (f64, f64)| (p.0.round() as i32, p.1.round() as i32);
    for (s, &(colour, width)) in l.series.iter().zip(&pens) {
        let px: Vec<(f64, f64)> = s
            .points
            .iter()
            .copied()
            .filter(|p| p.0.is_finite() && p.1.is_finite())
            .map(local)
            .collect();
        if s.pen == Pen::Paper {
            for &p in &px {
                draw_cross(&inner, round(p), 7, colour)?;
            }
            continue;
        }
        let kept: Vec<(i32, i32)> = simplify::keep(&px, simplify::TOLERANCE_PX)
            .into_iter()
            .map(|k| round(px[k]))
            .collect();
        let mut thinned = kept.clone();
        thinned.dedup();
        if thinned.len() > 1 {
            stroke(&inner, &thinned, colour.stroke_width(width), s.dashed)?;
        }
        if s.markers {
            for &p in &px {
                inner
                    .draw(&Circle::new(round(p), 4, colour.filled()))
                    .map_err(err)?;
            }
        }
    }
    // Ticks and ends over every line.
    for (s, &(colour, _)) in l.series.iter().zip(&pens) {
        for t in &s.ticks {
            let p = round(local(t.at));
            inner
                .draw(&Circle::new(p, 4, WHITE.filled()))
                .map_err(err)?;
            inner
                .draw(&Circle::new(p, 3, colour.filled()))
                .map_err(err)?;
            if let Some(text) = &t.label {
                inner
                    .draw_text(
                        text,
                        &font(FONT_PT.tick).color(&BLACK),
                        (p.0 + 6, p.1 - font_px(FONT_PT.tick) as i32 - 2),
                    )
                    .map_err(err)?;
            }
        }
        if s.ends {
            if let (Some(&a), Some(&b)) = (s.points.first(), s.points.last()) {
                let (a, b) = (round(local(a)), round(local(b)));
                // The ring over the square: a closed loop shows both.
                inner
                    .draw(&Rectangle::new(
                        [(b.0 - 5, b.1 - 5), (b.0 + 5, b.1 + 5)],
                        colour.filled(),
                    ))
                    .map_err(err)?;
                inner
                    .draw(&Circle::new(a, 8, WHITE.stroke_width(4)))
                    .map_err(err)?;
                inner
                    .draw(&Circle::new(a, 8, colour.stroke_width(2)))
                    .map_err(err)?;
            }
        }
    }
    draw_legend(root, f, l, &pens)?;
    Ok(())
}

fn draw_cross<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    p: (i32, i32),
    r: i32,
    colour: RGBColor,
) -> Result<()> {
    let style = colour.stroke_width(2);
    area.draw(&PathElement::new(
        vec![(p.0 - r, p.1 - r), (p.0 + r, p.1 + r)],
        style,
    ))
    .map_err(err)?;
    area.draw(&PathElement::new(
        vec![(p.0 - r, p.1 + r), (p.0 + r, p.1 - r)],
        style,
    ))
    .map_err(err)
}

/// The frame, ticks and axis labels of a panel, and its grid (major lines, lighter
/// minor ones) when `grid`.
fn draw_axes<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    f: &layout::Frame,
    x_label: &str,
    y_label: &str,
    grid: bool,
) -> Result<()> {
    let r = &f.plot;
    let tick_font = font(FONT_PT.tick);
    let tick_px = font_px(FONT_PT.tick) as i32;
    for (ticks, horizontal) in [(&f.xt, true), (&f.yt, false)] {
        let lines: &[(&Vec<f64>, RGBColor)] = if grid {
            &[(&ticks.minor, MINOR_GRID), (&ticks.major, MAJOR_GRID)]
        } else {
            &[]
        };
        for &(values, colour) in lines {
            for &v in values.iter() {
                let line = if horizontal {
                    let x = f.to_px((v, f.yr.0)).0.round() as i32;
                    if x < r.x0 || x > r.x1 {
                        continue;
                    }
                    vec![(x, r.y0), (x, r.y1)]
                } else {
                    let y = f.to_px((f.xr.0, v)).1.round() as i32;
                    if y < r.y0 || y > r.y1 {
                        continue;
                    }
                    vec![(r.x0, y), (r.x1, y)]
                };
                root.draw(&PathElement::new(line, colour.stroke_width(1)))
                    .map_err(err)?;
            }
        }
        for &v in &ticks.major {
            let text = ticks.label(v);
            if horizontal {
                let x = f.to_px((v, f.yr.0)).0.round() as i32;
                if x < r.x0 || x > r.x1 {
                    continue;
                }
                root.draw(&PathElement::new(
                    vec![(x, r.y1), (x, r.y1 + 5)],
                    BLACK.stroke_width(1),
                ))
                .map_err(err)?;
                let style = tick_font.color(&BLACK).pos(text_pos("center", "top"));
                root.draw_text(&text, &style, (x, r.y1 + 7)).map_err(err)?;
            } else {
                let y = f.to_px((f.xr.0, v)).1.round() as i32;
                if y < r.y0 || y > r.y1 {
                    continue;
                }
                root.draw(&PathElement::new(
                    vec![(r.x0 - 5, y), (r.x0, y)],
                    BLACK.stroke_width(1),
                ))
                .map_err(err)?;
                let style = tick_font.color(&BLACK).pos(text_pos("right", "center"));
                root.draw_text(&text, &style, (r.x0 - 8, y)).map_err(err)?;
            }
        }
    }
    root.draw(&Rectangle::new(
        [(r.x0, r.y0), (r.x1, r.y1)],
        BLACK.stroke_width(1),
    ))
    .map_err(err)?;
    let label_font = font(FONT_PT.label);
    let x_style = label_font.color(&BLACK).pos(text_pos("center", "top"));
    root.draw_text(x_label, &x_style, ((r.x0 + r.x1) / 2, r.y1 + 10 + tick_px))
        .map_err(err)?;
    let y_style = label_font
        .transform(FontTransform::Rotate270)
        .color(&BLACK)
        .pos(text_pos("center", "top"));
    root.draw_text(y_label, &y_style, (f.y_label_x, (r.y0 + r.y1) / 2))
        .map_err(err)?;
    Ok(())
}

fn text_pos(h: &str, v: &str) -> plotters::style::text_anchor::Pos {
    use plotters::style::text_anchor::{HPos, Pos, VPos};
    Pos::new(
        match h {
            "center" => HPos::Center,
            "right" => HPos::Right,
            _ => HPos::Left,
        },
        match v {
            "center" => VPos::Center,
            "top" => VPos::Top,
            _ => VPos::Bottom,
        },
    )
}

fn draw_legend<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    f: &layout::Frame,
    l: &LinePlot,
    pens: &[(RGBColor, u32)],
) -> Result<()> {
    let style = font(FONT_PT.tick).color(&BLACK);
    for item in &f.legend.items {
        let (x, y) = (item.x, item.y);
        let mid = y + item.h / 2;
        match item.glyph {
            layout::Glyph::Series(k) => {
                let s = &l.series[k];
                let (colour, width) = pens[k];
                if s.pen == Pen::Paper {
                    draw_cross(root, (x + 14, mid), 7, colour)?;
                } else {
                    stroke(
                        root,
                        &[(x, mid), (x + layout::GLYPH_W, mid)],
                        colour.stroke_width(width.max(2)),
                        s.dashed,
                    )?;
                    if s.markers {
                        root.draw(&Circle::new((x + 14, mid), 4, colour.filled()))
                            .map_err(err)?;
                    }
                }
            }
            layout::Glyph::Start => {
                root.draw(&Circle::new((x + 14, mid), 8, BLACK.stroke_width(2)))
                    .map_err(err)?;
            }
            layout::Glyph::End => {
                root.draw(&Rectangle::new(
                    [(x + 9, mid - 5), (x + 19, mid + 5)],
                    BLACK.filled(),
                ))
                .map_err(err)?;
            }
            layout::Glyph::Tick => {
                root.draw(&Circle::new((x + 14, mid), 3, BLACK.filled()))
                    .map_err(err)?;
            }
            layout::Glyph::Patch(k) => {
                let tint = ground::TINTS[k % ground::TINTS.len()];
                root.draw(&Rectangle::new(
                    [(x + 2, mid - 7), (x + 26, mid + 7)],
                    tint.mix(ground::TINT_ALPHA).filled(),
                ))
                .map_err(err)?;
                root.draw(&Rectangle::new(
                    [(x + 2, mid - 7), (x + 26, mid + 7)],
                    tint.mix(0.7).stroke_width(1),
                ))
                .map_err(err)?;
            }
            layout::Glyph::Uphill => {
                if let Some((u, _)) = l.ground.as_ref().and_then(|g| g.uphill.as_ref()) {
                    ground::draw_uphill_glyph(root, (x, mid), *u)?;
                }
            }
            layout::Glyph::None => {}
        }
        let tx = if matches!(item.glyph, layout::Glyph::None) {
            x
        } else {
            x + layout::GLYPH_W + 6
        };
        root.draw_text(
            &item.text,
            &style.pos(text_pos("left", "center")),
            (tx, mid),
        )
        .map_err(err)?;
    }
    Ok(())
}

/// A colour bar in `bar`: `shade` from 0 to 1 left to right for values `lo` to `hi`,
/// ticked below, `label` on its left.
fn draw_colour_bar<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    bar: &layout::Rect,
    (lo, hi): (f64, f64),
    shade: &dyn Fn(f64) -> RGBColor,
    label: &str,
) -> Result<()> {
    let steps = 120;
    let w = (bar.x1 - bar.x0) as f64;
    for k in 0..steps {
        let a = bar.x0 + (w * k as f64 / steps as f64).floor() as i32;
        let b = bar.x0 + (w * (k + 1) as f64 / steps as f64).ceil() as i32;
        root.draw(&Rectangle::new(
            [(a, bar.y0), (b, bar.y1)],
            shade((k as f64 + 0.5) / steps as f64).filled(),
        ))
        .map_err(err)?;
    }
    root.draw(&Rectangle::new(
        [(bar.x0, bar.y0), (bar.x1, bar.y1)],
        BLACK.stroke_width(1),
    ))
    .map_err(err)?;
    let t = Ticks::new(lo, hi, Scale::Linear);
    let style = font(FONT_PT.tick)
        .color(&BLACK)
        .pos(text_pos("center", "top"));
    for &v in &t.major {
        if v < lo - 1e-9 || v > hi + 1e-9 {
            continue;
        }
        let at = if hi > lo { (v - lo) / (hi - lo) } else { 0.5 };
        let x = bar.x0 + (w * at).round() as i32;
        root.draw(&PathElement::new(
            vec![(x, bar.y1), (x, bar.y1 + 5)],
            BLACK.stroke_width(1),
        ))
        .map_err(err)?;
        root.draw_text(&t.label(v), &style, (x, bar.y1 + 7))
            .map_err(err)?;
    }
    let text = font(FONT_PT.label)
        .color(&BLACK)
        .pos(text_pos("right", "center"));
    root.draw_text(label, &text, (bar.x0 - 10, (bar.y0 + bar.y1) / 2))
        .map_err(err)
}

fn draw_map<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    m: &ArrowMap,
    f: &layout::Frame,
) -> Result<()> {
    let (vmin, vmax) = value_range(m);
    let frac = |v: f64| {
        if vmax > vmin {
            ((v - vmin) / (vmax - vmin)).clamp(0.0, 1.0)
        } else {
            0.5
        }
    };
    // Cells first, then the axes' frame and ticks over them (no grid: the cells are it).
    let xs = layout::edges(&layout::distinct(m.arrows.iter().map(|a| a.x)));
    let ys = layout::edges(&layout::distinct(m.arrows.iter().map(|a| a.y)));
    let cell = |a: &Arrow| {
        let ix = xs.iter().position(|e| e.1 >= a.x - 1e-12).unwrap_or(0);
        let iy = ys.iter().position(|e| e.1 >= a.y - 1e-12).unwrap_or(0);
        let (x0, y0) = f.to_px((xs[ix].0, ys[iy].0));
        let (x1, y1) = f.to_px((xs[ix].1, ys[iy].1));
        (x0, y1, x1, y0)
    };
    for a in &m.arrows {
        let (x0, y0, x1, y1) = cell(a);
        root.draw(&Rectangle::new(
            [
                (x0.round() as i32, y0.round() as i32),
                (x1.round() as i32, y1.round() as i32),
            ],
            ViridisRGB::get_color(frac(a.value)).filled(),
        ))
        .map_err(err)?;
    }
    for a in &m.arrows {
        let (x0, y0, x1, y1) = cell(a);
        let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
        let half = 0.38 * (x1 - x0).abs().min((y1 - y0).abs());
        // Light arrows on the dark end of viridis, dark on the light end.
        let ink = if frac(a.value) < 0.55 { WHITE } else { BLACK };
        if a.dx == 0.0 && a.dy == 0.0 {
            root.draw(&Circle::new(
                (cx.round() as i32, cy.round() as i32),
                3,
                ink.filled(),
            ))
            .map_err(err)?;
            continue;
        }
        // Screen y grows downwards.
        let (ux, uy) = (a.dx, -a.dy);
        let tail = (cx - half * ux, cy - half * uy);
        let tip = (cx + half * ux, cy + half * uy);
        let head = (0.6 * half).max(6.0);
        let wing = |angle: f64| {
            let (s, c) = angle.sin_cos();
            let (bx, by) = (-ux, -uy);
            (
                (tip.0 + head * (c * bx - s * by)).round() as i32,
                (tip.1 + head * (s * bx + c * by)).round() as i32,
            )
        };
        let r = |p: (f64, f64)| (p.0.round() as i32, p.1.round() as i32);
        let style = ink.stroke_width(2);
        root.draw(&PathElement::new(vec![r(tail), r(tip)], style))
            .map_err(err)?;
        root.draw(&Polygon::new(
            vec![r(tip), wing(0.5), wing(-0.5)],
            ink.filled(),
        ))
        .map_err(err)?;
    }
    draw_axes(root, f, &m.x.label, &m.y.label, false)?;
    // The colour bar below, with its own ticks.
    if let Some(bar) = &f.colour_bar {
        draw_colour_bar(
            root,
            bar,
            (vmin, vmax),
            &|t| ViridisRGB::get_color(t),
            &m.value_label,
        )?;
    }
    let style = font(FONT_PT.tick).color(&BLACK);
    for item in &f.legend.items {
        root.draw_text(
            &item.text,
            &style.pos(text_pos("left", "center")),
            (item.x, item.y + item.h / 2),
        )
        .map_err(err)?;
    }
    Ok(())
}

/// The range of a map's values.
fn value_range(m: &ArrowMap) -> (f64, f64) {
    m.arrows
        .iter()
        .filter(|a| a.value.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), a| {
            (lo.min(a.value), hi.max(a.value))
        })
}

/// What a paths figure shows (like the paper's Figs. 12, 14, 16).
#[derive(Debug, Clone)]
pub struct PathsFigure<'a> {
    /// Caption, in the paper's words.
    pub title: String,
    /// Second caption line.
    pub subtitle: String,
    /// The run.
    pub trajectory: &'a Trajectory,
    /// The CMs whose paths are drawn (the COM's always is).
    pub bodies: Vec<String>,
    /// The mesh's links between CMs (names), drawn at the start and the end.
    pub links: Vec<(String, String)>,
    /// None: the ground frame; Some(heading): the gait frame at that heading (the mean
    /// frame the summary's velocities are in), origin at the centre of mass's start.
    pub frame: Option<f64>,
    /// The gait's period, s: a time mark on each path once a cycle.
    pub period: f64,
    /// The ground the run was on, drawn under the paths and named in the caption
    /// ([`ground`]); None: a white background.
    pub terrain: Option<&'a wormesh_sim::Terrain>,
}

/// Paths of the COM and the named CMs in the plane, mm, with time marks once a cycle,
/// start and end marked and the mesh drawn at both.
pub fn paths(fig: &PathsFigure) -> Plot {
    let tr = fig.trajectory;
    let origin = tr
        .path("COM")
        .and_then(|p| p.first().copied())
        .unwrap_or([0.0; 2]);
    let frame = fig.frame;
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
    let (x, y) = match frame {
        None => (
            Axis::linear("X_g (mm), ground frame"),
            Axis::linear("Y_g (mm), ground frame"),
        ),
        Some(_) => (
            Axis::linear("x (mm), across the chains (mean gait frame)"),
            Axis::linear("y (mm), along the chains"),
        ),
    };
    let (t0, t1) = (
        tr.t.first().copied().unwrap_or(0.0),
        tr.t.last().copied().unwrap_or(0.0),
    );
    // Rows at each whole cycle after the start.
    let marks: Vec<usize> = if fig.period > 0.0 {
        let mut rows = Vec::new();
        let mut k = 1;
        while t0 + k as f64 * fig.period <= t1 + 1e-9 {
            let t = t0 + k as f64 * fig.period;
            let row = tr.t.partition_point(|&v| v < t - 1e-9);
            if row < tr.len() {
                rows.push(row);
            }
            k += 1;
        }
        rows
    } else {
        Vec::new()
    };
    // Label the COM's marks, every one up to 8 cycles, else every 5th.
    let every = if marks.len() <= 8 { 1 } else { 5 };
    let index = |name: &str| tr.bodies.iter().position(|b| b == name);
    let mut series = Vec::new();
    for (k, (a, b)) in fig.links.iter().enumerate() {
        if let (Some(a), Some(b)) = (index(a), index(b)) {
            for (row, label) in [(0, "mesh at the start and the end"), (tr.len() - 1, "")] {
                if tr.is_empty() {
                    continue;
                }
                let r = tr.row(row);
                series.push(Series {
                    name: if k == 0 { label.into() } else { String::new() },
                    points: vec![place(&r[a]), place(&r[b])],
                    pen: Pen::Outline,
                    ..Series::default()
                });
            }
        }
    }
    let com = index("COM");
    let mut bodies: Vec<(usize, String)> = fig
        .bodies
        .iter()
        .filter_map(|b| index(b).map(|i| (i, b.clone())))
        .filter(|(i, _)| Some(*i) != com)
        .collect();
    if let Some(i) = com {
        bodies.push((i, "COM".into()));
    }
    for (i, name) in bodies {
        let is_com = Some(i) == com;
        let points: Vec<(f64, f64)> = (0..tr.len()).map(|k| place(&tr.row(k)[i])).collect();
        let ticks = marks
            .iter()
            .enumerate()
            .map(|(n, &row)| Tick {
                at: place(&tr.row(row)[i]),
                label: (is_com && (n + 1) % every == 0).then(|| {
                    format!(
                        "{} s",
                        ticks::tidy_numbers(&format!("{:.1}", tr.t[row] - t0))
                    )
                }),
            })
            .collect();
        series.push(Series {
            name: if is_com { "COM".into() } else { name },
            points,
            pen: if is_com { Pen::Com } else { Pen::Auto },
            ends: true,
            ticks,
            ..Series::default()
        });
    }
    let secs = |t: f64| ticks::tidy_numbers(&format!("{t:.1}"));
    let mut subtitle = fig.subtitle.clone();
    let ground = fig.terrain.map(|terrain| {
        subtitle = format!("{subtitle}\n{}", ground::terrain_line(terrain));
        // Plot units back to the ground frame, mm.
        let to_ground = match frame {
            None => [1.0, 0.0, 0.0, 0.0, 1.0, 0.0],
            Some(_) => [c, -s, origin[0] * 1e3, s, c, origin[1] * 1e3],
        };
        let mut lo = [f64::INFINITY; 2];
        let mut hi = [f64::NEG_INFINITY; 2];
        for k in 0..tr.len() {
            for q in tr.row(k) {
                for a in 0..2 {
                    lo[a] = lo[a].min(q[a] * 1e3);
                    hi[a] = hi[a].max(q[a] * 1e3);
                }
            }
        }
        if !(lo[0].is_finite() && hi[0].is_finite()) {
            (lo, hi) = ([0.0; 2], [0.0; 2]);
        }
        Box::new(ground::ground_layer(
            terrain,
            ([lo[0], hi[0]], [lo[1], hi[1]]),
            to_ground,
            frame.unwrap_or(0.0),
        ))
    });
    Plot::Lines(LinePlot {
        title: fig.title.clone(),
        subtitle,
        x,
        y,
        series,
        equal_axes: true,
        marks: Marks {
            start: format!("start, t = {} s", secs(0.0)),
            end: format!("end, t = {} s", secs(t1 - t0)),
            tick: if marks.is_empty() {
                String::new()
            } else {
                format!("every cycle ({} s)", secs(fig.period))
            },
        },
        note: String::new(),
        ground,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_font_is_at_least_8_pt_printed_85_mm_wide() {
        for pt in [FONT_PT.tick, FONT_PT.label, FONT_PT.title] {
            assert!(pt >= MIN_FONT_PT);
            // The pixels of the font, printed: 720 px over 85 mm.
            let printed_mm = font_px(pt) / WIDTH_PX as f64 * PRINT_WIDTH_MM;
            let printed_pt = printed_mm / 25.4 * 72.0;
            assert!(printed_pt >= MIN_FONT_PT - 1e-9, "{printed_pt} pt");
        }
        // 8 pt is 2.82 mm: 23.9 px of 720 over 85 mm, rounded up.
        assert_eq!(font_px(8.0), 24.0);
    }

    fn noisy_paths(n: usize, bodies: usize) -> Plot {
        let series = (0..bodies)
            .map(|b| {
                let points = (0..n)
                    .map(|k| {
                        let t = k as f64 / n as f64;
                        let jitter = ((k * 7919 + b * 31) % 17) as f64 / 17.0 - 0.5;
                        (
                            100.0 * b as f64 + 600.0 * t + 15.0 * (t * 120.0).sin(),
                            -500.0 * t + 10.0 * (t * 60.0).cos() + 0.05 * jitter,
                        )
                    })
                    .collect();
                Series::line(format!("M{b}"), points).ends()
            })
            .collect();
        Plot::Lines(LinePlot {
            title: "a long run".into(),
            x: Axis::linear("x (mm)"),
            y: Axis::linear("y (mm)"),
            series,
            equal_axes: true,
            ..LinePlot::default()
        })
    }

    #[test]
    fn a_long_run_makes_a_small_svg() {
        // Six paths of 30,000 samples (a firmware-drive run) were over 1 MB as 2000
        // points each; thinned to half a pixel they stay under 150 kB.
        let svg = svg_text(&noisy_paths(30_000, 6)).unwrap();
        assert!(svg.len() < 150_000, "{} bytes", svg.len());
    }

    #[test]
    fn tick_labels_are_drawn_as_text() {
        let plot = Plot::Lines(LinePlot {
            title: "beta".into(),
            x: Axis::pi("beta (rad)"),
            y: Axis::linear("v (mm/s)"),
            series: vec![Series::line(
                "v",
                vec![
                    (0.0, 0.0),
                    (std::f64::consts::PI, 10.0),
                    (std::f64::consts::TAU, 0.0),
                ],
            )
            .markers()],
            ..LinePlot::default()
        });
        let svg = svg_text(&plot).unwrap();
        for label in ["π/2", "3π/2", "2π"] {
            assert!(svg.contains(label), "{label} missing");
        }
        assert!(!svg.contains("10.0<"), "needless decimals");
    }
}
