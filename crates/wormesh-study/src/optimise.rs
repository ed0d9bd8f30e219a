//! Gait optimisation: CMA-ES (the `cmaes` crate) over chosen gait parameters within
//! bounds, through any source, for an objective; seeded and deterministic, a generation's
//! evaluations in parallel, Ctrl-C keeps the finished ones and a rerun resumes.
//!
//! The search runs in the unit box: a parameter's value is `lo + (hi - lo) r(y)`, r the
//! reflection of y into [0, 1], so that every candidate is within its bounds and an
//! optimum on a bound is reached; it starts at the box's centre with a step of 0.3 of it.
//! Every evaluation is appended to evaluations.csv as it finishes, keyed by its values. A
//! rerun with the same settings replays the search from the same seed and takes the
//! recorded values instead of running those gaits again: an interrupted search resumed
//! ends where an uninterrupted one does, and a rerun with a larger `--evaluations` goes on
//! from where the last one stopped.
//!
//! ```
//! use wormesh_study::optimise::maximise;
//! use wormesh_study::progress::Cancel;
//!
//! // The peak of a paraboloid in the box [0, 1] x [-2, 2].
//! let f = |_generation: usize, x: &[f64]| Some(-(x[0] - 0.3).powi(2) - 4.0 * (x[1] + 1.2).powi(2));
//! let s = maximise(&[(0.0, 1.0), (-2.0, 2.0)], None, 7, 2000, &f, &Cancel::new()).unwrap();
//! let (x, _) = s.best.unwrap();
//! assert!((x[0] - 0.3).abs() < 1e-3 && (x[1] + 1.2).abs() < 1e-3);
//! ```

use crate::error::StudyError;
use crate::outputs::{Rerun, RunFolder, Status};
use crate::progress::{Cancel, Progress};
use crate::shard::{shard_runs, Merge, Shard};
use crate::source::{run, Source};
use crate::sweep::{self, base_and_ground, gait_at, value_text, Ground};
use cmaes::{CMAESOptions, DVector, Mode};
use serde_json::json;
use std::collections::{BTreeMap, HashMap};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Mutex;
use wormesh_core::angle::parse_angle;
use wormesh_core::kinematics::NoSlip;
use wormesh_core::shape::ShapeSolver;
use wormesh_core::{Formation, Gait};
use wormesh_export::mm;
use wormesh_export::plot::{self, Axis, LinePlot, Plot, Series};
use wormesh_export::summary::{FormationRecord, Provenance};
use wormesh_sim::engine::rapier::Drive;
use wormesh_sim::{EngineConfig, TerrainSpec};

/// Most evaluations of one search.
pub const MAX_EVALUATIONS: usize = 1_000_000;

/// Largest population (candidates per generation).
pub const MAX_POPULATION: usize = 10_000;

/// Most optimised parameters (every corner of their box is checked before the search).
pub const MAX_PARAMS: usize = 12;

/// The search's first step, a fraction of the box.
const STEP: f64 = 0.3;

/// The value of a candidate whose run failed or was not made: below any objective's
/// (CMA-ES only ranks the values).
const WORST: f64 = -1e300;

/// One optimised parameter: `NAME=FROM..TO`.
#[derive(Debug, Clone, PartialEq)]
pub struct Bound {
    /// A `--set` name, or `friction`.
    pub name: String,
    /// The lower bound, rad (or the friction coefficient).
    pub lo: f64,
    /// The upper bound.
    pub hi: f64,
}

/// Parses `NAME=FROM..TO` (e.g. `beta=0..2pi`), FROM below TO.
pub fn parse_bound(s: &str) -> Result<Bound, StudyError> {
    let bad = || {
        StudyError::Invalid(format!(
            "`--param {s}` is not NAME=FROM..TO (e.g. beta=0..2pi)"
        ))
    };
    let (name, span) = s.split_once('=').ok_or_else(bad)?;
    let (from, to) = span.split_once("..").ok_or_else(bad)?;
    if name.trim().is_empty() || from.trim().is_empty() || to.trim().is_empty() {
        return Err(bad());
    }
    if to.starts_with('.') || to.contains(':') {
        return Err(bad());
    }
    let field = format!("--param {}", name.trim());
    let (lo, hi) = (parse_angle(&field, from)?, parse_angle(&field, to)?);
    if lo >= hi {
        return Err(StudyError::out_of_range(
            &format!("{field}: TO"),
            value_text(hi),
            &format!("above FROM = {}", value_text(lo)),
        ));
    }
    Ok(Bound {
        name: name.trim().to_string(),
        lo,
        hi,
    })
}

/// What the search maximises.
#[derive(Debug, Clone, PartialEq)]
pub enum Objective {
    /// Speed, mm/s.
    Speed,
    /// The velocity's component along a direction of the gait frame (rad from +x), mm/s.
    SpeedAlong(f64),
    /// Minus the contact slip over the body speed (engines only): less slip is better.
    Slip,
    /// The turn rate's magnitude, deg/s.
    TurnRate,
    /// Minus the cost of transport P / (m g v) (engines only; dimensionless): P the mean
    /// power the contacts dissipate in the ground, which in a steady gait on the shape
    /// engine is the joints' mean mechanical power (nothing else takes work over a
    /// cycle); on rapier the servos also work against joint and contact damping, so it is
    /// the friction's share. Less is better.
    CostOfTransport,
    /// A weighted sum of the objectives above, sum w_i f_i.
    Sum(Vec<(f64, Objective)>),
}

/// The objectives' names, as `--objective` takes them.
const OBJECTIVE_NAMES: &str = "speed, speed-along=DEG, slip, turn-rate, cost-of-transport, or a weighted sum such as `speed-along=90 + 2*slip`";

impl Objective {
    /// Parses `speed`, `speed-along=DEG` (an angle: `90`, `0.5pi`, `90deg`; a bare
    /// number is degrees), `slip`, `turn-rate`, `cost-of-transport`, or a weighted sum
    /// of them, `W*NAME + W*NAME ...` (W a number, 1 when left out).
    pub fn parse(s: &str) -> Result<Self, StudyError> {
        let s = s.trim();
        if !(s.contains('+') || s.contains('*')) {
            return Self::parse_one(s);
        }
        let terms = s
            .split('+')
            .map(|term| {
                let term = term.trim();
                let (weight, name) = match term.split_once('*') {
                    Some((w, name)) => {
                        let w = w.trim().parse::<f64>().ok().filter(|w| w.is_finite() && *w != 0.0);
                        let w = w.ok_or_else(|| {
                            StudyError::Invalid(format!(
                                "`--objective {s}`: the weight of `{term}` is not a finite non-zero number"
                            ))
                        })?;
                        (w, name)
                    }
                    None => (1.0, term),
                };
                Ok((weight, Self::parse_one(name)?))
            })
            .collect::<Result<Vec<_>, StudyError>>()?;
        Ok(Self::Sum(terms))
    }

    fn parse_one(s: &str) -> Result<Self, StudyError> {
        Ok(match s.trim() {
            "speed" => Self::Speed,
            "slip" => Self::Slip,
            "turn-rate" => Self::TurnRate,
            "cost-of-transport" => Self::CostOfTransport,
            other => match other.strip_prefix("speed-along=") {
                Some(deg) => {
                    let rad = match deg.trim().parse::<f64>() {
                        Ok(d) if d.is_finite() => d.to_radians(),
                        _ => parse_angle("--objective speed-along", deg)?,
                    };
                    Self::SpeedAlong(rad)
                }
                None => {
                    return Err(StudyError::Invalid(format!(
                        "`--objective {other}` is unknown: allowed {OBJECTIVE_NAMES}"
                    )))
                }
            },
        })
    }

    /// Whether it needs an engine (the kinematic model has no slip and no ground power).
    pub fn needs_engine(&self) -> bool {
        match self {
            Self::Slip | Self::CostOfTransport => true,
            Self::Sum(terms) => terms.iter().any(|(_, o)| o.needs_engine()),
            _ => false,
        }
    }

    /// Its name and unit.
    pub fn describe(&self) -> String {
        match self {
            Self::Speed => "speed (mm/s)".into(),
            Self::SpeedAlong(rad) => {
                format!("speed along {:.6} deg (mm/s)", rad.to_degrees())
            }
            Self::Slip => "minus the slip".into(),
            Self::TurnRate => "turn rate (deg/s)".into(),
            Self::CostOfTransport => "minus the cost of transport".into(),
            Self::Sum(terms) => terms
                .iter()
                .map(|(w, o)| format!("{w} x {}", o.describe()))
                .collect::<Vec<_>>()
                .join(" + "),
        }
    }

    /// Its value for an outcome of a gait of `period` s on a mesh of `mass` kg (None:
    /// the source has no slip or ground power, or a cost of transport of a still gait).
    fn value(&self, o: &crate::Outcome, period: f64, mass: f64) -> Option<f64> {
        match self {
            Self::Speed => Some(mm(o.speed())),
            Self::SpeedAlong(rad) => Some(mm(o.v[0] * rad.cos() + o.v[1] * rad.sin())),
            Self::Slip => o.slip.map(|s| -s),
            Self::TurnRate => Some((o.heading_per_cycle / period).to_degrees().abs()),
            Self::CostOfTransport => cost_of_transport(o, mass).map(|c| -c),
            Self::Sum(terms) => terms
                .iter()
                .map(|(w, t)| t.value(o, period, mass).map(|v| w * v))
                .sum(),
        }
    }
}

