//! `wormesh calibrate`: fit the kinematic model's side velocities to the engine
//! (`model`), and the unknown physical parameters to the prototype's figures
//! (`prototype`).

use crate::input::load_formation;
use crate::output::mm;
use crate::runner::{run, Source};
use anyhow::{bail, Context, Result};
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use serde_json::json;
use std::f64::consts::PI;
use std::path::PathBuf;
use wormesh_core::gait::presets;
use wormesh_core::kinematics::{Calibrated, NoSlip, Observation};
use wormesh_core::{Formation, Gait};
use wormesh_sim::TerrainSpec;

/// The `calibrate` subcommands.
#[derive(Debug, clap::Subcommand)]
pub enum CalibrateCommand {
    /// Fit f1, f2 (Eqs. 3-4) to a sweep of the shape engine; save the fit for
    /// `wormesh predict --model FILE`; report the error on held-out gaits.
    Model(ModelArgs),
    /// Fit CM spacing and contact compliance so that the engine reproduces the
    /// prototype's figures (C7); save the formation preset `wormesh2-prototype`.
    Prototype(PrototypeArgs),
}

/// Options of `wormesh calibrate model`.
#[derive(Debug, clap::Args)]
pub struct ModelArgs {
    /// A formation: `imc` (default), `wormesh2-prototype` or a TOML file.
    #[arg(long, short = 'f')]
    pub formation: Option<String>,
    /// `shape` (quasi-static), `shape-inertial`, `rapier` or `rapier-firmware`.
    #[arg(long, default_value = "shape")]
    pub engine: String,
    /// Cycles per gait (the first left out).
    #[arg(long, default_value_t = 3.0)]
    pub cycles: f64,
    /// Where to save the fit (JSON).
    #[arg(long, short = 'o', default_value = "out/calibrate/model.json")]
    pub output: PathBuf,
}

/// Options of `wormesh calibrate prototype`.
#[derive(Debug, clap::Args)]
pub struct PrototypeArgs {
    /// Where to save the formation preset (TOML).
    #[arg(
        long,
        short = 'o',
        default_value = "out/calibrate/wormesh2-prototype.toml"
    )]
    pub output: PathBuf,
    /// Objective evaluations of the search.
    #[arg(long, default_value_t = 120)]
    pub evaluations: usize,
}

/// Runs a `calibrate` subcommand.
pub fn run_calibrate(cmd: &CalibrateCommand) -> Result<()> {
    match cmd {
        CalibrateCommand::Model(a) => model(a),
        CalibrateCommand::Prototype(a) => prototype(a),
    }
}

