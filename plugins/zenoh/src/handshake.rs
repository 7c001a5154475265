//! The per-session handshake: each end draws a fresh nonce when it opens,
//! and the frames of a run are sealed with a key derived from both nonces,
//! so that a frame recorded in an earlier session (which carries an old
//! nonce's key) is refused however plausible its sequence number and send
//! time.
//!
//! ```text
//! each end, every HELLO_PERIOD until the peer's first session frame:
//!     Hello(mine, echo)        sealed with the long-term key
//!                              echo = the peer's nonce once heard, else 0
//! on a Hello(n, e) from the peer:
//!     e == mine  → the session:  K = HMAC(key, "mmt-session-v1" ‖ n_local ‖ n_remote)
//!     otherwise  → n is a candidate; the next Hello echoes it
//!                  (e ≠ 0: it echoes a nonce this run never drew, a replay
//!                  of an earlier session or an answer to one: counted)
//! ```
//!
//! Only the real peer can echo this end's nonce under the long-term key,
//! and the nonce is new in every run, so the session key is new in every
//! run. Before its first data frame an end sends a Hello that echoes the
//! peer's nonce, so the peer knows the session before its first data
//! frame arrives (one publisher, in order). The handshake runs on the
//! I/O thread and on Zenoh's receiving thread; the tick never sees it.

use crate::wire::Codec;
pub use crate::wire::{Nonce, NONCE};
use hmac::{Hmac, Mac};
use rand::TryRngCore;
use sha2::Sha256;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Mutex, OnceLock};
use std::time::{Duration, Instant};

/// How often an end repeats its Hello until the peer is confirmed.
pub const HELLO_PERIOD: Duration = Duration::from_millis(20);

/// Which end of the link this is: it fixes the order of the nonces in the
/// derived key.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Role {
    /// The operator's end.
    Local,
    /// The robot's end.
    Remote,
}

/// What a Hello from the peer did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum HelloOutcome {
    /// It carried this end's nonce: the session is established (or already was).
    Established,
    /// The peer has not heard this end yet: its nonce is noted and echoed.
    Candidate,
    /// It echoed a nonce this end never drew: a Hello recorded in an earlier session.
    EarlierSession,
}

/// One end's handshake state, shared by its I/O thread and its receiver.
pub struct Handshake {
    role: Role,
    mine: Nonce,
    long_term: Codec,
    key: Vec<u8>,
    opened: Instant,
    candidate: Mutex<Nonce>,
    session: OnceLock<[u8; 32]>,
    established_after: OnceLock<Duration>,
    /// A frame sealed with the session key has arrived from the peer: it
    /// knows the session, and the Hellos can stop.
    confirmed: AtomicBool,
    /// The I/O thread should send a Hello now (a candidate changed).
    reply: AtomicBool,
    /// Frames that fell due before the session existed and were not sent.
    pub unsent: AtomicU64,
}

impl Handshake {
    /// A handshake for `role` with the long-term `key`, with a nonce from
    /// the operating system's random source.
    pub fn new(role: Role, key: &[u8]) -> Result<Self, String> {
        let mut mine = [0u8; NONCE];
        rand::rngs::OsRng
            .try_fill_bytes(&mut mine)
            .map_err(|e| format!("zenoh link: no random nonce for the session handshake: {e}"))?;
        Ok(Self::with_nonce(role, key, mine))
    }

    /// A handshake with a given nonce (tests replay sessions with it).
    pub fn with_nonce(role: Role, key: &[u8], mine: Nonce) -> Self {
        Handshake {
            role,
            mine,
            long_term: Codec::new(key),
            key: key.to_vec(),
            opened: Instant::now(),
            candidate: Mutex::new([0; NONCE]),
            session: OnceLock::new(),
            established_after: OnceLock::new(),
            confirmed: AtomicBool::new(false),
            reply: AtomicBool::new(false),
            unsent: AtomicU64::new(0),
        }
    }

    /// The codec of the long-term key: Hellos only.
    pub fn long_term(&self) -> &Codec {
        &self.long_term
    }

    /// This end's nonce, and the peer's as far as heard (zeros if not).
    pub fn hello(&self) -> (Nonce, Nonce) {
        let echo = *self.candidate.lock().unwrap_or_else(|p| p.into_inner());
        (self.mine, echo)
    }

    /// The session key, once established (a lock-free read).
    pub fn session(&self) -> Option<&[u8; 32]> {
        self.session.get()
    }

    /// How long after opening the session was established.
    pub fn established_after(&self) -> Option<Duration> {
        self.established_after.get().copied()
    }

    /// True once the peer has sent a frame under the session key.
    pub fn confirmed(&self) -> bool {
        self.confirmed.load(Ordering::Acquire)
    }

    /// Notes that the peer sent a frame under the session key.
    pub fn confirm(&self) {
        self.confirmed.store(true, Ordering::Release);
    }

    /// True (once) if the I/O thread should send a Hello now.
    pub fn take_reply(&self) -> bool {
        self.reply.swap(false, Ordering::AcqRel)
    }

