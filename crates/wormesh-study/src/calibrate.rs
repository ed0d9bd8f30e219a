//! Calibration: the kinematic model's side velocities fitted to an engine
//! ([`calibrate_model`]), and the unknown physical parameters fitted to the prototype's
//! figures ([`calibrate_prototype`]).

use crate::claims::{PROTOTYPE, PROTOTYPE_TOLERANCE};
use crate::error::StudyError;
use crate::progress::{Cancel, Progress};
use crate::source::{run, Outcome, Source};
use rayon::prelude::*;
use serde::Serialize;
use std::f64::consts::PI;
use std::path::{Path, PathBuf};
use wormesh_core::formation::ChainEnd;
use wormesh_core::gait::presets;
use wormesh_core::kinematics::{Calibrated, ChainWave, NoSlip, Observation, SideVelocityModel};
use wormesh_core::{Formation, Gait};
use wormesh_export::mm;
use wormesh_sim::TerrainSpec;

/// The result of [`calibrate_model`].
#[derive(Debug, Clone)]
pub struct ModelFit {
    /// The fitted model (saved as JSON).
    pub model: Calibrated,
    /// Gaits run.
    pub gaits: usize,
    /// Gaits fitted.
    pub fitted: usize,
    /// Gaits held out.
    pub held_out: usize,
    /// Held-out gaits moving faster than 5 % of the fastest (the error's base).
    pub compared: usize,
    /// The analytic no-slip model's mean and largest error on the same gaits.
    pub analytic_error: (f64, f64),
    /// Where the model was saved.
    pub output: PathBuf,
}

/// The grid of uniform gaits the model is fitted on: beta over a whole turn, pitch and
/// yaw amplitudes per JM (module basis), table3's w and sigma.
fn grid() -> Vec<(f64, f64, f64)> {
    let mut grid = Vec::new();
    for k in 0..12 {
        for a_v in [0.1, 0.16, 0.24] {
            for a_h in [0.0, 0.04, 0.08, 0.12, 0.16] {
                grid.push((2.0 * PI * k as f64 / 12.0, a_v * PI, a_h * PI));
            }
        }
    }
    grid
}

/// The analytic no-slip model's (v_x, v_y) for the uniform gait of an observation.
fn no_slip(o: &Observation) -> (f64, f64) {
    let chain = ChainWave {
        a_v: vec![o.a_v; 2],
        a_h: vec![o.h.abs(); 2],
        w: o.w,
        beta: o.beta,
        sigma: if o.h >= 0.0 { 0.5 * PI } else { 1.5 * PI },
        spacing: o.spacing,
    };
    (NoSlip.f2(&chain, ChainEnd::First), NoSlip.f1(&chain))
}

/// Fits f1 and f2 (Eqs. 3-4) to the uniform gaits of a grid run on `source`, holds every
/// seventh out to measure the fit, and saves the model as JSON at `output`.
pub fn calibrate_model(
    formation: &Formation,
    source: &Source,
    cycles: f64,
    output: &Path,
    progress: &dyn Progress,
    cancel: &Cancel,
) -> Result<ModelFit, StudyError> {
    if *source == Source::Kinematics {
        return Err(StudyError::Invalid(
            "`--engine kinematics`: calibrate against an engine (`shape`, `shape-inertial`, `rapier` or `rapier-firmware`)".into(),
        ));
    }
    let terrain = TerrainSpec::default().build()?;
    let grid = grid();
    progress.start("calibrate model", grid.len() as u64);
    let observed: Vec<Result<Option<Observation>, StudyError>> = grid
        .par_iter()
        .map(|&(beta, a_v, a_h)| {
            if cancel.is_cancelled() {
                return Ok(None);
            }
            let mut spec = presets::spec("preset", "table3")?;
            for s in [
                format!("beta={beta}"),
                format!("A_v={a_v}"),
                format!("A_h={a_h}"),
            ] {
                spec.set(&s)?;
            }
            let gait = Gait::resolve(&spec, formation)?;
            let o = run(formation, &gait, &terrain, source, &NoSlip, cycles, 1)?;
            progress.advance(1);
            Ok(Some(Observation {
                a_v,
                h: a_h * gait.sigma.sin(),
                beta,
                w: gait.w,
                spacing: formation.morphology.spacing(),
                v_x: o.v[0],
                v_y: o.v[1],
            }))
        })
        .collect();
    progress.finish();
    if cancel.is_cancelled() {
        return Err(StudyError::Interrupted("no model saved".into()));
    }
    let observed: Vec<Observation> = observed
        .into_iter()
        .filter_map(Result::transpose)
        .collect::<Result<_, _>>()?;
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
    let (mean, max, compared) = errors(&|o| model.predict(o));
    model.held_out_mean_error = Some(mean);
    model.held_out_max_error = Some(max);
    let (amean, amax, _) = errors(&no_slip);
    let text = serde_json::to_string_pretty(&model)
        .map_err(|e| StudyError::Invalid(format!("the model as JSON: {e}")))?;
    wormesh_export::write_file(output, &(text + "\n"))?;
    Ok(ModelFit {
        model,
        gaits: observed.len(),
        fitted: fit.len(),
        held_out: held.len(),
        compared,
        analytic_error: (amean, amax),
        output: output.to_path_buf(),
    })
}

