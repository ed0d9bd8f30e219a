//! Text tables of a gait: the paper's per-JM tables (Tables 2-4), joint and motor level.

use wormesh_core::angle::format_pi;
use wormesh_core::gait::{Basis, Mechanism};
use wormesh_core::{Formation, Gait};

fn deg(a: f64) -> String {
    format!("{:.2}", a.to_degrees())
}

/// `gait` on `formation` as the paper's per-JM tables (Tables 2-4): chain, JM, A_v,
/// i*beta, Delta, A_h, the per-joint angles and the motor level side by side.
pub fn gait_table(formation: &Formation, gait: &Gait) -> String {
    let mut out = String::new();
    let mut line = |s: String| {
        out.push_str(&s);
        out.push('\n');
    };
    line(format!("{}: {}", gait.name, gait.description));
    line(format!(
        "active {:?}-chains, w = {} rad/s (period {:.3} s), beta = {}, sigma = {}, amplitudes per {} ({} mechanism for Delta)",
        gait.active,
        format_pi(gait.w),
        gait.period(),
        format_pi(gait.beta),
        format_pi(gait.sigma),
        if gait.basis == Basis::Module { "JM (CM to CM)" } else { "universal joint" },
        gait.mechanism.name(),
    ));
    line(String::new());
    line(format!(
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
    ));
    let shown = |a: f64| format_pi(gait.basis.from_joint(a));
    let mut lossy = 0.0f64;
    let mut no_motor_level: Vec<String> = Vec::new();
    for chain in formation.chains_along(gait.active) {
        let label = chain.label(formation.cells());
        for (n, &k) in chain.jms.iter().enumerate() {
            let jm = &formation.jms()[k];
            let Some(w) = gait.wave(k) else { continue };
            let motor = gait.motor_wave(k);
            let delta = gait
                .delta(k)
                .or(motor.as_ref().ok().copied().flatten().map(|m| m.delta));
            let (m_amp, m_delta, m_psi, ideal) = match motor {
                Ok(Some(m)) => {
                    let (v, h) = Mechanism::Ideal
                        .joint_from_motor(m.a_m / wormesh_core::gait::GEAR_RATIO, m.delta.abs());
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
                Ok(None) => ("-".into(), "-".into(), "-".into(), None),
                Err(e) => {
                    let reason = e.to_string();
                    if !no_motor_level.contains(&reason) {
                        no_motor_level.push(reason);
                    }
                    ("n/a".into(), "n/a".into(), "n/a".into(), None)
                }
            };
            line(format!(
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
            ));
        }
    }
    let names = formation
        .jms()
        .iter()
        .filter(|m| m.direction != gait.active)
        .map(|m| m.name.as_str())
        .collect::<Vec<_>>()
        .join(", ");
    line(String::new());
    for reason in &no_motor_level {
        line(format!("no motor level (n/a): {reason}"));
    }
    line(format!(
        "inactive JMs (pitch held at 0, yaw held softly): {names}"
    ));
    line(format!(
        "joint names: pitch P{d}_k1/P{d}_k2, yaw Y{d}_k1/Y{d}_k2 of JM Mj{l}k (Table 1); both joints of a JM turn alike",
        d = gait.active.letter().to_ascii_uppercase(),
        l = gait.active.letter()
    ));
    line(format!(
        "motor level: phi_1 = A_m sin(w t + psi), phi_2 = A_m sin(w t + psi + Delta), A = A_m / 4.8 per JM; \
         the ideal differential of the same motor waves differs from the gait's amplitudes by up to {:.2} deg per JM",
        lossy.to_degrees()
    ));
    out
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

/// `gait` in one line with every resolved value (what a run's banner prints): the active
/// chains, w, beta, sigma, and the amplitudes per universal joint of each position along
/// the chains (`JM 1/2`) where they differ.
pub fn gait_line(formation: &Formation, gait: &Gait) -> String {
    let mut positions: Vec<(usize, String, String)> = Vec::new();
    for (k, jm) in formation.jms().iter().enumerate() {
        if let Some(w) = gait.wave(k) {
            let (v, h) = (format_pi(w.a_v), format_pi(w.a_h));
            if !positions
                .iter()
                .any(|p| p.0 == jm.position && p.1 == v && p.2 == h)
            {
                positions.push((jm.position, v, h));
            }
        }
    }
    positions.sort();
    positions.dedup();
    let uniform = positions
        .iter()
        .all(|p| p.1 == positions[0].1 && p.2 == positions[0].2);
    let amplitudes = if positions.is_empty() {
        "no active JM".to_string()
    } else if uniform {
        format!("A_v {}, A_h {}", positions[0].1, positions[0].2)
    } else {
        let join = |f: &dyn Fn(&(usize, String, String)) -> String| {
            positions.iter().map(f).collect::<Vec<_>>().join("/")
        };
        format!(
            "A_v {}, A_h {} (JM {})",
            join(&|p| p.1.clone()),
            join(&|p| p.2.clone()),
            join(&|p| p.0.to_string())
        )
    };
    format!(
        "{:?}-chains, w = {} rad/s, beta = {}, sigma = {}, per joint {amplitudes}, {} mechanism",
        gait.active,
        format_pi(gait.w),
        format_pi(gait.beta),
        format_pi(gait.sigma),
        gait.mechanism.name()
    )
}
