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
//! 24      ...   body (command 24 B, report 1219 B, heartbeat and goodbye 0 B,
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

use chacha20poly1305::aead::AeadInPlace;
use chacha20poly1305::ChaCha20Poly1305;
use hmac::{Hmac, Mac};
use mmt_framework::geometry::{Cavity, Geometry, Plane};
use mmt_framework::plugin::{
    CommandMsg, Detection, EstimateReport, GroundTruth, MapObject, Regression, ReportMsg,
    RobotState, Site, Transition, TrueZone, MAX_PARAMETERS, MAX_REPORTS,
};
use mmt_framework::signals::{Vec2, Vec3, Wrench};
use sha2::Sha256;

/// Length of a session nonce, bytes (the handshake's Hello carries two).
pub const NONCE: usize = 16;
/// A session nonce; all zeros means "none heard yet".
pub type Nonce = [u8; NONCE];

/// The layout version this build speaks; a frame of another is refused.
pub const SCHEMA_VERSION: u16 = 5;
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
const REPORT_BODY: usize = 16 + 13 * 8 + MAX_REPORTS * ESTIMATE + DETECTION + TRUTH + MAP_OBJECT;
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

struct Writer<'a> {
    buf: &'a mut [u8; MAX_FRAME],
    at: usize,
}

impl Writer<'_> {
    fn bytes(&mut self, b: &[u8]) {
        self.buf[self.at..self.at + b.len()].copy_from_slice(b);
        self.at += b.len();
    }
    fn u8(&mut self, v: u8) {
        self.bytes(&[v]);
    }
    fn u16(&mut self, v: u16) {
        self.bytes(&v.to_le_bytes());
    }
    fn u64(&mut self, v: u64) {
        self.bytes(&v.to_le_bytes());
    }
    fn f64(&mut self, v: f64) {
        self.bytes(&v.to_le_bytes());
    }
    fn vec3(&mut self, v: &Vec3) {
        self.f64(v.x);
        self.f64(v.y);
        self.f64(v.z);
    }
    fn zeros(&mut self, n: usize) {
        self.buf[self.at..self.at + n].fill(0);
        self.at += n;
    }
}

struct Reader<'a> {
    buf: &'a [u8],
    at: usize,
}

impl Reader<'_> {
    fn take<const N: usize>(&mut self) -> [u8; N] {
        let mut out = [0; N];
        out.copy_from_slice(&self.buf[self.at..self.at + N]);
        self.at += N;
        out
    }
    fn u8(&mut self) -> u8 {
        self.take::<1>()[0]
    }
    fn u16(&mut self) -> u16 {
        u16::from_le_bytes(self.take())
    }
    fn u64(&mut self) -> u64 {
        u64::from_le_bytes(self.take())
    }
    fn f64(&mut self) -> f64 {
        f64::from_le_bytes(self.take())
    }
    fn vec3(&mut self) -> Vec3 {
        Vec3::new(self.f64(), self.f64(), self.f64())
    }
    fn present(&mut self) -> Result<bool, Rejection> {
        match self.u8() {
            0 => Ok(false),
            1 => Ok(true),
            _ => Err(Rejection::Malformed("presence byte is neither 0 nor 1")),
        }
    }
    fn skip(&mut self, n: usize) {
        self.at += n;
    }
}

fn write_estimate(w: &mut Writer, e: &Option<EstimateReport>) {
    let Some(e) = e else {
        return w.zeros(ESTIMATE);
    };
    w.u8(1);
    w.u16(e.submodel);
    w.u8(e.channel);
    w.u8(e.parameters);
    for t in e.theta {
        w.f64(t);
    }
    w.f64(e.error);
    for v in e.variance {
        w.f64(v);
    }
    for p in e.regression.phi {
        w.f64(p);
    }
    w.f64(e.regression.y);
}

