//! `wormesh robot follow` on a dry-run bus: poses on standard input or UDP, bad poses
//! counted, and the safe state (the halt frame `010#03`) when the source goes silent or
//! ends; bad options refused before any frame.

mod common;
use common::{failure, scratch};
use std::io::Write;
use std::process::{Command, Output, Stdio};

fn spawn(args: &[&str]) -> std::process::Child {
    Command::new(env!("CARGO_BIN_EXE_wormesh"))
        .args(["robot", "follow", "--dry-run"])
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run wormesh")
}

/// The frames printed (candump notation, the first word of each line).
fn frames(out: &Output) -> Vec<String> {
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .filter_map(|l| l.split_whitespace().next())
        .filter(|w| w.contains('#'))
        .map(str::to_string)
        .collect()
}

/// The run started the gait, then halted the mesh and sent nothing else after.
fn assert_started_then_halted(out: &Output) {
    let f = frames(out);
    assert!(f.iter().any(|x| x == "010#0101"), "no start: {f:?}");
    let halt = f.iter().position(|x| x == "010#03").expect("a halt frame");
    assert!(f[halt..].iter().all(|x| x == "010#03"), "{f:?}");
}

#[test]
fn a_silent_pose_source_on_stdin_halts_the_mesh_and_bad_poses_are_counted() {
    let mut child = spawn(&["--goal", "300,0", "--pose-timeout", "0.3"]);
    let mut stdin = child.stdin.take().unwrap();
    stdin
        .write_all(b"0 0 0 0\n0.1 1 0 0\nnot a pose\n0.2 NaN 0 0\n0.1 2 0 0\n")
        .unwrap();
    stdin.flush().unwrap();
    // Standard input stays open and says nothing more.
    let out = child.wait_with_output().unwrap();
    drop(stdin);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{err}");
    assert!(err.contains("--pose-timeout 0.3 s"), "{err}");
    assert!(err.contains("safe state"), "{err}");
    for (n, kind) in [(1, "is not `T X_MM"), (2, "out of range"), (3, "not newer")] {
        assert!(
            err.contains(&format!("warning: pose rejected ({n} so far)")) && err.contains(kind),
            "{err}"
        );
    }
    assert_started_then_halted(&out);
}

#[test]
fn the_end_of_the_pose_input_halts_the_mesh() {
    let mut child = spawn(&["--path", "square"]);
    child
        .stdin
        .take()
        .unwrap()
        .write_all(b"# t x y heading\n0 0 0 0\n")
        .unwrap();
    // The handle is dropped: end of input.
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(
        err.contains("standard input") && err.contains("ended"),
        "{err}"
    );
    assert_started_then_halted(&out);
}

#[test]
fn udp_poses_on_loopback_and_an_oversized_datagram_is_rejected() {
    // A free port on 127.0.0.1.
    let port = std::net::UdpSocket::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let pose = format!("udp:{port}");
    let child = spawn(&[
        "--goal",
        "0,300",
        "--pose",
        &pose,
        "--pose-timeout",
        "0.3",
        "--json",
    ]);
    let sender = std::net::UdpSocket::bind("127.0.0.1:0").unwrap();
    let to = ("127.0.0.1", port);
    // Until the listener is up, datagrams are lost: send the first pose a few times.
    for k in 0..20 {
        std::thread::sleep(std::time::Duration::from_millis(50));
        sender
            .send_to(format!("{} 0 0 0", k as f64 * 0.01).as_bytes(), to)
            .unwrap();
    }
    sender.send_to(&[b'1'; 400], to).unwrap();
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{err}");
    assert!(err.contains(&format!("UDP 127.0.0.1:{port}")), "{err}");
    assert!(err.contains("bytes or more (at most 256)"), "{err}");
    let summary: serde_json::Value = String::from_utf8_lossy(&out.stdout)
        .lines()
        .rev()
        .find_map(|l| serde_json::from_str(l).ok())
        .expect("a JSON summary last");
    assert_eq!(summary["poses_rejected"]["too long"], 1, "{summary}");
    assert!(
        summary["poses_accepted"].as_u64().unwrap() >= 1,
        "{summary}"
    );
    assert_eq!(summary["reached"], false);
    assert!(summary["ending"].as_str().unwrap().starts_with("halted"));
}

#[test]
fn bad_options_are_refused_before_any_frame() {
    let dir = scratch("robot-follow-bad");
    for (args, names) in [
        (
            vec!["--goal", "300,0", "--pose", "tcp:9"],
            "`--pose` = tcp:9",
        ),
        (vec!["--goal", "300,0", "--pose", "udp:99999"], "`--pose`"),
        (vec!["--goal", "300,0", "--blend", "3"], "`--blend`"),
        (vec!["--goal", "nan,0"], "`X_MM`"),
        (vec!["--path", "nowhere"], "nowhere"),
        (
            vec!["--goal", "300,0", "--pose-timeout", "0"],
            "`--pose-timeout`",
        ),
    ] {
        let mut all = vec!["robot", "follow", "--dry-run"];
        all.extend(args.iter());
        let out = common::wormesh(&dir, &all);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{args:?}");
        assert!(err.contains(names), "{args:?}: {err}");
        assert!(frames(&out).is_empty(), "{args:?} sent frames");
    }
    let err = failure(&dir, &["robot", "follow", "--dry-run"]);
    assert!(err.contains("--path") || err.contains("--goal"), "{err}");
}
