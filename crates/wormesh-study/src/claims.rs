//! The paper's claims C1-C7 (docs/model.md, "5. The paper's claims") and the
//! Discussion's figures F1-F2, written once: the tests of every engine and `wormesh
//! reproduce` check them with the same code and the same thresholds.

use crate::source::{Outcome, Source};

/// Smallest speed that counts as motion, m/s: 0.1 mm/s, an eighth of the slowest paper
/// case on the default engine (table2, 0.87 mm/s) and far above the numerical noise of
/// a still mesh (below 1e-10 m/s on the shape engine).
pub const MIN_SPEED: f64 = 1e-4;

/// Largest cross component of a motion the paper calls one-directional (C1, C2), and
/// smallest component of one it calls omnidirectional (C4), relative to the speed:
/// 5 %. The joint-level engine's solver drifts a mirror-symmetric gait by up to 1-3 %
/// of its speed (docs/simulation.md, solver study); 5 % stays clear of that.
pub const CROSS: f64 = 0.05;

/// Smallest heading change per cycle that counts as turning (C5, C6), rad: 1e-3 rad
/// (0.06 deg), above the straight gaits' turning on every engine (at most 0.016 deg per
/// cycle, rapier's solver asymmetry) and well below table4's 3-4 deg per cycle.
pub const MIN_TURN: f64 = 1e-3;

/// Smallest relative difference of the chain ends' travel that counts as unequal (C6):
/// 1 %, a tenth of the paper's 24.8 against 22.2 mm (11 %), above the engines' 0-0.4 %.
pub const UNEQUAL_ENDS: f64 = 0.01;

/// Largest relative error against the prototype's figures (C7): 25 %, the agreement the
/// toolkit aims for with a calibrated but physically bounded model.
pub const PROTOTYPE_TOLERANCE: f64 = 0.25;

/// The prototype's figures (C7): table2 speed, table3 v_x and v_y (mm/s), table4's
/// steering radius (mm).
pub const PROTOTYPE: [(&str, f64); 4] = [
    ("table2 speed (mm/s)", 2.5),
    ("table3 v_x (mm/s)", 4.13),
    ("table3 v_y (mm/s)", 1.53),
    ("table4 turning radius (mm)", 1860.0),
];

/// The Discussion's omnidirectional against translational speed: "The average velocity of
/// omnidirectional gait is 76% higher than that of the translational gait", 4.4 against
/// 2.5 mm/s (Table 3's |v| against Table 2's speed).
pub const OMNI_OVER_TRANSLATIONAL: f64 = 1.76;

/// The Discussion's pedal wave speed of the earlier WORMESH-II work (the paper's [7]),
/// mm/s: "sidewinding omnidirectional motion was higher by 57% (2.5mms^-1 and 2.8mms^-1
/// respectively)".
pub const PEDAL_WAVE_SPEED: f64 = 2.8;

/// One claim checked against one source (or against the engines together, for C6).
#[derive(Debug, Clone, PartialEq)]
pub struct ClaimCheck {
    /// `C1` ... `C7`.
    pub id: &'static str,
    /// The source's label, or `engines`.
    pub source: String,
    /// Whether the measured figures hold the claim.
    pub held: bool,
    /// The measured figures and the condition, in words.
    pub text: String,
}

/// The outcome of a case (by name) for a source, if it was run.
pub type Lookup<'a> = dyn Fn(&str, &Source) -> Option<&'a Outcome> + 'a;

fn mm(v: f64) -> f64 {
    v * 1e3 + 0.0
}

/// |a| / |b| (infinite for b = 0).
fn ratio(a: f64, b: f64) -> f64 {
    if b != 0.0 {
        a.abs() / b.abs()
    } else {
        f64::INFINITY
    }
}

/// A measured figure against the paper's: its relative error and `NAME GOT (paper WANT,
/// +E %)`, the form of C7 and the Discussion figures.
fn versus(name: &str, got: f64, want: f64) -> (f64, String) {
    let e = (got - want) / want;
    (
        e,
        format!("{name} {got:.2} (paper {want}, {:+.0} %)", 100.0 * e),
    )
}

/// `held when ... within 25 %`, the tolerance of C7 and the Discussion figures.
fn within_tolerance(what: &str) -> String {
    format!(
        "held when {what} within {:.0} %",
        100.0 * PROTOTYPE_TOLERANCE
    )
}

/// The angle of the motion from the chains, degrees (0: along them, 90: across).
fn from_chains(o: &Outcome) -> f64 {
    o.v[0].abs().atan2(o.v[1].abs()).to_degrees()
}

/// C1: the pedal wave (A_h = 0, beta != pi) moves along the chains only.
pub fn c1(pedal: &Outcome) -> (bool, String) {
    let r = ratio(pedal.v[0], pedal.v[1]);
    (
        pedal.v[1].abs() > MIN_SPEED && r < CROSS,
        format!(
            "pedal |v_x|/|v_y| = {r:.2e} (v_y = {:.3} mm/s); held below {CROSS}",
            mm(pedal.v[1])
        ),
    )
}

