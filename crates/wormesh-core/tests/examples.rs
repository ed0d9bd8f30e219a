//! Every file in `examples/` runs with the formations it is meant for: each gait file and
//! preset resolves on each of its formations, has a motor level, and the kinematic model
//! predicts finite motion; the pairs an example is not meant for are refused with an
//! error naming the field. A file added to `examples/` without a line here fails.

use std::path::{Path, PathBuf};
use wormesh_core::kinematics::{predict, NoSlip};
use wormesh_core::{Formation, Gait, GaitSpec};

fn examples() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples")
}

fn read(file: &str) -> String {
    std::fs::read_to_string(examples().join(file)).unwrap_or_else(|e| panic!("{file}: {e}"))
}

/// Formation files and presets, with the gait files and presets meant for them.
const RUNS: &[(&str, &[&str])] = &[
    (
        "imc.toml",
        &[
            "fig9a",
            "fig9d",
            "fig9e",
            "pedal",
            "table2",
            "table3",
            "table4",
            "steer-gradient.toml",
            "sigma-flipped.toml",
        ],
    ),
    ("preset:imc", &["steer-gradient.toml", "sigma-flipped.toml"]),
    (
        "preset:wormesh2-prototype",
        &["steer-gradient.toml", "sigma-flipped.toml"],
    ),
    (
        "2x4.toml",
        // Not `pedal`: a pedal wave needs two JMs per chain (no motion on one).
        &["fig9a", "fig9e", "table2", "table3", "sigma-flipped.toml"],
    ),
    (
        "plus.toml",
        &[
            "fig9a",
            "fig9d",
            "fig9e",
            "pedal",
            "table2",
            "table3",
            "table4",
            "sigma-flipped.toml",
        ],
    ),
    ("chain.toml", &["table2", "table3", "sigma-flipped.toml"]),
];

/// (formation, gait, what the error must contain): pairs an example is not meant for.
const REFUSED: &[(&str, &str, &[&str])] = &[
    // The Y-chains of 2x4 have one JM: no position 2 (today's message offered "1, 2, ...").
    ("2x4.toml", "steer-gradient.toml", &["`jm.2`", "(1)"]),
    ("2x4.toml", "fig9d", &["`jm.2`", "(1)"]),
    ("plus.toml", "steer-gradient.toml", &["`Mjy3`"]),
    ("chain.toml", "fig9a", &["`active`", "active = \"x\""]),
    ("chain.toml", "steer-gradient.toml", &["`active`"]),
];

/// Terrain files (read by wormesh-sim's `TerrainSpec`; here: their fields and values).
const TERRAINS: &[&str] = &[
    "wormesh2-prototype-terrain.toml",
    "slope.toml",
    "gravel.toml",
    "poppy-seeds.toml",
    "glass-beads.toml",
    "grippy-mask.toml",
    "sand-patch.toml",
];

/// Friction patch masks (PNG images named by a terrain file's `[[patch]] mask`).
const MASKS: &[&str] = &["grippy-mask.png"];

/// Path files (read by wormesh-control's `Path`; run by wormesh-cli's tests/steer.rs).
const PATHS: &[&str] = &["waypoints.toml"];

fn formation(name: &str) -> Formation {
    match name.strip_prefix("preset:") {
        Some(preset) => Formation::preset(preset).unwrap(),
        None => Formation::from_toml(&read(name)).unwrap_or_else(|e| panic!("{name}: {e}")),
    }
}

