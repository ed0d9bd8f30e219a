//! `wormesh sweep`: a grid of gaits through one engine, in parallel, one CSV row per gait,
//! and a Fig. 9f-style map (direction of motion as arrows, speed as colour).

use crate::input::{load_formation, GaitArgs};
use crate::output::mm;
use crate::plot::{self, Arrow, ArrowMap, LinePlot, Plot, Series};
use crate::runner::{run, Source};
use anyhow::{bail, Context, Result};
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use wormesh_core::angle::parse_angle;
use wormesh_core::kinematics::NoSlip;
use wormesh_core::{Gait, GaitSpec};
use wormesh_sim::TerrainSpec;

/// Options of `wormesh sweep`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// A swept parameter: NAME=FROM..TO:STEPS (e.g. beta=0..2pi:37, A_h=0..pi/30:16).
    /// Names: every `--set` name (beta, sigma, A_v, A_h, A_h1, A_h2, w, Delta, ...) and
    /// `friction`.
    #[arg(long = "param", value_name = "NAME=FROM..TO:STEPS", required = true)]
    pub params: Vec<String>,
    /// A fixed value for every gait: NAME=VALUE (as `--set`).
    #[arg(long = "fixed", value_name = "NAME=VALUE")]
    pub fixed: Vec<String>,
    /// The base gait: a preset or a TOML file.
    #[arg(long, short = 'g', default_value = "fig9a")]
    pub gait: String,
    /// A formation: `imc` (default), `wormesh2-prototype` or a TOML file.
    #[arg(long, short = 'f')]
    pub formation: Option<String>,
    /// `shape` (quasi-static), `shape-inertial`, `rapier`, `rapier-firmware` or
    /// `kinematics`.
    #[arg(long, default_value = "shape")]
    pub engine: String,
    /// Wave cycles per gait (the first left out of the averages when there are more).
    #[arg(long, default_value_t = 5.0)]
    pub cycles: f64,
    /// Output directory: sweep.csv and map.png / map.svg.
    #[arg(long, default_value = "out/sweep")]
    pub out: PathBuf,
}

/// One swept parameter.
#[derive(Debug, Clone)]
struct Param {
    name: String,
    text: Vec<String>,
    values: Vec<f64>,
}

