//! Summaries as JSON: the motion of a gait as every summary reports it ([`Motion`]), the
//! summaries of `predict`, `simulate` and `shape`, and the provenance every result
//! records ([`Provenance`]). Millimetres, degrees and seconds; every key in
//! docs/outputs.md.

use crate::mm;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use wormesh_core::kinematics::Prediction;
use wormesh_core::{Formation, Gait};
use wormesh_sim::EngineConfig;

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

/// A gait as it was run: every resolved value, SI (rad, rad/s), amplitudes per
/// universal joint.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GaitRecord {
    /// Its name.
    pub name: String,
    /// Its description.
    pub description: String,
    /// The active chains, `x` or `y`.
    pub active: String,
    /// The basis its amplitudes were written in (`joint` or `module`).
    pub basis: String,
    /// The mechanism mapping (`linear` or `ideal`).
    pub mechanism: String,
    /// Temporal frequency w, rad/s.
    pub w_rad_s: f64,
    /// Phase shift beta, rad.
    pub beta_rad: f64,
    /// Phase difference sigma, rad.
    pub sigma_rad: f64,
    /// Every active JM's wave.
    pub jms: Vec<JmWaveRecord>,
}

/// One active JM's wave (Eq. 1), per universal joint.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct JmWaveRecord {
    /// The JM (`Mjy1`).
    pub jm: String,
    /// Pitch amplitude, rad.
    pub a_v_rad: f64,
    /// Yaw amplitude, rad.
    pub a_h_rad: f64,
    /// Phase beta (i - 1), rad.
    pub phase_rad: f64,
}

impl GaitRecord {
    /// The record of `gait` on `formation`.
    pub fn of(formation: &Formation, gait: &Gait) -> Self {
        Self {
            name: gait.name.clone(),
            description: gait.description.clone(),
            active: format!("{:?}", gait.active).to_lowercase(),
            basis: gait.basis.name().to_string(),
            mechanism: gait.mechanism.name().to_string(),
            w_rad_s: gait.w,
            beta_rad: gait.beta,
            sigma_rad: gait.sigma,
            jms: formation
                .jms()
                .iter()
                .enumerate()
                .filter_map(|(k, m)| {
                    let w = gait.wave(k)?;
                    Some(JmWaveRecord {
                        jm: m.name.clone(),
                        a_v_rad: w.a_v,
                        a_h_rad: w.a_h,
                        phase_rad: w.phase,
                    })
                })
                .collect(),
        }
    }
}

/// A formation as it was run: its CMs and morphology, SI.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FormationRecord {
    /// Its name.
    pub name: String,
    /// The CMs' grid places `[i, j]`.
    pub cells: Vec<[usize; 2]>,
    /// CM edge length, m.
    pub cm_size_m: f64,
    /// CM mass, kg.
    pub cm_mass_kg: f64,
    /// JM length between the CM faces, m.
    pub jm_length_m: f64,
    /// JM height, m.
    pub jm_height_m: f64,
    /// JM mass, kg.
    pub jm_mass_kg: f64,
    /// Pitch, yaw and roll ranges of one joint, rad.
    pub limits_rad: [f64; 3],
    /// Passive roll spring and the inactive JMs' soft yaw hold, N m/rad.
    pub stiffness_nm_per_rad: [f64; 2],
    /// The passive yaw joints Y_Pi (stiffness N m/rad, damping N m s/rad), when modelled
    /// (absent from the record otherwise).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub passive_yaw: Option<[f64; 2]>,
}

impl FormationRecord {
    /// The record of `formation`.
    pub fn of(formation: &Formation) -> Self {
        let m = &formation.morphology;
        Self {
            name: formation.name.clone(),
            cells: formation.cells().iter().map(|c| [c.i, c.j]).collect(),
            cm_size_m: m.cm_size,
            cm_mass_kg: m.cm_mass,
            jm_length_m: m.jm_length,
            jm_height_m: m.jm_height,
            jm_mass_kg: m.jm_mass,
            limits_rad: [m.pitch_limit, m.yaw_limit, m.roll_limit],
            stiffness_nm_per_rad: [m.roll_stiffness, m.yaw_hold_stiffness],
            passive_yaw: m.passive_yaw.map(|p| [p.stiffness, p.damping]),
        }
    }
}

