//! Fuzz test of the spec parsers: 100,000 generated inputs in all (CI fixes
//! `PROPTEST_RNG_SEED` in .ci/run).
//!
//! - 40,000 gait TOML texts: the presets and the gait files of `examples/`, mutated
//!   (keys, values, numbers incl. nan/inf/huge, lines deleted, duplicated, swapped or
//!   inserted, characters inserted or deleted), each resolved on five formations;
//! - 30,000 formation TOML texts, mutated the same way from the formation presets, the
//!   formation files of `examples/` and two with passive yaw joints, each with a Y and
//!   an X gait;
//! - 30,000 sequences of `--set NAME=VALUE` strings on a preset.
//!
//! Asserted: nothing panics; what parses and resolves has finite values in range (every
//! wave amplitude, w, beta, sigma; the formation's sizes finite and positive, its
//! passive yaw joints' stiffness and damping within their ranges), a motor
//! level that is finite or an error, and `kinematics::predict` gives only finite numbers;
//! every error message names a field or a line (a backquoted name or "line").

use proptest::prelude::*;
use std::f64::consts::TAU;
use wormesh_core::formation::{
    FormationSpec, PASSIVE_YAW_DAMPING_RANGE, PASSIVE_YAW_STIFFNESS_RANGE,
};
use wormesh_core::kinematics::{predict, NoSlip};
use wormesh_core::{Formation, Gait, GaitSpec, SpecError};

const GAIT_CASES: u32 = 40_000;
const FORMATION_CASES: u32 = 30_000;
const SET_CASES: u32 = 30_000;
const _: () = assert!(GAIT_CASES + FORMATION_CASES + SET_CASES == 100_000);

fn gait_seeds() -> Vec<&'static str> {
    let mut seeds: Vec<&str> = wormesh_core::gait::presets::PRESETS
        .iter()
        .map(|p| p.1)
        .collect();
    seeds.push(include_str!("../../../examples/sigma-flipped.toml"));
    seeds.push(include_str!("../../../examples/steer-gradient.toml"));
    seeds
}

fn formation_seeds() -> Vec<&'static str> {
    let mut seeds: Vec<&str> = wormesh_core::formation::PRESETS
        .iter()
        .map(|p| p.1)
        .collect();
    seeds.push(include_str!("../../../examples/imc.toml"));
    seeds.push(include_str!("../../../examples/2x4.toml"));
    seeds.push(include_str!("../../../examples/plus.toml"));
    seeds.push(include_str!("../../../examples/chain.toml"));
    seeds.push("cells = [[1, 1], [1, 2], [2, 2], [3, 2]]\n");
    // The passive yaw joints Y_Pi (their table is absent from every preset).
    seeds.push("rows = 3\ncolumns = 3\n\n[passive_yaw]\nstiffness_nm_per_rad = 12.5\ndamping_nms_per_rad = 0.4\n");
    seeds.push("layout = [\"##\", \"#.\"]\n[passive_yaw]\nstiffness_nm_per_rad = 3\n");
    seeds
}

/// Values for the right-hand side of `key = ...` and for numbers.
const VALUES: &[&str] = &[
    "nan",
    "+nan",
    "-nan",
    "inf",
    "-inf",
    "1e308",
    "1.7976931348623157e308",
    "1e-320",
    "-0.0",
    "0",
    "1",
    "-1",
    "3",
    "64",
    "65",
    "0.5",
    "1e6",
    "99999999999999999999",
    "-9223372036854775808",
    "true",
    "[1]",
    "[[1, 1], [1, 1]]",
    "[[1, 1], [3, 3]]",
    "[[0, 1], [1, 1]]",
    "{}",
    "{ A_h = \"pi/60\" }",
    "\"\"",
    "\"0.5pi\"",
    "\"1.5pi\"",
    "\"pi/60\"",
    "\"pi/inf\"",
    "\"*pi\"",
    "\"nan\"",
    "\"1e400\"",
    "\"-pi\"",
    "\"2pi\"",
    "\"30deg\"",
    "\"0.25pi\"",
    "\"5deg\"",
    "\"ideal\"",
    "\"linear\"",
    "\"module\"",
    "\"joint\"",
    "\"x\"",
    "\"y\"",
    "\"z\"",
    "\"table3\"",
    "\"fig9a\"",
    "\"nope\"",
    "\"#.#\"",
    "\"##\\n##\"",
    "\"#x#\"",
    "\"\"\"\n.#.\n###\n\"\"\"",
];

