//! Summaries as JSON: the motion of a gait as every summary reports it ([`Motion`]), the
//! summaries of `predict`, `simulate` and `shape`, and the provenance every result
//! records ([`Provenance`]). Millimetres, degrees and seconds; every key in
//! docs/outputs.md.

use crate::mm;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use wormesh_core::kinematics::Prediction;
use wormesh_core::{Formation, Gait};

/// Where a result came from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Provenance {
    /// The wormesh version.
    pub wormesh: String,
    /// The git commit it was built from (with `-dirty` for uncommitted changes), when
    /// built from a checkout.
    pub commit: Option<String>,
    /// The command line (or the library call) that made it.
    pub command: Vec<String>,
}

impl Provenance {
    /// This build's provenance for a result made by `command`.
    pub fn new(command: Vec<String>) -> Self {
        Self {
            wormesh: env!("CARGO_PKG_VERSION").to_string(),
            commit: option_env!("WORMESH_GIT_COMMIT")
                .filter(|c| !c.is_empty())
                .map(String::from),
            command,
        }
    }

    /// The provenance of the running program's own command line.
    pub fn of_this_process() -> Self {
        Self::new(std::env::args().collect())
    }
}

/// The motion of a gait in the gait frame (y along the active chains), the keys shared
/// by every summary of motion.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Motion {
    /// The gait's name.
    pub gait: String,
    /// The formation's name.
    pub formation: String,
    /// The active chains, `x` or `y`.
    pub active: String,
    /// The mechanism mapping of the gait (`linear` or `ideal`).
    pub mechanism: String,
    /// v_x, transverse to the active chains, mm/s.
    pub v_x_mm_s: f64,
    /// v_y, along the active chains, mm/s.
    pub v_y_mm_s: f64,
    /// Speed, mm/s.
    pub speed_mm_s: f64,
    /// Direction of motion from +x, degrees.
    pub direction_deg: f64,
    /// Heading rate, counter-clockwise, deg/s.
    pub omega_deg_s: f64,
    /// Heading change per cycle, degrees.
    pub heading_deg_per_cycle: f64,
    /// Turning radius, mm (None when straight).
    pub turning_radius_mm: Option<f64>,
    /// Cycles the figures cover.
    pub cycles: f64,
    /// Wave period, s.
    pub period_s: f64,
}

impl Motion {
    /// The motion `v` (m/s, gait frame), `omega` (rad/s), heading change per cycle (rad)
    /// and turning radius (m) of `gait` on `formation` over `cycles` cycles.
    pub fn new(
        formation: &Formation,
        gait: &Gait,
        v: [f64; 2],
        omega: f64,
        heading_per_cycle: f64,
        turning_radius: Option<f64>,
        cycles: f64,
    ) -> Self {
        let [vx, vy] = v;
        Self {
            gait: gait.name.clone(),
            formation: formation.name.clone(),
            active: format!("{:?}", gait.active).to_lowercase(),
            mechanism: gait.mechanism.name().to_string(),
            v_x_mm_s: mm(vx),
            v_y_mm_s: mm(vy),
            speed_mm_s: mm(vx.hypot(vy)),
            direction_deg: (vy + 0.0).atan2(vx + 0.0).to_degrees(),
            omega_deg_s: omega.to_degrees() + 0.0,
            heading_deg_per_cycle: heading_per_cycle.to_degrees() + 0.0,
            turning_radius_mm: turning_radius.map(mm),
            cycles,
            period_s: gait.period(),
        }
    }
}

/// The summary of `wormesh predict`: the kinematic model's twist and side velocities.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PredictionSummary {
    /// The motion.
    #[serde(flatten)]
    pub motion: Motion,
    /// The side-velocity model.
    pub model: String,
    /// Instantaneous centre of rotation in the gait frame, mm (None when straight).
    pub icr_mm: Option<[f64; 2]>,
    /// V_L of Eq. 6, mm/s.
    #[serde(rename = "V_L_mm_s")]
    pub v_l_mm_s: f64,
    /// V_R of Eq. 6, mm/s.
    #[serde(rename = "V_R_mm_s")]
    pub v_r_mm_s: f64,
    /// V of each chain (F, M, B), mm/s.
    #[serde(rename = "V_chains_mm_s")]
    pub v_chains_mm_s: Vec<f64>,
    /// Travel per cycle of the first chain ends, mm.
    pub first_ends_mm_per_cycle: f64,
    /// Travel per cycle of the last chain ends, mm.
    pub last_ends_mm_per_cycle: f64,
    /// a of Fig. 7, mm.
    pub a_mm: f64,
    /// b of Fig. 7, mm.
    pub b_mm: f64,
    /// c of Fig. 7, mm.
    pub c_mm: f64,
    /// The trajectory file.
    pub trajectory_csv: String,
    /// What made it.
    pub provenance: Provenance,
}