fn gait(name: &str, f: &Formation) -> Result<Gait, wormesh_core::SpecError> {
    if name.ends_with(".toml") {
        let spec = GaitSpec::from_toml(&read(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
        Gait::resolve(&spec, f)
    } else {
        Gait::preset(name, f)
    }
}

#[test]
fn every_example_gait_runs_on_the_formations_it_is_meant_for() {
    for (fname, gaits) in RUNS {
        let f = formation(fname);
        for gname in *gaits {
            let g = gait(gname, &f).unwrap_or_else(|e| panic!("{gname} on {fname}: {e}"));
            g.check_motor_level()
                .unwrap_or_else(|e| panic!("{gname} on {fname}: {e}"));
            let p = predict(&f, &g, &NoSlip, 2.0, 8);
            let t = p.twist;
            let finite = [
                t.v_x,
                t.v_y,
                t.omega,
                p.geometry.a,
                p.geometry.b,
                p.geometry.c,
            ]
            .iter()
            .chain(&p.trajectory.heading)
            .chain(p.trajectory.xy.iter().flatten())
            .all(|v| v.is_finite());
            assert!(finite, "{gname} on {fname}: {t:?}");
            assert!(
                t.v_x.hypot(t.v_y) > 1e-5,
                "{gname} on {fname} does not move: {t:?}"
            );
        }
    }
}

#[test]
fn example_gaits_on_formations_they_are_not_meant_for_are_refused_by_name() {
    for (fname, gname, wants) in REFUSED {
        let err = gait(gname, &formation(fname))
            .err()
            .unwrap_or_else(|| panic!("{gname} on {fname} should be refused"))
            .to_string();
        for want in *wants {
            assert!(
                err.contains(want),
                "{gname} on {fname}: `{want}` not in {err}"
            );
        }
    }
}

#[test]
fn sigma_flipped_reverses_the_transverse_motion() {
    for fname in ["imc.toml", "2x4.toml", "chain.toml"] {
        let f = formation(fname);
        let a = predict(&f, &gait("table3", &f).unwrap(), &NoSlip, 1.0, 4);
        let b = predict(
            &f,
            &gait("sigma-flipped.toml", &f).unwrap(),
            &NoSlip,
            1.0,
            4,
        );
        assert!(
            a.twist.v_x < 0.0 && (a.twist.v_x + b.twist.v_x).abs() < 1e-15,
            "{fname}"
        );
    }
}

#[test]
fn terrain_examples_have_known_fields_with_finite_values() {
    // The ranges of docs/specs.md, "Terrain" (wormesh-sim checks them when it builds one).
    let known = [
        ("friction", 0.001, 10.0),
        ("stiffness_n_per_mm", 0.01, 1e5),
        ("damping_n_s_per_m", 0.0, 1e6),
        ("slip_scale_mm_s", 1e-6, 100.0),
        ("angle_deg", 0.0, 45.0),
        ("uphill_deg", -360.0, 360.0),
        ("seed", 0.0, 1.8e19),
        ("rms_mm", 0.0, 50.0),
        ("correlation_mm", 1.0, 500.0),
        ("size_mm", 100.0, 20000.0),
        ("cell_mm", 0.5, 1000.0),
        ("zeta_n_per_cm3", 0.01, 100.0),
    ];
    for file in TERRAINS {
        let table: toml::Table = read(file).parse().unwrap();
        for (key, value) in &table {
            if key == "kind" {
                assert!(
                    matches!(
                        value.as_str(),
                        Some("flat" | "slope" | "heightfield" | "gravel" | "granular")
                    ),
                    "{file}: kind {value}"
                );
                continue;
            }
            if key == "patch" {
                // `[[patch]]` tables: a mask beside the terrain file, or a rectangle.
                for patch in value.as_array().expect("[[patch]] tables") {
                    let patch = patch.as_table().expect("a [[patch]] table");
                    for (k, v) in patch {
                        match k.as_str() {
                            "mask" => {
                                let name = v.as_str().expect("a file name");
                                assert!(MASKS.contains(&name), "{file}: mask {name}");
                                assert!(examples().join(name).is_file(), "{file}: {name}");
                            }
                            "x_mm" | "y_mm" | "origin_mm" => {
                                let v = v.as_array().expect("[a, b]");
                                assert!(v.len() == 2, "{file}: {k}");
                            }
                            "friction" | "cell_mm" => {
                                let (lo, hi) = if k == "friction" {
                                    (0.001, 10.0)
                                } else {
                                    (0.5, 1000.0)
                                };
                                let x = v.as_float().or(v.as_integer().map(|i| i as f64));
                                assert!(x.is_some_and(|x| x >= lo && x <= hi), "{file}: {k} = {v}");
                            }
                            "medium" => {
                                // A preset's name (wormesh-sim's contact::rft::MEDIA) or a
                                // table of medium and zeta_n_per_cm3.
                                let ok = match v {
                                    toml::Value::String(m) => {
                                        matches!(m.as_str(), "poppy_seeds" | "glass_beads")
                                    }
                                    toml::Value::Table(t) => {
                                        t.keys().all(|k| k == "medium" || k == "zeta_n_per_cm3")
                                    }
                                    _ => false,
                                };
                                assert!(ok, "{file}: patch medium {v}");
                            }
                            other => panic!("{file}: unknown patch field `{other}`"),
                        }
                    }
                }
                continue;
            }
            if key == "medium" {
                // The presets of wormesh-sim's contact::rft::MEDIA.
                assert!(
                    matches!(value.as_str(), Some("poppy_seeds" | "glass_beads")),
                    "{file}: medium {value}"
                );
                continue;
            }
            let (_, lo, hi) = known
                .iter()
                .find(|k| k.0 == key)
                .unwrap_or_else(|| panic!("{file}: unknown terrain field `{key}`"));
            let v = value.as_float().or(value.as_integer().map(|i| i as f64));
            assert!(
                v.is_some_and(|v| v.is_finite() && v >= *lo && v <= *hi),
                "{file}: `{key}` = {value}"
            );
        }
    }
}

#[test]
fn every_file_in_examples_is_tested_here() {
    let mut named: Vec<&str> = RUNS
        .iter()
        .flat_map(|(f, gaits)| std::iter::once(*f).chain(gaits.iter().copied()))
        .chain(REFUSED.iter().flat_map(|(f, g, _)| [*f, *g]))
        .chain(TERRAINS.iter().copied())
        .chain(MASKS.iter().copied())
        .chain(PATHS.iter().copied())
        .collect();
    named.sort_unstable();
    named.dedup();
    for entry in std::fs::read_dir(examples()).unwrap() {
        let name = entry.unwrap().file_name().into_string().unwrap();
        assert!(
            named.contains(&name.as_str()),
            "examples/{name} is not paired with anything in tests/examples.rs"
        );
    }
    for name in named.iter().filter(|n| n.ends_with(".toml")) {
        assert!(
            examples().join(name).is_file(),
            "examples/{name} is missing"
        );
    }
}

#[test]
fn the_readme_urdf_formation_is_a_single_chain_of_three() {
    // README: `wormesh export urdf --formation chain.toml`.
    let f = formation("chain.toml");
    assert_eq!(f.cells().len(), 3);
    assert_eq!(f.chains().len(), 1);
    assert!(f.spanning_tree().loops.is_empty());
}
