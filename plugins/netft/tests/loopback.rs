//! The Net F/T client against a loopback stand-in that speaks RDT (and
//! serves `netftapi2.xml`): counts decode to newtons, sequence gaps are
//! counted, a status error is reported, bias is sent, and an unreachable
//! or silent sensor is a clear error within the timeout.

use mmt_netft::rdt::{self, Record};
use mmt_netft::{NetFt, NetFtConfig};
use std::io::{Read, Write};
use std::net::{TcpListener, UdpSocket};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// A fake sensor: waits for the start request, then sends `records`
/// (a few ms apart) and keeps listening; every request it gets is kept.
struct Sensor {
    port: u16,
    requests: Arc<Mutex<Vec<(u16, u32)>>>,
}

fn sensor(records: Vec<Record>) -> Sensor {
    let socket = UdpSocket::bind("127.0.0.1:0").unwrap();
    let port = socket.local_addr().unwrap().port();
    let requests = Arc::new(Mutex::new(Vec::new()));
    let seen = requests.clone();
    std::thread::spawn(move || {
        socket
            .set_read_timeout(Some(Duration::from_millis(20)))
            .unwrap();
        let mut buf = [0u8; 64];
        let mut client = None;
        let mut pending = records.into_iter();
        let deadline = Instant::now() + Duration::from_secs(10);
        while Instant::now() < deadline {
            if let Ok((n, from)) = socket.recv_from(&mut buf) {
                if let Some(req) = rdt::parse_request(&buf[..n]) {
                    seen.lock().unwrap().push(req);
                    match req.0 {
                        rdt::CMD_START_REALTIME => client = Some(from),
                        rdt::CMD_STOP => return,
                        _ => {}
                    }
                }
            }
            if let Some(to) = client {
                if let Some(r) = pending.next() {
                    socket.send_to(&r.encode(), to).unwrap();
                    std::thread::sleep(Duration::from_millis(2));
                }
            }
        }
    });
    Sensor { port, requests }
}

fn record(seq: u32, status: u32, counts: [i32; 6]) -> Record {
    Record {
        rdt_sequence: seq,
        ft_sequence: seq * 4,
        status,
        counts,
    }
}

fn config(port: u16) -> NetFtConfig {
    NetFtConfig {
        address: "127.0.0.1".into(),
        port,
        counts_per_force: Some(1_000_000.0),
        counts_per_torque: Some(1_000.0),
        bias_on_start: false,
        ..Default::default()
    }
}

fn wait_for(ft: &NetFt, received: u64) {
    let start = Instant::now();
    while ft.stats().received < received {
        assert!(start.elapsed() < Duration::from_secs(5), "{:?}", ft.stats());
        std::thread::sleep(Duration::from_millis(1));
    }
}

#[test]
fn counts_decode_to_newtons_and_newton_metres() {
    let s = sensor(vec![
        record(1, 0, [1_500_000, -250_000, 9_810_000, 120, -35, 0]),
        record(2, 0, [0, 0, -1, 1_000, 0, -1_000]),
    ]);
    let ft = NetFt::connect(&config(s.port)).unwrap();
    wait_for(&ft, 2);
    let sample = ft.latest().unwrap();
    assert_eq!(sample.rdt_sequence, 2);
    assert_eq!(sample.ft_sequence, 8);
    assert_eq!(sample.wrench.force.z, -1e-6);
    assert_eq!(sample.wrench.torque.x, 1.0);
    assert_eq!(sample.wrench.torque.z, -1.0);
    assert_eq!(ft.stats().lost, 0);
    assert_eq!(ft.status_error(), None);
    drop(ft);
    let s2 = sensor(vec![record(
        1,
        0,
        [1_500_000, -250_000, 9_810_000, 120, -35, 0],
    )]);
    let ft = NetFt::connect(&config(s2.port)).unwrap();
    wait_for(&ft, 1);
    let w = ft.latest().unwrap().wrench;
    assert_eq!((w.force.x, w.force.y, w.force.z), (1.5, -0.25, 9.81));
    assert_eq!((w.torque.x, w.torque.y), (0.12, -0.035));
}

