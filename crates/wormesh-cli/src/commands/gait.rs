//! `wormesh gait show`: a gait as the paper's per-JM tables, joint and motor level.

use crate::input::GaitArgs;
use anyhow::Result;
use wormesh_core::angle::format_pi;
use wormesh_core::gait::{Basis, Mechanism};

/// The `gait` subcommands.
#[derive(Debug, clap::Subcommand)]
pub enum GaitCommand {
    /// Print the per-JM table (like Tables 2-4): chain, JM, A_v, i*beta, Delta, A_h,
    /// per-joint angles and the motor level side by side.
    Show(GaitArgs),
    /// Write the joint targets (Eq. 1, every joint of Table 1) and motor targets
    /// (phi_1, phi_2 of every JM) over one cycle as CSV, in degrees.
    Targets(TargetsArgs),
}

/// Options of `wormesh gait targets`.
#[derive(Debug, clap::Args)]
pub struct TargetsArgs {
    #[command(flatten)]
    pub gait: GaitArgs,
    /// Instants per cycle.
    #[arg(long, default_value_t = 64)]
    pub samples: usize,
    /// Output CSV [default: out/targets/<gait>.csv].
    #[arg(long, short = 'o')]
    pub output: Option<std::path::PathBuf>,
}

/// Runs a `gait` subcommand.
pub fn run(cmd: &GaitCommand) -> Result<()> {
    match cmd {
        GaitCommand::Show(args) => show(args),
        GaitCommand::Targets(args) => targets(args),
    }
}

fn deg(a: f64) -> String {
    format!("{:.2}", a.to_degrees())
}

fn show(args: &GaitArgs) -> Result<()> {
    let (formation, gait) = args.load()?;
    println!("{}: {}", gait.name, gait.description);
    println!(
        "active {:?}-chains, w = {} rad/s (period {:.3} s), beta = {}, sigma = {}, amplitudes per {} ({} mechanism for Delta)",
        gait.active,
        format_pi(gait.w),
        gait.period(),
        format_pi(gait.beta),
        format_pi(gait.sigma),
        if gait.basis == Basis::Module { "JM (CM to CM)" } else { "universal joint" },
        gait.mechanism.name(),
    );
    println!();
    println!(
        "{:<12} {:<6} | {:>8} {:>7} {:>7} {:>8} | {:>11} {:>10} | {:>8} {:>7} {:>7} | {:>9} {:>9}",
        "chain",
        "JM",
        "A_v",
        "i*beta",
        "Delta",
        "A_h",
        "pitch k1,k2",
        "yaw k1,k2",
        "A_m deg",
        "Delta",
        "psi",
        "ideal A_v",
        "ideal A_h"
    );
    let shown = |a: f64| format_pi(gait.basis.from_joint(a));
    let mut lossy = 0.0f64;
    for chain in formation.chains_along(gait.active) {
        let label = chain.label(formation.cells());
        for (n, &k) in chain.jms.iter().enumerate() {
            let jm = &formation.jms()[k];
            let Some(w) = gait.wave(k) else { continue };
            let motor = gait.motor_wave(k);
            let delta = gait.delta(k).or(motor.map(|m| m.delta));
            let (m_amp, m_delta, m_psi, ideal) = match motor {
                Some(m) => {
                    let (v, h) = Mechanism::Ideal
                        .joint_from_motor(m.a_m / wormesh_core::gait::GEAR_RATIO, m.delta);
                    // The ideal differential's amplitudes are per JM; compare per JM.
                    lossy = lossy
                        .max((v - 2.0 * w.a_v).abs())
                        .max((h - 2.0 * w.a_h).abs());
                    (
                        deg(m.a_m),
                        format_pi(m.delta),
                        format_pi(m.psi.rem_euclid(std::f64::consts::TAU)),
                        Some((v, h)),
                    )
                }
                None => ("-".into(), "-".into(), "-".into(), None),
            };
            println!(
                "{:<12} {:<6} | {:>8} {:>7} {:>7} {:>8} | {:>11} {:>10} | {:>8} {:>7} {:>7} | {:>9} {:>9}",
                if n == 0 { label.as_str() } else { "" },
                jm.name,
                shown(w.a_v),
                format_pi(w.phase),
                delta.map(format_pi).unwrap_or_else(|| "-".into()),
                shown(w.a_h),
                format!("{} deg", deg(w.a_v)),
                format!("{} deg", deg(w.a_h)),
                m_amp,
                m_delta,
                m_psi,
                ideal.map(|p| format_pi_or_deg(gait.basis, p.0)).unwrap_or_else(|| "-".into()),
                ideal.map(|p| format_pi_or_deg(gait.basis, p.1)).unwrap_or_else(|| "-".into()),
            );
        }
    }
    let names = formation
        .jms()
        .iter()
        .filter(|m| m.direction != gait.active)
        .map(|m| m.name.as_str())
        .collect::<Vec<_>>()
        .join(", ");
    println!();
    println!("inactive JMs (pitch held at 0, yaw held softly): {names}");
    println!(
        "joint names: pitch P{d}_k1/P{d}_k2, yaw Y{d}_k1/Y{d}_k2 of JM Mj{l}k (Table 1); both joints of a JM turn alike",
        d = gait.active.letter().to_ascii_uppercase(),
        l = gait.active.letter()
    );
    println!(
        "motor level: phi_1 = A_m sin(w t + psi), phi_2 = A_m sin(w t + psi + Delta), A = A_m / 4.8 per JM; \
         the ideal differential of the same motor waves differs from the gait's amplitudes by up to {:.2} deg per JM",
        lossy.to_degrees()
    );
    Ok(())
}

