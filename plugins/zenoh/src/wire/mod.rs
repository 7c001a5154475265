//! The link's frames: a fixed little-endian layout, versioned, sequenced,
//! time-stamped and authenticated, encoded into a stack buffer so that the
//! tick never allocates.
//!
//! ```text
//! offset  size  field
//! 0       2     magic "mz"
//! 2       2     schema version (u16), SCHEMA_VERSION
//! 4       1     kind: 1 command, 2 report, 3 heartbeat, 4 goodbye, 5 hello
//! 5       3     zero
//! 8       8     sequence number (u64), per sender and kind stream
//! 16      8     send time on the sender's clock (f64, s)
//! 24      ...   body (command 24 B, report 1227 B, heartbeat and goodbye 0 B,
//!               hello 32 B: the sender's nonce, the nonce it echoes)
//! end-32  32    HMAC-SHA256(key, key expression ‖ bytes 0..end-32)
//! ```
//!
//! That is the layout a hello goes out in, tagged with the long-term key.
//! Every other frame is sealed with the session key the hellos derive
//! ([`crate::handshake`]), encrypted as well as authenticated:
//!
//! ```text
//! offset  size  field
//! 0       8     magic, schema version, kind, zero: in clear
//! 8       8     counter (u64), per direction and session, from 1
//! 16      ...   ChaCha20 of bytes 8.. of the layout above (sequence
//!               number, send time, body)
//! end-16  16    Poly1305 tag over all of it (RFC 8439); the key is
//!               HMAC-SHA256(session key, "mmt-direction-v1" ‖ key expression)
//! ```
//!
//! A frame of an earlier session does not open in this one; a counter not
//! above the last one opened is a replay within the session.
//!
//! The tag covers the key expression the frame is published on, so a
//! frame cannot be moved to another session or direction (a report
//! replayed as a command). Every f64 is IEEE 754 little-endian; every
//! `Option` is a presence byte (0 or 1) followed by its value, or zeros.

mod bytes;
mod fields;
mod keyed;
mod sealed;
#[cfg(test)]
mod tests;

pub use keyed::Codec;
pub use sealed::SessionCodec;

use bytes::{Reader, Writer};
use fields::{
    read_detection, read_estimate, read_map_object, read_truth, write_detection, write_estimate,
    write_map_object, write_truth,
};
use mmt_framework::plugin::{CommandMsg, ReportMsg, RobotState, MAX_PARAMETERS, MAX_REPORTS};
use mmt_framework::signals::Wrench;

/// Length of a session nonce, bytes (the handshake's Hello carries two).
pub const NONCE: usize = 16;
/// A session nonce; all zeros means "none heard yet".
pub type Nonce = [u8; NONCE];

/// The layout version this build speaks; a frame of another is refused.
pub const SCHEMA_VERSION: u16 = 6;
/// Length of the authentication tag, bytes.
pub const TAG: usize = 32;
const HEADER: usize = 24;
/// Magic, schema version, kind and padding: what a session frame shows in clear.
const PREFIX: usize = 8;
/// A session frame's counter, the AEAD nonce.
const COUNTER: usize = 8;
/// Length of a session frame's Poly1305 tag, bytes.
pub const AEAD_TAG: usize = 16;
const COMMAND_BODY: usize = 24;
const HELLO_BODY: usize = 2 * NONCE;
const ESTIMATE: usize =
    1 + 2 + 1 + 1 + 8 * MAX_PARAMETERS + 8 + 8 * MAX_PARAMETERS + 8 * MAX_PARAMETERS + 8;
const DETECTION: usize = 1 + 8 + 1 + 2 + 3 + 24 + 1;
const TRUTH: usize = 1 + 1 + 3 + 24;
/// A learned map's object: presence, id, submodel, geometry kind, 11 f64.
const MAP_OBJECT: usize = 1 + 2 + 2 + 1 + 11 * 8;
const REPORT_BODY: usize = 24 + 13 * 8 + MAX_REPORTS * ESTIMATE + DETECTION + TRUTH + MAP_OBJECT;
/// The longest frame, bytes.
pub const MAX_FRAME: usize = HEADER + REPORT_BODY + TAG;