/// The cost of transport P / (m g v) of an outcome on a mesh of `mass` kg (None without
/// the ground power or for a still gait).
fn cost_of_transport(o: &crate::Outcome, mass: f64) -> Option<f64> {
    let speed = o.speed();
    o.ground_power
        .filter(|_| speed > 1e-9)
        .map(|p| p / (mass * wormesh_core::GRAVITY * speed))
}

/// A limit on the candidates, checked on the gait before it runs; a candidate that breaks
/// one is not run, and ranks below every one that keeps them (the less it breaks them,
/// the higher).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Constraint {
    /// The largest pitch or yaw amplitude of any universal joint, rad.
    MaxAmplitude(f64),
    /// The smallest lift of the CMs, m: over a cycle of the mesh shape, the largest
    /// height of a CM's centre above the lowest CM's (in the centre CM's frame), the
    /// clearance a lifted CM has over ground the others stand on.
    MinClearance(f64),
}

/// Samples of a cycle at which [`Constraint::MinClearance`] solves the shape.
const CLEARANCE_SAMPLES: usize = 16;

/// The objective value of candidates that break a constraint (times 1 + the relative
/// amount they break it by).
const INFEASIBLE: f64 = -1e9;

impl Constraint {
    /// Parses `max-amplitude=ANGLE` (`20deg`, `pi/9`; a bare number is degrees) or
    /// `min-clearance=MM`.
    pub fn parse(s: &str) -> Result<Self, StudyError> {
        let bad = || {
            StudyError::Invalid(format!(
                "`--constraint {s}` is unknown: allowed max-amplitude=ANGLE, min-clearance=MM"
            ))
        };
        let (name, value) = s.split_once('=').ok_or_else(bad)?;
        let value = value.trim();
        let field = format!("--constraint {}", name.trim());
        match name.trim() {
            "max-amplitude" => {
                let rad = match value.parse::<f64>() {
                    Ok(d) if d.is_finite() => d.to_radians(),
                    _ => parse_angle(&field, value)?,
                };
                if !(rad > 0.0 && rad <= std::f64::consts::FRAC_PI_2) {
                    return Err(StudyError::out_of_range(
                        &field,
                        value,
                        "an angle in (0, 90] deg",
                    ));
                }
                Ok(Self::MaxAmplitude(rad))
            }
            "min-clearance" => match value.parse::<f64>() {
                Ok(mm) if mm.is_finite() && mm > 0.0 && mm <= 500.0 => {
                    Ok(Self::MinClearance(mm * 1e-3))
                }
                _ => Err(StudyError::out_of_range(
                    &field,
                    value,
                    "a height in (0, 500] mm",
                )),
            },
            _ => Err(bad()),
        }
    }

    /// Its name and value, as `--constraint` takes them.
    pub fn describe(&self) -> String {
        match self {
            Self::MaxAmplitude(rad) => format!("max-amplitude={:.3}deg", rad.to_degrees()),
            Self::MinClearance(m) => format!("min-clearance={:.3}", m * 1e3),
        }
    }

    /// By how much `gait` on `formation` breaks it, relative to the limit (None: kept),
    /// and why.
    pub fn broken(&self, formation: &Formation, gait: &Gait) -> Option<(f64, String)> {
        match *self {
            Self::MaxAmplitude(limit) => {
                let largest = (0..formation.jms().len())
                    .filter_map(|j| gait.wave(j))
                    .map(|w| w.a_v.max(w.a_h))
                    .fold(0.0, f64::max);
                (largest > limit + 1e-12).then(|| {
                    (
                        largest / limit - 1.0,
                        format!(
                            "a joint amplitude of {:.2} deg is above {:.2} deg",
                            largest.to_degrees(),
                            limit.to_degrees()
                        ),
                    )
                })
            }
            Self::MinClearance(least) => {
                let lift = clearance(formation, gait);
                (lift < least).then(|| {
                    (
                        1.0 - lift / least,
                        format!(
                            "the CMs lift {:.2} mm, below {:.2} mm",
                            lift * 1e3,
                            least * 1e3
                        ),
                    )
                })
            }
        }
    }
}

/// The lift of [`Constraint::MinClearance`], m.
pub fn clearance(formation: &Formation, gait: &Gait) -> f64 {
    let mut solver = ShapeSolver::new(formation, gait);
    let period = gait.period();
    (0..CLEARANCE_SAMPLES)
        .map(|k| {
            let shape = solver.solve(period * k as f64 / CLEARANCE_SAMPLES as f64);
            let z = shape.cms.iter().map(|c| c.translation.vector.z);
            let (lo, hi) = z.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), z| {
                (lo.min(z), hi.max(z))
            });
            hi - lo
        })
        .fold(0.0, f64::max)
}

/// One generation of a search.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Generation {
    /// Its number, from 1.
    pub generation: usize,
    /// Evaluations so far.
    pub evaluations: usize,
    /// The best value so far.
    pub best: f64,
    /// The best value of this generation.
    pub generation_best: f64,
    /// The step size after it (of the unit box).
    pub sigma: f64,
}

/// A finished (or stopped) search.
#[derive(Debug, Clone)]
pub struct Search {
    /// Every finished generation.
    pub history: Vec<Generation>,
    /// The best candidate's values and its value (None if none was evaluated).
    pub best: Option<(Vec<f64>, f64)>,
    /// Evaluations CMA-ES counted (a stopped generation's in full).
    pub evaluations: usize,
    /// Why it stopped: `evaluations` (the budget), `interrupted`, or CMA-ES's reasons.
    pub stopped: String,
}

/// The reflection of `y` into [0, 1].
fn reflect(y: f64) -> f64 {
    let t = y.rem_euclid(2.0);
    if t > 1.0 {
        2.0 - t
    } else {
        t
    }
}

/// Maximises `f` over the box `bounds` (`(lo, hi)` per parameter) with CMA-ES from the
/// box's centre: `population` candidates per generation (None: CMA-ES's default,
/// 4 + 3 ln n), seeded by `seed`, until `budget` evaluations are made or CMA-ES converges.
/// A generation's candidates are evaluated in parallel, `f(generation, values)` (the
/// generation from 1); `f` returns None for a candidate it did not evaluate (stopped),
/// which ends the search. `cancel` stops it between generations.
pub fn maximise(
    bounds: &[(f64, f64)],
    population: Option<usize>,
    seed: u64,
    budget: usize,
    f: &(dyn Fn(usize, &[f64]) -> Option<f64> + Sync),
    cancel: &Cancel,
) -> Result<Search, StudyError> {
    let point = |y: &DVector<f64>| -> Vec<f64> {
        y.iter()
            .zip(bounds)
            .map(|(&y, &(lo, hi))| lo + (hi - lo) * reflect(y))
            .collect()
    };
    let skipped = AtomicBool::new(false);
    let generation = AtomicUsize::new(1);
    let objective = |y: &DVector<f64>| -> f64 {
        f(generation.load(Ordering::SeqCst), &point(y)).unwrap_or_else(|| {
            skipped.store(true, Ordering::SeqCst);
            WORST
        })
    };
    let mut options = CMAESOptions::new(vec![0.5; bounds.len()], STEP)
        .mode(Mode::Maximize)
        .seed(seed);
    if let Some(p) = population {
        options = options.population_size(p);
    }
    let mut state = options
        .build(objective)
        .map_err(|e| StudyError::Invalid(format!("CMA-ES refused its settings: {e:?}")))?;
    let mut history = Vec::new();
    let stopped = loop {
        if state.function_evals() >= budget {
            break "evaluations".to_string();
        }
        if cancel.is_cancelled() {
            break "interrupted".to_string();
        }
        generation.store(state.generation() + 1, Ordering::SeqCst);
        let end = state.next_parallel();
        if skipped.load(Ordering::SeqCst) {
            // A generation not wholly evaluated is not one.
            break "interrupted".to_string();
        }
        if let (Some(best), Some(now)) = (
            state.overall_best_individual(),
            state.current_best_individual(),
        ) {
            history.push(Generation {
                generation: state.generation(),
                evaluations: state.function_evals(),
                best: best.value,
                generation_best: now.value,
                sigma: state.sigma(),
            });
        }
        if let Some(end) = end {
            let reasons: Vec<String> = end.reasons.iter().map(|r| format!("{r:?}")).collect();
            break reasons.join(", ");
        }
    };
    let best = state
        .overall_best_individual()
        .filter(|b| b.value > WORST)
        .map(|b| (point(&b.point), b.value));
    Ok(Search {
        history,
        best,
        evaluations: state.function_evals(),
        stopped,
    })
}