fn read_estimate(r: &mut Reader) -> Result<Option<EstimateReport>, Rejection> {
    if !r.present()? {
        r.skip(ESTIMATE - 1);
        return Ok(None);
    }
    let submodel = r.u16();
    let channel = r.u8();
    let parameters = r.u8();
    if parameters as usize > MAX_PARAMETERS {
        return Err(Rejection::Malformed(
            "more parameters than an estimate holds",
        ));
    }
    let mut theta = [0.0; MAX_PARAMETERS];
    for t in &mut theta {
        *t = r.f64();
    }
    let error = r.f64();
    let mut variance = [0.0; MAX_PARAMETERS];
    for v in &mut variance {
        *v = r.f64();
    }
    let mut regression = Regression::default();
    for p in &mut regression.phi {
        *p = r.f64();
    }
    regression.y = r.f64();
    Ok(Some(EstimateReport {
        submodel,
        channel,
        theta,
        parameters,
        error,
        variance,
        regression,
    }))
}

fn transition_code(t: Transition) -> u8 {
    match t {
        Transition::SurfaceToFree => 0,
        Transition::CavityToFree => 1,
        Transition::FreeToSurface => 2,
        Transition::FreeToCavity => 3,
    }
}

fn write_detection(w: &mut Writer, d: &Option<Detection>) {
    let Some(d) = d else {
        return w.zeros(DETECTION);
    };
    w.u8(1);
    w.f64(d.t);
    w.u8(match d.site {
        Site::Local => 0,
        Site::Remote => 1,
    });
    w.u16(d.submodel);
    w.u8(d.object.is_some() as u8);
    w.u16(d.object.unwrap_or(0));
    w.vec3(&d.position);
    w.u8(transition_code(d.transition));
}

fn read_detection(r: &mut Reader) -> Result<Option<Detection>, Rejection> {
    if !r.present()? {
        r.skip(DETECTION - 1);
        return Ok(None);
    }
    let t = r.f64();
    let site = match r.u8() {
        0 => Site::Local,
        1 => Site::Remote,
        _ => return Err(Rejection::Malformed("unknown site")),
    };
    let submodel = r.u16();
    let has_object = r.present()?;
    let object = r.u16();
    let position = r.vec3();
    let transition = match r.u8() {
        0 => Transition::SurfaceToFree,
        1 => Transition::CavityToFree,
        2 => Transition::FreeToSurface,
        3 => Transition::FreeToCavity,
        _ => return Err(Rejection::Malformed("unknown transition")),
    };
    Ok(Some(Detection {
        t,
        site,
        submodel,
        object: has_object.then_some(object),
        position,
        transition,
    }))
}

fn write_map_object(w: &mut Writer, m: &Option<MapObject>) {
    let Some(m) = m else {
        return w.zeros(MAP_OBJECT);
    };
    w.u8(1);
    w.u16(m.object);
    w.u16(m.submodel);
    let mut values = [0.0; 11];
    let kind = match m.geometry {
        Geometry::Free => 0,
        Geometry::Plane(p) => {
            values[..3].copy_from_slice(p.origin.as_slice());
            values[3..6].copy_from_slice(p.normal.as_slice());
            values[6..9].copy_from_slice(p.tangent.as_slice());
            values[9..].copy_from_slice(p.half_extents.as_slice());
            1
        }
        Geometry::Cavity(c) => {
            values[..2].copy_from_slice(c.centre.as_slice());
            values[2..4].copy_from_slice(c.clearance.as_slice());
            values[4] = c.top;
            values[5] = c.floor;
            values[6] = c.yaw;
            2
        }
    };
    w.u8(kind);
    for v in values {
        w.f64(v);
    }
}

