//! An interrupt (Ctrl-C, SIGTERM) ends a run in its safe state: zero force
//! on the master, the robot holding, the log finished and readable, the
//! report written, exit code 130.

mod common;

use mmt_framework::runtime::{interrupt, StopCause};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn dir(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("interrupt")
        .join(name);
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// Starts the thesis protocol in real time (76 s), sends `signal` once its
/// log exists and 0.5 s more have passed, and returns the exit code and
/// stderr.
fn interrupted_run(signal: &str, out: &Path) -> (Option<i32>, String) {
    let child = Command::new(env!("CARGO_BIN_EXE_mmt"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args([
            "run",
            "environments/thesis/proactive.ron",
            "--realtime",
            "--out",
        ])
        .arg(out)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let started = Instant::now();
    while !out.join("log.mcap").exists() {
        assert!(
            started.elapsed() < Duration::from_secs(30),
            "the run never started"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    std::thread::sleep(Duration::from_millis(500));
    let sent = Command::new("kill")
        .args([signal, &child.id().to_string()])
        .status()
        .unwrap();
    assert!(sent.success());
    let output = child.wait_with_output().unwrap();
    assert!(
        started.elapsed() < Duration::from_secs(40),
        "the run went on after the signal"
    );
    (
        output.status.code(),
        String::from_utf8_lossy(&output.stderr).into_owned(),
    )
}

#[test]
fn ctrl_c_and_sigterm_end_a_real_time_run_in_its_safe_state_with_its_log_and_report() {
    for (signal, name) in [("-INT", "sigint"), ("-TERM", "sigterm")] {
        let out = dir(name);
        let (code, stderr) = interrupted_run(signal, &out);
        assert_eq!(code, Some(130), "{signal}: {stderr}");
        assert!(
            stderr.contains("interrupted by the operator (Ctrl-C or SIGTERM)"),
            "{stderr}"
        );
        assert!(
            stderr.contains("safe state: zero force on the master; robot holding at"),
            "{stderr}"
        );
        // The report of the run so far, and a log that reads to its end.
        let report: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap())
                .unwrap();
        let ticks = report["ticks"].as_u64().unwrap();
        assert!(ticks > 100 && ticks < 60_000, "{ticks} ticks");
        let stop = common::exported_stop(&out);
        let header: Vec<&str> = stop.lines().next().unwrap().split(',').collect();
        let row: Vec<&str> = stop.lines().nth(1).unwrap().split(',').collect();
        let field = |k: &str| row[header.iter().position(|h| *h == k).unwrap()];
        assert_eq!(field("cause"), "interrupted");
        assert_eq!(field("master_zeroed"), "1");
        assert!(field("robot_held_z_m").parse::<f64>().is_ok(), "{stop}");
    }
}

#[test]
fn an_interrupted_virtual_run_stops_before_its_next_tick_in_the_safe_state() {
    // This binary's only in-process run: the flag is the process's.
    let mut registry = mmt_all::registry().unwrap();
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/environments/short_proactive.ron");
    let env = mmt_framework::config::load(&path, &mut registry).unwrap();
    let mut run = mmt_framework::runtime::build(&env, &registry).unwrap();
    let mut records = 0;
    assert!(run
        .run_virtual(500, |_| {
            records += 1;
            true
        })
        .is_none());
    interrupt::flag().store(true, std::sync::atomic::Ordering::SeqCst);
    let stop = run
        .run_virtual(500, |_| {
            records += 1;
            true
        })
        .expect("the interrupt stops the run");
    assert_eq!(records, 500, "no tick runs once interrupted");
    assert_eq!(stop.cause, StopCause::Interrupted);
    assert_eq!(stop.tick, 501);
    assert_eq!(stop.plugin, "the operator");
    assert!(stop.master_zeroed);
    assert!(stop.robot_held.is_some());
    assert!(run.finished());
}
