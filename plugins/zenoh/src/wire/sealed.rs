//! Frames sealed with a session key, ChaCha20-Poly1305 (RFC 8439): every
//! frame after the handshake.

use super::{
    decode, kind_of, Frame, Payload, Rejection, Unsealed, AEAD_TAG, COUNTER, HEADER, MAX_FRAME,
    PREFIX,
};
use chacha20poly1305::aead::AeadInPlace;
use chacha20poly1305::ChaCha20Poly1305;
use hmac::{Hmac, Mac};
use sha2::Sha256;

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