fn read_map_object(r: &mut Reader) -> Result<Option<MapObject>, Rejection> {
    if !r.present()? {
        r.skip(MAP_OBJECT - 1);
        return Ok(None);
    }
    let object = r.u16();
    let submodel = r.u16();
    let kind = r.u8();
    let mut v = [0.0; 11];
    for x in &mut v {
        *x = r.f64();
    }
    if !v.iter().all(|x| x.is_finite()) {
        return Err(Rejection::Malformed("non-finite map object"));
    }
    let geometry = match kind {
        0 => Geometry::Free,
        1 => Geometry::Plane(Plane {
            origin: Vec3::new(v[0], v[1], v[2]),
            normal: Vec3::new(v[3], v[4], v[5]),
            tangent: Vec3::new(v[6], v[7], v[8]),
            half_extents: Vec2::new(v[9], v[10]),
        }),
        2 => Geometry::Cavity(Cavity {
            centre: Vec2::new(v[0], v[1]),
            clearance: Vec2::new(v[2], v[3]),
            top: v[4],
            floor: v[5],
            yaw: v[6],
        }),
        _ => return Err(Rejection::Malformed("unknown map geometry")),
    };
    Ok(Some(MapObject {
        object,
        submodel,
        geometry,
    }))
}

fn write_truth(w: &mut Writer, g: &Option<GroundTruth>) {
    let Some(g) = g else {
        return w.zeros(TRUTH);
    };
    w.u8(1);
    w.u8(match g.zone {
        TrueZone::Free => 0,
        TrueZone::Surface => 1,
        TrueZone::Cavity => 2,
        TrueZone::Transition => 3,
    });
    w.u8(g.object.is_some() as u8);
    w.u16(g.object.unwrap_or(0));
    w.f64(g.mass);
    w.f64(g.kinetic_friction);
    w.f64(g.static_friction);
}

fn read_truth(r: &mut Reader) -> Result<Option<GroundTruth>, Rejection> {
    if !r.present()? {
        r.skip(TRUTH - 1);
        return Ok(None);
    }
    let zone = match r.u8() {
        0 => TrueZone::Free,
        1 => TrueZone::Surface,
        2 => TrueZone::Cavity,
        3 => TrueZone::Transition,
        _ => return Err(Rejection::Malformed("unknown zone")),
    };
    let has_object = r.present()?;
    let object = r.u16();
    Ok(Some(GroundTruth {
        zone,
        object: has_object.then_some(object),
        mass: r.f64(),
        kinetic_friction: r.f64(),
        static_friction: r.f64(),
    }))
}

/// Encodes and authenticates frames with one key, and checks them.
#[derive(Clone)]
pub struct Codec {
    mac: Hmac<Sha256>,
    schema: u16,
}

impl Codec {
    /// A codec keyed with `key` that writes [`SCHEMA_VERSION`].
    pub fn new(key: &[u8]) -> Self {
        Self::with_schema(key, SCHEMA_VERSION)
    }

    /// A codec that writes frames of `schema` (what another version of mmt
    /// would send; for tests of the refusal).
    pub fn with_schema(key: &[u8], schema: u16) -> Self {
        Codec {
            mac: Hmac::<Sha256>::new_from_slice(key).expect("HMAC takes a key of any length"),
            schema,
        }
    }

    /// Seals `frame` for `key_expr`: stamps this codec's schema version
    /// and appends the tag.
    pub fn seal(&self, key_expr: &str, frame: Unsealed) -> Frame {
        let mut frame = frame.0;
        frame.bytes[2..4].copy_from_slice(&self.schema.to_le_bytes());
        let mut mac = self.mac.clone();
        mac.update(key_expr.as_bytes());
        mac.update(&frame.bytes[..frame.len]);
        let tag = mac.finalize().into_bytes();
        frame.bytes[frame.len..frame.len + TAG].copy_from_slice(&tag);
        frame.len += TAG;
        frame
    }

    /// A sealed command frame for `key_expr`.
    pub fn command(&self, key_expr: &str, msg: &CommandMsg) -> Frame {
        self.seal(key_expr, Unsealed::command(msg))
    }

