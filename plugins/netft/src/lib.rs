//! ATI Net F/T client (the thesis's Mini40 sits behind one, §6.1).
//!
//! [`NetFt::connect`] asks the sensor to stream over RDT ([`rdt`]) and
//! starts a receiver thread that decodes each record into newtons and
//! newton-metres (counts per unit from the config, or read from the
//! sensor's `netftapi2.xml`) and publishes it through a lock-free slot
//! ([`mmt_framework::seqlock`]); the tick reads the newest with
//! [`NetFt::latest`], which never blocks. Gaps in the RDT sequence are
//! counted as lost packets, a record a little older than the newest as
//! reordered, and one far older as a restart of the stream (the box
//! numbers from 1 again), on which the client resynchronises; a record
//! with a non-zero status word is kept and surfaced by
//! [`NetFt::status_error`]. The start request is repeated until records
//! flow, and with `bias_on_start` [`NetFt::connect`] returns only once the
//! bias has taken effect. [`NetFt::tare`] sends the bias command. Dropping
//! the client stops the stream and joins the thread.
//!
//! Frame: the sensor's own (tool) frame; the robot driver rotates it into
//! the world frame with the end effector's pose.

#![warn(missing_docs)]

pub mod rdt;

use mmt_framework::seqlock::LatestWords;
use mmt_framework::signals::{Vec3, Wrench};
use serde::{Deserialize, Serialize};
use std::io::{Read, Write};
use std::net::{SocketAddr, TcpStream, ToSocketAddrs, UdpSocket};
use std::sync::atomic::{AtomicBool, AtomicU32, AtomicU64, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// Where the sensor is and how to read it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct NetFtConfig {
    /// The Net F/T box's address (ATI's default is 192.168.1.1).
    pub address: String,
    /// RDT port.
    pub port: u16,
    /// Counts per newton; None: read from the sensor.
    #[serde(deserialize_with = "counts_per_unit")]
    pub counts_per_force: Option<f64>,
    /// Counts per newton-metre; None: read from the sensor.
    #[serde(deserialize_with = "counts_per_unit")]
    pub counts_per_torque: Option<f64>,
    /// The sensor's web server port, for `netftapi2.xml`.
    pub http_port: u16,
    /// Send the bias command once streaming.
    pub bias_on_start: bool,
    /// How long to wait for the first record (and for the calibration), s.
    pub timeout_s: f64,
}

/// The range of a calibration's counts per unit: ATI's are 1 to 10^7;
/// `1e400` read as infinity and made every force 0 N.
pub const COUNTS_PER_UNIT: (f64, f64) = (1e-3, 1e12);

fn valid_counts(v: f64) -> bool {
    v.is_finite() && v >= COUNTS_PER_UNIT.0 && v <= COUNTS_PER_UNIT.1
}

fn counts_per_unit<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Option<f64>, D::Error> {
    use serde::de::Error as _;
    match Option::<f64>::deserialize(d)? {
        Some(v) if !valid_counts(v) => Err(D::Error::custom(format!(
            "{v:e} is out of range: allowed [1e-3, 1e12] counts per unit"
        ))),
        v => Ok(v),
    }
}

/// How far behind the newest a record may be and still count as reordered
/// rather than as a restart of the stream.
pub const REORDER_WINDOW: u32 = 64;

/// How often the start request is repeated until records flow.
const START_RETRY: Duration = Duration::from_millis(100);

/// How long after the bias command the first biased record is taken: the
/// box applies it at its next sample, and a record already on the wire
/// is still raw.
const BIAS_SETTLE: Duration = Duration::from_millis(20);

impl Default for NetFtConfig {
    fn default() -> Self {
        NetFtConfig {
            address: "192.168.1.1".into(),
            port: rdt::PORT,
            counts_per_force: None,
            counts_per_torque: None,
            http_port: 80,
            bias_on_start: true,
            timeout_s: 1.0,
        }
    }
}

/// One decoded record.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    /// RDT sequence number.
    pub rdt_sequence: u32,
    /// The sensor's sample number.
    pub ft_sequence: u32,
    /// Status word (0: healthy).
    pub status: u32,
    /// Force (N) and torque (N·m) in the sensor frame.
    pub wrench: Wrench,
}

/// Counts of the stream so far.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct NetFtStats {
    /// Records received.
    pub received: u64,
    /// Records lost (gaps in the RDT sequence).
    pub lost: u64,
    /// Records with a non-zero status word.
    pub status_errors: u64,
    /// Datagrams that were not 36-byte records.
    pub malformed: u64,
    /// Records dropped as duplicates or older than the newest (within
    /// [`REORDER_WINDOW`]).
    pub reordered: u64,
    /// Restarts of the stream's numbering the client resynchronised on.
    pub restarts: u64,
}