/// What a frame carries.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Kind {
    /// Local → remote: a commanded pose.
    Command = 1,
    /// Remote → local: a tick's report.
    Report = 2,
    /// Local → remote: the local site is alive (sent while no command is,
    /// e.g. with the clutch held).
    Heartbeat = 3,
    /// Local → remote: the local site finished its run normally.
    Goodbye = 4,
    /// Either way: the session handshake (long-term key).
    Hello = 5,
}

/// The round-trip echo a report carries: the send time of the newest
/// command the remote end had received, on the local clock, and how long
/// the remote end held it before this report, on the remote clock. Their
/// difference from the local receive time is the round trip, with no need
/// for synchronised clocks.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Echo {
    /// Send time of the command echoed, local clock, s (NaN: none yet).
    pub sent: f64,
    /// Time the remote end held it, s.
    pub held: f64,
}

/// A frame, decoded and authenticated.
// Unboxed on purpose: a boxed report would allocate per frame.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Payload {
    /// A command.
    Command(CommandMsg),
    /// A report, with its echo.
    Report(ReportMsg, Echo),
    /// A heartbeat: its sequence number and send time.
    Heartbeat(u64, f64),
    /// The local site's goodbye: its sequence number and send time.
    Goodbye(u64, f64),
    /// A handshake hello: the sender's nonce and the nonce it echoes.
    Hello(Nonce, Nonce),
}

/// Why a frame was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Rejection {
    /// Not an mmt frame (too short or wrong magic).
    NotAFrame,
    /// A frame of another layout version.
    Schema(u16),
    /// The tag does not match: another key, a frame of an earlier
    /// session, or the frame was altered.
    Tag,
    /// A data frame that arrived before this end had a session to check
    /// it with.
    BeforeSession,
    /// An authentic hello that echoes a nonce this end never drew: it was
    /// recorded in an earlier session.
    EarlierSession,
    /// An authentic session frame whose counter is not above the last one
    /// opened: a replay within the session.
    Replayed,
    /// Authentic but inconsistent (unknown kind, wrong length, bad enum).
    Malformed(&'static str),
}

impl std::fmt::Display for Rejection {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Rejection::NotAFrame => write!(f, "not an mmt link frame"),
            Rejection::Schema(v) => write!(
                f,
                "schema version {v}, this build speaks {SCHEMA_VERSION} (run the same mmt version on both machines)"
            ),
            Rejection::Tag => write!(
                f,
                "not authentic: its tag does not match the session's key (a sender without the key file, a different key, or a frame recorded in an earlier session)"
            ),
            Rejection::BeforeSession => write!(
                f,
                "not authentic yet: it arrived before the session handshake, with no session key to check it"
            ),
            Rejection::EarlierSession => write!(
                f,
                "a handshake of an earlier session: it echoes a nonce this run never drew (a replay)"
            ),
            Rejection::Replayed => write!(
                f,
                "a replay within the session: its counter is not above the last frame's"
            ),
            Rejection::Malformed(why) => write!(f, "malformed: {why}"),
        }
    }
}

/// An encoded frame in a fixed buffer.
#[derive(Clone, Copy)]
pub struct Frame {
    bytes: [u8; MAX_FRAME],
    len: usize,
}

impl Frame {
    /// The frame's bytes.
    pub fn as_bytes(&self) -> &[u8] {
        &self.bytes[..self.len]
    }
}

/// A frame encoded but not yet sealed: the tick encodes, the I/O thread
/// seals with the session key when the frame falls due.
#[derive(Clone, Copy)]
pub struct Unsealed(Frame);

fn encode(body: impl FnOnce(&mut Writer)) -> Unsealed {
    let mut frame = Frame {
        bytes: [0; MAX_FRAME],
        len: 0,
    };
    let mut w = Writer {
        buf: &mut frame.bytes,
        at: 0,
    };
    body(&mut w);
    frame.len = w.at;
    Unsealed(frame)
}

fn header(w: &mut Writer, kind: Kind, seq: u64, sent: f64) {
    w.bytes(b"mz");
    w.u16(SCHEMA_VERSION);
    w.u8(kind as u8);
    w.zeros(3);
    w.u64(seq);
    w.f64(sent);
}

impl Unsealed {
    /// A command.
    pub fn command(msg: &CommandMsg) -> Self {
        encode(|w| {
            header(w, Kind::Command, msg.seq, msg.sent);
            w.vec3(&msg.target);
        })
    }

