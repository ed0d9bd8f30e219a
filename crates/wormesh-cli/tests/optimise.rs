//! `wormesh optimise`: CMA-ES finds the best gait a fine sweep finds, writes it as a gait
//! TOML that `--gait` takes, goes on from a rerun, confirms its optimum on a second
//! engine, runs as independent restarts merged into the best, and checks its bounds
//! before any work.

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
        "--confirm-engine",
        "none",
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
    // A smaller budget is refused, and the 100 evaluations and their best stay.
    let before = std::fs::read(dir.join("a").join("evaluations.csv")).unwrap();
    let best = std::fs::read(dir.join("a").join("best.toml")).unwrap();
    let err = failure(&dir, &strs(&along("40", "a")));
    assert!(
        err.contains("100 evaluations") && err.contains("--evaluations 100"),
        "{err}"
    );
    assert_eq!(
        std::fs::read(dir.join("a").join("evaluations.csv")).unwrap(),
        before
    );
    assert_eq!(
        std::fs::read(dir.join("a").join("best.toml")).unwrap(),
        best
    );
    // A budget under one generation is refused before any work.
    let err = failure(
        &dir,
        &strs(&[along("3", "c"), vec!["--population".into(), "10".into()]].concat()),
    );
    assert!(
        err.contains("--evaluations") && err.contains("--population = 10"),
        "{err}"
    );
    assert!(!dir.join("c").exists());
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
            &["--param", "beta=0..pi", "--objective", "cost-of-transport"],
            &["cost of transport", "needs an engine"],
        ),
        (
            &["--param", "beta=0..pi", "--objective", "speed + x*slip"],
            &["the weight of `x*slip`"],
        ),
        (
            &["--param", "beta=0..pi", "--constraint", "max-amplitude=100"],
            &["--constraint max-amplitude", "(0, 90] deg"],
        ),
        (
            &["--param", "beta=0..pi", "--constraint", "lift=3"],
            &["--constraint lift=3", "min-clearance=MM"],
        ),
        (
            &["--param", "beta=0..pi", "--cycles", "0"],
            &["--cycles", "(0, 10000]"],
        ),
        (
            &["--param", "beta=0..pi", "--confirm-engine", "kinematics"],
            &["--confirm-engine kinematics", "the search's engine"],
        ),
        (
            &["--param", "beta=0..pi", "--confirm-engine", "mujoco"],
            &[
                "--confirm-engine mujoco",
                "allowed kinematics, shape",
                "none",
            ],
        ),
        (
            &["--param", "beta=0..pi", "--shard", "3/2"],
            &["--shard 3/2: K", "1..=2"],
        ),
        (
            &["--param", "beta=0..pi", "--shard", "1/0"],
            &["--shard 1/0: N", "1..=10000"],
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

#[test]
fn a_constraint_bounds_the_optimum_and_the_cost_of_transport_is_recorded() {
    let dir = scratch("optimise-constraint");
    let search = |objective: &str, param: &str, extra: &[&str], out: &str| {
        let mut a = vec![
            "optimise",
            "--gait",
            "pedal",
            "--param",
            param,
            "--objective",
            objective,
            "--engine",
            "shape",
            "--cycles",
            "2",
            "--evaluations",
            "16",
            "--confirm-engine",
            "none",
            "--out",
            out,
            "--json",
        ];
        a.extend_from_slice(extra);
        json(&dir, &a)
    };
    // The pedal wave's pitch amplitude, at most 3 deg per joint: the candidates above it
    // are not run, and the best keeps it.
    let v = search(
        "speed",
        "A_v=0.01..pi/20",
        &["--constraint", "max-amplitude=3"],
        "c",
    );
    let a_v = v["best"]["A_v"].as_f64().unwrap();
    assert!(a_v <= 3f64.to_radians() + 1e-12, "{a_v} rad");
    assert!(v["infeasible"].as_u64().unwrap() > 0, "{v}");
    assert_eq!(v["feasible"], true);
    assert_eq!(v["constraints"][0], "max-amplitude=3.000deg");
    let csv = std::fs::read_to_string(dir.join("c/evaluations.csv")).unwrap();
    assert!(
        csv.lines()
            .any(|l| l.contains("infeasible: a joint amplitude of")),
        "{csv}"
    );
    // Least cost of transport over beta: the best value is minus the recorded cost, which
    // is the ground power over m g v.
    let v = search("cost-of-transport", "beta=0.6pi..1.4pi", &[], "t");
    let cot = num(&v, "cost_of_transport");
    assert!(
        cot > 0.0 && (num(&v, "best_value") + cot).abs() < 1e-6 * cot,
        "{v}"
    );
    // A constraint nobody meets: the search says so and fails, its files kept.
    let err = failure(
        &dir,
        &[
            "optimise",
            "--gait",
            "pedal",
            "--param",
            "A_v=0.05..pi/20",
            "--engine",
            "shape",
            "--cycles",
            "2",
            "--evaluations",
            "4",
            "--confirm-engine",
            "none",
            "--constraint",
            "max-amplitude=1",
            "--out",
            "n",
        ],
    );
    assert!(err.contains("no candidate kept the constraints"), "{err}");
    assert!(dir.join("n/summary.json").exists());
}

#[test]
fn the_optimum_is_confirmed_on_rapier_as_simulate_runs_it() {
    let dir = scratch("optimise-confirm");
    // On the kinematic model, so the second engine is rapier by default; one cycle each.
    let base = along("24", "o");
    let mut args = strs(&base);
    args.truncate(args.len() - 4);
    args.extend(["--cycles", "1", "--out", "o"]);
    let out = wormesh(&dir, &args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let (text, err) = (
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr),
    );
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("o/summary.json")).unwrap())
            .unwrap();
    let c = &v["confirmation"];
    assert_eq!(v["confirm_engine"], "rapier");
    assert_eq!(c["engine"], "rapier");
    let (first, second) = (num(&v, "best_value"), num(c, "value"));
    assert_eq!(num(c, "search_value"), first);
    assert_eq!(num(c, "tolerance"), 0.25);
    let rel = num(c, "relative_difference");
    assert!(
        (rel - (second - first).abs() / first.abs()).abs() < 1e-12,
        "{c}"
    );
    let confirmed = c["confirmed"].as_bool().unwrap();
    assert_eq!(confirmed, rel <= 0.25, "{c}");
    assert_eq!(v["confirmed"], c["confirmed"]);
    // The text says so; an unconfirmed optimum warns on both streams.
    if confirmed {
        assert!(
            text.contains("confirmed on rapier: ") && !err.contains("warning"),
            "{text}"
        );
    } else {
        assert!(text.contains("warning: not confirmed on rapier"), "{text}");
        assert!(err.contains("warning: not confirmed on rapier"), "{err}");
    }
    // The best gait simulated on rapier moves as the confirmation measured.
    let s = json(
        &dir,
        &[
            "simulate",
            "--gait",
            "o/best.toml",
            "--engine",
            "rapier",
            "--cycles",
            "1",
            "--out",
            "s",
            "--json",
        ],
    );
    for key in ["v_x_mm_s", "v_y_mm_s"] {
        assert!(
            (num(&s, key) - num(c, key)).abs() < 1e-9,
            "{key}: {s} vs {c}"
        );
    }
    assert!((second - num(c, "v_y_mm_s")).abs() < 1e-9, "{c}");
}