/// Searched parameters with their documented bounds: spacing (mm), contact stiffness
/// (N/mm), JM height (mm).
pub const BOUNDS: [(&str, f64, f64); 3] = [
    ("spacing_mm", 120.0, 200.0),
    ("stiffness_n_per_mm", 5.0, 100.0),
    ("jm_height_mm", 30.0, 70.0),
];

/// The result of [`calibrate_prototype`].
#[derive(Debug, Clone, Serialize)]
pub struct PrototypeFit {
    /// The fitted parameters, in the order of [`BOUNDS`].
    pub parameters: [f64; 3],
    /// The prototype's figures (C7) the fit reaches, in the order of [`PROTOTYPE`].
    pub figures: [f64; 4],
    /// The same figures with the default parameters.
    pub default_figures: [f64; 4],
    /// Objective evaluations.
    pub evaluations: usize,
    /// Whether every figure is within 25 % of the prototype's (C7's tolerance).
    pub within_25_percent: bool,
    /// The formation preset written.
    pub formation_file: PathBuf,
    /// The terrain file written beside it.
    pub terrain_file: PathBuf,
}

/// The formation of parameters `p` (CM 80 mm kept, the JM length takes the rest of the
/// spacing, at least 20 mm) and its TOML text.
fn formation_for(p: &[f64; 3]) -> Result<(Formation, String), StudyError> {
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

/// The prototype's figures of the quasi-static engine with parameters `p`.
fn evaluate(p: &[f64; 3]) -> Result<[f64; 4], StudyError> {
    let (formation, _) = formation_for(p)?;
    let terrain = TerrainSpec {
        stiffness_n_per_mm: Some(p[1]),
        ..TerrainSpec::default()
    }
    .build()?;
    let source = Source::parse("shape")?;
    let runs: Vec<Result<Outcome, StudyError>> = ["table2", "table3", "table4"]
        .par_iter()
        .map(|name| {
            let g = Gait::preset(name, &formation)?;
            run(&formation, &g, &terrain, &source, &NoSlip, 3.0, 1)
        })
        .collect();
    let runs: Vec<Outcome> = runs.into_iter().collect::<Result<_, _>>()?;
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
        .zip(PROTOTYPE)
        .map(|(f, (_, t))| ((f - t) / t).powi(2))
        .sum()
}

/// Fits CM spacing, contact stiffness and JM height within [`BOUNDS`] so that the
/// quasi-static engine reproduces the prototype's figures (C7), by a coordinate search
/// of at most `evaluations` evaluations from the defaults; writes the formation preset
/// to `output` and its terrain (the stiffness) beside it.
pub fn calibrate_prototype(
    output: &Path,
    evaluations: usize,
    progress: &dyn Progress,
    cancel: &Cancel,
) -> Result<PrototypeFit, StudyError> {
    if evaluations == 0 {
        return Err(StudyError::out_of_range("--evaluations", 0, "at least 1"));
    }
    let to_param = |u: &[f64; 3]| -> [f64; 3] {
        let mut p = [0.0; 3];
        for k in 0..3 {
            p[k] = BOUNDS[k].1 + u[k].clamp(0.0, 1.0) * (BOUNDS[k].2 - BOUNDS[k].1);
        }
        p
    };
    // From the defaults: spacing 150 mm, 20 N/mm, JM height 50 mm.
    let mut u = [(150.0 - 120.0) / 80.0, (20.0 - 5.0) / 95.0, 0.5];
    let mut figures = evaluate(&to_param(&u))?;
    let first = figures;
    let mut best = objective(&figures);
    let mut step = 0.25;
    let mut done = 1;
    progress.start("calibrate prototype", evaluations as u64);
    progress.advance(1);
    while done < evaluations && step > 1e-3 && !cancel.is_cancelled() {
        let mut improved = false;
        for k in 0..3 {
            for sign in [1.0, -1.0] {
                if done >= evaluations || cancel.is_cancelled() {
                    break;
                }
                let mut t = u;
                t[k] = (t[k] + sign * step).clamp(0.0, 1.0);
                if t == u {
                    continue;
                }
                done += 1;
                progress.advance(1);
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
    progress.finish();
    let p = to_param(&u);
    let (_, mut text) = formation_for(&p)?;
    text.push_str(&format!(
        "# contact stiffness fitted with it: stiffness_n_per_mm = {:.3} (terrain spec)\n",
        p[1]
    ));
    wormesh_export::write_file(output, &text)?;
    let terrain_file = output.with_file_name("wormesh2-prototype-terrain.toml");
    wormesh_export::write_file(
        &terrain_file,
        &format!("stiffness_n_per_mm = {:.3}\n", p[1]),
    )?;
    let within = figures
        .iter()
        .zip(PROTOTYPE)
        .all(|(f, (_, t))| ((f - t) / t).abs() <= PROTOTYPE_TOLERANCE);
    let fit = PrototypeFit {
        parameters: p,
        figures,
        default_figures: first,
        evaluations: done,
        within_25_percent: within,
        formation_file: output.to_path_buf(),
        terrain_file,
    };
    wormesh_export::summary::write_json(&output.with_extension("json"), &fit)?;
    Ok(fit)
}
