//! The two sites as two processes joined by the `zenoh` link on loopback:
//! the protocol, its map learned from touch and sent over the
//! wire, identifies the same zones as in one process; a
//! third process publishing on the same keys cannot move the robot and its
//! attempts are counted; bad input (no peer, wrong key, missing key file)
//! ends in a clear error within its timeout.

use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

const ROOT: &str = env!("CARGO_MANIFEST_DIR");
/// The thesis's proactive system, the one the short runs use.
const THESIS: &str = "thesis/proactive";

fn tmp(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A loopback port nobody listens on right now.
fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

fn keygen(path: &Path) {
    let o = Command::new(env!("CARGO_BIN_EXE_mmt"))
        .arg("keygen")
        .arg(path)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// An environment: the system `system` (a file under `environments/`,
/// without `.ron`), optionally the short scenario, and a zenoh link on
/// `port` with `key`.
fn environment(
    dir: &Path,
    name: &str,
    system: &str,
    short: bool,
    port: u16,
    key: &Path,
    run: &str,
) -> PathBuf {
    let mut includes = vec![format!("{ROOT}/environments/{system}.ron")];
    if short {
        includes.push(format!("{ROOT}/environments/scenarios/touch_table.ron"));
    }
    let includes: Vec<String> = includes.iter().map(|i| format!("{i:?}")).collect();
    let text = format!(
        r#"Environment(
    include: [{}],
    {run}
    link: (kind: "zenoh", params: (
        session: "test-{port}",
        key_file: {:?},
        local: (connect: ["tcp/127.0.0.1:{port}"]),
        remote: (listen: ["tcp/127.0.0.1:{port}"]),
        connect_timeout_s: 5.0,
    )),
)"#,
        includes.join(", "),
        key.display().to_string()
    );
    let path = dir.join(format!("{name}.ron"));
    std::fs::write(&path, text).unwrap();
    path
}

fn site(env: &Path, site: &str, out: &Path) -> Child {
    Command::new(env!("CARGO_BIN_EXE_mmt"))
        .current_dir(ROOT)
        .args(["run"])
        .arg(env)
        .args(["--site", site, "--out"])
        .arg(out)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

/// Waits for `child` at most `limit`, killing it past that.
fn finish(mut child: Child, limit: Duration) -> Output {
    let started = Instant::now();
    loop {
        if child.try_wait().unwrap().is_some() {
            return child.wait_with_output().unwrap();
        }
        if started.elapsed() > limit {
            let _ = child.kill();
            let mut err = String::new();
            let _ = child.stderr.take().unwrap().read_to_string(&mut err);
            panic!("still running after {limit:?}; stderr: {err}");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// A zone's name, its right submodel, and each switch's mode and submodel.
type ZoneIdentification = (String, String, Vec<(String, String)>);

/// Per zone, the identification without the timings.
fn identification(report: &serde_json::Value) -> Vec<ZoneIdentification> {
    report["zones"]
        .as_array()
        .unwrap()
        .iter()
        .map(|z| {
            let switches = distinct(z["switches"].as_array().unwrap())
                .into_iter()
                .map(|s| {
                    (
                        s["mode"].as_str().unwrap().to_string(),
                        s["submodel"].as_str().unwrap().to_string(),
                    )
                })
                .collect();
            (
                z["zone"].as_str().unwrap().to_string(),
                z["submodel"].as_str().unwrap().to_string(),
                switches,
            )
        })
        .collect()
}

fn switch_times(report: &serde_json::Value) -> Vec<f64> {
    report["zones"]
        .as_array()
        .unwrap()
        .iter()
        .flat_map(|z| distinct(z["switches"].as_array().unwrap()))
        .map(|s| s["t"].as_f64().unwrap())
        .collect()
}

/// A zone's switches with each run of repeats (same mode, same submodel)
/// kept once, at its first. How many parameter updates the model manager
/// makes in a zone depends on when the estimates arrive: over a real
/// network a second update 0.9 s after the first may or may not come.
fn distinct(switches: &[serde_json::Value]) -> Vec<&serde_json::Value> {
    let key = |s: &serde_json::Value| (s["mode"].clone(), s["submodel"].clone());
    let mut kept: Vec<&serde_json::Value> = Vec::new();
    for s in switches {
        if kept.last().is_none_or(|last| key(last) != key(s)) {
            kept.push(s);
        }
    }
    kept
}

/// The thesis protocol with the map learned from touch: the map
/// the remote site learns reaches the local site over the wire, so the
/// revisits are recalls there, as in one process.
#[test]
fn the_protocol_over_two_processes_identifies_the_same_zones_as_in_one() {
    let dir = tmp("two-sites-protocol");
    let key = dir.join("link.key");
    keygen(&key);
    let system = "improved/proactive-learned-map";
    let env = environment(&dir, "proactive", system, false, free_port(), &key, "");
    // Either may start first: the local end retries within connect_timeout_s.
    let local = site(&env, "local", &dir.join("local"));
    let remote = site(&env, "remote", &dir.join("remote"));
    // The in-process reference, lockstep in virtual time, meanwhile.
    let reference = Command::new(env!("CARGO_BIN_EXE_mmt"))
        .current_dir(ROOT)
        .args(["run", &format!("environments/{system}.ron"), "--out"])
        .arg(dir.join("in-process"))
        .output()
        .unwrap();
    assert!(
        reference.status.success(),
        "{}",
        String::from_utf8_lossy(&reference.stderr)
    );
    let local = finish(local, Duration::from_secs(180));
    assert!(
        local.status.success(),
        "local: {}",
        String::from_utf8_lossy(&local.stderr)
    );
    let remote = finish(remote, Duration::from_secs(30));
    assert!(
        remote.status.success(),
        "remote: {}",
        String::from_utf8_lossy(&remote.stderr)
    );

    let two = json(&dir.join("local/report.json"));
    let one = json(&dir.join("in-process/report.json"));
    assert_eq!(identification(&two), identification(&one));
    let zones: Vec<String> = identification(&two).into_iter().map(|z| z.0).collect();
    assert_eq!(zones, ["Free", "Surface", "Free", "Cavity", "Free"]);
    // Free space met again after each object is a recall on the local site,
    // and each object was learned within 2 mm (walls) of the truth.
    for z in two["zones"].as_array().unwrap() {
        if z["revisit"] == true {
            assert_eq!(z["switches"][0]["mode"], "recall", "{z}");
        }
    }
    let map = two["map"]["objects"].as_array().unwrap();
    assert_eq!(map.len(), 2, "the table and the cavity: {map:?}");
    for o in map {
        let error = o["wall_error"].as_f64().or(o["position_error"].as_f64());
        assert!(error.unwrap() < 0.002, "{o}");
    }
    let (t2, t1) = (switch_times(&two), switch_times(&one));
    let worst = t2
        .iter()
        .zip(&t1)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    println!(
        "two processes vs one: same {} switches, timings differ by at most {worst:.3} s; right submodel {:.1} % vs {:.1} %",
        t2.len(),
        100.0 * two["correct_fraction"].as_f64().unwrap(),
        100.0 * one["correct_fraction"].as_f64().unwrap()
    );
    assert!(worst < 1.5, "{worst}");
    assert!(
        (two["correct_fraction"].as_f64().unwrap() - one["correct_fraction"].as_f64().unwrap())
            .abs()
            < 0.03
    );

    // Both ends counted the same traffic, and the remote ended on the goodbye.
    let rem = json(&dir.join("remote/remote.json"));
    assert_eq!(rem["local_finished"], true);
    let sent = two["link"]["commands"]["sent"].as_u64().unwrap();
    let delivered = rem["link"]["commands"]["delivered"].as_u64().unwrap();
    // Commands put before Zenoh routed them to the remote's subscriber are
    // not delivered (the first few milliseconds at most).
    assert!(
        sent > 50_000 && sent - delivered < 100,
        "{sent} sent, {delivered} delivered"
    );
    assert_eq!(rem["link"]["commands"]["rejected"], 0);
    let notes = two["link"]["notes"].to_string();
    assert!(notes.contains("zenoh round trip"), "{notes}");
}

/// What the intruder process (this test) sent.
struct Intrusion {
    wrong_key: u64,
    other_schema: u64,
    garbage: u64,
}

/// Publishes forged commands on `session`'s command key through `port`
/// until `until` is set: frames signed with another key that ask the robot
/// to go to (0.9, 0.9, 0.9), frames of schema version 2 signed with the
/// right key, and bytes that are no frame at all.
fn intrude(
    port: u16,
    session: &str,
    key: &Path,
    until: &std::sync::atomic::AtomicBool,
) -> Intrusion {
    use mmt_framework::plugin::CommandMsg;
    use mmt_framework::signals::Vec3;
    use mmt_zenoh::wire::{Codec, Kind};
    use zenoh::Wait;
    let endpoints = mmt_zenoh::Endpoints {
        mode: mmt_zenoh::Mode::Peer,
        listen: Vec::new(),
        connect: vec![format!("tcp/127.0.0.1:{port}")],
    };
    let session_z = mmt_zenoh::transport::open_session(&endpoints, 5.0).unwrap();
    let key_expr = format!("mmt/{session}/command");
    let publisher = session_z
        .declare_publisher(key_expr.clone())
        .wait()
        .unwrap();
    let forger = Codec::new(b"a key that is not the one in the key file");
    let (right_key, _) = mmt_framework::link_key::read_key(key).unwrap();
    let newer = Codec::with_schema(&right_key, mmt_zenoh::wire::SCHEMA_VERSION + 1);
    let mut sent = Intrusion {
        wrong_key: 0,
        other_schema: 0,
        garbage: 0,
    };
    let mut seq = 1_000_000;
    while !until.load(std::sync::atomic::Ordering::Acquire) {
        seq += 1;
        let forged = forger.command(
            &key_expr,
            &CommandMsg {
                seq,
                sent: 0.0,
                target: Vec3::new(0.9, 0.9, 0.9),
            },
        );
        publisher.put(forged.as_bytes().to_vec()).wait().unwrap();
        sent.wrong_key += 1;
        if seq % 10 == 0 {
            let f = newer.signal(&key_expr, Kind::Heartbeat, seq, 0.0);
            publisher.put(f.as_bytes().to_vec()).wait().unwrap();
            sent.other_schema += 1;
        }
        if seq % 50 == 0 {
            publisher.put(b"MOVE 0.9 0.9 0.9".to_vec()).wait().unwrap();
            sent.garbage += 1;
        }
        std::thread::sleep(Duration::from_millis(1));
    }
    sent
}

#[test]
fn a_third_process_without_the_key_cannot_move_the_robot_and_is_counted() {
    let dir = tmp("two-sites-intruder");
    let key = dir.join("link.key");
    keygen(&key);
    let port = free_port();
    let env = environment(&dir, "short", THESIS, true, port, &key, "");
    let remote = site(&env, "remote", &dir.join("remote"));
    std::thread::sleep(Duration::from_millis(300));
    let stop = std::sync::atomic::AtomicBool::new(false);
    let (local, remote, sent) = std::thread::scope(|s| {
        let intruder = s.spawn(|| intrude(port, &format!("test-{port}"), &key, &stop));
        let local = site(&env, "local", &dir.join("local"));
        // The intruder keeps on while the remote site is up (it ends on the
        // local site's goodbye), so that every attempt could have reached it.
        let remote = finish(remote, Duration::from_secs(60));
        stop.store(true, std::sync::atomic::Ordering::Release);
        let sent = intruder.join().unwrap();
        (finish(local, Duration::from_secs(60)), remote, sent)
    });
    assert!(
        local.status.success(),
        "local: {}",
        String::from_utf8_lossy(&local.stderr)
    );
    let remote_err = String::from_utf8_lossy(&remote.stderr).to_string();
    assert!(remote.status.success(), "remote: {remote_err}");

    // The run went as without an intruder: three zones, each identified.
    let report = json(&dir.join("local/report.json"));
    let zones = identification(&report);
    let names: Vec<&str> = zones.iter().map(|z| z.0.as_str()).collect();
    assert_eq!(names, ["Free", "Surface", "Free"]);
    assert!(
        report["correct_fraction"].as_f64().unwrap() > 0.8,
        "{report}"
    );
    // The robot never went towards the forged target.
    let csv = dir.join("csv");
    let o = Command::new(env!("CARGO_BIN_EXE_mmt"))
        .arg("export")
        .arg(dir.join("local/log.mcap"))
        .arg("--csv")
        .arg(&csv)
        .output()
        .unwrap();
    assert!(o.status.success());
    let slave = std::fs::read_to_string(csv.join("slave.csv")).unwrap();
    let farthest = slave
        .lines()
        .skip(1)
        .map(|l| {
            let v: Vec<f64> = l.split(',').take(4).map(|x| x.parse().unwrap()).collect();
            (v[1] - 0.9).hypot(v[2] - 0.9).hypot(v[3] - 0.9)
        })
        .fold(f64::INFINITY, f64::min);
    assert!(
        farthest > 1.0,
        "the robot came within {farthest} m of the forged target"
    );

    // Every attempt that reached the remote site was refused and counted.
    let rem = json(&dir.join("remote/remote.json"));
    let rejected = rem["link"]["commands"]["rejected"].as_u64().unwrap();
    let attempts = sent.wrong_key + sent.other_schema + sent.garbage;
    println!(
        "intruder sent {attempts} frames ({} with another key, {} of another schema, {} not frames); the remote site refused {rejected}",
        sent.wrong_key, sent.other_schema, sent.garbage
    );
    assert!(sent.wrong_key > 1000, "{}", sent.wrong_key);
    assert!(
        rejected <= attempts && rejected * 10 >= attempts * 9,
        "{rejected} of {attempts}"
    );
    let notes = rem["link"]["notes"].to_string();
    assert!(notes.contains("not authentic"), "{notes}");
    let schema = mmt_zenoh::wire::SCHEMA_VERSION;
    assert!(
        notes.contains(&format!(
            "schema version {}, this build speaks {schema}",
            schema + 1
        )),
        "{notes}"
    );
    // Logged once per sort, not once per frame.
    assert_eq!(
        remote_err.matches("warning: zenoh link refused").count(),
        2,
        "{remote_err}"
    );
    // The local site's commands all went through.
    assert_eq!(rem["link"]["commands"]["late"], 0);
    assert!(rem["link"]["commands"]["delivered"].as_u64().unwrap() > 3000);
}

#[test]
fn no_peer_is_a_clear_error_within_the_connect_timeout() {
    let dir = tmp("two-sites-no-peer");
    let key = dir.join("link.key");
    keygen(&key);
    let env = environment(&dir, "alone", THESIS, true, free_port(), &key, "");
    let text = std::fs::read_to_string(&env).unwrap();
    std::fs::write(
        &env,
        text.replace("connect_timeout_s: 5.0", "connect_timeout_s: 1.0"),
    )
    .unwrap();
    let started = Instant::now();
    let o = finish(
        site(&env, "local", &dir.join("local")),
        Duration::from_secs(20),
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("zenoh could not open the session"), "{err}");
    assert!(err.contains("within 1 s"), "{err}");
    assert!(
        started.elapsed() < Duration::from_secs(10),
        "{:?}",
        started.elapsed()
    );
}

#[test]
fn a_missing_key_file_says_how_to_make_one() {
    let dir = tmp("two-sites-no-key");
    let env = environment(
        &dir,
        "nokey",
        THESIS,
        true,
        free_port(),
        &dir.join("absent.key"),
        "",
    );
    let o = finish(
        site(&env, "remote", &dir.join("remote")),
        Duration::from_secs(20),
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("absent.key") && err.contains("mmt keygen"),
        "{err}"
    );
}

#[test]
fn sites_with_different_keys_stop_in_their_safe_states_within_their_timeouts() {
    let dir = tmp("two-sites-wrong-key");
    let (key_a, key_b) = (dir.join("a.key"), dir.join("b.key"));
    keygen(&key_a);
    keygen(&key_b);
    let port = free_port();
    let run = "run: (startup_timeout_s: 2.0),";
    let remote_env = environment(&dir, "remote", THESIS, true, port, &key_a, run);
    let local_env = environment(&dir, "local", THESIS, true, port, &key_b, run);
    let started = Instant::now();
    let remote = site(&remote_env, "remote", &dir.join("remote"));
    std::thread::sleep(Duration::from_millis(300));
    let local = finish(
        site(&local_env, "local", &dir.join("local")),
        Duration::from_secs(20),
    );
    let remote = finish(remote, Duration::from_secs(20));
    assert!(
        started.elapsed() < Duration::from_secs(15),
        "{:?}",
        started.elapsed()
    );
    let (lerr, rerr) = (
        String::from_utf8_lossy(&local.stderr),
        String::from_utf8_lossy(&remote.stderr),
    );
    assert_eq!(local.status.code(), Some(1), "{lerr}");
    assert!(
        lerr.contains("watchdog") && lerr.contains("startup_timeout_s = 2 s"),
        "{lerr}"
    );
    assert!(
        lerr.contains("reports refused") && lerr.contains("not authentic"),
        "{lerr}"
    );
    assert!(lerr.contains("zero force on the master"), "{lerr}");
    assert_eq!(remote.status.code(), Some(1), "{rerr}");
    // The local site never starts without an authentic report, so the
    // remote site hears nothing at all.
    assert!(
        rerr.contains("none arrived within run.startup_timeout_s = 2 s"),
        "{rerr}"
    );
    assert!(rerr.contains("robot holding at"), "{rerr}");
}

#[test]
fn the_robot_holds_when_the_operators_process_dies() {
    let dir = tmp("two-sites-killed");
    let key = dir.join("link.key");
    keygen(&key);
    let run = "run: (watchdog_s: 0.2),";
    let env = environment(&dir, "killed", THESIS, true, free_port(), &key, run);
    let remote = site(&env, "remote", &dir.join("remote"));
    std::thread::sleep(Duration::from_millis(300));
    let mut local = site(&env, "local", &dir.join("local"));
    std::thread::sleep(Duration::from_secs(3));
    // No goodbye: the operator's machine is gone at once.
    local.kill().unwrap();
    let killed = Instant::now();
    let _ = local.wait();
    let remote = finish(remote, Duration::from_secs(20));
    let waited = killed.elapsed();
    let err = String::from_utf8_lossy(&remote.stderr);
    assert_eq!(remote.status.code(), Some(1), "{err}");
    assert!(
        err.contains("watchdog") && err.contains("run.watchdog_s = 0.2 s"),
        "{err}"
    );
    assert!(err.contains("robot holding at"), "{err}");
    // The watchdog's 0.2 s, plus writing the summary.
    println!("remote process exited {waited:?} after the local one was killed: {err}");
    assert!(waited < Duration::from_secs(3), "{waited:?}");
    let rem = json(&dir.join("remote/remote.json"));
    assert_eq!(rem["local_finished"], false);
    assert!(rem["stop"]
        .as_str()
        .unwrap()
        .contains("nothing authentic from the local site"));
}
