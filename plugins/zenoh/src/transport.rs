//! The Zenoh side of one link end, off the tick path: the session, an
//! outbox whose I/O thread seals the tick's frames with the session key
//! and publishes them when the emulated delay has passed, and an inbox
//! that the subscriber's callback (on Zenoh's threads) fills with frames
//! it has authenticated and decoded. Both run the session handshake
//! ([`crate::handshake`]). The tick only pushes to and pops from bounded
//! lock-free queues.

use crate::config::{Endpoints, Mode};
use crate::handshake::{Handshake, HelloOutcome, HELLO_PERIOD, NONCE};
use crate::wire::{kind_of, Kind, Payload, Rejection, SessionCodec, Unsealed};
use crossbeam_queue::ArrayQueue;
use std::collections::BinaryHeap;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex, OnceLock};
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
    frame: Unsealed,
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
    /// An outbox publishing on `key_expr` in `session`, sealing with the
    /// session of `handshake` and sending its hellos.
    pub fn new(
        session: &zenoh::Session,
        key_expr: String,
        handshake: Arc<Handshake>,
    ) -> Result<Self, String> {
        let publisher = session
            .declare_publisher(key_expr.clone())
            .wait()
            .map_err(|e| format!("zenoh could not declare the publisher on `{key_expr}`: {e}"))?;
        let queue = Arc::new(ArrayQueue::<Outgoing>::new(QUEUE));
        let stop = Arc::new(AtomicBool::new(false));
        let (q, s, hs) = (queue.clone(), stop.clone(), handshake);
        let thread = std::thread::Builder::new()
            .name(format!("mmt-zenoh-out {key_expr}"))
            .spawn(move || {
                let mut waiting = BinaryHeap::<Outgoing>::with_capacity(QUEUE);
                let opened = Instant::now();
                let mut next_hello = opened;
                let mut hello_seq = 0;
                // A hello echoing the peer has gone out since the session
                // was made: the peer can open what follows.
                let mut announced = false;
                let mut codec: Option<SessionCodec> = None;
                let mut counter = 0u64;
                // A put fails only when the session is closing.
                let put = |bytes: &[u8]| {
                    let _ = publisher.put(bytes.to_vec()).wait();
                };
                loop {
                    while let Some(o) = q.pop() {
                        waiting.push(o);
                    }
                    let now = Instant::now();
                    if codec.is_none() {
                        codec = hs.session().map(|key| SessionCodec::new(key, &key_expr));
                    }
                    let session = codec.as_ref();
                    let reply = hs.take_reply();
                    let repeat = !hs.confirmed() && now >= next_hello;
                    if reply || repeat || (session.is_some() && !announced) {
                        hello_seq += 1;
                        let (mine, echo) = hs.hello();
                        let sent = (now - opened).as_secs_f64();
                        let hello = Unsealed::hello(hello_seq, sent, &mine, &echo);
                        put(hs.long_term().seal(&key_expr, hello).as_bytes());
                        next_hello = now + HELLO_PERIOD;
                        announced |= session.is_some() && echo != [0; NONCE];
                    }
                    while waiting.peek().is_some_and(|o| o.due <= now) {
                        let o = waiting.pop().expect("peeked");
                        match session {
                            Some(codec) => {
                                counter += 1;
                                put(codec.seal(o.frame, counter).as_bytes())
                            }
                            None => {
                                hs.unsent.fetch_add(1, Ordering::Relaxed);
                            }
                        }
                    }
                    let stopping = s.load(Ordering::Acquire);
                    if stopping && waiting.is_empty() && q.is_empty() {
                        return;
                    }
                    let mut wake = now + Duration::from_millis(5);
                    if let Some(o) = waiting.peek() {
                        wake = wake.min(o.due);
                    }
                    if !hs.confirmed() {
                        wake = wake.min(next_hello);
                    }
                    std::thread::park_timeout(wake.saturating_duration_since(Instant::now()));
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
    pub fn push(&mut self, due: Instant, frame: Unsealed) {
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
    /// Replays: authentic hellos of an earlier session, and session
    /// frames whose counter is not above the last one's.
    pub replayed: AtomicU64,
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
            + self.replayed.load(Ordering::Relaxed)
            + self.malformed.load(Ordering::Relaxed)
    }

    fn count(&self, key_expr: &str, why: Rejection) {
        let counter = match why {
            Rejection::NotAFrame | Rejection::Tag | Rejection::BeforeSession => &self.not_authentic,
            Rejection::Schema(_) => &self.schema,
            Rejection::EarlierSession | Rejection::Replayed => &self.replayed,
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
    /// An inbox for what arrives on `key_expr` in `session`: hellos go to
    /// `handshake`, every other frame is checked with its session key.
    pub fn new(
        session: &zenoh::Session,
        key_expr: String,
        handshake: Arc<Handshake>,
    ) -> Result<Self, String> {
        let queue = Arc::new(ArrayQueue::<Payload>::new(QUEUE));
        let refusals = Arc::new(Refusals::default());
        let arrived = Arc::new(AtomicBool::new(false));
        let (q, r, k, a) = (
            queue.clone(),
            refusals.clone(),
            key_expr.clone(),
            arrived.clone(),
        );
        let opener = OnceLock::<SessionCodec>::new();
        let last = AtomicU64::new(0);
        let subscriber = session
            .declare_subscriber(key_expr.clone())
            .callback(move |sample| {
                let bytes = sample.payload().to_bytes();
                let kind = match kind_of(&bytes) {
                    Ok(kind) => kind,
                    Err(why) => return r.count(&k, why),
                };
                if kind == Kind::Hello as u8 {
                    match handshake.long_term().open(&k, &bytes) {
                        Ok(Payload::Hello(nonce, echo)) => {
                            if handshake.on_hello(nonce, echo) == HelloOutcome::EarlierSession {
                                r.count(&k, Rejection::EarlierSession);
                            }
                        }
                        Ok(_) => r.count(&k, Rejection::Malformed("a hello that is not one")),
                        Err(why) => r.count(&k, why),
                    }
                    return;
                }
                let Some(key) = handshake.session() else {
                    return r.count(&k, Rejection::BeforeSession);
                };
                let codec = opener.get_or_init(|| SessionCodec::new(key, &k));
                match codec.open(&bytes) {
                    Ok((Payload::Hello(..), _)) => {
                        r.count(&k, Rejection::Malformed("a hello under the session key"))
                    }
                    // One publisher per direction: counters go out rising.
                    // Zenoh calls this from one task per connection, so
                    // two copies of a frame can race here; the atomic max
                    // lets exactly one through.
                    Ok((_, counter)) if last.fetch_max(counter, Ordering::AcqRel) >= counter => {
                        r.count(&k, Rejection::Replayed)
                    }
                    Ok((payload, _)) => {
                        handshake.confirm();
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