    /// A heartbeat or goodbye.
    pub fn signal(kind: Kind, seq: u64, sent: f64) -> Self {
        encode(|w| header(w, kind, seq, sent))
    }

    /// A handshake hello carrying `nonce` and echoing `echo`.
    pub fn hello(seq: u64, sent: f64, nonce: &Nonce, echo: &Nonce) -> Self {
        encode(|w| {
            header(w, Kind::Hello, seq, sent);
            w.bytes(nonce);
            w.bytes(echo);
        })
    }

    /// A report, with its round-trip echo.
    pub fn report(msg: &ReportMsg, echo: Echo) -> Self {
        encode(|w| {
            header(w, Kind::Report, msg.seq, msg.sent);
            w.f64(echo.sent);
            w.f64(echo.held);
            w.u64(msg.command);
            let s = &msg.state;
            w.f64(s.t);
            w.vec3(&s.position);
            w.vec3(&s.velocity);
            w.vec3(&s.wrench.force);
            w.vec3(&s.wrench.torque);
            for e in &msg.estimates {
                write_estimate(w, e);
            }
            write_detection(w, &msg.detection);
            write_truth(w, &msg.truth);
            write_map_object(w, &msg.map);
        })
    }

    /// Its kind.
    pub fn kind(&self) -> u8 {
        self.0.bytes[4]
    }
}

/// The kind byte of a received frame of this build's schema, read before
/// it is authenticated only to choose the key to check it with.
pub fn kind_of(bytes: &[u8]) -> Result<u8, Rejection> {
    if bytes.len() < PREFIX || &bytes[..2] != b"mz" {
        return Err(Rejection::NotAFrame);
    }
    let schema = u16::from_le_bytes([bytes[2], bytes[3]]);
    if schema != SCHEMA_VERSION {
        return Err(Rejection::Schema(schema));
    }
    Ok(bytes[4])
}

/// Decodes an authentic frame's bytes without its tag (the layout of an
/// [`Unsealed`] frame).
fn decode(signed: &[u8]) -> Result<Payload, Rejection> {
    if signed.len() < HEADER {
        return Err(Rejection::Malformed("shorter than a header"));
    }
    let body = signed.len() - HEADER;
    let mut r = Reader { buf: signed, at: 4 };
    let kind = r.u8();
    r.skip(3);
    let seq = r.u64();
    let sent = r.f64();
    let expect = |n: usize| {
        if body == n {
            Ok(())
        } else {
            Err(Rejection::Malformed("length does not match the kind"))
        }
    };
    match kind {
        1 => {
            expect(COMMAND_BODY)?;
            let target = r.vec3();
            if !(target.iter().all(|v| v.is_finite()) && sent.is_finite()) {
                return Err(Rejection::Malformed("non-finite command"));
            }
            Ok(Payload::Command(CommandMsg { seq, sent, target }))
        }
        2 => {
            expect(REPORT_BODY)?;
            let echo = Echo {
                sent: r.f64(),
                held: r.f64(),
            };
            let command = r.u64();
            let state = RobotState {
                t: r.f64(),
                position: r.vec3(),
                velocity: r.vec3(),
                wrench: Wrench {
                    force: r.vec3(),
                    torque: r.vec3(),
                },
            };
            let mut estimates = [None; MAX_REPORTS];
            for e in &mut estimates {
                *e = read_estimate(&mut r)?;
            }
            let detection = read_detection(&mut r)?;
            let truth = read_truth(&mut r)?;
            let map = read_map_object(&mut r)?;
            Ok(Payload::Report(
                ReportMsg {
                    seq,
                    sent,
                    command,
                    state,
                    estimates,
                    detection,
                    truth,
                    map,
                },
                echo,
            ))
        }
        5 => {
            expect(HELLO_BODY)?;
            let nonce: Nonce = r.take();
            let echo: Nonce = r.take();
            Ok(Payload::Hello(nonce, echo))
        }
        3 | 4 => {
            expect(0)?;
            Ok(if kind == 3 {
                Payload::Heartbeat(seq, sent)
            } else {
                Payload::Goodbye(seq, sent)
            })
        }
        _ => Err(Rejection::Malformed("unknown kind")),
    }
}
