//! Both ends of the zenoh link in one process (two sessions over loopback):
//! messages arrive intact and in time, the emulated delay and loss apply,
//! the heartbeat and the goodbye reach the remote end, and the tick's side
//! of each end does not allocate.

use mmt_framework::plugin::{
    CommandMsg, Fault, Link, LinkEnds, LinkStats, LocalLink, PeerStatus, RemoteLink, ReportMsg,
    RobotState, MAX_REPORTS,
};
use mmt_framework::signals::Vec3;
use mmt_zenoh::{ZenohLink, ZenohLinkConfig};
use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use zenoh::Wait;

/// Both ends of a link opened in this process, used as one.
struct Both {
    local: Box<dyn LocalLink>,
    remote: Box<dyn RemoteLink>,
    wall_clock: bool,
}

fn open_both(c: &ZenohLinkConfig, seed: u64) -> Both {
    let link = Box::new(ZenohLink::open(c, LinkEnds::Both, seed).unwrap());
    let wall_clock = link.wall_clock();
    let ends = link.into_ends();
    Both {
        local: ends.local.expect("the local end"),
        remote: ends.remote.expect("the remote end"),
        wall_clock,
    }
}

impl Both {
    fn send_command(&mut self, now: f64, msg: &CommandMsg) -> Result<(), Fault> {
        self.local.send_command(now, msg)
    }
    fn receive_report(&mut self, now: f64) -> Option<ReportMsg> {
        self.local.receive_report(now)
    }
    fn receive_command(&mut self, now: f64) -> Option<CommandMsg> {
        self.remote.receive_command(now)
    }
    fn send_report(&mut self, now: f64, msg: &ReportMsg) -> Result<(), Fault> {
        self.remote.send_report(now, msg)
    }
    fn finish(&mut self, now: f64) {
        self.local.finish(now)
    }
    /// What the remote end heard from the local one.
    fn peer(&self) -> PeerStatus {
        self.remote.peer()
    }
    fn stats(&self) -> (LinkStats, LinkStats) {
        let (l, r) = (self.local.stats(), self.remote.stats());
        (l.0.merged(r.0), l.1.merged(r.1))
    }
    fn notes(&self) -> Vec<String> {
        let mut notes = self.local.notes();
        notes.extend(self.remote.notes());
        notes
    }
}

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
        command: seq.saturating_sub(1),
        state: RobotState {
            t: sent,
            position: Vec3::new(0.3, -0.1, 0.2),
            ..Default::default()
        },
        estimates: [None; MAX_REPORTS],
        detection: None,
        truth: None,
        map: None,
    }
}

/// Sends a command every millisecond from the local end and polls the
/// remote end until `n` arrived or `limit` passed; returns the arrival
/// times after their send, s.
fn exchange(link: &mut Both, n: u64, limit: Duration) -> Vec<f64> {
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
    let mut link = open_both(&c, 1);
    assert!(link.wall_clock);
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
    let mut link = open_both(&c, 3);
    let _ = exchange(&mut link, 500, Duration::from_secs(10));
    let (commands, _) = link.stats();
    let share = commands.lost as f64 / commands.sent as f64;
    assert!((0.2..0.4).contains(&share), "{commands:?}");
}

