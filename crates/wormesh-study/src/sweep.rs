//! Parameter sweeps: a grid of gaits through one source, in parallel, one CSV row per
//! gait, and a Fig. 9f-style map (direction of motion as arrows, speed as colour). A
//! rerun into the same folder keeps the finished rows and runs the rest.
//!
//! ```
//! use wormesh_study::progress::{Cancel, Silent};
//! use wormesh_study::sweep::{parse_param, sweep, Sweep};
//! use wormesh_study::Source;
//!
//! let out = std::env::temp_dir().join(format!("wormesh-doc-sweep-{}", std::process::id()));
//! let job = Sweep {
//!     params: vec![parse_param("beta=0.5pi..1.5pi:3").unwrap()],
//!     fixed: vec![],
//!     gait: "fig9a".into(),
//!     formation: wormesh_core::Formation::imc(),
//!     source: Source::Kinematics,
//!     cycles: 2.0,
//!     out: out.clone(),
//! };
//! let done = sweep(&job, &Silent, &Cancel::new()).unwrap();
//! assert_eq!(done.rows.len(), 3);
//! // beta = pi: no motion along the chains (C2).
//! assert_eq!(done.value(1, "v_y_mm_s"), Some(0.0));
//! # std::fs::remove_dir_all(&out).unwrap();
//! ```

use crate::error::{Context, StudyError};
use crate::inputs;
use crate::progress::{Cancel, Progress};
use crate::source::{run, Source};
use rayon::prelude::*;
use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::Mutex;
use wormesh_core::angle::parse_angle;
use wormesh_core::kinematics::NoSlip;
use wormesh_core::{Formation, Gait, GaitSpec};
use wormesh_export::mm;
use wormesh_export::plot::{self, Arrow, ArrowMap, LinePlot, Plot, Series};
use wormesh_sim::TerrainSpec;

/// Most steps of one swept parameter.
pub const MAX_STEPS: usize = 10_000;

/// One swept parameter: `NAME=FROM..TO:STEPS`.
#[derive(Debug, Clone, PartialEq)]
pub struct Param {
    /// A `--set` name, or `friction`.
    pub name: String,
    /// The values, rad (or the friction coefficient).
    pub values: Vec<f64>,
    /// The values as written into the gait spec and the CSV.
    pub text: Vec<String>,
}

/// Parses `NAME=FROM..TO:STEPS` (e.g. `beta=0..2pi:37`).
pub fn parse_param(s: &str) -> Result<Param, StudyError> {
    let bad = || {
        StudyError::Invalid(format!(
            "`--param {s}` is not NAME=FROM..TO:STEPS (e.g. beta=0..2pi:37)"
        ))
    };
    let (name, range) = s.split_once('=').ok_or_else(bad)?;
    let (span, steps) = range.rsplit_once(':').ok_or_else(bad)?;
    let (from, to) = span.split_once("..").ok_or_else(bad)?;
    let steps: usize = steps.trim().parse().map_err(|_| {
        StudyError::Invalid(format!(
            "`--param {s}`: STEPS = {steps:?} is not a whole number"
        ))
    })?;
    if !(1..=MAX_STEPS).contains(&steps) {
        return Err(StudyError::out_of_range(
            &format!("--param {s}: STEPS"),
            steps,
            &format!("1..={MAX_STEPS}"),
        ));
    }
    let field = format!("--param {}", name.trim());
    let (a, b) = (parse_angle(&field, from)?, parse_angle(&field, to)?);
    let values: Vec<f64> = (0..steps)
        .map(|k| {
            if steps == 1 {
                a
            } else {
                a + (b - a) * k as f64 / (steps - 1) as f64
            }
        })
        .collect();
    Ok(Param {
        name: name.trim().to_string(),
        text: values.iter().map(|v| format!("{v:.12}")).collect(),
        values,
    })
}

