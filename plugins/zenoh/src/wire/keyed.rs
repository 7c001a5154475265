//! Frames tagged with the long-term key, HMAC-SHA256: the hellos of the
//! handshake.

use super::{decode, Echo, Frame, Kind, Payload, Rejection, Unsealed, HEADER, SCHEMA_VERSION, TAG};
use hmac::{Hmac, Mac};
use mmt_framework::plugin::{CommandMsg, ReportMsg};
use sha2::Sha256;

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