#[test]
fn heartbeats_keep_the_remote_end_hearing_and_the_goodbye_ends_it() {
    let mut link = open_both(&config("heartbeat", free_port()), 1);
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

/// A loopback config whose two ends also connect to an eavesdropper's
/// port, returned with it.
fn spied_config(name: &str) -> (ZenohLinkConfig, u16) {
    let spy = free_port();
    let mut c = config(name, free_port());
    c.remote.connect = vec![format!("tcp/127.0.0.1:{spy}")];
    c.local.connect.push(format!("tcp/127.0.0.1:{spy}"));
    (c, spy)
}

/// What a third Zenoh peer listening on its own port heard on
/// `mmt/<session>/**`: when (after `start`), on which key, which bytes.
type Recording = Arc<Mutex<Vec<(Duration, String, Vec<u8>)>>>;

fn eavesdropper(port: u16, session: &str, start: Instant) -> (zenoh::Session, Recording) {
    let endpoints = mmt_zenoh::Endpoints {
        mode: mmt_zenoh::Mode::Peer,
        listen: vec![format!("tcp/127.0.0.1:{port}")],
        connect: Vec::new(),
    };
    let z = mmt_zenoh::transport::open_session(&endpoints, 5.0).unwrap();
    let heard: Recording = Arc::default();
    let h = heard.clone();
    z.declare_subscriber(format!("mmt/{session}/**"))
        .callback(move |sample| {
            h.lock().unwrap().push((
                start.elapsed(),
                sample.key_expr().to_string(),
                sample.payload().to_bytes().to_vec(),
            ))
        })
        .background()
        .wait()
        .unwrap();
    (z, heard)
}

/// Runs both ends for `seconds`: a command with `target` and a report at
/// `position` every millisecond; returns what each end received.
fn session_traffic(
    link: &mut Both,
    start: Instant,
    seconds: f64,
    target: Vec3,
    position: Vec3,
) -> (Vec<CommandMsg>, Vec<ReportMsg>) {
    let (mut commands, mut reports) = (Vec::new(), Vec::new());
    let mut seq = 0;
    while start.elapsed().as_secs_f64() < seconds {
        let now = start.elapsed().as_secs_f64();
        seq += 1;
        link.send_command(
            now,
            &CommandMsg {
                seq,
                sent: now,
                target,
            },
        )
        .unwrap();
        let mut r = report(seq, now);
        r.state.position = position;
        link.send_report(now, &r).unwrap();
        let now = start.elapsed().as_secs_f64();
        commands.extend(std::iter::from_fn(|| link.receive_command(now)));
        reports.extend(std::iter::from_fn(|| link.receive_report(now)));
        std::thread::sleep(Duration::from_millis(1));
    }
    (commands, reports)
}

#[test]
fn frames_recorded_in_an_earlier_session_are_refused_in_the_next() {
    // Session 1, with an eavesdropper both ends also connect to.
    let (c, spy) = spied_config("replay");
    let start = Instant::now();
    let (z, heard) = eavesdropper(spy, &c.session, start);
    let old = Vec3::new(0.9, 0.9, 0.9);
    let mut link = open_both(&c, 1);
    let (commands, reports) = session_traffic(&mut link, start, 1.5, old, old);
    assert!(commands.len() > 500 && !reports.is_empty());
    drop(link);
    let recorded = std::mem::take(&mut *heard.lock().unwrap());
    let data = |key: &str| recorded.iter().filter(|r| r.1.ends_with(key)).count();
    assert!(
        data("/command") > 500 && data("/report") > 500,
        "{}",
        recorded.len()
    );

    // Session 2: same session name, same key, new ports; the recording is
    // replayed into both ends at its own pace, so that every frame's send
    // time and sequence number look as fresh as the live ones.
    let mut c2 = c.clone();
    let port = free_port();
    c2.remote.listen = vec![format!("tcp/127.0.0.1:{port}")];
    c2.local.connect = vec![
        format!("tcp/127.0.0.1:{port}"),
        format!("tcp/127.0.0.1:{spy}"),
    ];
    let start = Instant::now();
    let mut link = open_both(&c2, 2);
    let new = Vec3::new(0.1, 0.0, 0.2);
    let replayed = std::thread::scope(|s| {
        let replayer = s.spawn(|| {
            for (at, key, bytes) in &recorded {
                std::thread::sleep(at.saturating_sub(start.elapsed()));
                z.put(key, bytes.clone()).wait().unwrap();
            }
            recorded.len()
        });
        let got = session_traffic(&mut link, start, 2.5, new, new);
        (replayer.join().unwrap(), got)
    });
    let (sent_again, (commands, reports)) = replayed;
    assert_eq!(sent_again, recorded.len());
    assert!(
        commands.iter().all(|c| c.target == new),
        "a replayed command was taken"
    );
    assert!(
        reports.iter().all(|r| r.state.position == new),
        "a replayed report was taken"
    );
    // The live session went on, and the replay was counted.
    assert!(commands.len() > 1000, "{}", commands.len());
    assert!(reports.len() > 1000, "{}", reports.len());
    let (cs, rs) = link.stats();
    let notes = link.notes().join("\n");
    println!(
        "replayed {sent_again} frames of session 1; refused {} commands, {} reports\n{notes}",
        cs.rejected, rs.rejected
    );
    assert!(
        (cs.rejected + rs.rejected) as usize * 10 >= sent_again * 9,
        "{cs:?} {rs:?}"
    );
    assert!(notes.contains("not authentic"), "{notes}");
    assert!(
        notes.contains("session handshake: fresh session key"),
        "{notes}"
    );
}

#[test]
fn a_frame_replayed_within_the_session_is_refused() {
    // An eavesdropper both ends also connect to republishes every frame it
    // hears at once, well within the lateness bound.
    let (c, spy) = spied_config("replay-within");
    let endpoints = mmt_zenoh::Endpoints {
        mode: mmt_zenoh::Mode::Peer,
        listen: vec![format!("tcp/127.0.0.1:{spy}")],
        connect: Vec::new(),
    };
    let z = mmt_zenoh::transport::open_session(&endpoints, 5.0).unwrap();
    let (tx, rx) = std::sync::mpsc::channel::<(String, Vec<u8>)>();
    let tx = Mutex::new(tx);
    z.declare_subscriber(format!("mmt/{}/**", c.session))
        // Not its own republications, or it would echo them for ever.
        .allowed_origin(zenoh::sample::Locality::Remote)
        .callback(move |sample| {
            let _ = tx.lock().unwrap().send((
                sample.key_expr().to_string(),
                sample.payload().to_bytes().to_vec(),
            ));
        })
        .background()
        .wait()
        .unwrap();
    let done = Arc::new(std::sync::atomic::AtomicBool::new(false));
    let replays = std::thread::spawn({
        let (z, done) = (z.clone(), done.clone());
        move || {
            let mut n = 0;
            while !done.load(std::sync::atomic::Ordering::Acquire) {
                if let Ok((key, bytes)) = rx.recv_timeout(Duration::from_millis(20)) {
                    z.put(key, bytes).wait().unwrap();
                    n += 1;
                }
            }
            n
        }
    });
    let start = Instant::now();
    let mut link = open_both(&c, 1);
    let at = Vec3::new(0.2, 0.1, 0.3);
    let (commands, reports) = session_traffic(&mut link, start, 2.0, at, at);
    let mut seqs: Vec<u64> = commands.iter().map(|c| c.seq).collect();
    let taken = seqs.len();
    seqs.sort();
    seqs.dedup();
    assert_eq!(seqs.len(), taken, "a command was taken twice");
    let mut seqs: Vec<u64> = reports.iter().map(|r| r.seq).collect();
    let taken = seqs.len();
    seqs.sort();
    seqs.dedup();
    assert_eq!(seqs.len(), taken, "a report was taken twice");
    assert!(commands.len() > 800 && reports.len() > 800);
    let notes = link.notes().join("\n");
    let (cs, rs) = link.stats();
    drop(link);
    done.store(true, std::sync::atomic::Ordering::Release);
    let replayed = replays.join().unwrap();
    println!(
        "the eavesdropper republished {replayed} frames; refused {} commands, {} reports\n{notes}",
        cs.rejected, rs.rejected
    );
    assert!(replayed > 1600, "{replayed}");
    assert!(notes.contains("a replay within the session"), "{notes}");
    assert!(
        (cs.rejected + rs.rejected) * 10 >= replayed * 8,
        "{cs:?} {rs:?}"
    );
}

/// A TCP forwarder to `port` that keeps a copy of every byte it passes,
/// both ways; returns the port it listens on.
fn tap(port: u16) -> (u16, Arc<Mutex<Vec<u8>>>) {
    use std::io::{Read, Write};
    use std::net::{TcpListener, TcpStream};
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    let own = listener.local_addr().unwrap().port();
    let seen: Arc<Mutex<Vec<u8>>> = Arc::default();
    let s = seen.clone();
    std::thread::spawn(move || {
        for client in listener.incoming().flatten() {
            let Ok(server) = TcpStream::connect(("127.0.0.1", port)) else {
                continue;
            };
            for (mut from, mut to) in [
                (client.try_clone().unwrap(), server.try_clone().unwrap()),
                (server, client),
            ] {
                let s = s.clone();
                std::thread::spawn(move || {
                    let mut buf = [0u8; 16384];
                    while let Ok(n @ 1..) = from.read(&mut buf) {
                        s.lock().unwrap().extend_from_slice(&buf[..n]);
                        if to.write_all(&buf[..n]).is_err() {
                            break;
                        }
                    }
                    let _ = to.shutdown(std::net::Shutdown::Both);
                });
            }
        }
    });
    (own, seen)
}

#[test]
fn a_tap_on_the_wire_reads_no_command_and_no_report() {
    let port = free_port();
    let (tap_port, seen) = tap(port);
    let mut c = config("tap", port);
    c.local.connect = vec![format!("tcp/127.0.0.1:{tap_port}")];
    let start = Instant::now();
    let mut link = open_both(&c, 1);
    let target = Vec3::new(0.123456789, -0.0987654321, 0.31415926);
    let position = Vec3::new(0.2718281828, 0.1414213562, 0.1732050807);
    let (commands, reports) = session_traffic(&mut link, start, 1.5, target, position);
    drop(link);
    assert!(commands.len() > 500 && reports.len() > 500);
    let seen = seen.lock().unwrap().clone();
    let contains = |needle: &[u8]| seen.windows(needle.len()).any(|w| w == needle);
    println!(
        "{} commands and {} reports crossed; the tap saw {} bytes",
        commands.len(),
        reports.len(),
        seen.len()
    );
    // The tap reads the stream: Zenoh's key expressions cross in clear.
    assert!(contains(c.session.as_bytes()), "the tap saw nothing");
    assert!(seen.len() > (commands.len() + reports.len()) * 40);
    for (what, secret) in [
        ("a command's target", target.x.to_le_bytes()),
        ("a command's target", target.z.to_le_bytes()),
        ("a report's position", position.x.to_le_bytes()),
        ("a report's position", position.y.to_le_bytes()),
    ] {
        assert!(!contains(&secret), "{what} crossed in clear");
    }
}

#[test]
fn a_tls_endpoint_is_refused_with_the_reason_and_what_to_use() {
    let mut c = config("tls", free_port());
    c.remote.listen = vec!["tls/127.0.0.1:7447".into()];
    let e = ZenohLink::open(&c, LinkEnds::Remote, 1).err().unwrap();
    assert!(
        e.contains("remote: endpoint `tls/127.0.0.1:7447`")
            && e.contains("zenoh#2557")
            && e.contains("use `tcp/"),
        "{e}"
    );
}