/// A gait optimisation to run.
#[derive(Debug, Clone)]
pub struct Optimise {
    /// The optimised parameters and their bounds.
    pub bounds: Vec<Bound>,
    /// Fixed values for every gait: `NAME=VALUE` as `--set`, or `friction=MU`.
    pub fixed: Vec<String>,
    /// The base gait: a preset or a gait TOML file.
    pub gait: String,
    /// The formation.
    pub formation: Formation,
    /// The ground of every gait (a fixed or optimised `friction` overrides its coefficient).
    pub terrain: TerrainSpec,
    /// The source of motion.
    pub source: Source,
    /// Wave cycles per gait (the first left out of the averages when there are more).
    pub cycles: f64,
    /// What is maximised.
    pub objective: Objective,
    /// Limits on the candidates (checked on the gait before it runs).
    pub constraints: Vec<Constraint>,
    /// The budget of evaluations (a rerun with a larger one goes on).
    pub evaluations: usize,
    /// Candidates per generation (None: CMA-ES's default).
    pub population: Option<usize>,
    /// The search's seed (a shard's restart derives its own, [`restart_seed`]).
    pub seed: u64,
    /// The engine that re-simulates the best gait to confirm it (None: not confirmed).
    pub confirm: Option<Source>,
    /// Run only this restart, into its own folder inside `out` (None: one search).
    pub shard: Option<Shard>,
    /// Output folder.
    pub out: PathBuf,
    /// Replace a folder that holds another run.
    pub force: bool,
    /// What asked for it.
    pub provenance: Provenance,
}

impl Optimise {
    /// Checks the settings before any work: the cycles (as a sweep's), 1 to
    /// [`MAX_PARAMS`] parameters each once and not also fixed, an evaluation budget of 1
    /// to [`MAX_EVALUATIONS`], a population of 2 to [`MAX_POPULATION`], and a source with
    /// slip for the `slip` objective.
    pub fn check(&self) -> Result<(), StudyError> {
        if !(self.cycles.is_finite() && self.cycles > 0.0 && self.cycles <= sweep::MAX_CYCLES) {
            return Err(StudyError::out_of_range(
                "--cycles",
                self.cycles,
                &format!("a number in (0, {}]", sweep::MAX_CYCLES),
            ));
        }
        if !(1..=MAX_PARAMS).contains(&self.bounds.len()) {
            return Err(StudyError::out_of_range(
                "--param",
                format!("{} parameters", self.bounds.len()),
                &format!("1 to {MAX_PARAMS}"),
            ));
        }
        for (k, b) in self.bounds.iter().enumerate() {
            if self.bounds[..k].iter().any(|c| c.name == b.name) {
                return Err(StudyError::Invalid(format!(
                    "`--param {}` is given twice: optimise each parameter once",
                    b.name
                )));
            }
            if self
                .fixed
                .iter()
                .any(|f| f.split_once('=').map(|(n, _)| n.trim()) == Some(b.name.as_str()))
            {
                return Err(StudyError::Invalid(format!(
                    "`{}` is both optimised (`--param`) and fixed (`--fixed`): choose one",
                    b.name
                )));
            }
        }
        if !(1..=MAX_EVALUATIONS).contains(&self.evaluations) {
            return Err(StudyError::out_of_range(
                "--evaluations",
                self.evaluations,
                &format!("1..={MAX_EVALUATIONS}"),
            ));
        }
        if let Some(p) = self.population {
            if !(2..=MAX_POPULATION).contains(&p) {
                return Err(StudyError::out_of_range(
                    "--population",
                    p,
                    &format!("2..={MAX_POPULATION}"),
                ));
            }
            // The budget is checked between generations: one whole generation at least.
            if self.evaluations < p {
                return Err(StudyError::out_of_range(
                    "--evaluations",
                    self.evaluations,
                    &format!("at least one generation, --population = {p}, ..={MAX_EVALUATIONS}"),
                ));
            }
        }
        if self.objective.needs_engine() && self.source.engine().is_none() {
            return Err(StudyError::Invalid(format!(
                "`--objective {}` needs an engine: the kinematic model has no slip and no ground power",
                self.objective.describe()
            )));
        }
        if let Some(c) = &self.confirm {
            if c.name() == self.source.name() {
                return Err(StudyError::Invalid(format!(
                    "`--confirm-engine {}` is the search's engine: choose another engine, or none",
                    c.name()
                )));
            }
            if self.objective.needs_engine() && c.engine().is_none() {
                return Err(StudyError::Invalid(format!(
                    "`--objective {} --confirm-engine kinematics`: the kinematic model has no slip and no ground power; choose an engine, or none",
                    self.objective.describe()
                )));
            }
        }
        Ok(())
    }

    /// The folder it writes into: `out`, or a shard's `out/shard-K-of-N`.
    pub fn folder(&self) -> PathBuf {
        match self.shard {
            Some(s) => self.out.join(s.folder()),
            None => self.out.clone(),
        }
    }

    /// The seed of its search: `seed`, or its shard's [`restart_seed`].
    pub fn search_seed(&self) -> u64 {
        self.shard.map_or(self.seed, |s| restart_seed(self.seed, s))
    }
}

/// The seed of shard `shard`'s restart of a search seeded `seed`:
/// `seed + (K - 1) * 0x9E3779B97F4A7C15` (wrapping; SplitMix64's increment), so that
/// shard 1 is the un-sharded search and every shard's seed depends only on `seed` and K.
pub fn restart_seed(seed: u64, shard: Shard) -> u64 {
    seed.wrapping_add((shard.index() as u64 - 1).wrapping_mul(0x9E37_79B9_7F4A_7C15))
}

/// A finished (or interrupted) optimisation.
#[derive(Debug, Clone)]
pub struct Optimised {
    /// The search.
    pub search: Search,
    /// The evaluations in evaluations.csv (made now or taken from an earlier run).
    pub evaluations: usize,
    /// The best candidate's row of evaluations.csv (None if none was evaluated).
    pub best_row: Option<Vec<String>>,
    /// The header of evaluations.csv.
    pub header: Vec<String>,
    /// Evaluations taken from an earlier run.
    pub done_before: usize,
    /// Evaluations whose run failed.
    pub failed: usize,
    /// Whether it was interrupted.
    pub interrupted: bool,
    /// The best gait's TOML file (None if none was evaluated).
    pub best_gait: Option<PathBuf>,
    /// The best gait on the second engine (None: not asked for, none evaluated, or
    /// interrupted).
    pub confirmation: Option<Confirmation>,
    /// The output folder.
    pub out: PathBuf,
}

/// The columns of history.csv.
const HISTORY_COLUMNS: [&str; 5] = [
    "generation",
    "evaluations",
    "best",
    "generation_best",
    "sigma",
];

/// The header of evaluations.csv of a search over the parameters `names`.
fn evaluations_header<'a>(names: impl Iterator<Item = &'a str>) -> Vec<String> {
    let mut header: Vec<String> = vec!["evaluation".into(), "generation".into()];
    header.extend(names.map(String::from));
    header.extend(COLUMNS.iter().map(|c| c.to_string()));
    header
}

/// The result columns of evaluations.csv after the parameters.
const COLUMNS: [&str; 8] = [
    "objective",
    "v_x_mm_s",
    "v_y_mm_s",
    "speed_mm_s",
    "heading_deg_per_cycle",
    "slip",
    "cost_of_transport",
    "status",
];

/// The relative difference within which the second engine confirms an optimum.
pub const CONFIRM_TOLERANCE: f64 = 0.25;

/// How far `second` is from `first`, relative to `first`: |second - first| / |first| (0
/// when they are equal, infinite when only `first` is 0). Within [`CONFIRM_TOLERANCE`],
/// a signed value keeps its sign: a speed along a direction confirmed is not one the other
/// way.
pub fn relative_difference(first: f64, second: f64) -> f64 {
    let d = (second - first).abs();
    if d == 0.0 {
        0.0
    } else {
        d / first.abs()
    }
}

/// The engine that confirms an optimum found on `source`: rapier (servo drive) for the
/// kinematic model and the shape engines, the shape engine for the rapier engines.
pub fn second_engine(source: &Source) -> Source {
    match source.engine() {
        Some(EngineConfig::Rapier(_)) => Source::Engine(EngineConfig::default()),
        _ => Source::Engine(EngineConfig::rapier(Drive::Servo)),
    }
}

/// Parses `--confirm-engine`: an engine's name, `none` (no confirmation, None), or
/// [`second_engine`] of `search` when not given.
pub fn parse_confirm(name: Option<&str>, search: &Source) -> Result<Option<Source>, StudyError> {
    match name.map(str::trim) {
        None => Ok(Some(second_engine(search))),
        Some("none") => Ok(None),
        Some(n) => Source::parse(n).map(Some).map_err(|_| {
            StudyError::Invalid(format!(
                "`--confirm-engine {n}` is unknown: allowed {}, none",
                crate::SOURCE_NAMES.join(", ")
            ))
        }),
    }
}

/// What one run of a gait measured: the objective's value and the motion, as
/// evaluations.csv's columns.
#[derive(Debug, Clone, PartialEq)]
pub struct Measured {
    /// The objective's value.
    pub value: f64,
    /// v_x, gait frame, mm/s.
    pub v_x_mm_s: f64,
    /// v_y, gait frame, mm/s.
    pub v_y_mm_s: f64,
    /// Speed, mm/s.
    pub speed_mm_s: f64,
    /// Heading change per cycle, deg.
    pub heading_deg_per_cycle: f64,
    /// Contact slip over the body speed (engines only).
    pub slip: Option<f64>,
    /// The cost of transport (engines only, [`Objective::CostOfTransport`]).
    pub cost_of_transport: Option<f64>,
    /// The constraint the gait breaks (then it was not run, and the motion is zero).
    pub infeasible: Option<String>,
}

