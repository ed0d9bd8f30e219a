//! Writing results: trajectories as CSV in millimetres, and the JSON keys every
//! summary shares.

use anyhow::{Context, Result};
use serde_json::{json, Map, Value};
use std::path::Path;
use wormesh_core::trajectory::Trajectory;
use wormesh_core::{Formation, Gait};

/// Metres to millimetres (and -0 to 0, so that JSON shows 0).
pub fn mm(v: f64) -> f64 {
    v * 1e3 + 0.0
}

/// The motion of a gait in the gait frame, as every summary reports it.
pub struct Motion {
    /// v_x, v_y in the gait frame, m/s.
    pub v: [f64; 2],
    /// Heading rate, rad/s.
    pub omega: f64,
    /// Heading change per cycle, rad.
    pub heading_per_cycle: f64,
    /// Turning radius, m (None when straight).
    pub turning_radius: Option<f64>,
    /// Cycles.
    pub cycles: f64,
    /// Period, s.
    pub period: f64,
}

/// The keys shared by `predict --json` and `simulate --json`.
pub fn motion_json(formation: &Formation, gait: &Gait, m: &Motion) -> Map<String, Value> {
    let [vx, vy] = m.v;
    let v = json!({
        "gait": gait.name,
        "formation": formation.name,
        "active": format!("{:?}", gait.active).to_lowercase(),
        "mechanism": gait.mechanism.name(),
        "v_x_mm_s": mm(vx),
        "v_y_mm_s": mm(vy),
        "speed_mm_s": mm(vx.hypot(vy)),
        "direction_deg": (vy + 0.0).atan2(vx + 0.0).to_degrees(),
        "omega_deg_s": m.omega.to_degrees() + 0.0,
        "heading_deg_per_cycle": m.heading_per_cycle.to_degrees() + 0.0,
        "turning_radius_mm": m.turning_radius.map(mm),
        "cycles": m.cycles,
        "period_s": m.period,
    });
    match v {
        Value::Object(map) => map,
        _ => Map::new(),
    }
}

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