#[test]
fn sequence_gaps_are_counted_as_lost_and_a_status_error_is_reported() {
    let s = sensor(vec![
        record(10, 0, [0; 6]),
        record(11, 0, [0; 6]),
        record(13, 0, [0; 6]), // 12 lost
        record(13, 0, [0; 6]), // a duplicate is ignored
        record(17, 0, [0; 6]), // 14, 15, 16 lost
        record(18, 0x8001_0000, [0; 6]),
        record(19, 0, [0; 6]),
    ]);
    let ft = NetFt::connect(&config(s.port)).unwrap();
    wait_for(&ft, 6);
    let stats = ft.stats();
    assert_eq!(stats.received, 6, "{stats:?}");
    assert_eq!(stats.lost, 4, "{stats:?}");
    assert_eq!(stats.status_errors, 1);
    assert_eq!(ft.status_error(), Some(0x8001_0000));
    assert_eq!(ft.latest().unwrap().rdt_sequence, 19);
    // The stand-in has sent everything: the newest sample ages.
    std::thread::sleep(Duration::from_millis(100));
    assert!(ft.age() >= Duration::from_millis(90), "{:?}", ft.age());
}

/// How a [`streaming`] sensor behaves.
#[derive(Clone, Copy, Default)]
struct Behaviour {
    /// Start requests it ignores before it starts streaming (lost datagrams).
    ignore_starts: usize,
    /// After this many records it numbers its stream from 1 again.
    restart_after: Option<u32>,
}

/// A sensor that streams a record every millisecond while started, reading
/// 5 N on z until 10 ms after it gets the bias command, 0 N after.
fn streaming(behaviour: Behaviour) -> Sensor {
    let socket = UdpSocket::bind("127.0.0.1:0").unwrap();
    let port = socket.local_addr().unwrap().port();
    let requests = Arc::new(Mutex::new(Vec::new()));
    let seen = requests.clone();
    std::thread::spawn(move || {
        socket
            .set_read_timeout(Some(Duration::from_millis(1)))
            .unwrap();
        let mut buf = [0u8; 64];
        let (mut client, mut ignored, mut biased_at) = (None, 0, None::<Instant>);
        let (mut seq, mut sent) = (0u32, 0u32);
        let deadline = Instant::now() + Duration::from_secs(10);
        while Instant::now() < deadline {
            if let Ok((n, from)) = socket.recv_from(&mut buf) {
                if let Some(req) = rdt::parse_request(&buf[..n]) {
                    seen.lock().unwrap().push(req);
                    match req.0 {
                        rdt::CMD_START_REALTIME if ignored < behaviour.ignore_starts => {
                            ignored += 1
                        }
                        rdt::CMD_START_REALTIME => client = Some(from),
                        rdt::CMD_SET_BIAS => biased_at = Some(Instant::now()),
                        rdt::CMD_STOP => return,
                        _ => {}
                    }
                }
            }
            if let Some(to) = client {
                seq += 1;
                sent += 1;
                if behaviour.restart_after == Some(sent) {
                    seq = 1;
                }
                let biased = biased_at.is_some_and(|t| t.elapsed() >= Duration::from_millis(10));
                let z = if biased { 0 } else { 5_000_000 };
                let _ = socket.send_to(&record(seq, 0, [0, 0, z, 0, 0, 0]).encode(), to);
            }
        }
    });
    Sensor { port, requests }
}

#[test]
fn bias_is_sent_on_start_and_on_command_and_the_stream_is_stopped_on_drop() {
    let s = streaming(Behaviour::default());
    let ft = NetFt::connect(&NetFtConfig {
        bias_on_start: true,
        ..config(s.port)
    })
    .unwrap();
    // connect returns once the bias took effect: the first sample read is
    // biased (the box applied it 10 ms after the command; 5 N before).
    let first = ft.latest().unwrap();
    assert_eq!(first.wrench.force.z, 0.0, "{first:?}");
    ft.tare().unwrap();
    drop(ft);
    std::thread::sleep(Duration::from_millis(100));
    let commands: Vec<u16> = s.requests.lock().unwrap().iter().map(|r| r.0).collect();
    assert_eq!(
        commands,
        [
            rdt::CMD_START_REALTIME,
            rdt::CMD_SET_BIAS,
            rdt::CMD_SET_BIAS,
            rdt::CMD_STOP
        ]
    );
}

