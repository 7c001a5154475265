//! Handing the newest value from a driver's I/O thread to the tick without
//! a lock: a single-writer sequence lock over atomic words.
//!
//! The writer bumps the sequence to odd, stores the words, and bumps it to
//! even; a reader retries while the sequence is odd or changed under it.
//! Every word is an atomic, so a torn read is detected, never undefined. The
//! tick never blocks: a read retries only while a write of a few words is in
//! flight, and gives up (returning `None`) after a bounded number of tries.

use std::sync::atomic::{fence, AtomicU64, Ordering};

/// The newest `N`-word value, written by one thread, read by any.
pub struct LatestWords<const N: usize> {
    seq: AtomicU64,
    words: [AtomicU64; N],
}

impl<const N: usize> Default for LatestWords<N> {
    fn default() -> Self {
        LatestWords {
            seq: AtomicU64::new(0),
            words: std::array::from_fn(|_| AtomicU64::new(0)),
        }
    }
}

impl<const N: usize> LatestWords<N> {
    /// Publishes `value`. Only one thread may write.
    pub fn write(&self, value: &[u64; N]) {
        let s = self.seq.load(Ordering::Relaxed);
        self.seq.store(s.wrapping_add(1), Ordering::Relaxed);
        fence(Ordering::Release);
        for (w, v) in self.words.iter().zip(value) {
            w.store(*v, Ordering::Relaxed);
        }
        self.seq.store(s.wrapping_add(2), Ordering::Release);
    }

    /// The newest value and how many writes preceded it (0: none yet), or
    /// `None` if a write kept racing the read.
    pub fn read(&self) -> Option<(u64, [u64; N])> {
        for _ in 0..64 {
            let before = self.seq.load(Ordering::Acquire);
            if before % 2 == 1 {
                std::hint::spin_loop();
                continue;
            }
            let mut out = [0u64; N];
            for (o, w) in out.iter_mut().zip(&self.words) {
                *o = w.load(Ordering::Relaxed);
            }
            fence(Ordering::Acquire);
            if self.seq.load(Ordering::Relaxed) == before {
                return Some((before / 2, out));
            }
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Arc;

    #[test]
    fn a_reader_never_sees_a_torn_value() {
        let slot = Arc::new(LatestWords::<4>::default());
        assert_eq!(slot.read(), Some((0, [0; 4])));
        let writer = {
            let slot = slot.clone();
            std::thread::spawn(move || {
                for i in 1..=200_000u64 {
                    slot.write(&[i, i, i, i]);
                }
            })
        };
        let mut last = 0;
        while last < 200_000 {
            if let Some((n, v)) = slot.read() {
                assert!(v.iter().all(|w| *w == v[0]), "torn: {v:?}");
                assert!(v[0] >= last);
                assert_eq!(n, v[0], "the count is the writes before the value");
                last = v[0];
            }
        }
        writer.join().unwrap();
        assert_eq!(slot.read(), Some((200_000, [200_000; 4])));
    }
}