    /// A sealed heartbeat or goodbye frame for `key_expr`.
    pub fn signal(&self, key_expr: &str, kind: Kind, seq: u64, sent: f64) -> Frame {
        self.seal(key_expr, Unsealed::signal(kind, seq, sent))
    }

    /// A sealed report frame for `key_expr`, with its round-trip echo.
    pub fn report(&self, key_expr: &str, msg: &ReportMsg, echo: Echo) -> Frame {
        self.seal(key_expr, Unsealed::report(msg, echo))
    }

    /// Checks and decodes `bytes` received on `key_expr`: the magic, the
    /// schema version, then the tag, before anything else is read.
    pub fn open(&self, key_expr: &str, bytes: &[u8]) -> Result<Payload, Rejection> {
        if bytes.len() < HEADER + TAG || &bytes[..2] != b"mz" {
            return Err(Rejection::NotAFrame);
        }
        let schema = u16::from_le_bytes([bytes[2], bytes[3]]);
        if schema != self.schema {
            return Err(Rejection::Schema(schema));
        }
        let (signed, tag) = bytes.split_at(bytes.len() - TAG);
        let mut mac = self.mac.clone();
        mac.update(key_expr.as_bytes());
        mac.update(signed);
        mac.verify_slice(tag).map_err(|_| Rejection::Tag)?;
        decode(signed)
    }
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

/// Seals and opens one direction's frames of one session (see the module
/// documentation for the layout), in place, without allocating.
#[derive(Clone)]
pub struct SessionCodec {
    aead: ChaCha20Poly1305,
}

impl SessionCodec {
    /// The codec of the direction published on `key_expr` under
    /// `session_key`.
    pub fn new(session_key: &[u8; 32], key_expr: &str) -> Self {
        let mut mac =
            Hmac::<Sha256>::new_from_slice(session_key).expect("HMAC takes a key of any length");
        mac.update(b"mmt-direction-v1");
        mac.update(key_expr.as_bytes());
        let key = mac.finalize().into_bytes();
        SessionCodec {
            aead: <ChaCha20Poly1305 as chacha20poly1305::KeyInit>::new(&key),
        }
    }

    fn nonce(counter: u64) -> chacha20poly1305::Nonce {
        let mut n = [0u8; 12];
        n[..8].copy_from_slice(&counter.to_le_bytes());
        n.into()
    }

    /// Seals `frame` as the direction's frame number `counter` (which must
    /// never repeat in a session: the sender counts from 1).
    pub fn seal(&self, frame: Unsealed, counter: u64) -> Frame {
        let plain = frame.0;
        let mut out = Frame {
            bytes: [0; MAX_FRAME],
            len: 0,
        };
        let secret = plain.len - PREFIX;
        out.bytes[..PREFIX].copy_from_slice(&plain.bytes[..PREFIX]);
        out.bytes[PREFIX..PREFIX + COUNTER].copy_from_slice(&counter.to_le_bytes());
        let at = PREFIX + COUNTER;
        out.bytes[at..at + secret].copy_from_slice(&plain.bytes[PREFIX..plain.len]);
        let (clear, rest) = out.bytes.split_at_mut(at);
        let tag = self
            .aead
            .encrypt_in_place_detached(&Self::nonce(counter), clear, &mut rest[..secret])
            .expect("a frame is far below the AEAD's length limit");
        rest[secret..secret + AEAD_TAG].copy_from_slice(&tag);
        out.len = at + secret + AEAD_TAG;
        out
    }

