//! Writing results: trajectories as CSV in millimetres.

use anyhow::{Context, Result};
use std::path::Path;
use wormesh_core::trajectory::Trajectory;

/// Writes a trajectory as CSV: `t_s, heading_deg`, then `<body>_x_mm, <body>_y_mm`.
pub fn write_trajectory_csv(path: &Path, tr: &Trajectory) -> Result<()> {
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    let mut w =
        csv::Writer::from_path(path).with_context(|| format!("writing {}", path.display()))?;
    let mut header = vec!["t_s".to_string(), "heading_deg".to_string()];
    for b in &tr.bodies {
        header.push(format!("{b}_x_mm"));
        header.push(format!("{b}_y_mm"));
    }
    w.write_record(&header)?;
    let mut record = Vec::with_capacity(header.len());
    for k in 0..tr.len() {
        record.clear();
        record.push(format!("{:.6}", tr.t[k]));
        record.push(format!("{:.6}", tr.heading[k].to_degrees()));
        for p in tr.row(k) {
            record.push(format!("{:.6}", p[0] * 1e3));
            record.push(format!("{:.6}", p[1] * 1e3));
        }
        w.write_record(&record)?;
    }
    w.flush()?;
    Ok(())
}
