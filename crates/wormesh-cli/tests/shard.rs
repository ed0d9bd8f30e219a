//! `wormesh sweep --shard K/N` and `wormesh sweep merge DIR`: shards run as separate
//! processes into one folder and merged equal the single-process sweep, byte for byte.

mod common;
use common::*;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// A cheap two-parameter sweep: 5 x 3 = 15 gaits of the kinematic model.
const GRID: [&str; 9] = [
    "sweep",
    "--param",
    "beta=0.5pi..1.5pi:5",
    "--param",
    "A_h=0..pi/60:3",
    "--engine",
    "kinematics",
    "--cycles",
    "2",
];

/// The sweep `GRID` with `extra` options.
fn sweep(extra: &[&str]) -> Vec<String> {
    GRID.iter().chain(extra).map(|s| s.to_string()).collect()
}

/// Runs `wormesh` with `args` in `dir` (with `env` set), expecting success.
fn ok(dir: &PathBuf, args: &[String], env: &[(&str, &str)]) -> Output {
    let out = Command::new(env!("CARGO_BIN_EXE_wormesh"))
        .args(args)
        .envs(env.iter().copied())
        .current_dir(dir)
        .output()
        .expect("run wormesh");
    assert!(
        out.status.success(),
        "wormesh {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// Runs the shards `ks` of `n` of `GRID` (plus `extra`) into `out`, as separate processes
/// at the same time, sharing the folder as a cluster's tasks do.
fn shards(dir: &PathBuf, out: &str, n: usize, ks: &[usize], extra: &[&str]) {
    let children: Vec<_> = ks
        .iter()
        .map(|k| {
            let shard = format!("{k}/{n}");
            let mut args = sweep(extra);
            args.extend(["--shard".into(), shard, "--out".into(), out.into()]);
            Command::new(env!("CARGO_BIN_EXE_wormesh"))
                .args(&args)
                .current_dir(dir)
                .output()
        })
        .collect();
    for (k, c) in ks.iter().zip(children) {
        let c = c.expect("run wormesh");
        assert!(
            c.status.success(),
            "shard {k}/{n}: {}",
            String::from_utf8_lossy(&c.stderr)
        );
    }
}

fn read(path: &Path) -> Vec<u8> {
    std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn text(path: &Path) -> String {
    String::from_utf8(read(path)).expect("UTF-8")
}

/// The grid indices of a sweep.csv's rows.
fn indices(csv: &str) -> Vec<usize> {
    csv.lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap().parse().unwrap())
        .collect()
}

#[test]
fn four_shards_run_as_four_processes_and_merged_equal_the_single_process_sweep() {
    let dir = scratch("shard-merge");
    ok(&dir, &sweep(&["--out", "single"]), &[]);
    shards(&dir, "sharded", 4, &[1, 2, 3, 4], &[]);
    // Round robin: shard K holds the rows i with i mod 4 = K - 1, and no map.
    for k in 1..=4 {
        let folder = dir.join(format!("sharded/shard-{k}-of-4"));
        let rows = indices(&text(&folder.join("sweep.csv")));
        let want: Vec<usize> = (k - 1..15).step_by(4).collect();
        assert_eq!(rows, want, "shard {k}");
        let record = text(&folder.join("run.json"));
        assert!(record.contains("\"finished\""), "{record}");
        assert!(!folder.join("map.png").exists());
    }
    assert!(!dir.join("sharded/sweep.csv").exists());
    let v = json(&dir, &["sweep", "merge", "sharded", "--json"]);
    assert_eq!((num(&v, "shards"), num(&v, "rows")), (4.0, 15.0), "{v}");
    // The same rows in the same order, the same bytes; the same map.
    let single = text(&dir.join("single/sweep.csv"));
    assert_eq!(indices(&single), (0..15).collect::<Vec<_>>());
    assert_eq!(text(&dir.join("sharded/sweep.csv")), single);
    for map in ["map.svg", "map.png"] {
        assert!(
            read(&dir.join("sharded").join(map)) == read(&dir.join("single").join(map)),
            "{map} differs"
        );
    }
    assert_png_plot(&dir.join("sharded/map.png"));
    // The merged folder is the un-sharded sweep's: its record has the same settings (so a
    // single run into it finds every row done) and names the merge as what made it.
    let merged: serde_json::Value =
        serde_json::from_str(&text(&dir.join("sharded/run.json"))).unwrap();
    let alone: serde_json::Value =
        serde_json::from_str(&text(&dir.join("single/run.json"))).unwrap();
    assert_eq!(merged["settings"], alone["settings"]);
    assert_eq!(merged["status"], "finished");
    assert!(merged["provenance"]["command"]
        .as_array()
        .unwrap()
        .iter()
        .any(|a| a == "merge"));
    let again = ok(&dir, &sweep(&["--out", "sharded"]), &[]);
    let err = String::from_utf8_lossy(&again.stderr);
    assert!(err.contains("15 done before, 0 to run"), "{err}");
    assert_eq!(text(&dir.join("sharded/sweep.csv")), single);
    // Merging again replaces the merged files with the same ones.
    ok(
        &dir,
        &["sweep".into(), "merge".into(), "sharded".into()],
        &[],
    );
    assert_eq!(text(&dir.join("sharded/sweep.csv")), single);
}

#[test]
fn shards_of_the_shape_engine_merge_into_the_single_run_and_its_line_plot() {
    // One parameter (a line plot, not the arrow map), an engine with slip, more shards
    // than some have rows: 3 gaits in 4 shards leave shard 4 empty.
    let dir = scratch("shard-shape");
    let args = |extra: &[&str]| -> Vec<String> {
        [
            "sweep",
            "--param",
            "beta=0.5pi..1.5pi:3",
            "--engine",
            "shape",
            "--cycles",
            "1",
        ]
        .iter()
        .chain(extra)
        .map(|s| s.to_string())
        .collect()
    };
    ok(&dir, &args(&["--out", "single"]), &[]);
    for k in 1..=4 {
        ok(
            &dir,
            &args(&["--shard", &format!("{k}/4"), "--out", "sharded"]),
            &[],
        );
    }
    assert_eq!(
        indices(&text(&dir.join("sharded/shard-4-of-4/sweep.csv"))),
        Vec::<usize>::new()
    );
    ok(
        &dir,
        &[
            "sweep".into(),
            "merge".into(),
            "sharded".into(),
            "--out".into(),
            "merged".into(),
        ],
        &[],
    );
    let single = text(&dir.join("single/sweep.csv"));
    assert!(
        single.lines().skip(1).all(|l| l.ends_with(",ok")),
        "{single}"
    );
    assert_eq!(text(&dir.join("merged/sweep.csv")), single);
    assert!(read(&dir.join("merged/map.svg")) == read(&dir.join("single/map.svg")));
}

#[test]
fn the_shard_index_comes_from_the_batch_systems_environment_variable() {
    let dir = scratch("shard-env");
    // An array counted from 0 (`sbatch --array=0-1`): task 0 is shard 1.
    for task in ["0", "1"] {
        ok(
            &dir,
            &sweep(&["--shard", "SLURM_ARRAY_TASK_ID+1/2", "--out", "s"]),
            &[("SLURM_ARRAY_TASK_ID", task)],
        );
    }
    // Counted from 1 (`--array=1-2`), in another folder.
    for task in ["1", "2"] {
        ok(
            &dir,
            &sweep(&["--shard", "TASK/2", "--out", "t"]),
            &[("TASK", task)],
        );
    }
    let one = indices(&text(&dir.join("s/shard-1-of-2/sweep.csv")));
    assert_eq!(one, (0..15).step_by(2).collect::<Vec<_>>());
    for out in ["s", "t"] {
        ok(&dir, &["sweep".into(), "merge".into(), out.into()], &[]);
    }
    assert_eq!(
        text(&dir.join("s/sweep.csv")),
        text(&dir.join("t/sweep.csv"))
    );
    // Task 0 without the +1 is refused, with the way to write it.
    let err = String::from_utf8_lossy(
        &Command::new(env!("CARGO_BIN_EXE_wormesh"))
            .args(sweep(&["--shard", "SLURM_ARRAY_TASK_ID/2", "--out", "u"]))
            .env("SLURM_ARRAY_TASK_ID", "0")
            .current_dir(&dir)
            .output()
            .unwrap()
            .stderr,
    )
    .into_owned();
    assert!(
        err.contains("SLURM_ARRAY_TASK_ID = 0") && err.contains("SLURM_ARRAY_TASK_ID+1/2"),
        "{err}"
    );
    let err = failure(
        &dir,
        &sweep(&["--shard", "NO_SUCH_TASK_VARIABLE/2", "--out", "u"])
            .iter()
            .map(String::as_str)
            .collect::<Vec<_>>(),
    );
    assert!(err.contains("NO_SUCH_TASK_VARIABLE is not set"), "{err}");
    assert!(!dir.join("u").exists());
}

#[test]
fn a_shard_resumes_from_its_finished_rows_and_a_torn_one_is_not_merged() {
    let dir = scratch("shard-resume");
    shards(&dir, "s", 4, &[1, 2, 3, 4], &[]);
    let csv = dir.join("s/shard-2-of-4/sweep.csv");
    let full = text(&csv);
    // Cut inside the last row, as a kill during a write does.
    std::fs::write(&csv, &full[..full.len() - 9]).unwrap();
    let err = failure(&dir, &["sweep", "merge", "s"]);
    assert!(
        err.contains("shard 2/4") && err.contains("torn last row (line 5)"),
        "{err}"
    );
    assert!(!dir.join("s/sweep.csv").exists());
    // The shard's rerun keeps its three finished rows and runs the torn one again.
    let out = ok(&dir, &sweep(&["--shard", "2/4", "--out", "s"]), &[]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("torn last row (line 5)") && err.contains("3 done before, 1 to run"),
        "{err}"
    );
    assert_eq!(text(&csv), full);
    ok(&dir, &["sweep".into(), "merge".into(), "s".into()], &[]);
    // A row lost from the middle: incomplete, named.
    let mut lines: Vec<&str> = full.lines().collect();
    lines.remove(2);
    std::fs::write(&csv, lines.join("\n") + "\n").unwrap();
    let err = failure(&dir, &["sweep", "merge", "s"]);
    assert!(
        err.contains("shard 2/4 is incomplete") && err.contains("lacks 1 of its 4 rows (index 5)"),
        "{err}"
    );
    // An unfinished shard (killed: its record still says running).
    std::fs::write(&csv, &full).unwrap();
    let record = dir.join("s/shard-3-of-4/run.json");
    std::fs::write(
        &record,
        text(&record).replace("\"finished\"", "\"running\""),
    )
    .unwrap();
    let err = failure(&dir, &["sweep", "merge", "s"]);
    assert!(
        err.contains("shard 3/4 is running") && err.contains("rerun it"),
        "{err}"
    );
}

#[test]
fn merge_refuses_missing_shards_and_shards_of_other_settings_naming_them() {
    let dir = scratch("shard-refuse");
    let err = failure(&dir, &["sweep", "merge", "."]);
    assert!(err.contains("holds no shards"), "{err}");
    let err = failure(&dir, &["sweep", "merge", "nowhere"]);
    assert!(err.contains("nowhere"), "{err}");
    shards(&dir, "s", 4, &[1, 2, 4], &[]);
    let err = failure(&dir, &["sweep", "merge", "s"]);
    assert!(
        err.contains("1 of 4 shards missing (3/4)") && err.contains("--shard K/4"),
        "{err}"
    );
    // Shard 3 made with other settings: each is named.
    for (at, value, extra, differs) in [
        (8, "3", &[][..], "cycles"),
        (6, "shape", &[], "engine"),
        (2, "beta=0.5pi..1.4pi:5", &[], "grid"),
        (2, GRID[2], &["--fixed", "sigma=1.5pi"][..], "fixed"),
        (2, GRID[2], &["--gait", "table3"], "base_gait"),
    ] {
        let mut other = sweep(&[&["--shard", "3/4", "--out", "s", "--force"], extra].concat());
        other[at] = value.into();
        ok(&dir, &other, &[]);
        let err = failure(&dir, &["sweep", "merge", "s"]);
        assert!(
            err.contains("shard 3/4 was made with other settings than shard 1/4")
                && err.contains(differs),
            "{other:?}: {err}"
        );
        assert!(!dir.join("s/sweep.csv").exists());
    }
    shards(&dir, "s", 4, &[3], &["--force"]);
    ok(&dir, &["sweep".into(), "merge".into(), "s".into()], &[]);
    // A stale shard of another split beside them.
    shards(&dir, "s", 3, &[1], &[]);
    let err = failure(&dir, &["sweep", "merge", "s"]);
    assert!(err.contains("shards of 2 splits (into 3, 4"), "{err}");
}

#[test]
fn bad_shards_are_refused_before_any_work() {
    let dir = scratch("shard-bad");
    for (shard, wants) in [
        ("0/4", &["--shard 0/4: K", "= 0", "1..=4"][..]),
        ("5/4", &["--shard 5/4: K", "= 5", "1..=4"]),
        ("1/0", &["--shard 1/0: N", "= 0", "1..=10000"]),
        ("1/20000", &["--shard 1/20000: N", "1..=10000"]),
        ("two/4x", &["--shard two/4x: N", "not a whole number"]),
        ("4", &["--shard 4", "is not K/N"]),
        ("1.5/4", &["--shard 1.5/4", "is not K/N"]),
    ] {
        let args = sweep(&["--shard", shard, "--out", "s"]);
        let err = failure(&dir, &args.iter().map(String::as_str).collect::<Vec<_>>());
        for want in wants {
            assert!(err.contains(want), "{shard}: `{want}` not in {err}");
        }
        assert!(!err.contains("panicked"), "{err}");
    }
    assert!(!dir.join("s").exists());
}