/// A sweep to run.
#[derive(Debug, Clone)]
pub struct Sweep {
    /// The swept parameters (the grid is row-major in their order).
    pub params: Vec<Param>,
    /// Fixed values for every gait: `NAME=VALUE` as `--set`, or `friction=MU`.
    pub fixed: Vec<String>,
    /// The base gait: a preset or a gait TOML file.
    pub gait: String,
    /// The formation.
    pub formation: Formation,
    /// The source of motion.
    pub source: Source,
    /// Wave cycles per gait (the first left out of the averages when there are more).
    pub cycles: f64,
    /// Output folder: sweep.csv and map.png / map.svg.
    pub out: PathBuf,
}

/// The result columns after the parameters.
const COLUMNS: [&str; 10] = [
    "v_x_mm_s",
    "v_y_mm_s",
    "speed_mm_s",
    "direction_deg",
    "heading_deg_per_cycle",
    "turning_radius_mm",
    "first_ends_mm_per_cycle",
    "last_ends_mm_per_cycle",
    "slip",
    "status",
];

/// A finished (or interrupted) sweep.
#[derive(Debug, Clone)]
pub struct SweepResult {
    /// The CSV header.
    pub header: Vec<String>,
    /// The rows by grid index.
    pub rows: BTreeMap<usize, Vec<String>>,
    /// Gaits on the grid.
    pub total: usize,
    /// Rows kept from an earlier run.
    pub done_before: usize,
    /// Rows whose run failed.
    pub failed: usize,
    /// Whether it was interrupted before every row was done.
    pub interrupted: bool,
    /// The CSV file.
    pub csv: PathBuf,
    /// The map's file stem (`.png`, `.svg`), None when nothing was drawn.
    pub plot: Option<PathBuf>,
}

impl SweepResult {
    /// The number in column `col` of the row at grid index `n`.
    pub fn value(&self, n: usize, col: &str) -> Option<f64> {
        let k = self.header.iter().position(|h| h == col)?;
        self.rows.get(&n)?.get(k)?.parse().ok()
    }
}