#[derive(Default)]
struct Shared {
    latest: LatestWords<9>,
    received: AtomicU64,
    lost: AtomicU64,
    status_errors: AtomicU64,
    malformed: AtomicU64,
    reordered: AtomicU64,
    restarts: AtomicU64,
    last_bad_status: AtomicU32,
    /// When the newest record arrived, ns after `NetFt::epoch`.
    last_received_ns: AtomicU64,
    stop: AtomicBool,
}

/// A streaming Net F/T.
pub struct NetFt {
    socket: UdpSocket,
    shared: Arc<Shared>,
    receiver: Option<JoinHandle<()>>,
    sensor: SocketAddr,
    epoch: Instant,
}

fn resolve(address: &str, port: u16) -> Result<SocketAddr, String> {
    (address, port)
        .to_socket_addrs()
        .map_err(|e| format!("cannot resolve the Net F/T address {address}: {e}"))?
        .next()
        .ok_or_else(|| format!("the Net F/T address {address} resolves to nothing"))
}

/// Reads `cfgcpf` and `cfgcpt` from the sensor's `netftapi2.xml`.
pub fn read_calibration(
    address: &str,
    http_port: u16,
    timeout: Duration,
) -> Result<(f64, f64), String> {
    let at = resolve(address, http_port)?;
    let mut stream = TcpStream::connect_timeout(&at, timeout).map_err(|e| {
        format!("cannot reach the Net F/T web server at {at} to read its calibration: {e}; set counts_per_force and counts_per_torque instead")
    })?;
    stream.set_read_timeout(Some(timeout)).ok();
    stream.set_write_timeout(Some(timeout)).ok();
    // One write: `write!` would send the request in pieces, and a server that
    // answers the first piece and closes resets the connection under us.
    let request =
        format!("GET /netftapi2.xml HTTP/1.0\r\nHost: {address}\r\nConnection: close\r\n\r\n");
    stream
        .write_all(request.as_bytes())
        .map_err(|e| format!("cannot ask {at} for netftapi2.xml: {e}"))?;
    let mut body = String::new();
    stream
        .read_to_string(&mut body)
        .map_err(|e| format!("cannot read netftapi2.xml from {at}: {e}"))?;
    rdt::parse_calibration(&body)
        .ok_or_else(|| format!("netftapi2.xml from {at} has no cfgcpf/cfgcpt calibration"))
}

impl NetFt {
    /// Starts streaming and waits (up to `timeout_s`) for the first record.
    pub fn connect(config: &NetFtConfig) -> Result<NetFt, String> {
        let timeout = Duration::from_secs_f64(config.timeout_s.max(1e-3));
        let (cpf, cpt) = match (config.counts_per_force, config.counts_per_torque) {
            (Some(f), Some(t)) => (f, t),
            _ => read_calibration(&config.address, config.http_port, timeout)?,
        };
        if !(valid_counts(cpf) && valid_counts(cpt)) {
            return Err(format!(
                "the Net F/T's counts per unit are out of range (force {cpf:e}, torque {cpt:e}; allowed [1e-3, 1e12])"
            ));
        }
        let sensor = resolve(&config.address, config.port)?;
        let bind: SocketAddr = if sensor.is_ipv4() {
            "0.0.0.0:0".parse().unwrap()
        } else {
            "[::]:0".parse().unwrap()
        };
        let socket = UdpSocket::bind(bind).map_err(|e| format!("cannot open a UDP socket: {e}"))?;
        socket
            .connect(sensor)
            .map_err(|e| format!("cannot address the Net F/T at {sensor}: {e}"))?;
        socket
            .set_read_timeout(Some(Duration::from_millis(50)))
            .map_err(|e| e.to_string())?;
        let shared = Arc::new(Shared::default());
        let epoch = Instant::now();
        let receiver = {
            let socket = socket
                .try_clone()
                .map_err(|e| format!("cannot share the UDP socket: {e}"))?;
            let shared = shared.clone();
            std::thread::Builder::new()
                .name("netft-rdt".into())
                .spawn(move || receive(socket, shared, cpf, cpt, epoch))
                .map_err(|e| format!("cannot start the Net F/T receiver: {e}"))?
        };
        let client = NetFt {
            socket,
            shared,
            receiver: Some(receiver),
            sensor,
            epoch,
        };
        // A lost datagram was "RDT not enabled": the request is repeated.
        let started = Instant::now();
        let mut asked = None::<Instant>;
        while client.shared.received.load(Ordering::Acquire) == 0 {
            if started.elapsed() > timeout {
                return Err(format!(
                    "no RDT data from the Net F/T at {sensor} within {:.1} s: check its address, that RDT output is enabled on its web page, and the network",
                    config.timeout_s
                ));
            }
            if asked.is_none_or(|at| at.elapsed() >= START_RETRY) {
                client.send(rdt::CMD_START_REALTIME)?;
                asked = Some(Instant::now());
            }
            std::thread::sleep(Duration::from_millis(1));
        }
        if config.bias_on_start {
            client.tare()?;
            // The first sample the caller reads is biased: the records
            // sent before the box applied the bias are passed over.
            let sent = Instant::now();
            let mut at_settle = None;
            loop {
                let n = client.shared.received.load(Ordering::Acquire);
                if sent.elapsed() >= BIAS_SETTLE {
                    match at_settle {
                        None => at_settle = Some(n),
                        Some(m) if n > m => break,
                        Some(_) => {}
                    }
                }
                if sent.elapsed() > timeout + BIAS_SETTLE {
                    return Err(format!(
                        "the Net F/T at {sensor} sent no record after the bias command within {:.1} s",
                        config.timeout_s
                    ));
                }
                std::thread::sleep(Duration::from_millis(1));
            }
        }
        Ok(client)
    }