/// Keys to put in place of a key.
const KEYS: &[&str] = &[
    "w",
    "beta",
    "sigma",
    "A_v",
    "A_h",
    "Delta",
    "preset",
    "name",
    "description",
    "basis",
    "active",
    "mechanism",
    "jm",
    "jm.1",
    "jm.Mjy3",
    "rows",
    "columns",
    "cells",
    "layout",
    "cm_size_mm",
    "cm_mass_kg",
    "jm_length_mm",
    "jm_height_mm",
    "jm_mass_kg",
    "pitch_limit_deg",
    "yaw_limit_deg",
    "roll_limit_deg",
    "passive_yaw",
    "stiffness_nm_per_rad",
    "damping_nms_per_rad",
    "roll_stiffness_nm_per_rad",
    "yaw_hold_stiffness_nm_per_rad",
    "\"A_v\"",
    "beeta",
];

/// Whole lines to insert.
const LINES: &[&str] = &[
    "[jm.1]",
    "[jm.2]",
    "[jm.3]",
    "[jm.Mjy3]",
    "[jm.Mjx1]",
    "[jm.mjy1]",
    "[jm.0]",
    "[jm]",
    "[[jm]]",
    "[other]",
    "A_h = \"5deg\"",
    "A_v = \"0\"",
    "A_v = 0",
    "Delta = \"0.5pi\"",
    "Delta = \"pi\"",
    "mechanism = \"ideal\"",
    "active = \"x\"",
    "active = \"y\"",
    "basis = \"module\"",
    "sigma = \"0.25pi\"",
    "sigma = \"1.5pi\"",
    "w = \"1e-9\"",
    "w = 100",
    "beta = 1e300",
    "preset = \"table4\"",
    "preset = \"fig9d\"",
    "rows = 1",
    "columns = 1",
    "rows = 64",
    "columns = 64",
    "cells = [[1, 1], [1, 2], [1, 1]]",
    "cells = [[1, 1], [2, 1]]",
    "layout = \"#.#\"",
    "layout = \"##\"",
    "cm_size_mm = 1000",
    "jm_length_mm = 1",
    "pitch_limit_deg = 1",
    "yaw_limit_deg = 1",
    "x = = 1",
    "= 1",
    "\"unterminated",
    "# a comment",
    "",
];

/// Characters to insert.
const CHARS: &[char] = &[
    '=', '[', ']', '"', '\'', '\n', '#', '.', ',', '{', '}', ' ', '0', '9', 'e', '-', 'π', '\\',
    '*', '/',
];

/// One edit of a TOML text; the indices are taken modulo what they index.
#[derive(Debug, Clone)]
enum Edit {
    DeleteLine(usize),
    DuplicateLine(usize),
    SwapLines(usize, usize),
    InsertLine(usize, usize),
    ReplaceValue(usize, usize),
    ReplaceNumber(usize, usize),
    MutateKey(usize, usize),
    InsertChar(usize, usize),
    DeleteChar(usize),
}

fn edit() -> impl Strategy<Value = Edit> {
    let i = any::<usize>;
    prop_oneof![
        i().prop_map(Edit::DeleteLine),
        i().prop_map(Edit::DuplicateLine),
        (i(), i()).prop_map(|(a, b)| Edit::SwapLines(a, b)),
        (i(), i()).prop_map(|(a, b)| Edit::InsertLine(a, b)),
        (i(), i()).prop_map(|(a, b)| Edit::ReplaceValue(a, b)),
        (i(), i()).prop_map(|(a, b)| Edit::ReplaceNumber(a, b)),
        (i(), i()).prop_map(|(a, b)| Edit::MutateKey(a, b)),
        (i(), i()).prop_map(|(a, b)| Edit::InsertChar(a, b)),
        i().prop_map(Edit::DeleteChar),
    ]
}

