//! The live view: a server of the Foxglove WebSocket protocol
//! (`foxglove.websocket.v1`) that streams the run's log messages as they
//! are written, so that Foxglove (Open connection → Foxglove WebSocket)
//! shows a real-time or hardware run while it goes.
//!
//! It hangs off the log writer, never the tick: the writer hands each
//! message to every client's bounded queue without waiting (a full queue
//! drops the message for that client, counted), and each client has a
//! thread of its own that answers its subscriptions and writes its frames,
//! with a write timeout so that a client that stops reading is dropped
//! rather than holding the run's end. Continuous topics are thinned to
//! [`LIVE_HZ`] of run time; events (detections, switches, the stop) and the
//! 3D view's own messages go out as written.

use std::collections::HashMap;
use std::io::ErrorKind;
use std::net::{SocketAddr, TcpListener, TcpStream};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc::{sync_channel, Receiver, SyncSender, TryRecvError, TrySendError};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::Duration;
use tungstenite::handshake::server::{ErrorResponse, Request, Response};
use tungstenite::{Message, WebSocket};

/// The subprotocol the server speaks.
pub const SUBPROTOCOL: &str = "foxglove.websocket.v1";
/// Rate of the continuous topics on the live view, Hz of run time.
pub const LIVE_HZ: f64 = 100.0;
/// Messages queued per client before its messages are dropped.
const CLIENT_QUEUE: usize = 2048;
/// How long a client may keep a frame unwritten before it is dropped.
const WRITE_TIMEOUT: Duration = Duration::from_secs(1);
/// How often a client's thread looks for its subscriptions and frames.
const POLL: Duration = Duration::from_millis(5);

/// One channel of the live view: a topic of the log.
#[derive(Clone, Debug)]
pub struct Channel {
    /// The log's channel id, also the live view's.
    pub id: u16,
    /// The topic.
    pub topic: String,
    /// The schema's name (`mmt.master`, `foxglove.SceneUpdate`).
    pub schema_name: String,
    /// The JSON Schema.
    pub schema: String,
    /// Whether it carries one message per tick, thinned to [`LIVE_HZ`].
    pub continuous: bool,
}

/// One message on its way to a client: channel, stamp (ns), JSON payload.
type Frame = (u16, u64, Arc<[u8]>);

/// A running live view.
pub struct LiveView {
    address: SocketAddr,
    clients: Arc<Mutex<Vec<SyncSender<Frame>>>>,
    stop: Arc<AtomicBool>,
    dropped: Arc<AtomicU64>,
    acceptor: Option<JoinHandle<Vec<JoinHandle<()>>>>,
    /// Per channel id: whether it is thinned, and the run time of its next message.
    next: HashMap<u16, (bool, f64)>,
}

impl LiveView {
    /// Listens on `address` (`host:port`; port 0 picks a free one) for
    /// clients of the `channels`.
    pub fn start(address: &str, name: &str, channels: &[Channel]) -> Result<Self, String> {
        let listener = TcpListener::bind(address)
            .map_err(|e| format!("cannot listen for Foxglove on {address}: {e}"))?;
        let local = listener.local_addr().map_err(|e| e.to_string())?;
        listener
            .set_nonblocking(true)
            .map_err(|e| format!("cannot listen for Foxglove on {address}: {e}"))?;
        let greeting = Arc::new(greeting(name, channels));
        let clients: Arc<Mutex<Vec<SyncSender<Frame>>>> = Arc::default();
        let stop = Arc::new(AtomicBool::new(false));
        let acceptor = {
            let (clients, stop) = (clients.clone(), stop.clone());
            std::thread::Builder::new()
                .name("foxglove-accept".into())
                .spawn(move || accept(listener, greeting, clients, stop))
                .map_err(|e| e.to_string())?
        };
        Ok(LiveView {
            address: local,
            clients,
            stop,
            dropped: Arc::default(),
            acceptor: Some(acceptor),
            next: channels
                .iter()
                .map(|c| (c.id, (c.continuous, 0.0)))
                .collect(),
        })
    }

    /// The address clients connect to.
    pub fn address(&self) -> SocketAddr {
        self.address
    }

