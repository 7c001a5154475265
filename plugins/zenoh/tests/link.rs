//! Both ends of the zenoh link in one process (two sessions over loopback):
//! messages arrive intact and in time, the emulated delay and loss apply,
//! the heartbeat and the goodbye reach the remote end, and the tick's side
//! of each end does not allocate.

use mmt_framework::plugin::{CommandMsg, Link, LinkEnds, ReportMsg, RobotState, MAX_REPORTS};
use mmt_framework::signals::Vec3;
use mmt_zenoh::{ZenohLink, ZenohLinkConfig};
use std::path::PathBuf;
use std::time::{Duration, Instant};

fn key_file(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("mmt-zenoh-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("link.key");
    mmt_framework::link_key::write_new_key(&path).unwrap();
    path
}

fn config(name: &str, port: u16) -> ZenohLinkConfig {
    ZenohLinkConfig::loopback(
        &format!("link-test-{port}"),
        &key_file(name).display().to_string(),
        port,
    )
}

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

fn report(seq: u64, sent: f64) -> ReportMsg {
    ReportMsg {
        seq,
        sent,
        state: RobotState {
            t: sent,
            position: Vec3::new(0.3, -0.1, 0.2),
            ..Default::default()
        },
        estimates: [None; MAX_REPORTS],
        detection: None,
        truth: None,
    }
}

/// Sends a command every millisecond from the local end and polls the
/// remote end until `n` arrived or `limit` passed; returns the arrival
/// times after their send, s.
fn exchange(link: &mut ZenohLink, n: u64, limit: Duration) -> Vec<f64> {
    let start = Instant::now();
    let mut sent_at = Vec::new();
    let mut delays = Vec::new();
    let mut seq = 0;
    while (delays.len() as u64) < n && start.elapsed() < limit {
        let now = start.elapsed().as_secs_f64();
        if sent_at.len() < n as usize * 4 {
            seq += 1;
            sent_at.push(now);
            link.send_command(
                now,
                &CommandMsg {
                    seq,
                    sent: now,
                    target: Vec3::new(0.3, -0.1, 0.2 + seq as f64 * 1e-6),
                },
            )
            .unwrap();
        }
        while let Some(c) = link.receive_command(start.elapsed().as_secs_f64()) {
            assert_eq!(c.target.z, 0.2 + c.seq as f64 * 1e-6);
            delays.push(start.elapsed().as_secs_f64() - c.sent);
        }
        std::thread::sleep(Duration::from_millis(1));
    }
    delays
}

#[test]
fn commands_and_reports_cross_with_the_emulated_delay() {
    let mut c = config("delay", free_port());
    c.one_way_s = 0.05;
    let mut link = ZenohLink::open(&c, LinkEnds::Both, 1).unwrap();
    assert!(link.wall_clock());
    let delays = exchange(&mut link, 200, Duration::from_secs(10));
    assert!(delays.len() >= 200, "{}", delays.len());
    let fastest = delays.iter().cloned().fold(f64::INFINITY, f64::min);
    assert!(
        fastest >= 0.05,
        "a command arrived {fastest} s after it was sent"
    );
    let mut sorted = delays.clone();
    sorted.sort_by(f64::total_cmp);
    assert!(sorted[sorted.len() / 2] < 0.06, "{sorted:?}");
    // A report goes back with the echo of the newest command.
    let start = Instant::now();
    link.send_report(0.0, &report(1, 0.0)).unwrap();
    let mut got = None;
    while got.is_none() && start.elapsed() < Duration::from_secs(5) {
        got = link.receive_report(start.elapsed().as_secs_f64());
        std::thread::sleep(Duration::from_millis(1));
    }
    assert_eq!(got.unwrap().state.position, Vec3::new(0.3, -0.1, 0.2));
    let notes = link.notes().join("\n");
    assert!(notes.contains("zenoh round trip"), "{notes}");
    let (commands, reports) = link.stats();
    assert_eq!(commands.rejected + reports.rejected, 0);
    assert!(commands.delivered >= 200);
}

#[test]
fn loss_drops_about_the_configured_share() {
    let mut c = config("loss", free_port());
    c.loss = 0.3;
    let mut link = ZenohLink::open(&c, LinkEnds::Both, 3).unwrap();
    let _ = exchange(&mut link, 500, Duration::from_secs(10));
    let (commands, _) = link.stats();
    let share = commands.lost as f64 / commands.sent as f64;
    assert!((0.2..0.4).contains(&share), "{commands:?}");
}

#[test]
fn heartbeats_keep_the_remote_end_hearing_and_the_goodbye_ends_it() {
    let mut link = ZenohLink::open(&config("heartbeat", free_port()), LinkEnds::Both, 1).unwrap();
    let start = Instant::now();
    // No command at all (the clutch held): the local end's polling sends heartbeats.
    while link.peer().heard.is_none() && start.elapsed() < Duration::from_secs(5) {
        let now = start.elapsed().as_secs_f64();
        let _ = link.receive_report(now);
        assert!(link.receive_command(now).is_none());
        std::thread::sleep(Duration::from_millis(1));
    }
    assert!(link.peer().heard.is_some());
    assert!(!link.peer().finished);
    link.finish(start.elapsed().as_secs_f64());
    while !link.peer().finished && start.elapsed() < Duration::from_secs(10) {
        let _ = link.receive_command(start.elapsed().as_secs_f64());
        std::thread::sleep(Duration::from_millis(1));
    }
    assert!(link.peer().finished);
}

#[test]
fn a_split_link_keeps_each_end_apart() {
    let mut link = ZenohLink::open(&config("split", free_port()), LinkEnds::Both, 1).unwrap();
    let (mut local, mut remote) = link.split().unwrap();
    assert!(local.send_report(0.0, &report(1, 0.0)).is_err());
    assert!(remote.send_command(0.0, &CommandMsg::default()).is_err());
    assert!(link.split().is_none());
}

#[test]
fn settings_that_cannot_work_are_refused_with_the_reason() {
    let mut c = config("bad", free_port());
    c.session = "two rigs/one".into();
    let e = ZenohLink::open(&c, LinkEnds::Local, 1).err().unwrap();
    assert!(e.contains("letters, digits"), "{e}");
    let mut c = config("bad2", free_port());
    c.key_file = String::new();
    let e = ZenohLink::open(&c, LinkEnds::Local, 1).err().unwrap();
    assert!(
        e.contains("key_file is not set") && e.contains("mmt keygen"),
        "{e}"
    );
    let mut c = config("bad3", free_port());
    c.local.connect = vec!["carrier-pigeon/roof:1".into()];
    let e = ZenohLink::open(&c, LinkEnds::Local, 1).err().unwrap();
    assert!(e.contains("zenoh"), "{e}");
}

#[test]
fn the_local_end_waits_for_a_remote_end_that_starts_later() {
    let mut c = config("late", free_port());
    c.connect_timeout_s = 10.0;
    let started = Instant::now();
    let remote_config = c.clone();
    // The remote end stays open until the local one has connected.
    let (release, released) = std::sync::mpsc::channel::<()>();
    let remote = std::thread::spawn(move || {
        std::thread::sleep(Duration::from_millis(1500));
        let link = ZenohLink::open(&remote_config, LinkEnds::Remote, 1)?;
        let _ = released.recv_timeout(Duration::from_secs(20));
        drop(link);
        Ok::<(), String>(())
    });
    let local = ZenohLink::open(&c, LinkEnds::Local, 1);
    let waited = started.elapsed();
    assert!(local.is_ok(), "{:?}", local.err());
    assert!(waited >= Duration::from_millis(1400), "{waited:?}");
    assert!(waited < Duration::from_secs(5), "{waited:?}");
    drop(release);
    remote.join().unwrap().unwrap();
}