fn parse_param(s: &str) -> Result<Param> {
    let bad = || anyhow::anyhow!("`--param {s}` is not NAME=FROM..TO:STEPS (e.g. beta=0..2pi:37)");
    let (name, range) = s.split_once('=').ok_or_else(bad)?;
    let (span, steps) = range.rsplit_once(':').ok_or_else(bad)?;
    let (from, to) = span.split_once("..").ok_or_else(bad)?;
    let steps: usize = steps
        .trim()
        .parse()
        .map_err(|_| anyhow::anyhow!("`--param {s}`: STEPS = {steps:?} is not a whole number"))?;
    if !(1..=10_000).contains(&steps) {
        bail!("`--param {s}`: STEPS = {steps} is out of range: allowed 1..=10000");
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

/// Runs `wormesh sweep`.
pub fn run_sweep(args: &Args) -> Result<()> {
    let start = std::time::Instant::now();
    let params: Vec<Param> = args
        .params
        .iter()
        .map(|p| parse_param(p))
        .collect::<Result<_>>()?;
    let source = Source::parse(&args.engine)?;
    let formation = load_formation(args.formation.as_deref())?;
    let base = GaitArgs {
        gait: args.gait.clone(),
        formation: None,
        set: args
            .fixed
            .iter()
            .filter(|f| !f.starts_with("friction="))
            .cloned()
            .collect(),
    }
    .spec()?;
    let mut friction = None;
    for f in args
        .fixed
        .iter()
        .filter_map(|f| f.strip_prefix("friction="))
    {
        friction = Some(
            f.parse::<f64>()
                .with_context(|| format!("`--fixed friction={f}` is not a number"))?,
        );
    }
    // The grid, row-major in the order the parameters were given.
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
        let gait = Gait::resolve(&spec, &formation).with_context(|| {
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
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    let csv_path = args.out.join("sweep.csv");
    let mut header: Vec<String> = vec!["index".into()];
    header.extend(params.iter().map(|p| p.name.clone()));
    for h in [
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
    ] {
        header.push(h.into());
    }
    // Rows of an earlier run of the same sweep are kept and skipped.
    let mut done: BTreeMap<usize, Vec<String>> = BTreeMap::new();
    if csv_path.is_file() {
        let mut r = csv::Reader::from_path(&csv_path)?;
        let old: Vec<String> = r.headers()?.iter().map(String::from).collect();
        if old == header {
            for rec in r.records() {
                let rec = rec?;
                let row: Vec<String> = rec.iter().map(String::from).collect();
                if let Some(i) = row.first().and_then(|s| s.parse::<usize>().ok()) {
                    let idx = point(i);
                    let same = params
                        .iter()
                        .zip(&idx)
                        .enumerate()
                        .all(|(k, (p, &j))| row.get(k + 1) == Some(&p.text[j]));
                    if i < total && same && row.last().map(|s| s == "ok").unwrap_or(false) {
                        done.insert(i, row);
                    }
                }
            }
        }
    }
    let todo: Vec<_> = jobs.iter().filter(|j| !done.contains_key(&j.0)).collect();
    eprintln!(
        "sweep: {total} gaits ({} done before, {} to run) with the {} on {} threads",
        done.len(),
        todo.len(),
        source.label(),
        rayon::current_num_threads()
    );
    let writer = {
        let mut w = csv::Writer::from_path(&csv_path)?;
        w.write_record(&header)?;
        for row in done.values() {
            w.write_record(row)?;
        }
        w.flush()?;
        Mutex::new(w)
    };
    let rows = Mutex::new(done);
    let stop = Arc::new(AtomicBool::new(false));
    {
        let stop = stop.clone();
        let _ = ctrlc::set_handler(move || stop.store(true, Ordering::SeqCst));
    }
    let bar = ProgressBar::new(todo.len() as u64);
    bar.set_style(
        ProgressStyle::with_template("sweep {bar:40} {pos}/{len} gaits ({eta} left)")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let skip = if args.cycles >= 2.0 { 1 } else { 0 };
    let results: Vec<Result<()>> = todo
        .par_iter()
        .map(|(n, idx, gait, terrain)| {
            if stop.load(Ordering::SeqCst) {
                return Ok(());
            }
            let mut row: Vec<String> = vec![n.to_string()];
            row.extend(params.iter().zip(idx).map(|(p, &i)| p.text[i].clone()));
            match run(
                &formation,
                gait,
                terrain.as_ref(),
                source,
                &NoSlip,
                args.cycles,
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
                    row.extend(std::iter::repeat_n(String::new(), 9));
                    row.push(format!("failed: {e}").replace(',', ";"));
                }
            }
            {
                let mut w = writer
                    .lock()
                    .map_err(|_| anyhow::anyhow!("CSV writer poisoned"))?;
                w.write_record(&row)?;
                w.flush()?;
            }
            rows.lock()
                .map_err(|_| anyhow::anyhow!("rows poisoned"))?
                .insert(*n, row);
            bar.inc(1);
            Ok(())
        })
        .collect();
    bar.finish_and_clear();
    for r in results {
        r?;
    }
    let rows = rows
        .into_inner()
        .map_err(|_| anyhow::anyhow!("rows poisoned"))?;
    // Rewrite in grid order so that the file does not depend on the threads' timing.
    {
        let mut w = csv::Writer::from_path(&csv_path)?;
        w.write_record(&header)?;
        for row in rows.values() {
            w.write_record(row)?;
        }
        w.flush()?;
    }
    let interrupted = stop.load(Ordering::SeqCst) && rows.len() < total;
    let failed = rows
        .values()
        .filter(|r| r.last().map(|s| s != "ok").unwrap_or(true))
        .count();
    let value = |row: &Vec<String>, col: &str| -> Option<f64> {
        header
            .iter()
            .position(|h| h == col)
            .and_then(|k| row.get(k))
            .and_then(|s| s.parse().ok())
    };
    let stem = args.out.join("map");
    let plot = if params.len() >= 2 {
        let arrows = rows
            .iter()
            .filter_map(|(&n, row)| {
                let idx = point(n);
                let (vx, vy, speed) = (
                    value(row, "v_x_mm_s")?,
                    value(row, "v_y_mm_s")?,
                    value(row, "speed_mm_s")?,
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
                "{} sweep, {}: direction (gait frame) and speed",
                gait_name(&base),
                source.label()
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
                points: rows
                    .iter()
                    .filter_map(|(&n, row)| Some((params[0].values[point(n)[0]], value(row, col)?)))
                    .collect(),
                mark_start: false,
            })
            .collect();
        Plot::Lines(LinePlot {
            title: format!("{} sweep ({})", gait_name(&base), source.label()),
            x_label: axis_label(&params[0].name),
            y_label: "velocity (mm/s)".into(),
            series,
            equal_axes: false,
        })
    };
    if !rows.is_empty() {
        plot::write(&stem, &plot)?;
    }
    println!(
        "wrote {} ({} of {total} gaits{}{}) and {}.png/.svg in {:.1} s",
        csv_path.display(),
        rows.len(),
        if failed > 0 {
            format!(", {failed} failed")
        } else {
            String::new()
        },
        if interrupted {
            ", interrupted: rerun to finish"
        } else {
            ""
        },
        stem.display(),
        start.elapsed().as_secs_f64()
    );
    if interrupted {
        bail!(
            "interrupted; {} finished rows kept in {}",
            rows.len(),
            csv_path.display()
        );
    }
    Ok(())
}

fn gait_name(spec: &GaitSpec) -> String {
    spec.name.clone().unwrap_or_else(|| "gait".into())
}

fn axis_label(name: &str) -> String {
    match name {
        "w" => "w (rad/s)".into(),
        "friction" => "friction coefficient".into(),
        other => format!("{other} (rad)"),
    }
}