/// A terrain as it was run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TerrainRecord {
    /// Its name (geometry and friction).
    pub name: String,
    /// The spec's kind: `flat`, `slope`, `heightfield`, `gravel` or `granular`.
    #[serde(default)]
    pub kind: String,
    /// The contact model.
    pub contact: String,
    /// Slip-velocity scale of regularised friction (inertial mode), m/s.
    pub slip_scale_m_s: f64,
    /// The Coulomb coefficient outside every patch (None on granular ground).
    #[serde(default)]
    pub friction: Option<f64>,
    /// The granular medium's name (None on Coulomb ground).
    #[serde(default)]
    pub medium: Option<String>,
    /// The granular medium's RFT scale zeta, N/m^3.
    #[serde(default)]
    pub zeta_n_per_m3: Option<f64>,
    /// A slope's angle to the horizontal, rad.
    #[serde(default)]
    pub slope_rad: Option<f64>,
    /// A slope's uphill direction from +X_g, rad.
    #[serde(default)]
    pub uphill_rad: Option<f64>,
    /// A height field's source: its file as given, or the gravel's seed and sizes.
    #[serde(default)]
    pub height_field: Option<String>,
    /// A height field's node spacing, m.
    #[serde(default)]
    pub height_field_cell_m: Option<f64>,
    /// The friction patches, in their order.
    #[serde(default)]
    pub patches: Vec<PatchRecord>,
}

/// A friction patch as it was run, SI.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PatchRecord {
    /// Its Coulomb coefficient (a granular patch: its medium's drag ratio).
    pub friction: f64,
    /// A granular patch's medium's name (None: a rigid Coulomb patch).
    #[serde(default)]
    pub medium: Option<String>,
    /// A granular patch's RFT scale zeta, N/m^3.
    #[serde(default)]
    pub zeta_n_per_m3: Option<f64>,
    /// X_g range, m: the rectangle, or the mask's extent.
    pub x_m: [f64; 2],
    /// Y_g range, m.
    pub y_m: [f64; 2],
    /// The mask's file as given (None: a rectangle).
    pub mask: Option<String>,
    /// The mask's pixel size, m.
    pub mask_cell_m: Option<f64>,
    /// The mask's pixels in the patch.
    pub mask_pixels: Option<usize>,
}

impl TerrainRecord {
    /// The record of `terrain`.
    pub fn of(terrain: &wormesh_sim::Terrain) -> Self {
        let field = terrain.ground().height_field();
        let medium = terrain.medium();
        Self {
            name: terrain.name(),
            kind: terrain.kind().to_string(),
            contact: terrain.contact().name(),
            slip_scale_m_s: terrain.slip_scale(),
            friction: medium.is_none().then(|| terrain.base_friction()),
            medium: medium.map(|m| m.0.to_string()),
            zeta_n_per_m3: medium.map(|m| m.1),
            slope_rad: terrain.slope().map(|s| s.angle),
            uphill_rad: terrain.slope().map(|s| s.uphill),
            height_field: field.map(|f| f.source().to_string()),
            height_field_cell_m: field.map(|f| f.cell()),
            patches: terrain
                .patches()
                .iter()
                .map(|p| PatchRecord {
                    friction: p.friction,
                    medium: p.medium.as_ref().map(|g| g.medium.to_string()),
                    zeta_n_per_m3: p.medium.as_ref().map(|g| g.zeta),
                    x_m: p.x,
                    y_m: p.y,
                    mask: p.mask.as_ref().map(|m| m.name().to_string()),
                    mask_cell_m: p.mask.as_ref().map(|m| m.cell()),
                    mask_pixels: p.mask.as_ref().map(|m| m.count()),
                })
                .collect(),
        }
    }
}