impl PredictionSummary {
    /// The summary of prediction `p` of `gait` on `formation`, its trajectory in `csv`.
    pub fn new(
        formation: &Formation,
        gait: &Gait,
        p: &Prediction,
        csv: &str,
        provenance: Provenance,
    ) -> Self {
        let t = &p.twist;
        Self {
            motion: Motion::new(
                formation,
                gait,
                [t.v_x, t.v_y],
                t.omega,
                p.heading_per_cycle(),
                p.turning_radius(),
                p.cycles,
            ),
            model: p.model.clone(),
            icr_mm: p.icr().map(|c| [mm(c[0]), mm(c[1])]),
            v_l_mm_s: mm(p.sides.v_l),
            v_r_mm_s: mm(p.sides.v_r),
            v_chains_mm_s: p.sides.v_chains.iter().map(|v| mm(*v)).collect(),
            first_ends_mm_per_cycle: mm(p.sides.v_l.abs() * p.period),
            last_ends_mm_per_cycle: mm(p.sides.v_r.abs() * p.period),
            a_mm: mm(p.geometry.a),
            b_mm: mm(p.geometry.b),
            c_mm: mm(p.geometry.c),
            trajectory_csv: csv.to_string(),
            provenance,
        }
    }
}

/// The summary of `wormesh simulate`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SimulationSummary {
    /// The motion over the whole cycles after the skipped ones.
    #[serde(flatten)]
    pub motion: Motion,
    /// Travel per cycle of the first chain ends (Fig. 7's P1, P3, P5), mm.
    pub first_ends_mm_per_cycle: f64,
    /// Travel per cycle of the last chain ends (P2, P4, P6), mm.
    pub last_ends_mm_per_cycle: f64,
    /// The engine (`shape`, `shape-inertial`, `rapier`, `rapier-firmware`).
    pub engine: String,
    /// The engine in words.
    pub engine_label: String,
    /// The rapier engine's drive (`servo` or `firmware`), None for the shape engine.
    pub drive: Option<String>,
    /// The engine's settings (time step, substeps, ...), SI.
    pub engine_settings: BTreeMap<String, f64>,
    /// The terrain.
    pub terrain: String,
    /// Simulated time, s.
    pub sim_s: f64,
    /// Wall time of the whole run, outputs included, s.
    pub wall_s: f64,
    /// Simulated over wall time.
    pub real_time_factor: f64,
    /// Time step, s.
    pub dt_s: f64,
    /// Cycles simulated.
    pub cycles_simulated: f64,
    /// Cycles left out of the averages at the start.
    pub skip_cycles: usize,
    /// Load-weighted contact slip over the body speed (None when the body did not move).
    pub slip: Option<f64>,
    /// Mean travel per cycle of every CM, mm.
    pub per_cycle_displacement_mm: BTreeMap<String, f64>,
    /// Smallest and largest normal force of a loaded contact point, N.
    pub normal_force_range_n: [f64; 2],
    /// Deepest penetration, mm.
    pub max_sinkage_mm: f64,
    /// Fewest and most loaded contact points at once.
    pub loaded_contacts_range: [usize; 2],
    /// Largest loop-closure gap: the solved shapes' (shape engine) or the welds' (rapier), mm.
    pub closure_residual_mm: f64,
    /// RMS joint tracking error after the first cycle, degrees (rapier).
    pub joint_tracking_rms_deg: Option<f64>,
    /// Largest joint tracking error, degrees (rapier).
    pub joint_tracking_max_deg: Option<f64>,
    /// RMS gap of the loop welds, mm (rapier).
    pub loop_gap_rms_mm: Option<f64>,
    /// Largest gap of the loop welds, mm (rapier).
    pub loop_gap_max_mm: Option<f64>,
    /// Whether the run was interrupted (the figures cover the finished cycles).
    pub interrupted: bool,
    /// The trajectory file.
    pub trajectory_csv: String,
    /// What made it.
    pub provenance: Provenance,
}

/// The summary of `wormesh shape`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ShapeSummary {
    /// The gait's name.
    pub gait: String,
    /// The formation's name.
    pub formation: String,
    /// Closure equations (six per loop).
    pub closure_equations: usize,
    /// Free angles (passive rolls, soft yaw holds).
    pub free_angles: usize,
    /// Largest closure residual, mm.
    pub residual_mm: f64,
    /// Largest closure residual in orientation, degrees.
    pub residual_deg: f64,
    /// Whether every loop closes (residuals below 1e-9).
    pub closed: bool,
    /// Largest passive hinge angle, degrees.
    pub max_passive_angle_deg: f64,
    /// The passive roll range, degrees.
    pub passive_range_deg: f64,
    /// Largest spring energy, mJ.
    #[serde(rename = "max_energy_mJ")]
    pub max_energy_mj: f64,
    /// Most Newton iterations of an instant.
    pub max_iterations: usize,
    /// Instants solved.
    pub samples: usize,
    /// The shape file.
    pub shape_csv: String,
    /// What made it.
    pub provenance: Provenance,
}

/// Writes `value` as pretty JSON (and a final newline) to `path`.
pub fn write_json(
    path: &std::path::Path,
    value: &impl Serialize,
) -> Result<(), crate::ExportError> {
    let text =
        serde_json::to_string_pretty(value).map_err(|e| crate::ExportError::io(path, e.into()))?;
    crate::write_file(path, &(text + "\n"))
}
