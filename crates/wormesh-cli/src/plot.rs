//! Plots (plotters, with the DejaVu Sans font embedded so no system font is needed).

use anyhow::{anyhow, Result};
use plotters::prelude::*;
use std::path::Path;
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

const COLOURS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(23, 23, 23),
];

/// Ground-plane paths of the named bodies (like the paper's Figs. 12, 14, 16), mm, equal
/// axes, start marked with a dot; written as PNG.
pub fn paths_png(path: &Path, title: &str, tr: &Trajectory, bodies: &[&str]) -> Result<()> {
    register_font();
    let paths: Vec<(&str, Vec<(f64, f64)>)> = bodies
        .iter()
        .filter_map(|b| {
            tr.path(b)
                .map(|p| (*b, p.iter().map(|q| (q[0] * 1e3, q[1] * 1e3)).collect()))
        })
        .collect();
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for (_, p) in &paths {
        for &(x, y) in p {
            x0 = x0.min(x);
            x1 = x1.max(x);
            y0 = y0.min(y);
            y1 = y1.max(y);
        }
    }
    if paths.is_empty() || !x0.is_finite() {
        return Err(anyhow!("nothing to plot in {}", path.display()));
    }
    // Equal scales: a square window around the data with a margin.
    let span = (x1 - x0).max(y1 - y0).max(1.0) * 1.1;
    let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
    let root = BitMapBackend::new(path, (900, 900)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| anyhow!("plot: {e}"))?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 22))
        .margin(20)
        .x_label_area_size(50)
        .y_label_area_size(70)
        .build_cartesian_2d(
            cx - span / 2.0..cx + span / 2.0,
            cy - span / 2.0..cy + span / 2.0,
        )
        .map_err(|e| anyhow!("plot: {e}"))?;
    chart
        .configure_mesh()
        .x_desc("X_g (mm)")
        .y_desc("Y_g (mm)")
        .label_style(("sans-serif", 15))
        .draw()
        .map_err(|e| anyhow!("plot: {e}"))?;
    for (k, (name, p)) in paths.iter().enumerate() {
        let colour = COLOURS[k % COLOURS.len()];
        chart
            .draw_series(LineSeries::new(p.iter().copied(), colour.stroke_width(2)))
            .map_err(|e| anyhow!("plot: {e}"))?
            .label(*name)
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(3))
            });
        if let Some(&start) = p.first() {
            chart
                .draw_series(std::iter::once(Circle::new(start, 4, colour.filled())))
                .map_err(|e| anyhow!("plot: {e}"))?;
        }
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .label_font(("sans-serif", 16))
        .draw()
        .map_err(|e| anyhow!("plot: {e}"))?;
    root.present()
        .map_err(|e| anyhow!("plot {}: {e}", path.display()))?;
    Ok(())
}
