//! `wormesh optimise`: CMA-ES finds the best gait a fine sweep finds, writes it as a gait
//! TOML that `--gait` takes, goes on from a rerun, and checks its bounds before any work.

mod common;
use common::*;

/// An optimisation of beta for the speed along the chains on the kinematic model.
fn along(budget: &str, out: &str) -> Vec<String> {
    [
        "optimise",
        "--param",
        "beta=0..2pi",
        "--engine",
        "kinematics",
        "--objective",
        "speed-along=90",
        "--evaluations",
        budget,
        "--out",
        out,
    ]
    .iter()
    .map(|s| s.to_string())
    .collect()
}

fn strs(args: &[String]) -> Vec<&str> {
    args.iter().map(String::as_str).collect()
}

#[test]
fn optimise_finds_the_sweeps_best_gait_and_writes_a_gait_toml_that_predict_takes() {
    let dir = scratch("optimise");
    let v = json(
        &dir,
        &strs(&[along("200", "o"), vec!["--json".into()]].concat()),
    );
    let best = num(&v, "best_value");
    let beta = v["best"]["beta"].as_f64().unwrap();
    // A sweep of 3601 gaits (0.1 deg apart) over the same range.
    let out = wormesh(
        &dir,
        &[
            "sweep",
            "--param",
            "beta=0..2pi:3601",
            "--engine",
            "kinematics",
            "--out",
            "s",
        ],
    );
    assert!(out.status.success());
    let csv = std::fs::read_to_string(dir.join("s/sweep.csv")).unwrap();
    let (sweep_beta, sweep_best) = csv
        .lines()
        .skip(1)
        .map(|l| {
            let f: Vec<f64> = l.split(',').take(4).map(|v| v.parse().unwrap()).collect();
            (f[1], f[3])
        })
        .fold(
            (0.0, f64::NEG_INFINITY),
            |a, b| if b.1 > a.1 { b } else { a },
        );
    // At least as fast as the sweep's best (its CSV rounds to 1e-6), at the same beta.
    assert!(best >= sweep_best - 1e-6, "{best} < {sweep_best}");
    assert!(
        (beta - sweep_beta).abs() < 1e-3,
        "beta {beta} vs {sweep_beta}"
    );
    // The best gait, run by predict, moves as the optimiser measured it.
    let p = json(&dir, &["predict", "--gait", "o/best.toml", "--json"]);
    assert!((num(&p, "v_y_mm_s") - best).abs() < 1e-6, "{p}");
    assert_eq!(p["gait"], "fig9a optimised");
    assert_png_plot(&dir.join("o/history.png"));
    let history = std::fs::read_to_string(dir.join("o/history.csv")).unwrap();
    assert!(history.starts_with("generation,evaluations,best,generation_best,sigma\n"));
    let record = std::fs::read_to_string(dir.join("o/run.json")).unwrap();
    assert!(record.contains("\"finished\""), "{record}");
}

#[test]
fn a_rerun_with_a_larger_budget_goes_on_and_ends_as_one_run() {
    let dir = scratch("optimise-resume");
    let ok = |args: Vec<String>| {
        let out = wormesh(&dir, &strs(&args));
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        String::from_utf8_lossy(&out.stderr).into_owned()
    };
    ok(along("40", "a"));
    let err = ok(along("100", "a"));
    assert!(err.contains("100 evaluations (40 done before)"), "{err}");
    ok(along("100", "b"));
    for f in ["evaluations.csv", "history.csv", "best.toml", "history.svg"] {
        assert!(
            std::fs::read(dir.join("a").join(f)).unwrap()
                == std::fs::read(dir.join("b").join(f)).unwrap(),
            "{f} differs"
        );
    }
    // Another seed is another search, refused in the same folder.
    let err = failure(
        &dir,
        &strs(&[along("100", "a"), vec!["--seed".into(), "2".into()]].concat()),
    );
    assert!(err.contains("seed") && err.contains("--force"), "{err}");
}

#[test]
fn optimise_bounds_and_settings_are_checked_before_any_work() {
    let dir = scratch("optimise-errors");
    let run = |extra: &[&str]| {
        let mut a = vec!["optimise", "--engine", "kinematics", "--out", "o"];
        a.extend_from_slice(extra);
        failure(&dir, &a)
    };
    for (extra, wants) in [
        (&["--param", "beta=0..2pi:3"][..], &["NAME=FROM..TO"][..]),
        (
            &["--param", "beta=2..1"],
            &["--param beta: TO", "above FROM"],
        ),
        (&["--param", "A_v=0..pi/2"], &["A_v", "pitch limit"]),
        (
            &["--param", "beta=0..pi", "--param", "beta=0..2pi"],
            &["twice"],
        ),
        (
            &["--param", "beta=0..pi", "--fixed", "beta=1"],
            &["both optimised"],
        ),
        (
            &["--param", "beta=0..pi", "--evaluations", "0"],
            &["--evaluations", "1..=1000000"],
        ),
        (
            &["--param", "beta=0..pi", "--population", "1"],
            &["--population", "2..=10000"],
        ),
        (
            &["--param", "beta=0..pi", "--objective", "slip"],
            &["slip", "needs an engine"],
        ),
        (
            &["--param", "beta=0..pi", "--objective", "fast"],
            &["fast", "speed-along=DEG"],
        ),
        (
            &["--param", "beta=0..pi", "--cycles", "0"],
            &["--cycles", "(0, 10000]"],
        ),
    ] {
        let err = run(extra);
        for want in wants {
            assert!(err.contains(want), "{extra:?}: `{want}` not in {err}");
        }
        assert!(!err.contains("panicked"), "{err}");
    }
    assert!(!dir.join("o").exists());
}
