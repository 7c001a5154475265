//! What sealing and opening one frame costs, on the I/O thread and the
//! receiving thread (the tick only encodes): the session's
//! ChaCha20-Poly1305 against the long-term key's HMAC-SHA256 that tagged
//! every frame before, for a command (24 B body) and a report (805 B).
//!
//!     cargo bench -p mmt-zenoh --bench codec

use mmt_framework::plugin::{CommandMsg, ReportMsg, MAX_REPORTS};
use mmt_framework::signals::Vec3;
use mmt_zenoh::wire::{Codec, Echo, SessionCodec, Unsealed};
use std::hint::black_box;
use std::time::Instant;

const N: u32 = 200_000;

fn time(what: &str, mut f: impl FnMut(u64)) {
    for k in 0..N as u64 / 10 {
        f(k);
    }
    let start = Instant::now();
    for k in 0..N as u64 {
        f(k);
    }
    let ns = start.elapsed().as_nanos() as f64 / N as f64;
    println!("{what:<44} {ns:>8.0} ns");
}

fn main() {
    let command = Unsealed::command(&CommandMsg {
        seq: 1,
        sent: 0.5,
        target: Vec3::new(0.3, -0.1, 0.2),
    });
    let report = Unsealed::report(
        &ReportMsg {
            seq: 1,
            sent: 0.5,
            command: 1,
            state: Default::default(),
            estimates: [None; MAX_REPORTS],
            detection: None,
            truth: None,
            map: None,
        },
        Echo::default(),
    );
    let key = "mmt/bench/command";
    let session = SessionCodec::new(&[7; 32], key);
    let long_term = Codec::new(&[9; 32]);
    for (name, frame) in [("command", command), ("report", report)] {
        time(&format!("{name}: seal, ChaCha20-Poly1305"), |k| {
            black_box(session.seal(black_box(frame), k + 1));
        });
        let sealed = session.seal(frame, 1);
        time(&format!("{name}: open, ChaCha20-Poly1305"), |_| {
            black_box(session.open(black_box(sealed.as_bytes())).unwrap());
        });
        time(&format!("{name}: seal, HMAC-SHA256 (before)"), |_| {
            black_box(long_term.seal(key, black_box(frame)));
        });
        let tagged = long_term.seal(key, frame);
        time(&format!("{name}: open, HMAC-SHA256 (before)"), |_| {
            black_box(long_term.open(key, black_box(tagged.as_bytes())).unwrap());
        });
    }
}