impl Measured {
    /// Its cells of evaluations.csv ([`COLUMNS`], status `ok`).
    fn cells(&self) -> Vec<String> {
        let mut row = vec![format!("{:.9}", self.value)];
        for v in [
            self.v_x_mm_s,
            self.v_y_mm_s,
            self.speed_mm_s,
            self.heading_deg_per_cycle,
        ] {
            row.push(format!("{v:.6}"));
        }
        row.push(self.slip.map(|s| format!("{s:.6}")).unwrap_or_default());
        row.push(
            self.cost_of_transport
                .map(|c| format!("{c:.9}"))
                .unwrap_or_default(),
        );
        row.push(match &self.infeasible {
            Some(why) => format!("infeasible: {why}").replace([',', '\n'], ";"),
            None => "ok".into(),
        });
        row
    }

    /// Its fields as JSON.
    fn json(&self) -> serde_json::Value {
        json!({
            "value": self.value,
            "v_x_mm_s": self.v_x_mm_s,
            "v_y_mm_s": self.v_y_mm_s,
            "speed_mm_s": self.speed_mm_s,
            "heading_deg_per_cycle": self.heading_deg_per_cycle,
            "slip": self.slip,
            "cost_of_transport": self.cost_of_transport,
            "infeasible": self.infeasible,
        })
    }
}

/// The optimised parameters' names with their values `x` and texts (as recorded, and set
/// in a gait by the text), for [`gait_at`].
fn named<'a>(bounds: &'a [Bound], x: &[f64], texts: &'a [String]) -> Vec<(&'a str, f64, &'a str)> {
    bounds
        .iter()
        .zip(x.iter().zip(texts))
        .map(|(b, (&v, t))| (b.name.as_str(), t.parse().unwrap_or(v), t.as_str()))
        .collect()
}

/// Runs the gait of `values` (on `base`, over `ground`) through `source` as `job` runs its
/// candidates, and measures it; errors name `what`.
fn measure(
    job: &Optimise,
    base: &wormesh_core::GaitSpec,
    ground: &Ground,
    values: &[(&str, f64, &str)],
    source: &Source,
    what: &str,
) -> Result<Measured, StudyError> {
    let (gait, terrain) = gait_at(&job.formation, base, ground, values, what)?;
    let broken: Vec<(f64, String)> = job
        .constraints
        .iter()
        .filter_map(|c| c.broken(&job.formation, &gait))
        .collect();
    if !broken.is_empty() {
        let excess: f64 = broken.iter().map(|b| b.0).sum();
        let why: Vec<&str> = broken.iter().map(|b| b.1.as_str()).collect();
        return Ok(Measured {
            value: INFEASIBLE * (1.0 + excess),
            v_x_mm_s: 0.0,
            v_y_mm_s: 0.0,
            speed_mm_s: 0.0,
            heading_deg_per_cycle: 0.0,
            slip: None,
            cost_of_transport: None,
            infeasible: Some(why.join("; ")),
        });
    }
    let skip = if job.cycles >= 2.0 { 1 } else { 0 };
    let o = run(
        &job.formation,
        &gait,
        &terrain,
        source,
        &NoSlip,
        job.cycles,
        skip,
    )?;
    let value = job
        .objective
        .value(&o, gait.period(), job.formation.mass())
        .ok_or_else(|| StudyError::Invalid("no value of the objective".into()))?;
    Ok(Measured {
        value,
        v_x_mm_s: mm(o.v[0]),
        v_y_mm_s: mm(o.v[1]),
        speed_mm_s: mm(o.speed()),
        heading_deg_per_cycle: o.heading_per_cycle.to_degrees() + 0.0,
        slip: o.slip,
        cost_of_transport: cost_of_transport(&o, job.formation.mass()),
        infeasible: None,
    })
}

/// The best gait re-simulated on a second engine.
#[derive(Debug, Clone)]
pub struct Confirmation {
    /// The second engine.
    pub source: Source,
    /// The search's value of the best gait.
    pub first: f64,
    /// What the second engine measured, or why its run failed.
    pub measured: Result<Measured, String>,
    /// Whether the second engine's value is within [`CONFIRM_TOLERANCE`] of the first
    /// ([`relative_difference`]); false when its run failed.
    pub confirmed: bool,
}

impl Confirmation {
    /// The confirmation by `source` of the search's value `first`, from what `source`
    /// measured (or why its run failed).
    pub fn new(source: Source, first: f64, measured: Result<Measured, String>) -> Self {
        let confirmed = measured
            .as_ref()
            .is_ok_and(|m| relative_difference(first, m.value) <= CONFIRM_TOLERANCE);
        Self {
            source,
            first,
            measured,
            confirmed,
        }
    }

    /// The relative difference of the second engine's value (None when its run failed).
    pub fn relative_difference(&self) -> Option<f64> {
        self.measured
            .as_ref()
            .ok()
            .map(|m| relative_difference(self.first, m.value))
    }

    /// Its record in summary.json.
    fn json(&self) -> serde_json::Value {
        let mut v = match &self.measured {
            Ok(m) => m.json(),
            Err(_) => json!({}),
        };
        if let serde_json::Value::Object(map) = &mut v {
            map.insert("engine".into(), json!(self.source.name()));
            map.insert("search_value".into(), json!(self.first));
            map.insert(
                "relative_difference".into(),
                json!(self.relative_difference().filter(|r| r.is_finite())),
            );
            map.insert("tolerance".into(), json!(CONFIRM_TOLERANCE));
            map.insert("confirmed".into(), json!(self.confirmed));
            map.insert("error".into(), json!(self.measured.as_ref().err()));
        }
        v
    }

    /// A line saying whether it confirms the optimum (a warning when it does not).
    pub fn line(&self) -> String {
        let name = self.source.name();
        match &self.measured {
            Ok(m) => {
                let off = self
                    .relative_difference()
                    .map_or("".into(), |r| format!("{:.1} %", 100.0 * r));
                if self.confirmed {
                    format!(
                        "confirmed on {name}: {:.6} against {:.6} ({off} off, within {:.0} %)",
                        m.value,
                        self.first,
                        100.0 * CONFIRM_TOLERANCE
                    )
                } else {
                    format!(
                        "warning: not confirmed on {name}: {:.6} against {:.6} ({off} off, more than {:.0} %): the optimum may exploit an artefact of the search's engine",
                        m.value,
                        self.first,
                        100.0 * CONFIRM_TOLERANCE
                    )
                }
            }
            Err(e) => format!("warning: not confirmed on {name}: its run failed: {e}"),
        }
    }
}