    /// Offers one message of `channel` at run time `t` (s), stamped `stamp`
    /// ns, to every client; never waits.
    pub fn publish(&mut self, channel: u16, t: f64, stamp: u64, payload: &[u8]) {
        if let Some((true, next)) = self.next.get_mut(&channel) {
            if t + 1e-9 < *next {
                return;
            }
            *next = super::scene::next_frame(t, LIVE_HZ);
        }
        let Ok(mut clients) = self.clients.lock() else {
            return;
        };
        if clients.is_empty() {
            return;
        }
        let frame: Frame = (channel, stamp, Arc::from(payload));
        clients.retain(|c| match c.try_send(frame.clone()) {
            Ok(()) => true,
            Err(TrySendError::Full(_)) => {
                self.dropped.fetch_add(1, Ordering::Relaxed);
                true
            }
            Err(TrySendError::Disconnected(_)) => false,
        });
    }

    /// Messages dropped because a client fell behind.
    pub fn dropped(&self) -> u64 {
        self.dropped.load(Ordering::Relaxed)
    }

    /// Ends the view: every client's stream closes once its queue is
    /// written.
    pub fn finish(mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Ok(mut clients) = self.clients.lock() {
            clients.clear();
        }
        if let Some(threads) = self.acceptor.take().and_then(|a| a.join().ok()) {
            for t in threads {
                let _ = t.join();
            }
        }
    }
}

/// The server's first two messages to each client: who it is, and its
/// channels.
fn greeting(name: &str, channels: &[Channel]) -> [String; 2] {
    let info = serde_json::json!({
        "op": "serverInfo",
        "name": name,
        "capabilities": [],
        "metadata": {},
        "sessionId": std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_millis())
            .to_string(),
    });
    let advertise = serde_json::json!({
        "op": "advertise",
        "channels": channels.iter().map(|c| serde_json::json!({
            "id": c.id,
            "topic": c.topic,
            "encoding": "json",
            "schemaName": c.schema_name,
            "schema": c.schema,
            "schemaEncoding": "jsonschema",
        })).collect::<Vec<_>>(),
    });
    [info.to_string(), advertise.to_string()]
}

fn accept(
    listener: TcpListener,
    greeting: Arc<[String; 2]>,
    clients: Arc<Mutex<Vec<SyncSender<Frame>>>>,
    stop: Arc<AtomicBool>,
) -> Vec<JoinHandle<()>> {
    let mut threads = Vec::new();
    while !stop.load(Ordering::Relaxed) {
        match listener.accept() {
            Ok((stream, _)) => {
                let (tx, rx) = sync_channel(CLIENT_QUEUE);
                let greeting = greeting.clone();
                let spawned = std::thread::Builder::new()
                    .name("foxglove-client".into())
                    .spawn(move || serve(stream, &greeting, rx));
                if let Ok(t) = spawned {
                    if let Ok(mut c) = clients.lock() {
                        c.push(tx);
                    }
                    threads.push(t);
                }
            }
            Err(e) if e.kind() == ErrorKind::WouldBlock => std::thread::sleep(POLL * 4),
            Err(_) => std::thread::sleep(POLL * 4),
        }
    }
    threads
}

/// Accepts the handshake only for a client that speaks the protocol.
#[allow(clippy::result_large_err)]
fn handshake(request: &Request, mut response: Response) -> Result<Response, ErrorResponse> {
    let offered = request
        .headers()
        .get_all("Sec-WebSocket-Protocol")
        .iter()
        .filter_map(|v| v.to_str().ok())
        .flat_map(|v| v.split(','))
        .any(|p| p.trim() == SUBPROTOCOL);
    if !offered {
        let mut refusal = ErrorResponse::new(Some(format!(
            "this is a Foxglove WebSocket server: offer the subprotocol {SUBPROTOCOL}"
        )));
        *refusal.status_mut() = tungstenite::http::StatusCode::BAD_REQUEST;
        return Err(refusal);
    }
    response.headers_mut().insert(
        "Sec-WebSocket-Protocol",
        tungstenite::http::HeaderValue::from_static(SUBPROTOCOL),
    );
    Ok(response)
}