/// C2: beta = pi moves across the chains only, towards x < 0 for sigma = 0.5 pi (the
/// toolkit's sign convention, docs/kinematics.md).
pub fn c2(fig9e: &Outcome, table2: &Outcome) -> (bool, String) {
    let one = |o: &Outcome| o.v[0] < -MIN_SPEED && ratio(o.v[1], o.v[0]) < CROSS;
    (
        one(fig9e) && one(table2),
        format!(
            "|v_y|/|v_x| = {:.2e} (fig9e, v_x = {:.3} mm/s), {:.2e} (table2, v_x = {:.3} mm/s); held below {CROSS} with v_x < 0",
            ratio(fig9e.v[1], fig9e.v[0]),
            mm(fig9e.v[0]),
            ratio(table2.v[1], table2.v[0]),
            mm(table2.v[0])
        ),
    )
}

/// C3: flipping sigma between 0.5 pi and 1.5 pi flips the transverse direction.
pub fn c3(pairs: &[(&str, &Outcome, &Outcome)]) -> (bool, String) {
    let held = pairs.iter().all(|(_, a, b)| a.v[0] * b.v[0] < 0.0);
    let text = pairs
        .iter()
        .map(|(name, a, b)| {
            format!(
                "{name} v_x = {:.3} (sigma = 0.5 pi) and {:.3} mm/s (1.5 pi)",
                mm(a.v[0]),
                mm(b.v[0])
            )
        })
        .collect::<Vec<_>>()
        .join("; ");
    (held, text)
}

/// C4: beta != pi with A_v, A_h != 0 moves in both components; more A_h turns the
/// direction towards the transverse.
pub fn c4(table3: &Outcome, more_a_h: &Outcome) -> (bool, String) {
    let speed = table3.speed();
    let both =
        speed > MIN_SPEED && table3.v[0].abs() > CROSS * speed && table3.v[1].abs() > CROSS * speed;
    (
        both && from_chains(more_a_h) > from_chains(table3),
        format!(
            "table3 v = ({:.3}, {:.3}) mm/s, {:.1} deg off the chains; with Delta = 0.4 pi {:.1} deg",
            mm(table3.v[0]),
            mm(table3.v[1]),
            from_chains(table3),
            from_chains(more_a_h)
        ),
    )
}

/// C5: unequal A_h between first and second JMs turns the robot, the side with the larger
/// A_h travels further, and the turning rate grows with the difference.
pub fn c5(table4: &Outcome, smaller_difference: &Outcome) -> (bool, String) {
    let turn = table4.heading_per_cycle.abs();
    (
        turn > MIN_TURN
            && table4.turning_radius.is_some()
            && table4.ends[0] > table4.ends[1]
            && smaller_difference.heading_per_cycle.abs() < turn,
        format!(
            "table4 turns {:.3} deg/cycle; first ends (A_h 0.192 pi) {:.1} vs last ends (0.048 pi) {:.1} mm/cycle; \
             with a smaller difference (Delta1 = 0.25 pi) {:.3} deg/cycle",
            table4.heading_per_cycle.to_degrees(),
            mm(table4.ends[0]),
            mm(table4.ends[1]),
            smaller_difference.heading_per_cycle.to_degrees()
        ),
    )
}

/// C6 on one engine: fig9a (equal A_h) curves slightly the paper's way, its chains' last
/// ends (M3x, next to the second JMs) travelling further than the first (Fig. 9b: M32
/// 24.8 mm a cycle, M12 22.2 mm), and fig9d (an A_h gradient) runs straighter.
pub fn c6(fig9a: &Outcome, fig9d: &Outcome) -> (bool, String) {
    let [first, last] = fig9a.ends;
    let unequal = (last - first) / (0.5 * (first + last)).max(1e-12);
    let way = if last > first {
        "the last ends further, the paper's way"
    } else {
        "the first ends further, the paper's opposite"
    };
    (
        fig9a.heading_per_cycle.abs() > MIN_TURN
            && fig9d.heading_per_cycle.abs() < fig9a.heading_per_cycle.abs()
            && unequal > UNEQUAL_ENDS,
        format!(
            "fig9a {:.4} deg/cycle, ends {:.2} / {:.2} mm ({:.1} % apart, {way}); fig9d {:.4} deg/cycle",
            fig9a.heading_per_cycle.to_degrees(),
            mm(first),
            mm(last),
            100.0 * unequal.abs(),
            fig9d.heading_per_cycle.to_degrees()
        ),
    )
}