/// Runs `job` into its folder: evaluations.csv (every candidate), history.csv and
/// history.png / .svg (the convergence), best.toml (the best gait, for `--gait`),
/// summary.json and run.json. A rerun with the same settings resumes (see the module);
/// Ctrl-C (`cancel`) keeps the finished evaluations.
pub fn optimise(
    job: &Optimise,
    progress: &dyn Progress,
    cancel: &Cancel,
) -> Result<Optimised, StudyError> {
    job.check()?;
    let (base, ground) = base_and_ground(&job.gait, &job.fixed, &job.terrain)?;
    let swept_friction = job.bounds.iter().any(|b| b.name == "friction");
    let label = ground.label(&job.source, swept_friction)?;
    for source in std::iter::once(&job.source).chain(&job.confirm) {
        ground.label(source, swept_friction)?;
        if let Some(engine) = source.engine() {
            engine.check(&job.formation)?;
        }
    }
    // Every corner of the box must be a valid gait before anything runs.
    let d = job.bounds.len();
    for corner in 0..1usize << d {
        let values: Vec<(f64, String)> = job
            .bounds
            .iter()
            .enumerate()
            .map(|(k, b)| {
                let v = if corner >> k & 1 == 1 { b.hi } else { b.lo };
                (v, value_text(v))
            })
            .collect();
        let at: Vec<(&str, f64, &str)> = job
            .bounds
            .iter()
            .zip(&values)
            .map(|(b, (v, t))| (b.name.as_str(), *v, t.as_str()))
            .collect();
        gait_at(&job.formation, &base, &ground, &at, "the bounds' corner")?;
    }
    let mut settings = json!({
        "base_gait": sweep::base_record(&base, &job.formation),
        "fixed": job.fixed,
        "bounds": job.bounds.iter().map(|b| json!({"name": b.name, "lo": b.lo, "hi": b.hi})).collect::<Vec<_>>(),
        "formation": FormationRecord::of(&job.formation),
        "terrain": ground.record(),
        "engine": sweep::source_record(&job.source),
        "cycles": job.cycles,
        "objective": job.objective.describe(),
        "constraints": job.constraints.iter().map(Constraint::describe).collect::<Vec<_>>(),
        "population": job.population,
        "seed": job.seed,
    });
    if let (Some(s), serde_json::Value::Object(map)) = (job.shard, &mut settings) {
        map.insert(
            "shard".into(),
            json!({ "index": s.index(), "count": s.count(), "seed": job.search_seed() }),
        );
    }
    let out = job.folder();
    let mut folder = RunFolder::claim(
        &out,
        "optimise",
        settings,
        job.provenance.clone(),
        Rerun::Resume,
        job.force,
    )?;
    let csv_path = out.join("evaluations.csv");
    let header = evaluations_header(job.bounds.iter().map(|b| b.name.as_str()));
    // The evaluations of an earlier run with the same settings (a torn last row dropped),
    // kept in the file and taken by their values.
    let mut kept = BTreeMap::new();
    if csv_path.is_file() {
        if !folder.resumed && !job.force {
            return folder.close(Err(StudyError::Invalid(format!(
                "{} has no record of the settings that made it: choose another --out, or add --force to replace it",
                csv_path.display()
            ))));
        }
        if folder.resumed {
            kept = sweep::read_rows(&csv_path, &header)?.0;
            // A smaller budget would end the search earlier and write fewer rows and
            // perhaps a worse best.toml over the earlier run's.
            if kept.len() > job.evaluations {
                return folder.close(Err(StudyError::Invalid(format!(
                    "{} holds {} evaluations of these settings, more than `--evaluations` = {}: \
                     rerun with --evaluations {} or more to go on, choose another --out, or add \
                     --force to start again",
                    csv_path.display(),
                    kept.len(),
                    job.evaluations,
                    kept.len()
                ))));
            }
        }
    }
    let cache: HashMap<Vec<String>, Vec<String>> = kept
        .values()
        .map(|row| (row[2..2 + d].to_vec(), row.clone()))
        .collect();
    sweep::write_rows(&csv_path, &header, &kept)?;
    folder.wrote(&csv_path)?;
    let io_error = |e: String| StudyError::Invalid(format!("{}: {e}", csv_path.display()));
    let writer = Mutex::new(csv::Writer::from_writer(
        std::fs::OpenOptions::new()
            .append(true)
            .open(&csv_path)
            .map_err(|e| io_error(e.to_string()))?,
    ));
    // New rows' provisional numbers follow the kept ones' (renumbered at the end).
    let made = AtomicUsize::new(kept.keys().next_back().map_or(0, |&k| k + 1));
    let done_before = AtomicUsize::new(0);
    let used: Mutex<Vec<Vec<String>>> = Mutex::new(Vec::new());
    let error: Mutex<Option<StudyError>> = Mutex::new(None);
    let best = Mutex::new(f64::NEG_INFINITY);
    let objective_index = 2 + d;
    let evaluate = |g: usize, x: &[f64]| -> Option<f64> {
        let texts: Vec<String> = x.iter().map(|&v| value_text(v)).collect();
        let row = if let Some(row) = cache.get(&texts) {
            done_before.fetch_add(1, Ordering::SeqCst);
            row.clone()
        } else {
            if cancel.is_cancelled() {
                return None;
            }
            let values = named(&job.bounds, x, &texts);
            let mut row = vec![
                made.fetch_add(1, Ordering::SeqCst).to_string(),
                g.to_string(),
            ];
            row.extend(texts.iter().cloned());
            match measure(job, &base, &ground, &values, &job.source, "candidate") {
                Ok(m) => row.extend(m.cells()),
                Err(e) => {
                    row.extend(std::iter::repeat_n(String::new(), COLUMNS.len() - 1));
                    row.push(format!("failed: {e}").replace([',', '\n'], ";"));
                }
            }
            let written = writer
                .lock()
                .map_err(|_| "poisoned".to_string())
                .and_then(|mut w| {
                    w.write_record(&row).map_err(|e| e.to_string())?;
                    w.flush().map_err(|e| e.to_string())
                });
            if let Err(e) = written {
                if let Ok(mut slot) = error.lock() {
                    slot.get_or_insert(io_error(e));
                }
                return None;
            }
            row
        };
        let value = row[objective_index].parse::<f64>().unwrap_or(WORST);
        if let Ok(mut b) = best.lock() {
            if value > *b && value > WORST {
                *b = value;
                progress.note(&format!("best {value:.6}"));
            }
        }
        progress.advance(1);
        if let Ok(mut u) = used.lock() {
            u.push(row);
        }
        Some(value)
    };
    progress.start("optimise", job.evaluations as u64);
    let bounds: Vec<(f64, f64)> = job.bounds.iter().map(|b| (b.lo, b.hi)).collect();
    let search = maximise(
        &bounds,
        job.population,
        job.search_seed(),
        job.evaluations,
        &evaluate,
        cancel,
    );
    progress.finish();
    if let Some(e) = error.into_inner().ok().flatten() {
        return folder.close(Err(e));
    }
    let search = match search {
        Ok(s) => s,
        Err(e) => return folder.close(Err(e)),
    };
    // In a deterministic order: by generation, then by the values.
    let mut rows = used
        .into_inner()
        .map_err(|_| StudyError::Invalid("evaluations poisoned".into()))?;
    rows.sort_by(|a, b| {
        let g = |r: &Vec<String>| r[1].parse::<usize>().unwrap_or(usize::MAX);
        g(a).cmp(&g(b)).then_with(|| a[2..2 + d].cmp(&b[2..2 + d]))
    });
    rows.dedup_by(|a, b| a[2..2 + d] == b[2..2 + d]);
    let rows: BTreeMap<usize, Vec<String>> = rows
        .into_iter()
        .enumerate()
        .map(|(k, mut r)| {
            r[0] = k.to_string();
            (k, r)
        })
        .collect();
    let result = write_results(
        job,
        (&base, &ground, &label, cancel),
        &mut folder,
        &header,
        rows,
        search,
        done_before.into_inner(),
    );
    match result {
        Ok(r) if r.interrupted => {
            folder.end(
                Status::Interrupted,
                Some(format!("{} evaluations", r.evaluations)),
            )?;
            Ok(r)
        }
        other => folder.close(other),
    }
}