/// One CM's sinkage over a run, mm: the depth of its deepest bottom contact below the
/// ground surface at each step (0 when it does not touch), its mean over the steps and
/// its largest.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CmSinkage {
    /// Mean over the steps, mm.
    pub mean: f64,
    /// Largest, mm.
    pub max: f64,
}

/// The resolved inputs of a run: gait, formation and (for the engines) terrain.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Inputs {
    /// The gait.
    pub gait: GaitRecord,
    /// The formation.
    pub formation: FormationRecord,
    /// The terrain (None for the kinematic model).
    pub terrain: Option<TerrainRecord>,
}

impl Inputs {
    /// The inputs of `gait` on `formation` over `terrain`.
    pub fn of(formation: &Formation, gait: &Gait, terrain: Option<&wormesh_sim::Terrain>) -> Self {
        Self {
            gait: GaitRecord::of(formation, gait),
            formation: FormationRecord::of(formation),
            terrain: terrain.map(TerrainRecord::of),
        }
    }
}

/// The settings of an engine, SI (time step, solver, drive), for the record.
pub fn engine_settings(engine: &EngineConfig, dt: Option<f64>) -> BTreeMap<String, f64> {
    let mut s = BTreeMap::new();
    if let Some(dt) = dt {
        s.insert("dt_s".to_string(), dt);
    }
    let mut put = |k: &str, v: f64| {
        s.insert(k.to_string(), v);
    };
    match engine {
        EngineConfig::QuasiStatic(c) => {
            put("shape_samples", c.shape.shape_samples as f64);
            put("harmonics", c.shape.harmonics as f64);
            put("eps_min_m_s", c.eps_min);
            put("reuse_cycles", f64::from(u8::from(c.reuse_cycles)));
            put("momentum", f64::from(u8::from(c.momentum)));
        }
        EngineConfig::Inertial(c) => {
            put("shape_samples", c.shape_samples as f64);
            put("harmonics", c.harmonics as f64);
        }
        EngineConfig::Rapier(c) => {
            put("substep_s", c.substep);
            put("iterations", c.iterations as f64);
            put("servo_stiffness_nm_per_rad", c.servo_stiffness);
            put("servo_damping_nms_per_rad", c.servo_damping);
            put("passive_damping_nms_per_rad", c.passive_damping);
            put("ramp_cycles", c.ramp_cycles);
            put(
                "firmware_drive",
                f64::from(u8::from(
                    c.drive == wormesh_sim::engine::rapier::Drive::Firmware,
                )),
            );
        }
    }
    s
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
    /// The resolved gait and formation.
    pub inputs: Inputs,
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
            inputs: Inputs::of(formation, gait, None),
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
    /// Each CM's sinkage by name (empty when the engine does not report it), mm.
    #[serde(default)]
    pub sinkage_per_cm_mm: BTreeMap<String, CmSinkage>,
    /// Mean power friction dissipated in the ground (friction force times slip speed,
    /// summed over the contacts), mW.
    pub ground_power_mw: Option<f64>,
    /// Fewest and most loaded contact points at once.
    pub loaded_contacts_range: [usize; 2],
    /// Largest loop-closure gap: the solved shapes' (shape engine) or the welds' (rapier), mm.
    pub closure_residual_mm: f64,
    /// Steps the quasi-static mode took from the steady gait's cycle before instead of
    /// solving them again (None for the other engines).
    pub reused_steps: Option<usize>,
    /// RMS joint tracking error after the first cycle, degrees (rapier; null for the
    /// other engines and for a run of one cycle or less, where nothing was measured).
    pub joint_tracking_rms_deg: Option<f64>,
    /// Largest joint tracking error, degrees (rapier; null as the RMS).
    pub joint_tracking_max_deg: Option<f64>,
    /// RMS gap of the loop welds, mm (rapier).
    pub loop_gap_rms_mm: Option<f64>,
    /// Largest gap of the loop welds, mm (rapier).
    pub loop_gap_max_mm: Option<f64>,
    /// Whether the run was interrupted (the figures cover the finished cycles).
    pub interrupted: bool,
    /// The trajectory file.
    pub trajectory_csv: String,
    /// The resolved gait, formation and terrain.
    pub inputs: Inputs,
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