    /// Opens `bytes`: checks the prefix, decrypts and authenticates, then
    /// decodes; returns the payload and the frame's counter.
    pub fn open(&self, bytes: &[u8]) -> Result<(Payload, u64), Rejection> {
        kind_of(bytes)?;
        let at = PREFIX + COUNTER;
        if bytes.len() < at + AEAD_TAG + HEADER - PREFIX || bytes.len() > MAX_FRAME {
            return Err(Rejection::Tag);
        }
        let counter = u64::from_le_bytes(bytes[PREFIX..at].try_into().expect("8 bytes"));
        let secret = bytes.len() - at - AEAD_TAG;
        let mut plain = [0u8; MAX_FRAME];
        plain[..PREFIX].copy_from_slice(&bytes[..PREFIX]);
        plain[PREFIX..PREFIX + secret].copy_from_slice(&bytes[at..at + secret]);
        let tag = chacha20poly1305::Tag::from_slice(&bytes[at + secret..]);
        self.aead
            .decrypt_in_place_detached(
                &Self::nonce(counter),
                &bytes[..at],
                &mut plain[PREFIX..PREFIX + secret],
                tag,
            )
            .map_err(|_| Rejection::Tag)?;
        Ok((decode(&plain[..PREFIX + secret])?, counter))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    const KEY: &[u8] = b"0123456789abcdef0123456789abcdef";
    const CMD: &str = "mmt/test/command";

    fn report(seed: f64) -> ReportMsg {
        let v = |k: f64| Vec3::new(seed + k, -seed * k, 0.5 * k);
        let mut estimates = [None; MAX_REPORTS];
        estimates[0] = Some(EstimateReport {
            submodel: 2,
            channel: 1,
            theta: [0.8, 0.3, seed, 0.0],
            parameters: 3,
            error: -0.01 * seed,
            variance: [1e-3, 2e-2, seed, 0.0],
            regression: Regression {
                phi: [0.1 * seed, -9.81, 0.0, 0.0],
                y: 3.5 - seed,
            },
        });
        estimates[5] = Some(EstimateReport {
            submodel: 0,
            channel: 0,
            theta: [seed; MAX_PARAMETERS],
            parameters: 1,
            error: 1e-9,
            variance: [0.5; MAX_PARAMETERS],
            regression: Regression::default(),
        });
        ReportMsg {
            seq: 77,
            sent: 12.345,
            state: RobotState {
                t: seed,
                position: v(1.0),
                velocity: v(2.0),
                wrench: Wrench {
                    force: v(3.0),
                    torque: v(4.0),
                },
            },
            estimates,
            detection: Some(Detection {
                t: 3.0,
                site: Site::Remote,
                submodel: 1,
                object: Some(4),
                position: v(5.0),
                transition: Transition::FreeToCavity,
            }),
            truth: Some(GroundTruth {
                zone: TrueZone::Surface,
                object: None,
                mass: 0.8,
                kinetic_friction: 0.3,
                static_friction: 0.45,
            }),
            map: Some(MapObject {
                object: 17,
                submodel: 1,
                geometry: Geometry::Plane(Plane::oriented(
                    v(6.0),
                    Vec3::new(0.6, 0.0, 0.8),
                    0.3,
                    Vec2::new(0.1, 0.2),
                )),
            }),
        }
    }

    #[test]
    fn every_kind_round_trips_exactly() {
        let c = Codec::new(KEY);
        let cmd = CommandMsg {
            seq: 9,
            sent: 0.25,
            target: Vec3::new(0.3, -0.1, 0.2),
        };
        let f = c.command(CMD, &cmd);
        assert_eq!(f.as_bytes().len(), HEADER + COMMAND_BODY + TAG);
        assert_eq!(c.open(CMD, f.as_bytes()), Ok(Payload::Command(cmd)));
        let echo = Echo {
            sent: 0.5,
            held: 0.001,
        };
        let r = report(0.7);
        let f = c.report("mmt/test/report", &r, echo);
        assert_eq!(f.as_bytes().len(), MAX_FRAME);
        assert_eq!(
            c.open("mmt/test/report", f.as_bytes()),
            Ok(Payload::Report(r, echo))
        );
        let mut quiet = r;
        quiet.detection = None;
        quiet.truth = None;
        quiet.estimates = [None; MAX_REPORTS];
        quiet.map = Some(MapObject {
            object: 2,
            submodel: 2,
            geometry: Geometry::Cavity(Cavity {
                centre: Vec2::new(0.55, 0.2),
                clearance: Vec2::new(0.001, 0.002),
                top: 0.14,
                floor: 0.11,
                yaw: 0.2,
            }),
        });
        let f = c.report("mmt/test/report", &quiet, echo);
        assert_eq!(
            c.open("mmt/test/report", f.as_bytes()),
            Ok(Payload::Report(quiet, echo))
        );
        let hello = c.seal(CMD, Unsealed::hello(2, 0.5, &[7; NONCE], &[9; NONCE]));
        assert_eq!(hello.as_bytes().len(), HEADER + HELLO_BODY + TAG);
        assert_eq!(kind_of(hello.as_bytes()), Ok(Kind::Hello as u8));
        assert_eq!(
            c.open(CMD, hello.as_bytes()),
            Ok(Payload::Hello([7; NONCE], [9; NONCE]))
        );
        for (kind, expect) in [
            (Kind::Heartbeat, Payload::Heartbeat(3, 1.5)),
            (Kind::Goodbye, Payload::Goodbye(3, 1.5)),
        ] {
            let f = c.signal(CMD, kind, 3, 1.5);
            assert_eq!(c.open(CMD, f.as_bytes()), Ok(expect));
        }
    }

    #[test]
    fn another_key_another_key_expression_or_a_flipped_bit_is_refused() {
        let c = Codec::new(KEY);
        let f = c.command(
            CMD,
            &CommandMsg {
                seq: 1,
                sent: 0.0,
                target: Vec3::new(0.9, 0.9, 0.9),
            },
        );
        let intruder = Codec::new(b"not the key");
        assert_eq!(intruder.open(CMD, f.as_bytes()), Err(Rejection::Tag));
        assert_eq!(
            c.open("mmt/other-rig/command", f.as_bytes()),
            Err(Rejection::Tag)
        );
        assert_eq!(c.open("mmt/test/report", f.as_bytes()), Err(Rejection::Tag));
        for i in [4, 8, 16, 24, 40, f.as_bytes().len() - 1] {
            let mut b = f.as_bytes().to_vec();
            b[i] ^= 0x01;
            assert_eq!(c.open(CMD, &b), Err(Rejection::Tag), "bit at byte {i}");
        }
        assert_eq!(c.open(CMD, &f.as_bytes()[..20]), Err(Rejection::NotAFrame));
        assert_eq!(
            c.open(CMD, b"hello, robot, please move to (1,1,1) ......"),
            Err(Rejection::NotAFrame)
        );
    }

    #[test]
    fn a_frame_of_another_schema_version_is_refused_before_its_tag_is_checked() {
        let newer = Codec::with_schema(KEY, SCHEMA_VERSION + 1);
        let f = newer.signal(CMD, Kind::Heartbeat, 1, 0.0);
        let c = Codec::new(KEY);
        let e = c.open(CMD, f.as_bytes()).unwrap_err();
        assert_eq!(e, Rejection::Schema(SCHEMA_VERSION + 1));
        assert!(
            e.to_string()
                .contains(&format!("this build speaks {SCHEMA_VERSION}")),
            "{e}"
        );
    }

    #[test]
    fn an_authentic_but_non_finite_command_is_refused() {
        let c = Codec::new(KEY);
        let f = c.command(
            CMD,
            &CommandMsg {
                seq: 1,
                sent: 0.0,
                target: Vec3::new(f64::NAN, 0.0, 0.0),
            },
        );
        assert_eq!(
            c.open(CMD, f.as_bytes()),
            Err(Rejection::Malformed("non-finite command"))
        );
    }

    fn contains(haystack: &[u8], needle: &[u8]) -> bool {
        haystack.windows(needle.len()).any(|w| w == needle)
    }

    #[test]
    fn a_session_frame_round_trips_and_shows_nothing_of_its_content() {
        let session = [5u8; 32];
        let c = SessionCodec::new(&session, CMD);
        let cmd = CommandMsg {
            seq: 0x0102_0304_0506_0708,
            sent: 12.625,
            target: Vec3::new(0.123456789, -0.25, 0.3),
        };
        let f = c.seal(Unsealed::command(&cmd), 7);
        assert_eq!(
            f.as_bytes().len(),
            HEADER + COMMAND_BODY + COUNTER + AEAD_TAG
        );
        assert_eq!(c.open(f.as_bytes()), Ok((Payload::Command(cmd), 7)));
        for secret in [
            &cmd.target.x.to_le_bytes()[..],
            &cmd.target.y.to_le_bytes(),
            &cmd.seq.to_le_bytes(),
            &cmd.sent.to_le_bytes(),
        ] {
            assert!(!contains(f.as_bytes(), secret), "{secret:?} in clear");
        }
        let echo = Echo {
            sent: 0.5,
            held: 0.001,
        };
        let r = report(0.7);
        let rc = SessionCodec::new(&session, "mmt/test/report");
        let f = rc.seal(Unsealed::report(&r, echo), 1);
        assert_eq!(rc.open(f.as_bytes()), Ok((Payload::Report(r, echo), 1)));
        assert!(!contains(f.as_bytes(), &0.8f64.to_le_bytes()));
        let f = c.seal(Unsealed::signal(Kind::Goodbye, 3, 1.5), u64::MAX);
        assert_eq!(
            c.open(f.as_bytes()),
            Ok((Payload::Goodbye(3, 1.5), u64::MAX))
        );
    }

    #[test]
    fn a_session_frame_opens_only_in_its_session_and_direction_and_unaltered() {
        let c = SessionCodec::new(&[5; 32], CMD);
        let f = c.seal(
            Unsealed::command(&CommandMsg {
                seq: 1,
                sent: 0.0,
                target: Vec3::new(0.9, 0.9, 0.9),
            }),
            1,
        );
        let bytes = f.as_bytes();
        assert_eq!(
            SessionCodec::new(&[6; 32], CMD).open(bytes),
            Err(Rejection::Tag)
        );
        assert_eq!(
            SessionCodec::new(&[5; 32], "mmt/test/report").open(bytes),
            Err(Rejection::Tag)
        );
        for i in 0..bytes.len() {
            let mut b = bytes.to_vec();
            b[i] ^= 0x10;
            assert!(c.open(&b).is_err(), "bit at byte {i}");
        }
        assert!(c.open(&bytes[..bytes.len() - 1]).is_err());
        // The long-term codec's frames are not session frames.
        let long_term = Codec::new(KEY).command(CMD, &CommandMsg::default());
        assert!(c.open(long_term.as_bytes()).is_err());
    }

    proptest! {
        #[test]
        fn arbitrary_bytes_never_open_in_a_session(bytes in proptest::collection::vec(any::<u8>(), 0..900)) {
            let c = SessionCodec::new(&[5; 32], CMD);
            prop_assert!(c.open(&bytes).is_err());
        }

        #[test]
        fn arbitrary_bytes_never_panic_and_never_pass(bytes in proptest::collection::vec(any::<u8>(), 0..700)) {
            let c = Codec::new(KEY);
            prop_assert!(c.open(CMD, &bytes).is_err());
        }

        #[test]
        fn reports_round_trip(seed in -1e3f64..1e3, seq in any::<u64>()) {
            let c = Codec::new(KEY);
            let mut r = report(seed);
            r.seq = seq;
            let echo = Echo { sent: seed, held: 1e-3 };
            let f = c.report(CMD, &r, echo);
            prop_assert_eq!(c.open(CMD, f.as_bytes()), Ok(Payload::Report(r, echo)));
        }
    }
}