/// Writes the results of `search` (its evaluations `rows`) into `folder`.
fn write_results(
    job: &Optimise,
    (base, ground, label, cancel): (&wormesh_core::GaitSpec, &Ground, &str, &Cancel),
    folder: &mut RunFolder,
    header: &[String],
    rows: BTreeMap<usize, Vec<String>>,
    search: Search,
    done_before: usize,
) -> Result<Optimised, StudyError> {
    let d = job.bounds.len();
    let out = job.folder();
    let csv_path = out.join("evaluations.csv");
    sweep::write_rows(&csv_path, header, &rows)?;
    let history_path = out.join("history.csv");
    let history: BTreeMap<usize, Vec<String>> = search
        .history
        .iter()
        .map(|g| {
            (
                g.generation,
                vec![
                    g.generation.to_string(),
                    g.evaluations.to_string(),
                    format!("{:.9}", g.best),
                    format!("{:.9}", g.generation_best),
                    format!("{:.9e}", g.sigma),
                ],
            )
        })
        .collect();
    let history_header: Vec<String> = HISTORY_COLUMNS.iter().map(|s| s.to_string()).collect();
    sweep::write_rows(&history_path, &history_header, &history)?;
    folder.wrote(&history_path)?;
    if !search.history.is_empty() {
        let series = |name: &str, value: fn(&Generation) -> f64| {
            Series::line(
                name,
                search
                    .history
                    .iter()
                    .map(|g| (g.evaluations as f64, value(g)))
                    .collect(),
            )
        };
        let objective = plot::ticks::tidy_numbers(&job.objective.describe());
        let [png, svg] = plot::write(
            &out.join("history"),
            &Plot::Lines(LinePlot {
                title: format!("Gait optimisation (CMA-ES): {objective}"),
                subtitle: format!(
                    "gait {}, {}; a dot a generation",
                    base.name.clone().unwrap_or_else(|| "gait".into()),
                    label,
                ),
                x: Axis::linear("evaluations"),
                y: Axis::linear(objective),
                series: vec![
                    series("best so far", |g| g.best),
                    series("generation's best", |g| g.generation_best).markers(),
                ],
                ..LinePlot::default()
            }),
        )?;
        folder.wrote(&png)?;
        folder.wrote(&svg)?;
    }
    let status = |r: &Vec<String>| r.last().cloned().unwrap_or_default();
    let infeasible = rows
        .values()
        .filter(|r| status(r).starts_with("infeasible"))
        .count();
    let failed = sweep::failed(&rows) - infeasible;
    let best_row = search.best.as_ref().and_then(|(x, _)| {
        let texts: Vec<String> = x.iter().map(|&v| value_text(v)).collect();
        rows.values().find(|r| r[2..2 + d] == texts[..]).cloned()
    });
    let best_gait = match &best_row {
        Some(row) => {
            let mut spec = base.clone();
            let mut on = Vec::new();
            for (b, text) in job.bounds.iter().zip(&row[2..2 + d]) {
                if b.name == "friction" {
                    on.push(format!("friction = {text}"));
                } else {
                    spec.set(&format!("{}={text}", b.name))?;
                }
            }
            let name = base.name.clone().unwrap_or_else(|| "gait".into());
            spec.name = Some(format!("{name} optimised"));
            spec.description = Some(format!(
                "{name} with the best {} found by wormesh optimise ({}, seed {})",
                job.objective.describe(),
                label,
                job.search_seed()
            ));
            let mut text = format!(
                "# wormesh optimise: {} = {} (evaluation {} of {})\n",
                job.objective.describe(),
                row[2 + d],
                row[0],
                rows.len()
            );
            if !on.is_empty() {
                text.push_str(&format!(
                    "# on ground with {} (a terrain file's, not the gait's)\n",
                    on.join(", ")
                ));
            }
            text.push_str(&spec.to_toml());
            let path = out.join("best.toml");
            std::fs::write(&path, text)
                .map_err(|e| StudyError::Invalid(format!("writing {}: {e}", path.display())))?;
            folder.wrote(&path)?;
            Some(path)
        }
        None => None,
    };
    // A stop asked for once the search has ended skips the confirmation: the run is
    // interrupted, and a rerun takes every evaluation from evaluations.csv and confirms.
    let interrupted = search.stopped == "interrupted"
        || (job.confirm.is_some() && best_row.is_some() && cancel.is_cancelled());
    // The best gait on the second engine (not for an interrupted search: its best is not
    // the search's yet).
    let confirmation = match (&search.best, &best_row, &job.confirm) {
        (Some((x, _)), Some(row), Some(second)) if !interrupted => {
            let texts = &row[2..2 + d];
            let first = row[2 + d].parse::<f64>().unwrap_or(f64::NAN);
            let measured = measure(
                job,
                base,
                ground,
                &named(&job.bounds, x, texts),
                second,
                "the best gait",
            )
            .map_err(|e| e.to_string());
            Some(Confirmation::new(second.clone(), first, measured))
        }
        _ => None,
    };
    let column = |name: &str| -> serde_json::Value {
        let k = header.iter().position(|h| h == name);
        best_row
            .as_ref()
            .zip(k)
            .and_then(|(r, k)| r[k].parse::<f64>().ok())
            .map_or(serde_json::Value::Null, |v| json!(v))
    };
    let summary = json!({
        "objective": job.objective.describe(),
        "best_value": column("objective"),
        "best": best_row.as_ref().map(|r| {
            job.bounds
                .iter()
                .zip(&r[2..2 + d])
                .map(|(b, t)| (b.name.clone(), json!(t.parse::<f64>().ok())))
                .collect::<serde_json::Map<_, _>>()
        }),
        "v_x_mm_s": column("v_x_mm_s"),
        "v_y_mm_s": column("v_y_mm_s"),
        "speed_mm_s": column("speed_mm_s"),
        "heading_deg_per_cycle": column("heading_deg_per_cycle"),
        "slip": column("slip"),
        "cost_of_transport": column("cost_of_transport"),
        "constraints": job.constraints.iter().map(Constraint::describe).collect::<Vec<_>>(),
        "feasible": best_row.as_ref().map(|r| !status(r).starts_with("infeasible")),
        "evaluations": rows.len(),
        "done_before": done_before,
        "failed": failed,
        "infeasible": infeasible,
        "generations": search.history.len(),
        "stopped": search.stopped,
        "interrupted": interrupted,
        "seed": job.seed,
        "restart_seed": job.shard.map(|_| job.search_seed()),
        "shard": job.shard.map(|s| s.to_string()),
        "population": job.population,
        "engine": job.source.name(),
        "confirm_engine": job.confirm.as_ref().map(Source::name),
        "confirmed": confirmation.as_ref().map(|c| c.confirmed),
        "confirmation": confirmation.as_ref().map(Confirmation::json),
        "best_gait": best_gait.as_ref().map(|p| p.display().to_string()),
        "evaluations_csv": csv_path.display().to_string(),
        "history_csv": history_path.display().to_string(),
        "provenance": job.provenance,
    });
    let summary_path = out.join("summary.json");
    wormesh_export::summary::write_json(&summary_path, &summary)?;
    folder.wrote(&summary_path)?;
    Ok(Optimised {
        evaluations: rows.len(),
        search,
        best_row,
        header: header.to_vec(),
        done_before,
        failed,
        interrupted,
        best_gait,
        confirmation,
        out,
    })
}

/// A sharded optimisation's restarts, merged.
#[derive(Debug, Clone)]
pub struct Restarts {
    /// The restarts (shards) merged.
    pub shards: usize,
    /// The restart with the best value (the lowest K of equal ones).
    pub best: Shard,
    /// Its best value.
    pub best_value: f64,
    /// The merged summary.json's contents.
    pub summary: serde_json::Value,
    /// The merged folder.
    pub out: PathBuf,
}

/// One shard's restart, as its folder holds it.
struct Restart {
    shard: Shard,
    folder: PathBuf,
    summary: serde_json::Value,
    evaluations: BTreeMap<usize, Vec<String>>,
    history: BTreeMap<usize, Vec<String>>,
}

/// The rows of `path` (with `header`), refused when its last row is torn.
fn whole_rows(
    s: Shard,
    path: &std::path::Path,
    header: &[String],
) -> Result<BTreeMap<usize, Vec<String>>, StudyError> {
    match sweep::read_rows(path, header)? {
        (rows, None) => Ok(rows),
        (_, Some(line)) => Err(StudyError::Invalid(format!(
            "shard {s}: {} has a torn last row (line {line}): rerun the shard to finish it",
            path.display()
        ))),
    }
}