/// Runs `job`, keeping the finished rows of an earlier run of the same grid in its
/// folder; Ctrl-C (`cancel`) keeps the rows finished so far.
pub fn sweep(
    job: &Sweep,
    progress: &dyn Progress,
    cancel: &Cancel,
) -> Result<SweepResult, StudyError> {
    let params = &job.params;
    let sets: Vec<String> = job
        .fixed
        .iter()
        .filter(|f| !f.starts_with("friction="))
        .cloned()
        .collect();
    let base = inputs::gait_spec(&job.gait, &sets)?;
    let mut friction = None;
    for f in job.fixed.iter().filter_map(|f| f.strip_prefix("friction=")) {
        friction =
            Some(f.parse::<f64>().map_err(|_| {
                StudyError::Invalid(format!("`--fixed friction={f}` is not a number"))
            })?);
    }
    let total: usize = params.iter().map(|p| p.values.len()).product();
    let point = |mut index: usize| -> Vec<usize> {
        let mut idx = vec![0; params.len()];
        for (k, p) in params.iter().enumerate().rev() {
            idx[k] = index % p.values.len();
            index /= p.values.len();
        }
        idx
    };
    // Every gait of the grid must be valid before anything runs.
    let mut jobs = Vec::with_capacity(total);
    for n in 0..total {
        let idx = point(n);
        let mut spec: GaitSpec = base.clone();
        let mut mu = friction;
        for (p, &i) in params.iter().zip(&idx) {
            if p.name == "friction" {
                mu = Some(p.values[i]);
            } else {
                spec.set(&format!("{}={}", p.name, p.text[i]))?;
            }
        }
        let gait = Gait::resolve(&spec, &job.formation).context(|| {
            let at: Vec<String> = params
                .iter()
                .zip(&idx)
                .map(|(p, &i)| format!("{}={}", p.name, p.text[i]))
                .collect();
            format!("sweep point {}", at.join(", "))
        })?;
        let terrain = TerrainSpec {
            friction: mu,
            ..TerrainSpec::default()
        }
        .build()?;
        jobs.push((n, idx, gait, terrain));
    }
    let csv_path = job.out.join("sweep.csv");
    let mut header: Vec<String> = vec!["index".into()];
    header.extend(params.iter().map(|p| p.name.clone()));
    header.extend(COLUMNS.iter().map(|c| c.to_string()));
    // Rows of an earlier run of the same sweep are kept and skipped.
    let mut done: BTreeMap<usize, Vec<String>> = BTreeMap::new();
    let csv_error = |e: csv::Error| StudyError::Invalid(format!("{}: {e}", csv_path.display()));
    if csv_path.is_file() {
        let mut r = csv::Reader::from_path(&csv_path).map_err(csv_error)?;
        let old: Vec<String> = r
            .headers()
            .map_err(csv_error)?
            .iter()
            .map(String::from)
            .collect();
        if old == header {
            for rec in r.records() {
                let row: Vec<String> = rec.map_err(csv_error)?.iter().map(String::from).collect();
                if let Some(i) = row.first().and_then(|s| s.parse::<usize>().ok()) {
                    if i >= total {
                        continue;
                    }
                    let idx = point(i);
                    let same = params
                        .iter()
                        .zip(&idx)
                        .enumerate()
                        .all(|(k, (p, &j))| row.get(k + 1) == Some(&p.text[j]));
                    if same && row.last().is_some_and(|s| s == "ok") {
                        done.insert(i, row);
                    }
                }
            }
        }
    }
    let done_before = done.len();
    let todo: Vec<_> = jobs.iter().filter(|j| !done.contains_key(&j.0)).collect();
    let write_all = |rows: &BTreeMap<usize, Vec<String>>| -> Result<(), StudyError> {
        wormesh_export::create_parent(&csv_path)?;
        let mut w = csv::Writer::from_path(&csv_path).map_err(csv_error)?;
        w.write_record(&header).map_err(csv_error)?;
        for row in rows.values() {
            w.write_record(row).map_err(csv_error)?;
        }
        w.flush()
            .map_err(|e| StudyError::Invalid(format!("{}: {e}", csv_path.display())))
    };
    write_all(&done)?;
    let writer = Mutex::new(
        csv::WriterBuilder::new().from_writer(
            std::fs::OpenOptions::new()
                .append(true)
                .open(&csv_path)
                .map_err(|e| StudyError::Invalid(format!("{}: {e}", csv_path.display())))?,
        ),
    );
    let rows = Mutex::new(done);
    progress.start("sweep", todo.len() as u64);
    let skip = if job.cycles >= 2.0 { 1 } else { 0 };
    let results: Vec<Result<(), StudyError>> = todo
        .par_iter()
        .map(|(n, idx, gait, terrain)| {
            if cancel.is_cancelled() {
                return Ok(());
            }
            let mut row: Vec<String> = vec![n.to_string()];
            row.extend(params.iter().zip(idx).map(|(p, &i)| p.text[i].clone()));
            match run(
                &job.formation,
                gait,
                terrain,
                &job.source,
                &NoSlip,
                job.cycles,
                skip,
            ) {
                Ok(o) => {
                    for v in [
                        mm(o.v[0]),
                        mm(o.v[1]),
                        mm(o.speed()),
                        o.direction_deg(),
                        o.heading_per_cycle.to_degrees() + 0.0,
                    ] {
                        row.push(format!("{v:.6}"));
                    }
                    row.push(
                        o.turning_radius
                            .map(|r| format!("{:.3}", mm(r)))
                            .unwrap_or_default(),
                    );
                    row.push(format!("{:.6}", mm(o.ends[0])));
                    row.push(format!("{:.6}", mm(o.ends[1])));
                    row.push(o.slip.map(|s| format!("{s:.6}")).unwrap_or_default());
                    row.push("ok".into());
                }
                Err(e) => {
                    row.extend(std::iter::repeat_n(String::new(), COLUMNS.len() - 1));
                    row.push(format!("failed: {e}").replace(',', ";"));
                }
            }
            {
                let mut w = writer
                    .lock()
                    .map_err(|_| StudyError::Invalid("CSV writer poisoned".into()))?;
                w.write_record(&row).map_err(csv_error)?;
                w.flush()
                    .map_err(|e| StudyError::Invalid(format!("{}: {e}", csv_path.display())))?;
            }
            rows.lock()
                .map_err(|_| StudyError::Invalid("rows poisoned".into()))?
                .insert(*n, row);
            progress.advance(1);
            Ok(())
        })
        .collect();
    progress.finish();
    results.into_iter().collect::<Result<(), _>>()?;
    let rows = rows
        .into_inner()
        .map_err(|_| StudyError::Invalid("rows poisoned".into()))?;
    // Rewrite in grid order so that the file does not depend on the threads' timing.
    write_all(&rows)?;
    let interrupted = cancel.is_cancelled() && rows.len() < total;
    let failed = rows
        .values()
        .filter(|r| r.last().is_none_or(|s| s != "ok"))
        .count();
    let mut result = SweepResult {
        header,
        rows,
        total,
        done_before,
        failed,
        interrupted,
        csv: csv_path,
        plot: None,
    };
    if !result.rows.is_empty() {
        let stem = job.out.join("map");
        plot::write(&stem, &map(job, &base, &result, &point))?;
        result.plot = Some(stem);
    }
    Ok(result)
}