/// The byte ranges of the numbers of `text`: a digit not preceded by a letter, digit or
/// `_`, and what follows it of digits, `.`, `e`, `E`, `+`, `-`, `_`.
fn numbers(text: &str) -> Vec<(usize, usize)> {
    let chars: Vec<(usize, char)> = text.char_indices().collect();
    let mut out = Vec::new();
    let mut k = 0;
    while k < chars.len() {
        let (at, c) = chars[k];
        let after_word = k > 0 && {
            let p = chars[k - 1].1;
            p.is_alphanumeric() || p == '_'
        };
        if c.is_ascii_digit() && !after_word {
            let mut end = k + 1;
            while end < chars.len()
                && (chars[end].1.is_ascii_digit() || ".eE+-_".contains(chars[end].1))
            {
                end += 1;
            }
            let stop = chars.get(end).map(|c| c.0).unwrap_or(text.len());
            out.push((at, stop));
            k = end;
        } else {
            k += 1;
        }
    }
    out
}

fn apply(seed: &str, edits: &[Edit]) -> String {
    let mut lines: Vec<String> = seed.lines().map(str::to_string).collect();
    for e in edits {
        let n = lines.len();
        match *e {
            Edit::DeleteLine(a) if n > 0 => {
                lines.remove(a % n);
            }
            Edit::DuplicateLine(a) if n > 0 => {
                let l = lines[a % n].clone();
                lines.insert(a % n, l);
            }
            Edit::SwapLines(a, b) if n > 0 => lines.swap(a % n, b % n),
            Edit::InsertLine(a, b) => lines.insert(a % (n + 1), LINES[b % LINES.len()].into()),
            Edit::ReplaceValue(a, b) if n > 0 => {
                let l = &mut lines[a % n];
                if let Some((key, _)) = l.split_once('=') {
                    *l = format!("{key}= {}", VALUES[b % VALUES.len()]);
                }
            }
            Edit::ReplaceNumber(a, b) => {
                let mut text = lines.join("\n");
                let spans = numbers(&text);
                if !spans.is_empty() {
                    let (s, t) = spans[a % spans.len()];
                    text.replace_range(s..t, VALUES[b % VALUES.len()]);
                    lines = text.lines().map(str::to_string).collect();
                }
            }
            Edit::MutateKey(a, b) if n > 0 => {
                let l = &mut lines[a % n];
                if let Some((key, value)) = l.split_once('=') {
                    let key = key.trim();
                    let new = match b % 5 {
                        0 => key.chars().skip(1).collect(),
                        1 => format!("{key}{}", key.chars().last().unwrap_or('x')),
                        2 => key.to_uppercase(),
                        3 => format!("{key}x"),
                        _ => KEYS[(b / 5) % KEYS.len()].to_string(),
                    };
                    *l = format!("{new} ={value}");
                }
            }
            Edit::InsertChar(a, b) => {
                let mut text = lines.join("\n");
                let at: Vec<usize> = text
                    .char_indices()
                    .map(|c| c.0)
                    .chain([text.len()])
                    .collect();
                text.insert(at[a % at.len()], CHARS[b % CHARS.len()]);
                lines = text.lines().map(str::to_string).collect();
            }
            Edit::DeleteChar(a) => {
                let mut text = lines.join("\n");
                let at: Vec<usize> = text.char_indices().map(|c| c.0).collect();
                if !at.is_empty() {
                    text.remove(at[a % at.len()]);
                    lines = text.lines().map(str::to_string).collect();
                }
            }
            _ => {}
        }
    }
    lines.join("\n") + "\n"
}

/// Every error message names a field or a line.
fn check_error(input: &str, e: &SpecError) -> Result<(), TestCaseError> {
    let m = e.to_string();
    prop_assert!(
        m.contains('`') || m.contains("line"),
        "the error names no field or line: {m}\ninput:\n{input}"
    );
    Ok(())
}

fn finite(values: impl IntoIterator<Item = f64>) -> bool {
    values.into_iter().all(f64::is_finite)
}