    fn send(&self, command: u16) -> Result<(), String> {
        self.socket
            .send(&rdt::request(command, 0))
            .map(|_| ())
            .map_err(|e| format!("cannot send to the Net F/T at {}: {e}", self.sensor))
    }

    /// Biases (tares) the sensor at its current reading.
    pub fn tare(&self) -> Result<(), String> {
        self.send(rdt::CMD_SET_BIAS)
    }

    /// The newest sample; never blocks (None before the first record).
    pub fn latest(&self) -> Option<Sample> {
        let (n, w) = self.shared.latest.read()?;
        if n == 0 {
            return None;
        }
        let f = |i: usize| f64::from_bits(w[3 + i]);
        Some(Sample {
            rdt_sequence: w[0] as u32,
            ft_sequence: w[1] as u32,
            status: w[2] as u32,
            wrench: Wrench {
                force: Vec3::new(f(0), f(1), f(2)),
                torque: Vec3::new(f(3), f(4), f(5)),
            },
        })
    }

    /// How long ago the newest record arrived (a silent sensor's grows).
    pub fn age(&self) -> Duration {
        let at = Duration::from_nanos(self.shared.last_received_ns.load(Ordering::Acquire));
        self.epoch.elapsed().saturating_sub(at)
    }

    /// The last non-zero status word seen, if any.
    pub fn status_error(&self) -> Option<u32> {
        match self.shared.last_bad_status.load(Ordering::Acquire) {
            0 => None,
            s => Some(s),
        }
    }

    /// Counts of the stream so far.
    pub fn stats(&self) -> NetFtStats {
        NetFtStats {
            received: self.shared.received.load(Ordering::Acquire),
            lost: self.shared.lost.load(Ordering::Acquire),
            status_errors: self.shared.status_errors.load(Ordering::Acquire),
            malformed: self.shared.malformed.load(Ordering::Acquire),
            reordered: self.shared.reordered.load(Ordering::Acquire),
            restarts: self.shared.restarts.load(Ordering::Acquire),
        }
    }
}

/// The receiver thread: decode, count, publish.
fn receive(socket: UdpSocket, shared: Arc<Shared>, cpf: f64, cpt: f64, epoch: Instant) {
    let mut buf = [0u8; 64];
    let mut last: Option<u32> = None;
    while !shared.stop.load(Ordering::Acquire) {
        let Ok(n) = socket.recv(&mut buf) else {
            continue; // timeout: look at the stop flag again
        };
        let Some(r) = rdt::Record::decode(&buf[..n]) else {
            shared.malformed.fetch_add(1, Ordering::AcqRel);
            continue;
        };
        if let Some(prev) = last {
            let gap = r.rdt_sequence.wrapping_sub(prev);
            let behind = prev.wrapping_sub(r.rdt_sequence);
            if gap == 0 || (gap > u32::MAX / 2 && behind <= REORDER_WINDOW) {
                // A duplicate, or a little older than what we have.
                shared.reordered.fetch_add(1, Ordering::AcqRel);
                continue;
            }
            if gap > u32::MAX / 2 {
                // Far older: the box numbers its stream afresh (a new start
                // request, a reboot). Fresh data: resynchronise on it.
                shared.restarts.fetch_add(1, Ordering::AcqRel);
            } else {
                shared.lost.fetch_add(u64::from(gap - 1), Ordering::AcqRel);
            }
        }
        last = Some(r.rdt_sequence);
        if r.status != 0 {
            shared.status_errors.fetch_add(1, Ordering::AcqRel);
            shared.last_bad_status.store(r.status, Ordering::Release);
        }
        let c = |i: usize, per: f64| (f64::from(r.counts[i]) / per).to_bits();
        shared.latest.write(&[
            u64::from(r.rdt_sequence),
            u64::from(r.ft_sequence),
            u64::from(r.status),
            c(0, cpf),
            c(1, cpf),
            c(2, cpf),
            c(3, cpt),
            c(4, cpt),
            c(5, cpt),
        ]);
        shared
            .last_received_ns
            .store(epoch.elapsed().as_nanos() as u64, Ordering::Release);
        shared.received.fetch_add(1, Ordering::AcqRel);
    }
}

impl Drop for NetFt {
    fn drop(&mut self) {
        let _ = self.send(rdt::CMD_STOP);
        self.shared.stop.store(true, Ordering::Release);
        if let Some(t) = self.receiver.take() {
            let _ = t.join();
        }
    }
}