/// C7 on one engine: the prototype's figures within [`PROTOTYPE_TOLERANCE`], table4 with
/// the captions' beta = 1.5 pi (`table4`, the preset). Table 4's own i*beta column gives
/// beta = pi (`table4_beta_pi`): its radius is compared with the prototype's too and
/// reported, but does not decide the claim (the preset follows the captions,
/// docs/specs.md).
pub fn c7(
    table2: &Outcome,
    table3: &Outcome,
    table4: &Outcome,
    table4_beta_pi: Option<&Outcome>,
) -> (bool, String) {
    let radius = |o: &Outcome| o.turning_radius.map(mm).unwrap_or(f64::INFINITY);
    let got = [
        mm(table2.speed()),
        mm(table3.v[0].abs()),
        mm(table3.v[1].abs()),
        radius(table4),
    ];
    let checked: Vec<(f64, String)> = got
        .iter()
        .zip(PROTOTYPE)
        .map(|(g, (name, want))| versus(name, *g, want))
        .collect();
    let mut text: Vec<String> = checked.iter().map(|c| c.1.clone()).collect();
    if let Some(t) = text.last_mut() {
        t.push_str(" with beta = 1.5 pi (the captions of Figs. 15-16, case table4)");
    }
    if let Some(o) = table4_beta_pi {
        let (name, want) = PROTOTYPE[3];
        text.push(format!(
            "{} with beta = pi (the table's i*beta column, case table4-beta-pi; not counted)",
            versus(name, radius(o), want).1
        ));
    }
    let missed: Vec<&str> = checked
        .iter()
        .zip(PROTOTYPE)
        .filter(|(c, _)| c.0.abs() > PROTOTYPE_TOLERANCE)
        .map(|(_, (name, _))| name)
        .collect();
    let held = missed.is_empty();
    let mut line = format!(
        "{}; {}",
        text.join("; "),
        within_tolerance("table2, table3 and table4 with beta = 1.5 pi are")
    );
    if !held {
        line.push_str(&format!(
            "; beyond 25 %: {} (no model tried within the paper's amplitudes reaches \
             table2's speed and table3's v_x together with table3's v_y: \
             docs/calibration.md, \"The explanations tried\")",
            missed.join(", ")
        ));
    }
    (held, line)
}

/// The Discussion's first figure on one engine: the omnidirectional gait's speed (table3,
/// |v|) over the translational's (table2), against the paper's [`OMNI_OVER_TRANSLATIONAL`]
/// within [`PROTOTYPE_TOLERANCE`].
pub fn omni_over_translational(table2: &Outcome, table3: &Outcome) -> (bool, String) {
    let got = ratio(table3.speed(), table2.speed());
    let (e, text) = versus("speed ratio table3 / table2", got, OMNI_OVER_TRANSLATIONAL);
    (
        e.abs() <= PROTOTYPE_TOLERANCE,
        format!(
            "{text}: {:.3} / {:.3} mm/s = {got:.3}, paper 4.4 / 2.5 mm/s (\"76 % higher\"); {}",
            mm(table3.speed()),
            mm(table2.speed()),
            within_tolerance("the ratio is")
        ),
    )
}

/// The Discussion's second figure on one engine: the pedal wave's speed (the `pedal`
/// preset, Fig. 9f's A_h = 0) against the earlier work's [`PEDAL_WAVE_SPEED`] within
/// [`PROTOTYPE_TOLERANCE`].
pub fn pedal_wave_speed(pedal: &Outcome) -> (bool, String) {
    let (e, text) = versus("pedal speed (mm/s)", mm(pedal.speed()), PEDAL_WAVE_SPEED);
    (
        e.abs() <= PROTOTYPE_TOLERANCE,
        format!(
            "{text}; the paper's 2.8 mm/s is the prototype's pedal wave of its reference [7], whose \
             gait this paper does not give: the preset is Fig. 9f's simulated pedal wave, not the \
             prototype's; {}",
            within_tolerance("the speed is")
        ),
    )
}

/// The Discussion's figures (F1: the omnidirectional gait 76 % faster than the
/// translational, F2: the earlier pedal wave's 2.8 mm/s) for every engine, checked as
/// C7 is. They are reported beside the claims, not as claims: F1 follows from C7's
/// figures and F2 compares a gait the paper does not specify. A figure whose runs are
/// missing is left out.
pub fn figures(sources: &[Source], get: &Lookup) -> Vec<ClaimCheck> {
    let mut out = Vec::new();
    for s in sources.iter().filter(|s| **s != Source::Kinematics) {
        let mut push = |id, (held, text): (bool, String)| {
            out.push(ClaimCheck {
                id,
                source: s.label().to_string(),
                held,
                text,
            })
        };
        if let (Some(t2), Some(t3)) = (get("table2", s), get("table3", s)) {
            push("F1", omni_over_translational(t2, t3));
        }
        if let Some(pedal) = get("pedal", s) {
            push("F2", pedal_wave_speed(pedal));
        }
    }
    out
}