/// What resolved: values in range, a finite motor level or an error, a finite prediction.
fn check_gait(input: &str, f: &Formation, g: &Gait) -> Result<(), TestCaseError> {
    prop_assert!(g.w > 0.0 && g.w <= 100.0, "w = {}\n{input}", g.w);
    prop_assert!((0.0..TAU).contains(&g.beta), "beta = {}\n{input}", g.beta);
    prop_assert!(
        (0.0..TAU).contains(&g.sigma),
        "sigma = {}\n{input}",
        g.sigma
    );
    let m = &f.morphology;
    let mut active = 0;
    for k in 0..f.jms().len() {
        let Some(w) = g.wave(k) else { continue };
        active += 1;
        prop_assert!(finite([w.a_v, w.a_h, w.phase]), "{w:?}\n{input}");
        prop_assert!(
            w.a_v >= 0.0 && w.a_v <= m.pitch_limit + 1e-12,
            "{w:?}\n{input}"
        );
        prop_assert!(
            w.a_h >= 0.0 && w.a_h <= m.yaw_limit + 1e-12,
            "{w:?}\n{input}"
        );
        match g.motor_wave(k) {
            Ok(Some(mw)) => {
                prop_assert!(finite([mw.a_m, mw.delta, mw.psi]), "{mw:?}\n{input}")
            }
            Ok(None) => prop_assert!(false, "an active JM without a motor wave\n{input}"),
            Err(e) => check_error(input, &e)?,
        }
    }
    prop_assert!(active > 0, "no active JM\n{input}");
    let p = predict(f, g, &NoSlip, 1.5, 4);
    let t = p.twist;
    let ok = finite([t.v_x, t.v_y, t.omega, p.period, p.sides.v_l, p.sides.v_r])
        && finite([p.geometry.a, p.geometry.b, p.geometry.c])
        && finite(p.sides.v_chains.iter().copied())
        && finite(p.trajectory.t.iter().copied())
        && finite(p.trajectory.heading.iter().copied())
        && finite(p.trajectory.xy.iter().flatten().copied());
    prop_assert!(ok, "a prediction with NaN or inf: {t:?}\n{input}");
    Ok(())
}

fn check_formation(input: &str, f: &Formation) -> Result<(), TestCaseError> {
    let m = &f.morphology;
    let sizes = [
        m.cm_size,
        m.cm_mass,
        m.jm_length,
        m.jm_height,
        m.jm_mass,
        m.pitch_limit,
        m.yaw_limit,
        m.roll_stiffness,
        m.yaw_hold_stiffness,
    ];
    prop_assert!(
        sizes.iter().all(|v| v.is_finite() && *v > 0.0),
        "{m:?}\n{input}"
    );
    prop_assert!(
        m.roll_limit.is_finite() && m.roll_limit >= 0.0,
        "{m:?}\n{input}"
    );
    if let Some(p) = m.passive_yaw {
        let (k, c) = (PASSIVE_YAW_STIFFNESS_RANGE, PASSIVE_YAW_DAMPING_RANGE);
        prop_assert!(
            (k.0..=k.1).contains(&p.stiffness) && (c.0..=c.1).contains(&p.damping),
            "{p:?}\n{input}"
        );
    }
    prop_assert!(f.cells().len() >= 2 && !f.jms().is_empty(), "{input}");
    let mut cells: Vec<_> = f.cells().to_vec();
    cells.dedup();
    prop_assert_eq!(cells.len(), f.cells().len(), "duplicate CMs\n{}", input);
    Ok(())
}

fn resolve_and_check(input: &str, spec: &GaitSpec, f: &Formation) -> Result<(), TestCaseError> {
    match Gait::resolve(spec, f) {
        Ok(g) => check_gait(input, f, &g),
        Err(e) => check_error(input, &e),
    }
}