/// The map of a two-parameter sweep (arrows), or the velocities along a one-parameter one.
fn map(job: &Sweep, base: &GaitSpec, r: &SweepResult, point: &dyn Fn(usize) -> Vec<usize>) -> Plot {
    let params = &job.params;
    let name = base.name.clone().unwrap_or_else(|| "gait".into());
    if params.len() >= 2 {
        let arrows = r
            .rows
            .keys()
            .filter_map(|&n| {
                let idx = point(n);
                let (vx, vy, speed) = (
                    r.value(n, "v_x_mm_s")?,
                    r.value(n, "v_y_mm_s")?,
                    r.value(n, "speed_mm_s")?,
                );
                let len = vx.hypot(vy);
                let (dx, dy) = if len > 0.0 {
                    (vx / len, vy / len)
                } else {
                    (0.0, 0.0)
                };
                Some(Arrow {
                    x: params[0].values[idx[0]],
                    y: params[1].values[idx[1]],
                    dx,
                    dy,
                    value: speed,
                })
            })
            .collect();
        Plot::Map(ArrowMap {
            title: format!(
                "{name} sweep, {}: direction (gait frame) and speed",
                job.source.label()
            ),
            x_label: axis_label(&params[0].name),
            y_label: axis_label(&params[1].name),
            value_label: "speed (mm/s)".into(),
            arrows,
        })
    } else {
        let series = ["v_x_mm_s", "v_y_mm_s"]
            .iter()
            .map(|col| Series {
                name: col.replace("_mm_s", ""),
                points: r
                    .rows
                    .keys()
                    .filter_map(|&n| Some((params[0].values[point(n)[0]], r.value(n, col)?)))
                    .collect(),
                mark_start: false,
            })
            .collect();
        Plot::Lines(LinePlot {
            title: format!("{name} sweep ({})", job.source.label()),
            x_label: axis_label(&params[0].name),
            y_label: "velocity (mm/s)".into(),
            series,
            equal_axes: false,
        })
    }
}

fn axis_label(name: &str) -> String {
    match name {
        "w" => "w (rad/s)".into(),
        "friction" => "friction coefficient".into(),
        other => format!("{other} (rad)"),
    }
}