#[test]
fn a_lost_start_request_is_repeated_until_records_flow() {
    let s = streaming(Behaviour {
        ignore_starts: 2,
        ..Default::default()
    });
    let ft = NetFt::connect(&config(s.port)).unwrap();
    wait_for(&ft, 1);
    let starts = s
        .requests
        .lock()
        .unwrap()
        .iter()
        .filter(|r| r.0 == rdt::CMD_START_REALTIME)
        .count();
    assert_eq!(starts, 3);
}

#[test]
fn a_stream_that_numbers_from_one_again_is_resynchronised_and_counted() {
    let s = streaming(Behaviour {
        restart_after: Some(200),
        ..Default::default()
    });
    let ft = NetFt::connect(&config(s.port)).unwrap();
    wait_for(&ft, 260);
    let stats = ft.stats();
    assert_eq!(stats.restarts, 1, "{stats:?}");
    // Fresh records are taken at once, not after the numbers catch up.
    let newest = ft.latest().unwrap().rdt_sequence;
    assert!(newest < 200, "{newest}");
    assert_eq!(stats.reordered, 0, "{stats:?}");
}

#[test]
fn counts_per_unit_out_of_range_are_refused_where_they_are_written() {
    for text in [
        "(counts_per_force: Some(1e400))",
        "(counts_per_torque: Some(0.0))",
    ] {
        let e = ron::from_str::<NetFtConfig>(text).unwrap_err().to_string();
        assert!(
            e.contains("out of range: allowed [1e-3, 1e12]"),
            "{text}: {e}"
        );
    }
    assert!(ron::from_str::<NetFtConfig>("(counts_per_force: Some(1000000.0))").is_ok());
}

#[test]
fn the_calibration_is_read_from_the_sensor_when_not_configured() {
    let http = TcpListener::bind("127.0.0.1:0").unwrap();
    let http_port = http.local_addr().unwrap().port();
    std::thread::spawn(move || {
        let (mut c, _) = http.accept().unwrap();
        // Read the whole request before answering: closing with unread
        // bytes would reset the connection.
        let mut req = Vec::new();
        let mut buf = [0u8; 512];
        while !req.windows(4).any(|w| w == b"\r\n\r\n") {
            let n = c.read(&mut buf).unwrap();
            assert!(n > 0, "the client closed before ending its request");
            req.extend_from_slice(&buf[..n]);
        }
        assert!(String::from_utf8_lossy(&req).starts_with("GET /netftapi2.xml"));
        c.write_all(b"HTTP/1.0 200 OK\r\nContent-Type: text/xml\r\n\r\n<netft><cfgcpf>1000</cfgcpf><cfgcpt>2000</cfgcpt></netft>")
            .unwrap();
    });
    let s = sensor(vec![record(1, 0, [500, 0, 0, 4_000, 0, 0])]);
    let ft = NetFt::connect(&NetFtConfig {
        counts_per_force: None,
        counts_per_torque: None,
        http_port,
        ..config(s.port)
    })
    .unwrap();
    wait_for(&ft, 1);
    let w = ft.latest().unwrap().wrench;
    assert_eq!((w.force.x, w.torque.x), (0.5, 2.0));
}

#[test]
fn a_silent_or_unreachable_sensor_is_a_clear_error_within_the_timeout() {
    // Nothing answers on this port.
    let silent = UdpSocket::bind("127.0.0.1:0").unwrap();
    let port = silent.local_addr().unwrap().port();
    let started = Instant::now();
    let e = NetFt::connect(&NetFtConfig {
        timeout_s: 0.2,
        ..config(port)
    })
    .err()
    .unwrap();
    assert!(started.elapsed() < Duration::from_secs(2));
    assert!(
        e.contains("no RDT data from the Net F/T at 127.0.0.1"),
        "{e}"
    );
    assert!(e.contains("within 0.2 s"), "{e}");
    // No calibration configured and no web server: says what to set.
    let closed = TcpListener::bind("127.0.0.1:0").unwrap();
    let http_port = closed.local_addr().unwrap().port();
    drop(closed);
    let e = NetFt::connect(&NetFtConfig {
        counts_per_force: None,
        http_port,
        timeout_s: 0.2,
        ..config(port)
    })
    .err()
    .unwrap();
    assert!(e.contains("cannot reach the Net F/T web server"), "{e}");
    assert!(
        e.contains("set counts_per_force and counts_per_torque"),
        "{e}"
    );
}