/// Merges the restarts of a sharded optimisation in `job.dir` (the folders
/// `shard-K-of-N` of `optimise --shard`) into `job.out`: the best restart's best.toml and
/// summary.json (with every restart's best under `restarts`), every restart's
/// evaluations.csv and history.csv rows (a first column `restart`: K), the history plot
/// (each restart's best so far) and run.json. The best is the highest best value, equal
/// ones going to the lowest K. Refused, before anything is written, when a shard is
/// missing, unfinished, torn or made with other settings.
pub fn merge(job: &Merge) -> Result<Restarts, StudyError> {
    let (runs, settings) = shard_runs(&job.dir, "optimise", &job.provenance)?;
    let names: Vec<String> = settings["bounds"]
        .as_array()
        .map(|b| {
            b.iter()
                .filter_map(|b| b["name"].as_str().map(String::from))
                .collect()
        })
        .unwrap_or_default();
    let header = evaluations_header(names.iter().map(String::as_str));
    let history_header: Vec<String> = HISTORY_COLUMNS.iter().map(|s| s.to_string()).collect();
    let mut restarts = Vec::new();
    for (s, folder, _) in runs {
        let path = folder.join("summary.json");
        let text = std::fs::read_to_string(&path).map_err(|error| StudyError::Read {
            path: path.clone(),
            error,
        })?;
        let summary: serde_json::Value = serde_json::from_str(&text).map_err(|e| {
            StudyError::Invalid(format!(
                "shard {s}: {} is not a summary: {e}",
                path.display()
            ))
        })?;
        restarts.push(Restart {
            shard: s,
            evaluations: whole_rows(s, &folder.join("evaluations.csv"), &header)?,
            history: whole_rows(s, &folder.join("history.csv"), &history_header)?,
            folder,
            summary,
        });
    }
    let mut best: Option<(&Restart, f64)> = None;
    for r in &restarts {
        if let Some(v) = r.summary["best_value"].as_f64() {
            if best.is_none_or(|(_, b)| v > b) {
                best = Some((r, v));
            }
        }
    }
    let (winner, best_value) = best.ok_or_else(|| {
        StudyError::Invalid(format!(
            "no restart in {} evaluated a candidate: nothing to merge",
            job.dir.display()
        ))
    })?;
    let toml_path = winner.folder.join("best.toml");
    let best_toml = std::fs::read(&toml_path).map_err(|error| StudyError::Read {
        path: toml_path,
        error,
    })?;
    let mut single = settings.clone();
    if let serde_json::Value::Object(map) = &mut single {
        map.insert("shards".into(), json!(restarts.len()));
    }
    let mut folder = job.claim("optimise merge", single)?;
    let out = job.out.clone();
    let result = (|| -> Result<Restarts, StudyError> {
        let best_path = out.join("best.toml");
        std::fs::write(&best_path, &best_toml)
            .map_err(|e| StudyError::Invalid(format!("writing {}: {e}", best_path.display())))?;
        folder.wrote(&best_path)?;
        let tagged = |header: &[String], pick: fn(&Restart) -> &BTreeMap<usize, Vec<String>>| {
            let header: Vec<String> = std::iter::once("restart".to_string())
                .chain(header.iter().cloned())
                .collect();
            let rows: BTreeMap<usize, Vec<String>> = restarts
                .iter()
                .flat_map(|r| {
                    pick(r).values().map(move |row| {
                        std::iter::once(r.shard.index().to_string())
                            .chain(row.iter().cloned())
                            .collect::<Vec<String>>()
                    })
                })
                .enumerate()
                .collect();
            (header, rows)
        };
        let csv_path = out.join("evaluations.csv");
        let (h, rows) = tagged(&header, |r| &r.evaluations);
        sweep::write_rows(&csv_path, &h, &rows)?;
        folder.wrote(&csv_path)?;
        let history_path = out.join("history.csv");
        let (h, rows) = tagged(&history_header, |r| &r.history);
        sweep::write_rows(&history_path, &h, &rows)?;
        folder.wrote(&history_path)?;
        let objective = winner.summary["objective"].as_str().unwrap_or("objective");
        let series: Vec<Series> = restarts
            .iter()
            .filter(|r| !r.history.is_empty())
            .map(|r| {
                Series::line(
                    format!("restart {}", r.shard),
                    r.history
                        .values()
                        .filter_map(|g| Some((g.get(1)?.parse().ok()?, g.get(2)?.parse().ok()?)))
                        .collect(),
                )
            })
            .collect();
        if !series.is_empty() {
            let objective = plot::ticks::tidy_numbers(objective);
            let [png, svg] = plot::write(
                &out.join("history"),
                &Plot::Lines(LinePlot {
                    title: format!("Gait optimisation (CMA-ES): {objective}"),
                    subtitle: format!(
                        "{} restarts, {}: each one's best so far",
                        restarts.len(),
                        winner.summary["engine"].as_str().unwrap_or("engine")
                    ),
                    x: Axis::linear("evaluations (of the restart)"),
                    y: Axis::linear(objective),
                    series,
                    ..LinePlot::default()
                }),
            )?;
            folder.wrote(&png)?;
            folder.wrote(&svg)?;
        }
        let listed: Vec<serde_json::Value> = restarts
            .iter()
            .map(|r| {
                let v = &r.summary;
                json!({
                    "shard": r.shard.to_string(),
                    "seed": v["restart_seed"],
                    "best_value": v["best_value"],
                    "best": v["best"],
                    "confirmed": v["confirmed"],
                    "evaluations": v["evaluations"],
                    "stopped": v["stopped"],
                    "folder": r.folder.display().to_string(),
                })
            })
            .collect();
        let count = |key: &str| -> u64 {
            restarts
                .iter()
                .filter_map(|r| r.summary[key].as_u64())
                .sum()
        };
        let mut summary = winner.summary.clone();
        if let serde_json::Value::Object(map) = &mut summary {
            for (key, value) in [
                ("best_restart", json!(winner.shard.to_string())),
                ("shards", json!(restarts.len())),
                ("restarts", json!(listed)),
                ("evaluations", json!(count("evaluations"))),
                ("failed", json!(count("failed"))),
                ("generations", json!(count("generations"))),
                ("done_before", json!(0)),
                ("shard", serde_json::Value::Null),
                ("best_gait", json!(best_path.display().to_string())),
                ("evaluations_csv", json!(csv_path.display().to_string())),
                ("history_csv", json!(history_path.display().to_string())),
                ("provenance", json!(job.provenance)),
            ] {
                map.insert(key.into(), value);
            }
        }
        let summary_path = out.join("summary.json");
        wormesh_export::summary::write_json(&summary_path, &summary)?;
        folder.wrote(&summary_path)?;
        Ok(Restarts {
            shards: restarts.len(),
            best: winner.shard,
            best_value,
            summary,
            out: out.clone(),
        })
    })();
    folder.close(result)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::AtomicU64;

    /// An outcome moving at `v` m/s with `power` W in the ground and `slip`.
    fn outcome(v: [f64; 2], power: Option<f64>, slip: Option<f64>) -> crate::Outcome {
        crate::Outcome {
            v,
            heading_per_cycle: 0.0,
            turning_radius: None,
            ends: [0.0; 2],
            slip,
            ground_power: power,
            frame_heading: 0.0,
            trajectory: Default::default(),
        }
    }

    #[test]
    fn cost_of_transport_and_weighted_sums_by_hand() {
        // 3, 4 mm/s: 5 mm/s; 0.1 W on 4.45 kg: 0.1 / (4.45 x 9.81 x 0.005) = 0.458142.
        let o = outcome([0.003, 0.004], Some(0.1), Some(0.6));
        let cot = Objective::CostOfTransport.value(&o, 4.0, 4.45).unwrap();
        assert!((cot + 0.1 / (4.45 * 9.81 * 0.005)).abs() < 1e-12, "{cot}");
        assert!((cot + 0.458142).abs() < 1e-6);
        let sum = Objective::parse("speed-along=90 + 2*slip + -0.5*cost-of-transport").unwrap();
        assert_eq!(
            sum,
            Objective::Sum(vec![
                (1.0, Objective::SpeedAlong(std::f64::consts::FRAC_PI_2)),
                (2.0, Objective::Slip),
                (-0.5, Objective::CostOfTransport),
            ])
        );
        // 4 mm/s along +y, minus 2 x 0.6, minus -0.5 x 0.458142.
        let v = sum.value(&o, 4.0, 4.45).unwrap();
        assert!((v - (4.0 - 1.2 + 0.5 * 0.458142)).abs() < 1e-6, "{v}");
        assert!(
            sum.needs_engine()
                && !Objective::parse("speed + turn-rate")
                    .unwrap()
                    .needs_engine()
        );
        // The kinematic model has neither; a still gait has no cost of transport.
        assert!(sum
            .value(&outcome([0.003, 0.004], None, None), 4.0, 4.45)
            .is_none());
        assert!(Objective::CostOfTransport
            .value(&outcome([0.0, 0.0], Some(0.1), Some(0.0)), 4.0, 4.45)
            .is_none());
        for (bad, wants) in [
            ("x*speed", "the weight of `x*speed`"),
            ("0*speed", "non-zero"),
            ("speed + fast", "`--objective fast` is unknown"),
        ] {
            let e = Objective::parse(bad).unwrap_err().to_string();
            assert!(e.contains(wants), "{bad}: {e}");
        }
    }

    #[test]
    fn constraints_are_checked_on_the_gait_by_hand() {
        let imc = Formation::imc();
        // fig9a: A_v = pi/40 (4.5 deg) and A_h = pi/60 (3 deg) per universal joint.
        let g = Gait::preset("fig9a", &imc).unwrap();
        let tight = Constraint::parse("max-amplitude=4").unwrap();
        let (excess, why) = tight.broken(&imc, &g).unwrap();
        assert!((excess - (4.5 / 4.0 - 1.0)).abs() < 1e-9, "{excess}");
        assert!(why.contains("4.50 deg is above 4.00 deg"), "{why}");
        assert!(Constraint::parse("max-amplitude=0.025pi")
            .unwrap()
            .broken(&imc, &g)
            .is_none());
        // A flat gait lifts nothing; fig9a lifts its CMs by some mm.
        let mut flat = wormesh_core::gait::presets::spec("gait", "fig9a").unwrap();
        flat.set("A_v=0").unwrap();
        flat.set("A_h=0").unwrap();
        let flat = Gait::resolve(&flat, &imc).unwrap();
        let lift = clearance(&imc, &g);
        assert!(clearance(&imc, &flat) < 1e-9 && lift > 2e-3, "{lift} m");
        let high = Constraint::MinClearance(2.0 * lift);
        let (excess, _) = high.broken(&imc, &g).unwrap();
        assert!((excess - 0.5).abs() < 1e-9, "{excess}");
        assert!(Constraint::MinClearance(0.5 * lift)
            .broken(&imc, &g)
            .is_none());
        for (bad, wants) in [
            ("max-amplitude=100deg", "(0, 90] deg"),
            ("min-clearance=-1", "(0, 500] mm"),
            ("height=3", "max-amplitude=ANGLE"),
        ] {
            let e = Constraint::parse(bad).unwrap_err().to_string();
            assert!(e.contains(wants), "{bad}: {e}");
        }
    }

    #[test]
    fn the_search_finds_a_known_optimum_inside_and_on_the_bounds_to_1e_3() {
        // Inside: a tilted, ill-conditioned paraboloid in 3 dimensions.
        let f = |_: usize, x: &[f64]| {
            let (a, b, c) = (x[0] - 0.25, x[1] + 1.5, x[2] - 2.0);
            Some(-(a * a + 30.0 * b * b + 4.0 * c * c + 3.0 * a * b))
        };
        let bounds = [(0.0, 1.0), (-2.0, 2.0), (0.0, 6.3)];
        let s = maximise(&bounds, None, 3, 4000, &f, &Cancel::new()).unwrap();
        let (x, v) = s.best.unwrap();
        for (got, want) in x.iter().zip([0.25, -1.5, 2.0]) {
            assert!((got - want).abs() < 1e-3, "{x:?}");
        }
        assert!(v > -1e-6 && v <= 0.0);
        assert!(s.history.windows(2).all(|w| w[1].best >= w[0].best));
        // On a bound: the slope rises to x = 1 (reached through the reflection).
        let g = |_: usize, x: &[f64]| Some(x[0] - (x[1] - 0.5).powi(2));
        let s = maximise(
            &[(0.0, 1.0), (0.0, 1.0)],
            Some(8),
            1,
            2000,
            &g,
            &Cancel::new(),
        )
        .unwrap();
        let (x, _) = s.best.unwrap();
        assert!(
            (x[0] - 1.0).abs() < 1e-3 && (x[1] - 0.5).abs() < 1e-3,
            "{x:?}"
        );
        // The same seed, the same search.
        let again = maximise(
            &[(0.0, 1.0), (0.0, 1.0)],
            Some(8),
            1,
            2000,
            &g,
            &Cancel::new(),
        )
        .unwrap();
        assert_eq!(again.best.unwrap().0, x);
    }

    #[test]
    fn confirmation_is_relative_to_the_search_value_and_keeps_its_sign() {
        assert!((relative_difference(2.0, 1.6) - 0.2).abs() < 1e-12);
        assert!((relative_difference(-2.0, -2.4) - 0.2).abs() < 1e-12);
        assert!(relative_difference(2.0, 1.4) > CONFIRM_TOLERANCE);
        // The other way is never within 25 %: 2 against -2 is 200 % off.
        assert_eq!(relative_difference(2.0, -2.0), 2.0);
        assert!(relative_difference(1.0, -0.1) > CONFIRM_TOLERANCE);
        assert_eq!(relative_difference(0.0, 0.0), 0.0);
        assert!(relative_difference(0.0, 1e-9).is_infinite());
        // The second engine: rapier for the others, shape for rapier.
        for (search, second) in [
            ("kinematics", "rapier"),
            ("shape", "rapier"),
            ("shape-inertial", "rapier"),
            ("rapier", "shape"),
            ("rapier-firmware", "shape"),
        ] {
            let s = Source::parse(search).unwrap();
            assert_eq!(second_engine(&s).name(), second);
            assert_eq!(parse_confirm(None, &s).unwrap().unwrap().name(), second);
        }
        let shape = Source::parse("shape").unwrap();
        assert_eq!(parse_confirm(Some("none"), &shape).unwrap(), None);
        assert_eq!(
            parse_confirm(Some("shape-inertial"), &shape).unwrap(),
            Some(Source::parse("shape-inertial").unwrap())
        );
        let err = parse_confirm(Some("fast"), &shape).unwrap_err().to_string();
        assert!(
            err.contains("--confirm-engine fast") && err.contains("none"),
            "{err}"
        );
    }

    #[test]
    fn an_unconfirmed_optimum_warns_and_a_confirmed_one_does_not() {
        let measured = |value| Measured {
            value,
            v_x_mm_s: 0.0,
            v_y_mm_s: value,
            speed_mm_s: value,
            heading_deg_per_cycle: 0.0,
            slip: None,
            cost_of_transport: None,
            infeasible: None,
        };
        let c = |first, m| Confirmation::new(Source::parse("rapier").unwrap(), first, m);
        let ok = c(2.0, Ok(measured(1.8)));
        assert!(ok.confirmed, "{}", ok.line());
        assert!(ok
            .line()
            .starts_with("confirmed on rapier: 1.800000 against 2.000000 (10.0 % off"));
        assert_eq!(ok.json()["confirmed"], true);
        let rel = ok.json()["relative_difference"].as_f64().unwrap();
        assert!((rel - 0.1).abs() < 1e-12, "{rel}");
        let off = c(2.0, Ok(measured(-2.0)));
        assert!(!off.confirmed);
        assert!(
            off.line().starts_with("warning: not confirmed on rapier"),
            "{}",
            off.line()
        );
        assert!(
            off.line().contains("200.0 % off, more than 25 %"),
            "{}",
            off.line()
        );
        let failed = c(2.0, Err("the rapier engine diverged".into()));
        assert!(!failed.confirmed && failed.relative_difference().is_none());
        assert!(failed
            .line()
            .contains("its run failed: the rapier engine diverged"));
        assert_eq!(failed.json()["error"], "the rapier engine diverged");
        assert!(failed.json()["value"].is_null());
    }

    #[test]
    fn a_stop_before_the_confirmation_interrupts_and_a_rerun_confirms() {
        let dir = std::env::temp_dir().join(format!("wormesh-confirm-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let job = Optimise {
            bounds: vec![parse_bound("beta=0..2pi").unwrap()],
            fixed: vec![],
            gait: "fig9a".into(),
            formation: Formation::imc(),
            terrain: TerrainSpec::default(),
            source: Source::Kinematics,
            cycles: 1.0,
            objective: Objective::SpeedAlong(0.5 * std::f64::consts::PI),
            constraints: Vec::new(),
            evaluations: 12,
            population: Some(6),
            seed: 3,
            confirm: Some(Source::parse("shape").unwrap()),
            shard: None,
            out: dir.clone(),
            force: false,
            provenance: Provenance::new(vec!["test".into()]),
        };
        // The stop comes with the last evaluation of the budget.
        let cancel = Cancel::new();
        let stop = StopAfter {
            after: 12,
            done: AtomicU64::new(0),
            cancel: cancel.clone(),
        };
        let cut = optimise(&job, &stop, &cancel).unwrap();
        assert_eq!(cut.search.stopped, "evaluations");
        assert!(cut.interrupted && cut.confirmation.is_none());
        assert!(dir.join("best.toml").is_file());
        let record = std::fs::read_to_string(dir.join("run.json")).unwrap();
        assert!(record.contains("\"interrupted\""), "{record}");
        let again = optimise(&job, &crate::progress::Silent, &Cancel::new()).unwrap();
        assert_eq!(again.done_before, 12);
        assert!(!again.interrupted);
        let c = again.confirmation.expect("confirmed on the rerun");
        assert_eq!(c.source.name(), "shape");
        assert!(c.measured.is_ok(), "{:?}", c.measured);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_restarts_seed_depends_on_the_seed_and_its_number_only() {
        let s = |k, n| Shard::new(k, n).unwrap();
        assert_eq!(restart_seed(7, s(1, 4)), 7);
        assert_eq!(restart_seed(7, s(2, 4)), restart_seed(7, s(2, 9)));
        assert_eq!(restart_seed(7, s(2, 4)), 7 + 0x9E37_79B9_7F4A_7C15);
        let seeds: std::collections::BTreeSet<u64> = (1..=100)
            .map(|k| restart_seed(u64::MAX, s(k, 100)))
            .collect();
        assert_eq!(seeds.len(), 100);
    }

    /// Asks to stop once `after` evaluations are done.
    struct StopAfter {
        after: u64,
        done: AtomicU64,
        cancel: Cancel,
    }

    impl Progress for StopAfter {
        fn advance(&self, n: u64) {
            if self.done.fetch_add(n, Ordering::SeqCst) + n >= self.after {
                self.cancel.cancel();
            }
        }
    }

    #[test]
    fn an_interrupted_search_resumed_ends_as_an_uninterrupted_one() {
        let dir = std::env::temp_dir().join(format!("wormesh-optimise-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let job = |out: &str| Optimise {
            bounds: vec![
                parse_bound("beta=0..2pi").unwrap(),
                parse_bound("A_h=0..pi/30").unwrap(),
            ],
            fixed: vec![],
            gait: "fig9a".into(),
            formation: Formation::imc(),
            terrain: TerrainSpec::default(),
            source: Source::Kinematics,
            cycles: 2.0,
            objective: Objective::SpeedAlong(0.0),
            constraints: Vec::new(),
            evaluations: 120,
            population: Some(6),
            seed: 11,
            confirm: None,
            shard: None,
            out: dir.join(out),
            force: false,
            provenance: Provenance::new(vec!["test".into()]),
        };
        let files = |out: &str| -> Vec<String> {
            ["evaluations.csv", "history.csv", "best.toml"]
                .iter()
                .map(|f| std::fs::read_to_string(dir.join(out).join(f)).unwrap())
                .collect()
        };
        let whole = optimise(&job("whole"), &crate::progress::Silent, &Cancel::new()).unwrap();
        assert!(!whole.interrupted && whole.search.evaluations == 120);
        let cancel = Cancel::new();
        let stop = StopAfter {
            after: 50,
            done: AtomicU64::new(0),
            cancel: cancel.clone(),
        };
        let cut = optimise(&job("cut"), &stop, &cancel).unwrap();
        assert!(cut.interrupted, "{}", cut.search.stopped);
        let record = std::fs::read_to_string(dir.join("cut/run.json")).unwrap();
        assert!(record.contains("\"interrupted\""), "{record}");
        let kept = std::fs::read_to_string(dir.join("cut/evaluations.csv")).unwrap();
        let kept = kept.lines().count() - 1;
        assert_eq!(cut.evaluations, kept);
        assert!((50..120).contains(&kept), "{kept} evaluations kept");
        // Resumed and interrupted again: the kept evaluations stay in the file.
        let cancel = Cancel::new();
        let stop = StopAfter {
            after: 90,
            done: AtomicU64::new(0),
            cancel: cancel.clone(),
        };
        let again = optimise(&job("cut"), &stop, &cancel).unwrap();
        assert!(again.interrupted && again.done_before == kept);
        let kept = again.evaluations;
        assert!((90..120).contains(&kept), "{kept} evaluations kept");
        let resumed = optimise(&job("cut"), &crate::progress::Silent, &Cancel::new()).unwrap();
        assert_eq!(resumed.done_before, kept);
        assert!(!resumed.interrupted);
        assert_eq!(files("cut"), files("whole"));
        assert_eq!(resumed.search.best, whole.search.best);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
