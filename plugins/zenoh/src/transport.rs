//! The Zenoh side of one link end, off the tick path: the session, an
//! outbox whose I/O thread publishes the tick's frames when the emulated
//! delay has passed, and an inbox that the subscriber's callback (on
//! Zenoh's threads) fills with frames it has authenticated and decoded.
//! The tick only pushes to and pops from bounded lock-free queues.

use crate::config::{Endpoints, Mode};
use crate::wire::{Codec, Frame, Payload, Rejection};
use crossbeam_queue::ArrayQueue;
use std::collections::BinaryHeap;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};
use zenoh::Wait;

/// Frames in flight in either queue of one end.
pub const QUEUE: usize = 4096;

fn json_list(items: &[String]) -> String {
    let quoted: Vec<String> = items.iter().map(|s| format!("{s:?}")).collect();
    format!("[{}]", quoted.join(","))
}

/// Opens a Zenoh session on `endpoints`, retrying a connection every 50 to
/// 250 ms; an endpoint it cannot reach or bind within `timeout_s` is an
/// error that names it.
pub fn open_session(endpoints: &Endpoints, timeout_s: f64) -> Result<zenoh::Session, String> {
    let mut config = zenoh::Config::default();
    let ms = ((timeout_s * 1000.0).round() as i64).max(1).to_string();
    let mode = match endpoints.mode {
        Mode::Peer => "\"peer\"",
        Mode::Client => "\"client\"",
    };
    let settings = [
        ("mode", mode.to_string()),
        // Two rigs on one network must not find each other by themselves.
        ("scouting/multicast/enabled", "false".into()),
        ("listen/endpoints", json_list(&endpoints.listen)),
        ("connect/endpoints", json_list(&endpoints.connect)),
        ("connect/timeout_ms", ms),
        ("connect/exit_on_failure", "true".into()),
        // Retry often within the timeout, so that whichever site starts
        // first waits for the other (Zenoh's default first retry is 1 s).
        (
            "connect/retry",
            "{period_init_ms: 50, period_max_ms: 250, period_increase_factor: 1.5}".into(),
        ),
    ];
    for (key, value) in settings {
        config
            .insert_json5(key, &value)
            .map_err(|e| format!("zenoh configuration `{key}` = {value}: {e}"))?;
    }
    zenoh::open(config).wait().map_err(|e| {
        let text = e.to_string();
        let text = text.split(" at /").next().unwrap_or(&text).to_string();
        format!(
            "zenoh could not open the session (listen {:?}, connect {:?}, within {timeout_s} s): {text}",
            endpoints.listen, endpoints.connect
        )
    })
}

/// A frame the tick handed over and when it is due on the wire.
struct Outgoing {
    due: Instant,
    frame: Frame,
}

impl PartialEq for Outgoing {
    fn eq(&self, other: &Self) -> bool {
        self.due == other.due
    }
}
impl Eq for Outgoing {}
impl PartialOrd for Outgoing {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Outgoing {
    // Earliest due first out of the max-heap.
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        other.due.cmp(&self.due)
    }
}

/// The tick's side of the outbox, and its I/O thread.
pub struct Outbox {
    queue: Arc<ArrayQueue<Outgoing>>,
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
    /// Frames the queue was too full to take.
    pub overflowed: u64,
}

impl Outbox {
    /// An outbox publishing on `key_expr` in `session`.
    pub fn new(session: &zenoh::Session, key_expr: String) -> Result<Self, String> {
        let publisher = session
            .declare_publisher(key_expr.clone())
            .wait()
            .map_err(|e| format!("zenoh could not declare the publisher on `{key_expr}`: {e}"))?;
        let queue = Arc::new(ArrayQueue::<Outgoing>::new(QUEUE));
        let stop = Arc::new(AtomicBool::new(false));
        let (q, s) = (queue.clone(), stop.clone());
        let thread = std::thread::Builder::new()
            .name(format!("mmt-zenoh-out {key_expr}"))
            .spawn(move || {
                let mut waiting = BinaryHeap::<Outgoing>::with_capacity(QUEUE);
                loop {
                    while let Some(o) = q.pop() {
                        waiting.push(o);
                    }
                    let now = Instant::now();
                    while waiting.peek().is_some_and(|o| o.due <= now) {
                        let o = waiting.pop().expect("peeked");
                        // A put fails only when the session is closing.
                        let _ = publisher.put(o.frame.as_bytes().to_vec()).wait();
                    }
                    let stopping = s.load(Ordering::Acquire);
                    if stopping && waiting.is_empty() && q.is_empty() {
                        return;
                    }
                    match waiting.peek() {
                        Some(o) => {
                            let left = o.due.saturating_duration_since(Instant::now());
                            std::thread::park_timeout(left.min(Duration::from_millis(5)));
                        }
                        None => std::thread::park_timeout(Duration::from_millis(5)),
                    }
                }
            })
            .map_err(|e| format!("cannot start the link's I/O thread: {e}"))?;
        Ok(Outbox {
            queue,
            stop,
            thread: Some(thread),
            overflowed: 0,
        })
    }

