//! `mmt run` with the real `franka` driver against franka-sim:
//! the rehearsal a hardware user makes before the real arm, end to end, and
//! a control box that dies mid-run. Built with `--features franka`; `.ci/run`
//! installs franka-sim.
#![cfg(feature = "franka")]

mod common;
#[path = "../plugins/franka/tests/sim_server/mod.rs"]
mod sim_server;

use sim_server::{Options, SimServer};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// One franka-sim session at a time: each is a 1 kHz simulator enforcing
/// the FCI's communication constraints and a 1 kHz mmt, and two of them at
/// once on a 2-core machine can miss the deadline the simulator enforces
/// (its reflex "communication_constraints_violation"), which says nothing
/// about mmt.
static ONE_SESSION: Mutex<()> = Mutex::new(());

fn dir(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("franka-sim-run")
        .join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The shipped rehearsal with the simulator's port and `steps`.
fn environment(dir: &Path, sim: &SimServer, steps: &str) -> PathBuf {
    let rehearsal = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("environments/hardware/franka-sim-rehearsal.ron");
    let text = std::fs::read_to_string(&rehearsal)
        .unwrap()
        .replace(
            "../systems/reactive.ron",
            &format!(
                "{}/environments/systems/reactive.ron",
                env!("CARGO_MANIFEST_DIR")
            ),
        )
        .replace("127.0.0.1:1337", &sim.address);
    let start = text.find("        steps: [").unwrap();
    let end = start + text[start..].find("        ],").unwrap() + "        ],".len();
    let text = format!(
        "{}        steps: [{steps}],{}",
        &text[..start],
        &text[end..]
    );
    let path = dir.join("rehearsal.ron");
    std::fs::write(&path, text).unwrap();
    path
}

/// `mmt run ENV --realtime --out OUT`, to its end.
fn realtime_run(env: &Path, out: &Path) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_mmt"))
        .arg("run")
        .arg(env)
        .arg("--realtime")
        .arg("--out")
        .arg(out)
        .output()
        .unwrap()
}

fn report(out: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap()
}

#[test]
fn a_rehearsal_against_franka_sim_runs_paced_by_the_robot() {
    let _one = ONE_SESSION.lock().unwrap_or_else(|e| e.into_inner());
    let sim = SimServer::start(Options {
        enforce: true,
        ..Default::default()
    });
    let work = dir("rehearsal");
    let env = environment(
        &work,
        &sim,
        "MoveTo(target: (0.45, 0.10, 0.40), speed: 0.08), MoveTo(target: (0.40, 0.0, 0.35), speed: 0.08)",
    );
    let out = work.join("run");
    let run = realtime_run(&env, &out);
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(run.status.success(), "{stderr}");
    let r = report(&out);
    assert!(r.get("stop").is_none(), "{r}");
    let deadlines = r["deadlines"].as_array().unwrap();
    let remote = deadlines
        .iter()
        .find(|d| d["site"] == "remote")
        .unwrap_or_else(|| panic!("{deadlines:?}"));
    assert_eq!(remote["paced_by_robot"], true);
    assert_eq!(remote["late"], 0, "a robot-paced site is not judged late");
    let period = remote["period_median_s"].as_f64().unwrap();
    // About the robot's 1 ms; a debug build on a loaded machine misses
    // some states, which lengthens the median a little. The simulator's
    // physics may itself fall behind real time on a loaded 2-core machine
    // (0.5x in one CI run, a 3.7 ms median): its states then come that
    // much further apart, and the bound stretches with them.
    let pace = sim.slowest_pace();
    let longest = 0.002 / pace.clamp(0.25, 1.0);
    assert!(
        (0.0009..longest).contains(&period),
        "median period {period} s, the simulator at {pace}x real time at its slowest"
    );
    // The tick sleeps until the robot's next state: a spin would be a
    // whole core.
    let cpu = remote["cpu_fraction"].as_f64().unwrap();
    eprintln!(
        "remote site: period {:.3} ms, jitter p99 {:.3} ms, {} missed, {:.0} % of a core",
        period * 1e3,
        remote["period_jitter_p99_s"].as_f64().unwrap() * 1e3,
        remote["missed_states"],
        cpu * 100.0
    );
    assert!(cpu < 0.5, "{cpu}");
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(md.contains("no ground-truth zones to score"), "{md}");
    assert!(
        md.contains("ticks paced by the robot's states: period median"),
        "{md}"
    );
}