fn targets(args: &TargetsArgs) -> Result<()> {
    anyhow::ensure!(
        (1..=100_000).contains(&args.samples),
        "`--samples` = {} is out of range: allowed 1..=100000",
        args.samples
    );
    let (formation, gait) = args.gait.load()?;
    let path = args
        .output
        .clone()
        .unwrap_or_else(|| std::path::PathBuf::from(format!("out/targets/{}.csv", gait.name)));
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir)?;
    }
    let mut w = csv::Writer::from_path(&path)?;
    let active: Vec<usize> = (0..formation.jms().len())
        .filter(|&k| gait.wave(k).is_some())
        .collect();
    let mut header = vec!["t_s".to_string()];
    for &k in &active {
        let names = formation.jms()[k].joint_names();
        for n in &names[..4] {
            header.push(format!("{n}_deg"));
        }
        header.push(format!("{}_phi1_deg", formation.jms()[k].name));
        header.push(format!("{}_phi2_deg", formation.jms()[k].name));
    }
    w.write_record(&header)?;
    for i in 0..args.samples {
        let t = gait.period() * i as f64 / args.samples as f64;
        let mut row = vec![format!("{t:.6}")];
        for &k in &active {
            if let wormesh_core::gait::JointTargets::Active { pitch, yaw } = gait.targets(k, t) {
                for a in [pitch, pitch, yaw, yaw] {
                    row.push(format!("{:.6}", a.to_degrees()));
                }
            }
            match gait.motor_targets(k, t) {
                Some((p1, p2)) => {
                    row.push(format!("{:.6}", p1.to_degrees()));
                    row.push(format!("{:.6}", p2.to_degrees()));
                }
                None => row.extend(["".to_string(), "".to_string()]),
            }
        }
        w.write_record(&row)?;
    }
    w.flush()?;
    println!(
        "wrote {} ({} instants of one {:.3} s cycle; {} active JMs; inactive JMs hold pitch 0 and yaw softly)",
        path.display(),
        args.samples,
        gait.period(),
        active.len()
    );
    Ok(())
}

fn format_pi_or_deg(basis: Basis, per_jm: f64) -> String {
    // per_jm is a CM-to-CM amplitude: show it in the gait's basis.
    let v = match basis {
        Basis::Module => per_jm,
        Basis::Joint => 0.5 * per_jm,
    };
    let s = format_pi(v);
    if s.ends_with("rad") {
        format!("{:.4}pi", v / std::f64::consts::PI)
    } else {
        s
    }
}