    /// Hands `frame` to the I/O thread, to go out at `due`. No allocation,
    /// no lock: a full queue drops and counts the frame.
    pub fn push(&mut self, due: Instant, frame: Frame) {
        if self.queue.push(Outgoing { due, frame }).is_err() {
            self.overflowed += 1;
        }
        if let Some(t) = &self.thread {
            t.thread().unpark();
        }
    }
}

impl Drop for Outbox {
    /// Sends what is still due (the goodbye among it), then stops.
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Release);
        if let Some(t) = self.thread.take() {
            t.thread().unpark();
            let _ = t.join();
        }
    }
}

/// Counts of refused frames, shared with the subscriber's callback.
#[derive(Default)]
pub struct Refusals {
    /// Frames whose tag did not match (or that were not frames).
    pub not_authentic: AtomicU64,
    /// Frames of another schema version.
    pub schema: AtomicU64,
    /// Authentic frames that did not decode.
    pub malformed: AtomicU64,
    /// Frames the inbox was too full to take.
    pub overflowed: AtomicU64,
    /// The first refusal of each sort, for the log and the report.
    pub first: Mutex<Vec<String>>,
}

impl Refusals {
    /// Frames refused so far.
    pub fn rejected(&self) -> u64 {
        self.not_authentic.load(Ordering::Relaxed)
            + self.schema.load(Ordering::Relaxed)
            + self.malformed.load(Ordering::Relaxed)
    }

    fn count(&self, key_expr: &str, why: Rejection) {
        let counter = match why {
            Rejection::NotAFrame | Rejection::Tag => &self.not_authentic,
            Rejection::Schema(_) => &self.schema,
            Rejection::Malformed(_) => &self.malformed,
        };
        if counter.fetch_add(1, Ordering::Relaxed) == 0 {
            let line = format!("refused a frame on `{key_expr}`: {why}");
            // Logged once per sort; the rest are counted.
            eprintln!("warning: zenoh link {line}");
            self.first
                .lock()
                .unwrap_or_else(|p| p.into_inner())
                .push(line);
        }
    }
}

/// The tick's side of the inbox; the subscriber lives as long as it does.
pub struct Inbox {
    queue: Arc<ArrayQueue<Payload>>,
    /// An authentic frame has arrived.
    arrived: Arc<AtomicBool>,
    /// What the callback refused.
    pub refusals: Arc<Refusals>,
    _subscriber: zenoh::pubsub::Subscriber<()>,
}

impl Inbox {
    /// An inbox for what arrives on `key_expr` in `session`, checked with
    /// `codec`.
    pub fn new(session: &zenoh::Session, key_expr: String, codec: Codec) -> Result<Self, String> {
        let queue = Arc::new(ArrayQueue::<Payload>::new(QUEUE));
        let refusals = Arc::new(Refusals::default());
        let arrived = Arc::new(AtomicBool::new(false));
        let (q, r, k, a) = (
            queue.clone(),
            refusals.clone(),
            key_expr.clone(),
            arrived.clone(),
        );
        let subscriber = session
            .declare_subscriber(key_expr.clone())
            .callback(move |sample| {
                let bytes = sample.payload().to_bytes();
                match codec.open(&k, &bytes) {
                    Ok(payload) => {
                        a.store(true, Ordering::Release);
                        if q.push(payload).is_err() {
                            r.overflowed.fetch_add(1, Ordering::Relaxed);
                        }
                    }
                    Err(why) => r.count(&k, why),
                }
            })
            .wait()
            .map_err(|e| format!("zenoh could not declare the subscriber on `{key_expr}`: {e}"))?;
        Ok(Inbox {
            queue,
            arrived,
            refusals,
            _subscriber: subscriber,
        })
    }

    /// True once an authentic frame has arrived.
    pub fn arrived(&self) -> bool {
        self.arrived.load(Ordering::Acquire)
    }

    /// The next frame that arrived, if any (no allocation, no lock).
    pub fn pop(&self) -> Option<Payload> {
        self.queue.pop()
    }
}