/// C1-C7 with the measured figures: C1-C5 for every source, C6 once for the engines
/// together (held if any engine holds it), C7 for every engine. A claim whose runs are
/// missing is left out.
pub fn check(sources: &[Source], get: &Lookup) -> Vec<ClaimCheck> {
    let mut out = Vec::new();
    let mut push = |id, source: &str, (held, text): (bool, String)| {
        out.push(ClaimCheck {
            id,
            source: source.to_string(),
            held,
            text,
        })
    };
    for s in sources {
        let at = |name: &str| get(name, s);
        let tag = s.label();
        if let Some(pedal) = at("pedal") {
            push("C1", tag, c1(pedal));
        }
        if let (Some(e), Some(t2)) = (at("fig9e"), at("table2")) {
            push("C2", tag, c2(e, t2));
        }
        let pairs: Vec<(&str, &Outcome, &Outcome)> = [
            ("fig9a", "sigma-flipped"),
            ("table3", "table3-sigma-flipped"),
        ]
        .iter()
        .filter_map(|(a, b)| Some((*a, at(a)?, at(b)?)))
        .collect();
        if !pairs.is_empty() {
            push("C3", tag, c3(&pairs));
        }
        if let (Some(t3), Some(t3b)) = (at("table3"), at("table3-delta0.4")) {
            push("C4", tag, c4(t3, t3b));
        }
        if let (Some(t4), Some(t4b)) = (at("table4"), at("table4-delta1-0.25")) {
            push("C5", tag, c5(t4, t4b));
        }
    }
    let engines: Vec<&Source> = sources
        .iter()
        .filter(|s| **s != Source::Kinematics)
        .collect();
    let c6s: Vec<(bool, String)> = engines
        .iter()
        .filter_map(|s| {
            let (held, text) = c6(get("fig9a", s)?, get("fig9d", s)?);
            Some((held, format!("{}: {text}", s.label())))
        })
        .collect();
    if !c6s.is_empty() {
        let mut text: Vec<String> = c6s.iter().map(|c| c.1.clone()).collect();
        text.push(
            "paper: ends 22.2 / 24.8 mm (first / last, M12 / M32, 11 % apart), curved; fig9d straight. A 180 deg \
             rotation of the mirror-symmetric mesh with time reversal maps fig9a (sigma = 0.5 pi, equal A_h) onto \
             itself (the sigma = pi/2 symmetry); the rotation keeps a cycle's heading change and the reversal \
             negates it, so any model whose shape is the commanded one and whose ground forces are \
             rate-independent (the kinematic model, the shape engine's slow limit) runs it exactly straight; the \
             momentum of the default shape engine turns it by a few thousandths of a degree per cycle. A curve \
             needs joints that yield to the ground (servos, the inactive JMs' yaw hold, passive yaws: the \
             joint-level engine, whose curve at its default substep is not converged), rate-dependent effects, \
             or a mesh, joint layout or ground that the half turn does not map onto itself (docs/simulation.md, \
             \"The sigma = pi/2 symmetry (tests)\" and \"The direction of Fig. 9a's curve\")"
                .into(),
        );
        push("C6", "engines", (c6s.iter().any(|c| c.0), text.join("; ")));
    }
    for s in &engines {
        if let (Some(t2), Some(t3), Some(t4)) =
            (get("table2", s), get("table3", s), get("table4", s))
        {
            let (held, text) = c7(t2, t3, t4, get("table4-beta-pi", s));
            push(
                "C7",
                s.label(),
                (
                    held,
                    format!(
                        "{text}; the calibrated prototype: `--formation wormesh2-prototype --terrain \
                         examples/wormesh2-prototype-terrain.toml` (docs/calibration.md)"
                    ),
                ),
            );
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn c6_holds_only_for_a_curve_in_the_papers_direction() {
        let run = |ends: [f64; 2], heading_deg: f64| crate::Outcome {
            v: [-4e-3, 3e-3],
            heading_per_cycle: heading_deg.to_radians(),
            turning_radius: None,
            ends,
            slip: None,
            ground_power: None,
            frame_heading: 0.0,
            trajectory: wormesh_core::trajectory::Trajectory::new(Vec::new()),
        };
        let straighter = run([23.0e-3, 23.1e-3], 0.01);
        // Fig. 9b's figures: the last ends (M32) 11.1 % further.
        let (held, text) = c6(&run([22.2e-3, 24.8e-3], 0.4), &straighter);
        assert!(
            held && text.contains("11.1 % apart, the last ends further"),
            "{text}"
        );
        // The same curve the other way round is not the paper's.
        let (held, text) = c6(&run([24.8e-3, 22.2e-3], -0.4), &straighter);
        assert!(!held && text.contains("the paper's opposite"), "{text}");
    }
}