#[test]
fn a_two_shard_optimisation_merged_is_the_better_of_its_restarts() {
    let dir = scratch("optimise-shards");
    let restart = |shard: &str, out: &str, extra: &[&str]| -> serde_json::Value {
        let base = along("30", out);
        let mut a = strs(&base);
        a.extend(["--param", "A_h=0..pi/30", "--shard", shard, "--json"]);
        a.extend_from_slice(extra);
        json(&dir, &a)
    };
    let one = restart("1/2", "r", &[]);
    // Shard 1 is the un-sharded search with the same seed.
    let base = along("30", "u");
    let mut plain = strs(&base);
    plain.extend(["--param", "A_h=0..pi/30"]);
    assert!(wormesh(&dir, &plain).status.success());
    let read = |p: &str| std::fs::read(dir.join(p)).unwrap();
    assert_eq!(
        read("r/shard-1-of-2/evaluations.csv"),
        read("u/evaluations.csv")
    );
    // Only one of two: refused, naming the missing one.
    let err = failure(&dir, &["optimise", "merge", "r"]);
    assert!(err.contains("1 of 2 shards missing (2/2)"), "{err}");
    let two = restart("2/2", "r", &[]);
    assert_eq!(one["seed"], two["seed"]);
    assert_ne!(one["restart_seed"], two["restart_seed"]);
    let m = json(&dir, &["optimise", "merge", "r", "--json"]);
    let (b1, b2) = (num(&one, "best_value"), num(&two, "best_value"));
    let winner = if b1 >= b2 { 1 } else { 2 };
    assert_eq!(num(&m, "best_value"), b1.max(b2));
    assert_eq!(m["best_restart"], format!("{winner}/2"));
    assert_eq!(
        read("r/best.toml"),
        read(&format!("r/shard-{winner}-of-2/best.toml"))
    );
    let listed = m["restarts"].as_array().unwrap();
    assert_eq!(listed.len(), 2);
    assert_eq!(listed[0]["best_value"], one["best_value"]);
    assert_eq!(listed[1]["best_value"], two["best_value"]);
    assert_eq!(listed[1]["seed"], two["restart_seed"]);
    let lines = |p: &str| String::from_utf8(read(p)).unwrap().lines().count();
    assert_eq!(
        lines("r/evaluations.csv"),
        lines("r/shard-1-of-2/evaluations.csv") + lines("r/shard-2-of-2/evaluations.csv") - 1
    );
    assert!(String::from_utf8(read("r/history.csv"))
        .unwrap()
        .starts_with("restart,generation,"));
    assert_png_plot(&dir.join("r/history.png"));
    // The merged best gait runs as its restart measured it.
    let p = json(&dir, &["predict", "--gait", "r/best.toml", "--json"]);
    assert!((num(&p, "v_y_mm_s") - b1.max(b2)).abs() < 1e-6, "{p}");
    // A shard made with other settings is refused, naming the setting.
    restart("1/2", "x", &[]);
    restart("2/2", "x", &["--cycles", "2"]);
    let err = failure(&dir, &["optimise", "merge", "x"]);
    assert!(
        err.contains("shard 2/2 was made with other settings") && err.contains("cycles"),
        "{err}"
    );
    // A sweep's merge does not take an optimisation's shards.
    let err = failure(&dir, &["sweep", "merge", "r", "--out", "y"]);
    assert!(
        err.contains("is not the record of sweep shard 1/2"),
        "{err}"
    );
}