/// One client, until it leaves or the run ends.
fn serve(stream: TcpStream, greeting: &[String; 2], frames: Receiver<Frame>) {
    let _ = stream.set_nonblocking(false);
    let _ = stream.set_write_timeout(Some(WRITE_TIMEOUT));
    let Ok(mut ws) = tungstenite::accept_hdr(stream, handshake) else {
        return;
    };
    for text in greeting {
        if ws.send(Message::text(text.as_str())).is_err() {
            return;
        }
    }
    let _ = ws.get_mut().set_read_timeout(Some(POLL));
    // Channel id -> the client's subscription id.
    let mut subscriptions: HashMap<u16, u32> = HashMap::new();
    loop {
        match ws.read() {
            Ok(Message::Text(text)) => control(&text, &mut subscriptions),
            Ok(Message::Close(_)) => return,
            Ok(_) => {}
            Err(tungstenite::Error::Io(e))
                if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) => {}
            Err(_) => return,
        }
        loop {
            match frames.try_recv() {
                Ok((channel, stamp, payload)) => {
                    let Some(id) = subscriptions.get(&channel) else {
                        continue;
                    };
                    if ws
                        .write(Message::binary(message_data(*id, stamp, &payload)))
                        .is_err()
                    {
                        return;
                    }
                }
                Err(TryRecvError::Empty) => break,
                Err(TryRecvError::Disconnected) => {
                    let _ = ws.flush();
                    close(&mut ws);
                    return;
                }
            }
        }
        if ws.flush().is_err() {
            return;
        }
    }
}

/// Closes the stream and waits briefly for the client's answer.
fn close(ws: &mut WebSocket<TcpStream>) {
    if ws.close(None).is_err() {
        return;
    }
    for _ in 0..200 {
        match ws.read() {
            Err(tungstenite::Error::Io(e))
                if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) => {}
            Err(_) => return,
            Ok(_) => {}
        }
    }
}

/// A client's `subscribe` or `unsubscribe`.
fn control(text: &str, subscriptions: &mut HashMap<u16, u32>) {
    let Ok(v) = serde_json::from_str::<serde_json::Value>(text) else {
        return;
    };
    let as_u32 = |v: &serde_json::Value| v.as_u64().and_then(|n| u32::try_from(n).ok());
    match v["op"].as_str() {
        Some("subscribe") => {
            for s in v["subscriptions"].as_array().into_iter().flatten() {
                let channel = s["channelId"].as_u64().and_then(|n| u16::try_from(n).ok());
                if let (Some(id), Some(channel)) = (as_u32(&s["id"]), channel) {
                    subscriptions.insert(channel, id);
                }
            }
        }
        Some("unsubscribe") => {
            let gone: Vec<u32> = v["subscriptionIds"]
                .as_array()
                .into_iter()
                .flatten()
                .filter_map(as_u32)
                .collect();
            subscriptions.retain(|_, id| !gone.contains(id));
        }
        _ => {}
    }
}

/// A Message Data frame: opcode 1, subscription id, stamp, payload (little-endian).
fn message_data(subscription: u32, stamp: u64, payload: &[u8]) -> Vec<u8> {
    let mut frame = Vec::with_capacity(13 + payload.len());
    frame.push(1);
    frame.extend_from_slice(&subscription.to_le_bytes());
    frame.extend_from_slice(&stamp.to_le_bytes());
    frame.extend_from_slice(payload);
    frame
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_message_data_frame_is_opcode_subscription_stamp_payload() {
        let f = message_data(7, 1_500_000_000, b"{}");
        assert_eq!(f[0], 1);
        assert_eq!(u32::from_le_bytes(f[1..5].try_into().unwrap()), 7);
        assert_eq!(
            u64::from_le_bytes(f[5..13].try_into().unwrap()),
            1_500_000_000
        );
        assert_eq!(&f[13..], b"{}");
    }

    #[test]
    fn subscriptions_follow_the_clients_requests() {
        let mut s = HashMap::new();
        control(
            r#"{"op":"subscribe","subscriptions":[{"id":0,"channelId":3},{"id":1,"channelId":5}]}"#,
            &mut s,
        );
        assert_eq!(s.get(&3), Some(&0));
        assert_eq!(s.get(&5), Some(&1));
        control(r#"{"op":"unsubscribe","subscriptionIds":[0]}"#, &mut s);
        assert_eq!(s.get(&3), None);
        control("not json", &mut s);
        control(
            r#"{"op":"subscribe","subscriptions":[{"id":-1,"channelId":99999999}]}"#,
            &mut s,
        );
        assert_eq!(s.len(), 1);
    }
}