    /// Takes the peer's authentic Hello carrying `nonce` and `echo`.
    pub fn on_hello(&self, nonce: Nonce, echo: Nonce) -> HelloOutcome {
        if echo == self.mine {
            let mut candidate = self.candidate.lock().unwrap_or_else(|p| p.into_inner());
            if self.session.get().is_none() {
                *candidate = nonce;
                let (local, remote) = match self.role {
                    Role::Local => (self.mine, nonce),
                    Role::Remote => (nonce, self.mine),
                };
                let _ = self.session.set(session_key(&self.key, &local, &remote));
                let _ = self.established_after.set(self.opened.elapsed());
                self.reply.store(true, Ordering::Release);
            } else if *candidate != nonce {
                // Our nonce echoed with another peer nonce: not the peer
                // this session was made with.
                return HelloOutcome::EarlierSession;
            }
            return HelloOutcome::Established;
        }
        // Not an echo of ours: its nonce is only echoed back, which is
        // harmless, since only an echo of this end's nonce makes the
        // session. Taking it whatever it echoes lets two ends that each
        // heard a replayed hello first still find each other.
        if self.session.get().is_none() {
            let mut candidate = self.candidate.lock().unwrap_or_else(|p| p.into_inner());
            if *candidate != nonce {
                *candidate = nonce;
                self.reply.store(true, Ordering::Release);
            }
        }
        if echo != [0; NONCE] {
            return HelloOutcome::EarlierSession;
        }
        HelloOutcome::Candidate
    }
}

/// The session key of the nonces of the local and the remote end.
pub fn session_key(key: &[u8], local: &Nonce, remote: &Nonce) -> [u8; 32] {
    let mut mac = Hmac::<Sha256>::new_from_slice(key).expect("HMAC takes a key of any length");
    mac.update(b"mmt-session-v1");
    mac.update(local);
    mac.update(remote);
    mac.finalize().into_bytes().into()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::wire::{Kind, Payload, SessionCodec, Unsealed};

    const KEY: &[u8] = b"0123456789abcdef0123456789abcdef";

    #[test]
    fn two_ends_agree_on_a_key_that_is_new_in_every_session() {
        let run = || {
            let l = Handshake::new(Role::Local, KEY).unwrap();
            let r = Handshake::new(Role::Remote, KEY).unwrap();
            // The remote's first Hello: the local end has not been heard.
            let (rn, re) = r.hello();
            assert_eq!(re, [0; NONCE]);
            assert_eq!(l.on_hello(rn, re), HelloOutcome::Candidate);
            assert!(l.take_reply() && !l.take_reply());
            let (ln, le) = l.hello();
            assert_eq!(le, rn);
            assert_eq!(r.on_hello(ln, le), HelloOutcome::Established);
            let (rn2, re2) = r.hello();
            assert_eq!(l.on_hello(rn2, re2), HelloOutcome::Established);
            assert_eq!(l.session(), r.session());
            let f = Unsealed::signal(Kind::Heartbeat, 1, 0.0);
            let sealed = SessionCodec::new(l.session().unwrap(), "k").seal(f, 1);
            let opened = SessionCodec::new(r.session().unwrap(), "k").open(sealed.as_bytes());
            assert_eq!(opened, Ok((Payload::Heartbeat(1, 0.0), 1)));
            // The long-term key does not open a session frame.
            assert!(l.long_term().open("k", sealed.as_bytes()).is_err());
            session_key(KEY, &ln, &rn)
        };
        assert_ne!(run(), run());
    }

    #[test]
    fn two_ends_that_each_heard_a_replayed_hello_first_still_meet() {
        let l = Handshake::new(Role::Local, KEY).unwrap();
        let r = Handshake::new(Role::Remote, KEY).unwrap();
        // Replays of an earlier session reach both ends first.
        let (old_l, old_r) = ([1; NONCE], [2; NONCE]);
        assert_eq!(r.on_hello(old_l, [0; NONCE]), HelloOutcome::Candidate);
        assert_eq!(l.on_hello(old_r, [0; NONCE]), HelloOutcome::Candidate);
        // Now each end's hellos echo a stale nonce; they still converge.
        for _ in 0..3 {
            let (n, e) = l.hello();
            r.on_hello(n, e);
            let (n, e) = r.hello();
            l.on_hello(n, e);
        }
        assert!(l.session().is_some());
        assert_eq!(l.session(), r.session());
    }

    #[test]
    fn a_hello_echoing_a_nonce_this_end_never_drew_is_of_an_earlier_session() {
        let r = Handshake::with_nonce(Role::Remote, KEY, [7; NONCE]);
        assert_eq!(
            r.on_hello([1; NONCE], [6; NONCE]),
            HelloOutcome::EarlierSession
        );
        assert!(r.session().is_none());
        assert_eq!(
            r.on_hello([2; NONCE], [7; NONCE]),
            HelloOutcome::Established
        );
        // Once made, the session is not re-made by another peer nonce.
        assert_eq!(
            r.on_hello([3; NONCE], [7; NONCE]),
            HelloOutcome::EarlierSession
        );
        assert_eq!(r.hello().1, [2; NONCE]);
    }
}