#[test]
fn a_control_box_that_dies_mid_run_ends_it_in_the_safe_state_with_the_cause_reported() {
    let _one = ONE_SESSION.lock().unwrap_or_else(|e| e.into_inner());
    // The simulator's own checks off: this test's subject is the stop when
    // the control box dies, and under I/O load on CI the enforcing
    // simulator aborted the approach with its communication-constraints
    // reflex first, in 3 of 5 runs (the rehearsal above keeps them on).
    let mut sim = SimServer::start(Options {
        enforce: false,
        ..Default::default()
    });
    let work = dir("killed");
    let env = environment(&work, &sim, "Hold(duration: 30.0)");
    let out = work.join("run");
    let mut child = Command::new(env!("CARGO_BIN_EXE_mmt"))
        .arg("run")
        .arg(&env)
        .arg("--realtime")
        .arg("--out")
        .arg(&out)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let started = Instant::now();
    while !out.join("log.mcap").exists() {
        // A run that ended before its log says why; one that is slow to
        // connect on a loaded machine is given a minute.
        if child.try_wait().unwrap().is_some() {
            let output = child.wait_with_output().unwrap();
            panic!(
                "mmt ended before its run started: {}",
                String::from_utf8_lossy(&output.stderr)
            );
        }
        assert!(started.elapsed() < Duration::from_secs(60), "never started");
        std::thread::sleep(Duration::from_millis(50));
    }
    // The log is opened when the run is built, before the drivers are
    // activated (the approach takes about 2 s, far longer on a loaded
    // machine); it grows by about 300 kB a second once ticks write to it
    // (measured: 11 kB while the arm approached for 7 s, then chunks).
    // Kill the control box a second into the 30 s hold, not during the
    // approach.
    let opened = std::fs::metadata(out.join("log.mcap")).unwrap().len();
    while std::fs::metadata(out.join("log.mcap")).map_or(0, |m| m.len()) < opened + 50_000 {
        assert!(
            child.try_wait().unwrap().is_none(),
            "mmt ended during the approach"
        );
        assert!(started.elapsed() < Duration::from_secs(90), "no tick ran");
        std::thread::sleep(Duration::from_millis(50));
    }
    std::thread::sleep(Duration::from_secs(1));
    sim.kill();
    let killed = Instant::now();
    let output = child.wait_with_output().unwrap();
    assert!(
        killed.elapsed() < Duration::from_secs(5),
        "{:?}",
        killed.elapsed()
    );
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("franka: "), "{stderr}");
    assert!(
        stderr.contains("safe state: zero force on the master"),
        "{stderr}"
    );
    let r = report(&out);
    assert!(
        r["stop"]["message"].as_str().unwrap().contains("franka: "),
        "{r}"
    );
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(
        md.lines()
            .nth(2)
            .unwrap()
            .starts_with("**The run ended in its safe state at tick"),
        "{md}"
    );
    // The log is finished, and its /stop record carries the driver's words.
    let stop = common::exported_stop(&out);
    let header: Vec<&str> = stop.lines().next().unwrap().split(',').collect();
    let row = stop.lines().nth(1).unwrap();
    let column = |k: &str| header.iter().position(|h| *h == k).unwrap();
    // The detail is quoted (it holds commas): read the fields around it.
    let cells: Vec<&str> = row.split(',').collect();
    assert_eq!(cells[column("cause")], "fault", "{stop}");
    assert!(
        row.contains(",franka: no robot state within state_timeout_s,"),
        "{stop}"
    );
    assert!(
        row.contains("\"the control box sent no state in time, and the robot reported no error"),
        "{stop}"
    );
}

#[test]
fn a_robot_that_ends_in_a_reflex_is_reported_from_the_drivers_deactivation() {
    let _one = ONE_SESSION.lock().unwrap_or_else(|e| e.into_inner());
    // A control box stricter than the driver (100 N m/s per joint against
    // the driver's 500): the approach and the stroke stay under it, but a
    // run that ends while the arm still moves leaves torques that the
    // driver's ramp-down takes away faster than that, and the robot
    // aborts the motion with a reflex after the last tick, inside
    // `deactivate`. Measured 3 of 3 by hand; the full rehearsal too.
    let sim = SimServer::start(Options {
        enforce: true,
        torque_rate_limit: Some(100.0),
    });
    let work = dir("reflex-at-the-end");
    let env = environment(
        &work,
        &sim,
        "MoveTo(target: (0.45, 0.10, 0.40), speed: 0.08)",
    );
    let out = work.join("run");
    let run = realtime_run(&env, &out);
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("failed when deactivated after the last tick"),
        "{stderr}"
    );
    let r = report(&out);
    let message = r["stop"]["message"].as_str().unwrap();
    assert!(
        message.contains("franka: the robot ended in an error"),
        "{r}"
    );
    assert!(message.contains("controller_torque_discontinuity"), "{r}");
    // The run itself went to its end: more than a second of ticks.
    assert!(r["stop"]["tick"].as_u64().unwrap() > 1000, "{r}");
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    let third = md.lines().nth(2).unwrap();
    assert!(
        third.starts_with("**The run ended in its safe state at tick")
            && third.contains("failed when deactivated")
            && third.contains("controller_torque_discontinuity"),
        "{md}"
    );
    // The log's /stop record says the same, the robot's words as detail.
    let stop = common::exported_stop(&out);
    let row = stop.lines().nth(1).unwrap();
    assert!(
        row.contains(",franka: the robot ended in an error,"),
        "{stop}"
    );
    assert!(row.contains("controller_torque_discontinuity"), "{stop}");
}
