//! Round trip of the zenoh link on loopback at 1 kHz: the local end sends a
//! command every millisecond; a thread at the remote end answers each with
//! a report as soon as it arrives; the local end times the answer. Both
//! ends run the link's whole path (encoding, sealing with
//! ChaCha20-Poly1305, the I/O thread, Zenoh over TCP, the subscriber's
//! check and decoding).
//!
//!     cargo bench -p mmt-zenoh --bench round_trip

use hdrhistogram::Histogram;
use mmt_framework::plugin::{CommandMsg, Link, LinkEnds, ReportMsg, RobotState, MAX_REPORTS};
use mmt_framework::signals::Vec3;
use mmt_zenoh::wire::{Echo, SessionCodec, Unsealed};
use mmt_zenoh::{ZenohLink, ZenohLinkConfig};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

const SECONDS: u64 = 10;

fn main() {
    let dir = std::env::temp_dir().join(format!("mmt-zenoh-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let key = dir.join("link.key");
    let _ = std::fs::remove_file(&key);
    mmt_framework::link_key::write_new_key(&key).unwrap();
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let config = ZenohLinkConfig::loopback("bench", &key.display().to_string(), port);
    let ends = Box::new(ZenohLink::open(&config, LinkEnds::Both, 1).unwrap()).into_ends();
    let (mut local, mut remote) = (ends.local.unwrap(), ends.remote.unwrap());
    let start = Instant::now();
    let done = AtomicBool::new(false);
    let mut rtt = Histogram::<u64>::new_with_bounds(1, 10_000_000, 3).unwrap();
    let (mut sent, mut answered) = (0u64, 0u64);
    let warm_up = Duration::from_millis(500);
    std::thread::scope(|s| {
        s.spawn(|| {
            while !done.load(Ordering::Acquire) {
                let now = start.elapsed().as_secs_f64();
                while let Some(c) = remote.receive_command(now) {
                    let report = ReportMsg {
                        seq: c.seq,
                        sent: now,
                        command: c.seq,
                        // The command's send time rides back in the state.
                        state: RobotState {
                            t: c.sent,
                            ..Default::default()
                        },
                        estimates: [None; MAX_REPORTS],
                        detection: None,
                        truth: None,
                        map: None,
                    };
                    remote.send_report(now, &report).unwrap();
                }
                std::thread::yield_now();
            }
        });
        let period = Duration::from_millis(1);
        let end = warm_up + Duration::from_secs(SECONDS);
        let mut next = start;
        while start.elapsed() < end {
            if Instant::now() >= next {
                let now = start.elapsed().as_secs_f64();
                sent += 1;
                let msg = CommandMsg {
                    seq: sent,
                    sent: now,
                    target: Vec3::new(0.3, -0.1, 0.2),
                };
                local.send_command(now, &msg).unwrap();
                next += period;
            }
            let now = start.elapsed().as_secs_f64();
            while let Some(r) = local.receive_report(now) {
                if r.state.t >= warm_up.as_secs_f64() {
                    answered += 1;
                    let us = ((now - r.state.t) * 1e6).max(1.0) as u64;
                    let _ = rtt.record(us);
                }
            }
            std::thread::yield_now();
        }
        done.store(true, Ordering::Release);
    });
    // The sizes on the wire, measured from the codec rather than written down.
    let codec = SessionCodec::new(&[0; 32], "mmt/bench/command");
    let command = codec.seal(Unsealed::command(&CommandMsg::default()), 1);
    let report = ReportMsg {
        seq: 0,
        sent: 0.0,
        command: 0,
        state: RobotState::default(),
        estimates: [None; MAX_REPORTS],
        detection: None,
        truth: None,
        map: None,
    };
    let report = codec.seal(Unsealed::report(&report, Echo::default()), 1);
    println!(
        "zenoh link round trip on loopback at 1 kHz, {SECONDS} s after a 0.5 s warm-up \
         (TCP, ChaCha20-Poly1305 per frame, {} B commands, {} B reports):",
        command.as_bytes().len(),
        report.as_bytes().len()
    );
    println!(
        "  median {} µs, p90 {} µs, p99 {} µs, p99.9 {} µs, max {} µs",
        rtt.value_at_quantile(0.5),
        rtt.value_at_quantile(0.9),
        rtt.value_at_quantile(0.99),
        rtt.value_at_quantile(0.999),
        rtt.max()
    );
    println!(
        "  {answered} of the {} commands sent after the warm-up answered",
        SECONDS * 1000
    );
    let _ = std::fs::remove_dir_all(&dir);
}