fn progress(len: usize, what: &str) -> ProgressBar {
    let bar = ProgressBar::new(len as u64);
    bar.set_style(
        ProgressStyle::with_template(&format!("{what} {{bar:40}} {{pos}}/{{len}} ({{eta}} left)"))
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    bar
}

fn model(args: &ModelArgs) -> Result<()> {
    let start = std::time::Instant::now();
    let source = Source::parse(&args.engine)?;
    if source == Source::Kinematics {
        bail!("`--engine kinematics`: calibrate against an engine (`shape`, `shape-inertial`, `rapier` or `rapier-firmware`)");
    }
    let formation = load_formation(args.formation.as_deref())?;
    let terrain = TerrainSpec::default().build()?;
    // The grid: beta over a whole turn, pitch and yaw amplitudes per JM; table3's w.
    let mut grid = Vec::new();
    for k in 0..12 {
        for a_v in [0.1, 0.16, 0.24] {
            for a_h in [0.0, 0.04, 0.08, 0.12, 0.16] {
                grid.push((2.0 * PI * k as f64 / 12.0, a_v * PI, a_h * PI));
            }
        }
    }
    let bar = progress(grid.len(), "calibrate model");
    let observed: Vec<Result<Observation>> = grid
        .par_iter()
        .map(|&(beta, a_v, a_h)| {
            let mut spec = presets::spec("preset", "table3")?;
            for s in [
                format!("beta={beta}"),
                format!("A_v={a_v}"),
                format!("A_h={a_h}"),
            ] {
                spec.set(&s)?;
            }
            let gait = Gait::resolve(&spec, &formation)?;
            let o = run(
                &formation,
                &gait,
                terrain.as_ref(),
                source,
                &NoSlip,
                args.cycles,
                1,
            )?;
            bar.inc(1);
            Ok(Observation {
                a_v,
                h: a_h * gait.sigma.sin(),
                beta,
                w: gait.w,
                spacing: formation.morphology.spacing(),
                v_x: o.v[0],
                v_y: o.v[1],
            })
        })
        .collect();
    bar.finish_and_clear();
    let observed: Vec<Observation> = observed.into_iter().collect::<Result<_>>()?;
    // Every seventh gait (a step coprime with the grid's loops) is held out of the fit.
    let (held, fit): (Vec<_>, Vec<_>) = observed.iter().enumerate().partition(|(i, _)| i % 7 == 3);
    let fit: Vec<Observation> = fit.into_iter().map(|(_, o)| *o).collect();
    let held: Vec<Observation> = held.into_iter().map(|(_, o)| *o).collect();
    let mut model = Calibrated::fit(&format!("{}, {} gaits", source.label(), fit.len()), &fit);
    let vmax = observed
        .iter()
        .map(|o| o.v_x.hypot(o.v_y))
        .fold(0.0, f64::max);
    let errors = |predict: &dyn Fn(&Observation) -> (f64, f64)| -> (f64, f64, usize) {
        let e: Vec<f64> = held
            .iter()
            .filter(|o| o.v_x.hypot(o.v_y) > 0.05 * vmax)
            .map(|o| {
                let (vx, vy) = predict(o);
                (vx - o.v_x).hypot(vy - o.v_y) / o.v_x.hypot(o.v_y)
            })
            .collect();
        let mean = e.iter().sum::<f64>() / e.len().max(1) as f64;
        (mean, e.iter().copied().fold(0.0, f64::max), e.len())
    };
    let (mean, max, n) = errors(&|o| model.predict(o));
    model.held_out_mean_error = Some(mean);
    model.held_out_max_error = Some(max);
    // The analytic no-slip model on the same gaits, for comparison.
    let analytic = |o: &Observation| {
        let s = o.w * o.spacing;
        (
            -(s / PI) * o.h,
            -(s / (4.0 * PI))
                * o.a_v
                * o.a_v
                * if (o.beta - PI).abs() < 1e-9 {
                    0.0
                } else {
                    o.beta.sin()
                },
        )
    };
    let (amean, amax, _) = errors(&analytic);
    if let Some(dir) = args.output.parent() {
        std::fs::create_dir_all(dir)?;
    }
    std::fs::write(&args.output, serde_json::to_string_pretty(&model)? + "\n")
        .with_context(|| format!("writing {}", args.output.display()))?;
    println!(
        "calibrate model: {} gaits ({} fitted, {} held out, {} of them moving faster than 5 % of the fastest) with the {} in {:.1} s",
        observed.len(),
        fit.len(),
        held.len(),
        n,
        source.label(),
        start.elapsed().as_secs_f64()
    );
    println!(
        "  held-out error relative to the speed: calibrated mean {:.1} %, max {:.1} %; analytic no-slip mean {:.0} %, max {:.0} %",
        100.0 * mean,
        100.0 * max,
        100.0 * amean,
        100.0 * amax
    );
    println!(
        "  wrote {} (use: wormesh predict --gait G --model {})",
        args.output.display(),
        args.output.display()
    );
    Ok(())
}

/// The prototype's figures (C7): table2 speed, table3 v_x and v_y, table4 radius.
const TARGETS: [(&str, f64); 4] = [
    ("table2 speed (mm/s)", 2.5),
    ("table3 v_x (mm/s)", 4.13),
    ("table3 v_y (mm/s)", 1.53),
    ("table4 turning radius (mm)", 1860.0),
];

/// Searched parameters with their documented bounds: spacing (mm), contact stiffness
/// (N/mm), JM height (mm).
const BOUNDS: [(&str, f64, f64); 3] = [
    ("spacing_mm", 120.0, 200.0),
    ("stiffness_n_per_mm", 5.0, 100.0),
    ("jm_height_mm", 30.0, 70.0),
];

fn formation_for(p: &[f64; 3]) -> Result<(Formation, String)> {
    // Spacing: CM 80 mm kept, the JM length takes the rest (at least 20 mm).
    let jm_length = (p[0] - 80.0).max(20.0);
    let text = format!(
        "# The WORMESH-II prototype as calibrated by `wormesh calibrate prototype`:\n\
         # CM spacing and JM height fitted to the prototype's figures (C7), within the\n\
         # documented bounds; everything else at its default.\n\
         name = \"wormesh2-prototype\"\n\
         rows = 3\ncolumns = 3\ncm_size_mm = 80.0\njm_length_mm = {jm_length:.3}\njm_height_mm = {:.3}\n",
        p[2]
    );
    Ok((Formation::from_toml(&text)?, text))
}

fn evaluate(p: &[f64; 3]) -> Result<[f64; 4]> {
    let (formation, _) = formation_for(p)?;
    let terrain = TerrainSpec {
        stiffness_n_per_mm: Some(p[1]),
        ..TerrainSpec::default()
    }
    .build()?;
    let runs: Vec<Result<crate::runner::Outcome>> = ["table2", "table3", "table4"]
        .par_iter()
        .map(|name| {
            let g = Gait::preset(name, &formation)?;
            run(
                &formation,
                &g,
                terrain.as_ref(),
                Source::Shape(wormesh_sim::Mode::QuasiStatic),
                &NoSlip,
                3.0,
                1,
            )
        })
        .collect();
    let runs: Vec<_> = runs.into_iter().collect::<Result<_>>()?;
    Ok([
        mm(runs[0].speed()),
        mm(runs[1].v[0].abs()),
        mm(runs[1].v[1].abs()),
        runs[2].turning_radius.map(mm).unwrap_or(1e9),
    ])
}

fn objective(figures: &[f64; 4]) -> f64 {
    figures
        .iter()
        .zip(TARGETS)
        .map(|(f, (_, t))| ((f - t) / t).powi(2))
        .sum()
}

fn prototype(args: &PrototypeArgs) -> Result<()> {
    let start = std::time::Instant::now();
    // Coordinate search in the unit box, from the defaults (spacing 150, 20 N/mm, 50 mm).
    let to_param = |u: &[f64; 3]| -> [f64; 3] {
        let mut p = [0.0; 3];
        for k in 0..3 {
            p[k] = BOUNDS[k].1 + u[k].clamp(0.0, 1.0) * (BOUNDS[k].2 - BOUNDS[k].1);
        }
        p
    };
    let mut u = [(150.0 - 120.0) / 80.0, (20.0 - 5.0) / 95.0, 0.5];
    let mut figures = evaluate(&to_param(&u))?;
    let first = figures;
    let mut best = objective(&figures);
    let mut step = 0.25;
    let mut evaluations = 1;
    let bar = progress(args.evaluations, "calibrate prototype");
    while evaluations < args.evaluations && step > 1e-3 {
        let mut improved = false;
        for k in 0..3 {
            for sign in [1.0, -1.0] {
                if evaluations >= args.evaluations {
                    break;
                }
                let mut t = u;
                t[k] = (t[k] + sign * step).clamp(0.0, 1.0);
                if t == u {
                    continue;
                }
                evaluations += 1;
                bar.inc(1);
                // A parameter set the engine cannot run is no candidate.
                let Ok(f) = evaluate(&to_param(&t)) else {
                    continue;
                };
                if objective(&f) < best {
                    best = objective(&f);
                    u = t;
                    figures = f;
                    improved = true;
                }
            }
        }
        if !improved {
            step *= 0.5;
        }
    }
    bar.finish_and_clear();
    let p = to_param(&u);
    let (_, text) = formation_for(&p)?;
    let mut text = text;
    text.push_str(&format!(
        "# contact stiffness fitted with it: stiffness_n_per_mm = {:.3} (terrain spec)\n",
        p[1]
    ));
    if let Some(dir) = args.output.parent() {
        std::fs::create_dir_all(dir)?;
    }
    std::fs::write(&args.output, &text)
        .with_context(|| format!("writing {}", args.output.display()))?;
    let terrain_path = args
        .output
        .with_file_name("wormesh2-prototype-terrain.toml");
    std::fs::write(&terrain_path, format!("stiffness_n_per_mm = {:.3}\n", p[1]))?;
    println!(
        "calibrate prototype: {evaluations} evaluations in {:.1} s",
        start.elapsed().as_secs_f64()
    );
    for (k, (name, lo, hi)) in BOUNDS.iter().enumerate() {
        println!("  {name} = {:.2} (bounds {lo}-{hi})", p[k]);
    }
    for (k, (name, target)) in TARGETS.iter().enumerate() {
        println!(
            "  {name}: prototype {target}, default {:.2}, calibrated {:.2} ({:+.0} %)",
            first[k],
            figures[k],
            100.0 * (figures[k] - target) / target
        );
    }
    let within = figures
        .iter()
        .zip(TARGETS)
        .all(|(f, (_, t))| ((f - t) / t).abs() <= 0.25);
    println!(
        "  C7 within 25 %: {}",
        if within {
            "yes".to_string()
        } else {
            "no: see docs/calibration.md for why".to_string()
        }
    );
    println!(
        "  wrote {} and {}",
        args.output.display(),
        terrain_path.display()
    );
    let summary = json!({
        "parameters": { "spacing_mm": p[0], "stiffness_n_per_mm": p[1], "jm_height_mm": p[2] },
        "figures": figures, "targets": TARGETS.iter().map(|t| t.1).collect::<Vec<_>>(),
        "default_figures": first, "evaluations": evaluations, "within_25_percent": within,
    });
    std::fs::write(
        args.output.with_extension("json"),
        serde_json::to_string_pretty(&summary)? + "\n",
    )?;
    Ok(())
}