/// The formations every mutated gait is resolved on.
fn formations() -> &'static [Formation] {
    static FORMATIONS: std::sync::OnceLock<Vec<Formation>> = std::sync::OnceLock::new();
    FORMATIONS.get_or_init(|| {
        [
            "rows = 3\ncolumns = 3",
            "rows = 2\ncolumns = 4",
            "rows = 1\ncolumns = 3",
        ]
        .iter()
        .map(|t| Formation::from_toml(t).unwrap())
        .chain([
            Formation::from_toml(include_str!("../../../examples/plus.toml")).unwrap(),
            Formation::preset("wormesh2-prototype").unwrap(),
        ])
        .collect()
    })
}

const SET_NAMES: &[&str] = &[
    "w",
    "beta",
    "sigma",
    "A_v",
    "A_h",
    "Delta",
    "A_v1",
    "A_h2",
    "Delta1",
    "A_h3",
    "A_h0",
    "Mjy3.A_h",
    "Mjx1.Delta",
    "Mjy9.A_v",
    "mjy1.A_h",
    "basis",
    "active",
    "mechanism",
    "name",
    "gamma",
    "",
    " w ",
    "Mjy1.",
    ".A_h",
    "A_h99999999999999999999",
];

const SET_VALUES: &[&str] = &[
    "0.5pi", "1.5pi", "pi/60", "pi/40", "3*pi/4", "30deg", "5deg", "-pi", "1e-3", "1e-4", "0",
    "-0", "nan", "inf", "-inf", "pi/inf", "*pi", "pi*", "", "x", "y", "ideal", "linear", "module",
    "joint", "1e308", "1e400", "2pi", "1.5π", "0.25pi", "100", "100.0001", "66", "pi/0", "0/0",
    "=", "1/2/3", "0x10", ".5", "5.", "1e", "90deg", "0.24pi", "0.9pi",
];

fn set_string() -> impl Strategy<Value = String> {
    let name = prop_oneof![
        4 => (0..SET_NAMES.len()).prop_map(|k| SET_NAMES[k].to_string()),
        1 => "[A-Za-z_.0-9]{0,6}",
    ];
    let value = prop_oneof![
        4 => (0..SET_VALUES.len()).prop_map(|k| SET_VALUES[k].to_string()),
        1 => "[-+*/.0-9a-zπ ]{0,8}",
    ];
    prop_oneof![
        9 => (name.clone(), value).prop_map(|(n, v)| format!("{n}={v}")),
        1 => name,
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(GAIT_CASES))]
    #[test]
    fn mutated_gait_files(seed in 0..9usize, edits in prop::collection::vec(edit(), 0..5)) {
        let seeds = gait_seeds();
        let input = apply(seeds[seed % seeds.len()], &edits);
        match GaitSpec::from_toml(&input) {
            Err(e) => check_error(&input, &e)?,
            Ok(spec) => {
                for f in formations() {
                    resolve_and_check(&input, &spec, f)?;
                }
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(FORMATION_CASES))]
    #[test]
    fn mutated_formation_files(seed in 0..7usize, edits in prop::collection::vec(edit(), 0..5)) {
        let seeds = formation_seeds();
        let input = apply(seeds[seed % seeds.len()], &edits);
        let spec = match FormationSpec::from_toml(&input) {
            Ok(spec) => spec,
            Err(e) => return check_error(&input, &e),
        };
        match Formation::from_spec(&spec) {
            Err(e) => check_error(&input, &e)?,
            Ok(f) => {
                check_formation(&input, &f)?;
                for preset in ["fig9d", "table3"] {
                    match Gait::preset(preset, &f) {
                        Ok(g) => check_gait(&input, &f, &g)?,
                        Err(e) => check_error(&input, &e)?,
                    }
                }
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(SET_CASES))]
    #[test]
    fn set_overrides(preset in 0..7usize, sets in prop::collection::vec(set_string(), 1..5)) {
        let (name, _) = wormesh_core::gait::presets::PRESETS[preset];
        let mut spec = wormesh_core::gait::presets::spec("gait", name).unwrap();
        let input = format!("--gait {name} --set {}", sets.join(" --set "));
        for s in &sets {
            if let Err(e) = spec.set(s) {
                return check_error(&input, &e);
            }
        }
        let f = Formation::imc();
        resolve_and_check(&input, &spec, &f)?;
    }
}
