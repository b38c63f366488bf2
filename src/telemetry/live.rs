//! The live view (`serpens run --live [ADDR]`, `docs/telemetry.md`): the Foxglove WebSocket
//! protocol (subprotocol `foxglove.websocket.v1`) served while a mission runs, with the topics
//! and schemas of the MCAP export ([`super::mcap::channels`], [`super::mcap::tick_messages`]),
//! so Foxglove or Lichtblick connected to `ws://ADDR` watches the run as it happens.
//!
//! It never holds up the control loop: the loop's [`LivePublisher`] only hands each tick record
//! to the publisher thread through a bounded channel (`try_send`: a full channel drops the
//! tick); the publisher thread encodes the messages once and offers each client its tick
//! through the client's own bounded queue, dropped when full. A client that stops reading
//! blocks only its own thread. Each client's thread reads `subscribe`/`unsubscribe` with a
//! short read timeout and writes the messages of its subscriptions as binary frames:
//! opcode `0x01`, subscription id (u32 LE), timestamp (u64 LE, ns of mission time), the JSON
//! payload.

use std::collections::BTreeMap;
use std::net::{SocketAddr, TcpListener, TcpStream};
use std::sync::mpsc::{sync_channel, Receiver, SyncSender, TrySendError};
use std::sync::{Arc, Mutex};
use std::thread;
use std::time::Duration;

use serde_json::{json, Value};
use thiserror::Error;
use tungstenite::handshake::server::{ErrorResponse, Request, Response};
use tungstenite::{Message, WebSocket};

use super::foxglove::nanos;
use super::mcap::{channels, schema_name, start_messages, tick_messages};
use super::observer::TickObserver;
use super::record::{Header, Summary, TickRecord};

/// The WebSocket subprotocol of the Foxglove protocol.
pub const SUBPROTOCOL: &str = "foxglove.websocket.v1";
/// The default address of `serpens run --live`.
pub const DEFAULT_ADDR: &str = "127.0.0.1:8765";
/// Ticks the loop may hand over before the publisher thread takes them (more are dropped).
const LOOP_QUEUE_TICKS: usize = 16;
/// Ticks queued for one client before its newer ticks are dropped.
const CLIENT_QUEUE_TICKS: usize = 64;
/// How long a client's thread waits for a request before it writes what is queued.
const READ_POLL: Duration = Duration::from_millis(10);
/// A client whose socket takes no bytes for this long is dropped.
const WRITE_TIMEOUT: Duration = Duration::from_secs(5);

/// The live view could not start.
#[derive(Debug, Error)]
pub enum LiveError {
    #[error("--live {addr}: {source}")]
    Bind {
        addr: String,
        source: std::io::Error,
    },
}

/// One message of a tick, encoded once for every client.
struct Encoded {
    channel_id: u32,
    time_ns: u64,
    payload: Vec<u8>,
}

/// What the clients share: the advertised channels and the start messages, set from the run's
/// header; the clients' queues.
#[derive(Default)]
struct Shared {
    /// `advertise` as sent, once the header is known.
    advertise: Option<String>,
    /// Topic → channel id.
    channel_ids: BTreeMap<&'static str, u32>,
    /// The messages of the start (walls), sent to a client when it subscribes.
    start: Vec<Arc<Encoded>>,
    clients: Vec<SyncSender<Arc<Vec<Arc<Encoded>>>>>,
}

/// What the loop hands the publisher thread.
enum Feed {
    Header(Box<Header>),
    Tick(Box<TickRecord>),
}

/// The loop's end of the live view: a [`TickObserver`] that hands each tick record over
/// without waiting.
pub struct LivePublisher {
    addr: SocketAddr,
    shared: Arc<Mutex<Shared>>,
    feed: SyncSender<Feed>,
    /// Ticks handed over, and ticks dropped because the publisher thread was behind.
    pub sent: u64,
    pub dropped: u64,
}

impl LivePublisher {
    /// Binds `addr` (e.g. [`DEFAULT_ADDR`]; port 0: any free port) and starts the acceptor and
    /// the publisher threads.
    pub fn bind(addr: &str) -> Result<LivePublisher, LiveError> {
        let bind_error = |source| LiveError::Bind {
            addr: addr.to_string(),
            source,
        };
        let listener = TcpListener::bind(addr).map_err(bind_error)?;
        let local = listener.local_addr().map_err(bind_error)?;
        let shared = Arc::new(Mutex::new(Shared::default()));
        let s = shared.clone();
        thread::spawn(move || accept_loop(listener, s));
        let (feed, rx) = sync_channel::<Feed>(LOOP_QUEUE_TICKS);
        let s = shared.clone();
        thread::spawn(move || publish_loop(rx, s));
        Ok(LivePublisher {
            addr: local,
            shared,
            feed,
            sent: 0,
            dropped: 0,
        })
    }

    /// The address it listens on.
    pub fn addr(&self) -> SocketAddr {
        self.addr
    }

    /// Clients connected now (a client that went away leaves at the next tick).
    pub fn clients(&self) -> usize {
        self.shared.lock().map_or(0, |s| s.clients.len())
    }

    fn hand_over(&mut self, f: Feed) {
        match self.feed.try_send(f) {
            Ok(()) => self.sent += 1,
            Err(TrySendError::Full(_)) | Err(TrySendError::Disconnected(_)) => self.dropped += 1,
        }
    }
}

impl TickObserver for LivePublisher {
    fn header(&mut self, header: &Header) {
        self.hand_over(Feed::Header(Box::new(header.clone())));
    }

    fn tick(&mut self, tick: &TickRecord) {
        self.hand_over(Feed::Tick(Box::new(tick.clone())));
    }

    fn summary(&mut self, _summary: &Summary) {}
}

/// The `advertise` of the run's channels, ids from 1 in the export's order.
fn advertise(h: &Header, has_truth: bool) -> (String, BTreeMap<&'static str, u32>) {
    let mut ids = BTreeMap::new();
    let list: Vec<Value> = channels(h, has_truth)
        .into_iter()
        .zip(1u32..)
        .map(|((topic, schema), id)| {
            ids.insert(topic, id);
            json!({
                "id": id,
                "topic": topic,
                "encoding": "json",
                "schemaName": schema_name(topic),
                "schema": schema.to_string(),
                "schemaEncoding": "jsonschema",
            })
        })
        .collect();
    (
        json!({ "op": "advertise", "channels": list }).to_string(),
        ids,
    )
}

fn encode(
    ids: &BTreeMap<&'static str, u32>,
    t_s: f64,
    msgs: Vec<(&str, Value)>,
) -> Vec<Arc<Encoded>> {
    msgs.into_iter()
        .filter_map(|(topic, v)| {
            Some(Arc::new(Encoded {
                channel_id: *ids.get(topic)?,
                time_ns: nanos(t_s),
                payload: serde_json::to_vec(&v).ok()?,
            }))
        })
        .collect()
}

/// The publisher thread: sets the channels from the header, then encodes each tick once and
/// offers it to every client (a full client queue drops it; a closed one removes the client).
fn publish_loop(rx: Receiver<Feed>, shared: Arc<Mutex<Shared>>) {
    let mut header: Option<(Header, bool)> = None;
    while let Ok(feed) = rx.recv() {
        match feed {
            Feed::Header(h) => {
                // Only a simulator reports its truth; the bus has none.
                let has_truth = h.backend != "dynamixel";
                let (adv, ids) = advertise(&h, has_truth);
                let start = encode(&ids, 0.0, start_messages(&h, 0.0));
                if let Ok(mut s) = shared.lock() {
                    s.advertise = Some(adv);
                    s.channel_ids = ids;
                    s.start = start;
                }
                header = Some((*h, has_truth));
            }
            Feed::Tick(t) => {
                let Some((h, has_truth)) = &header else {
                    continue;
                };
                let Ok(mut s) = shared.lock() else {
                    return;
                };
                let batch = Arc::new(encode(
                    &s.channel_ids,
                    t.t,
                    tick_messages(h, &t, *has_truth),
                ));
                s.clients.retain(|c| {
                    !matches!(
                        c.try_send(batch.clone()),
                        Err(TrySendError::Disconnected(_))
                    )
                });
            }
        }
    }
}

fn accept_loop(listener: TcpListener, shared: Arc<Mutex<Shared>>) {
    for stream in listener.incoming().flatten() {
        let s = shared.clone();
        thread::spawn(move || {
            if let Err(e) = serve_client(stream, s) {
                tracing::debug!("live view client: {e}");
            }
        });
    }
}

/// Accepts the handshake only with the Foxglove subprotocol, and answers with it.
fn handshake(stream: TcpStream) -> Result<WebSocket<TcpStream>, String> {
    let callback = |req: &Request, mut resp: Response| -> Result<Response, ErrorResponse> {
        let offered = req
            .headers()
            .get_all("Sec-WebSocket-Protocol")
            .iter()
            .filter_map(|v| v.to_str().ok())
            .any(|v| v.split(',').any(|p| p.trim() == SUBPROTOCOL));
        if !offered {
            let mut e = ErrorResponse::new(Some(format!("subprotocol {SUBPROTOCOL} required")));
            *e.status_mut() = tungstenite::http::StatusCode::BAD_REQUEST;
            return Err(e);
        }
        resp.headers_mut().insert(
            "Sec-WebSocket-Protocol",
            tungstenite::http::HeaderValue::from_static(SUBPROTOCOL),
        );
        Ok(resp)
    };
    tungstenite::accept_hdr(stream, callback).map_err(|e| e.to_string())
}

fn server_info() -> String {
    json!({
        "op": "serverInfo",
        "name": "serpens",
        "capabilities": [],
        "supportedEncodings": [],
        "metadata": {},
        "sessionId": format!("{}", std::process::id()),
    })
    .to_string()
}

/// One binary message frame of the protocol.
fn frame(subscription: u32, m: &Encoded) -> Vec<u8> {
    let mut b = Vec::with_capacity(13 + m.payload.len());
    b.push(1);
    b.extend_from_slice(&subscription.to_le_bytes());
    b.extend_from_slice(&m.time_ns.to_le_bytes());
    b.extend_from_slice(&m.payload);
    b
}

fn is_timeout(e: &tungstenite::Error) -> bool {
    matches!(e, tungstenite::Error::Io(io) if matches!(io.kind(), std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut))
}

/// One client: handshake, `serverInfo`, `advertise` (once the run's header is known), then
/// requests and the frames of its subscriptions until it goes away.
fn serve_client(stream: TcpStream, shared: Arc<Mutex<Shared>>) -> Result<(), String> {
    stream
        .set_write_timeout(Some(WRITE_TIMEOUT))
        .map_err(|e| e.to_string())?;
    let mut ws = handshake(stream)?;
    ws.get_ref()
        .set_read_timeout(Some(READ_POLL))
        .map_err(|e| e.to_string())?;
    ws.send(Message::text(server_info()))
        .map_err(|e| e.to_string())?;
    let (tx, rx) = sync_channel(CLIENT_QUEUE_TICKS);
    let mut advertised = false;
    // Subscription id → channel id.
    let mut subs: BTreeMap<u32, u32> = BTreeMap::new();
    loop {
        if !advertised {
            let adv = shared.lock().ok().and_then(|s| s.advertise.clone());
            if let Some(a) = adv {
                ws.send(Message::text(a)).map_err(|e| e.to_string())?;
                if let Ok(mut s) = shared.lock() {
                    s.clients.push(tx.clone());
                }
                advertised = true;
            }
        }
        match ws.read() {
            Ok(Message::Text(t)) => {
                let start = shared.lock().map(|s| s.start.clone()).unwrap_or_default();
                for (sub, m) in request(&t, &mut subs, &start) {
                    ws.send(Message::binary(frame(sub, &m)))
                        .map_err(|e| e.to_string())?;
                }
            }
            Ok(Message::Close(_)) => return Ok(()),
            Ok(_) => {}
            Err(e) if is_timeout(&e) => {}
            Err(e) => return Err(e.to_string()),
        }
        while let Ok(batch) = rx.try_recv() {
            let batch: Arc<Vec<Arc<Encoded>>> = batch;
            for m in batch.iter() {
                for (&sub, _) in subs.iter().filter(|(_, &c)| c == m.channel_id) {
                    ws.write(Message::binary(frame(sub, m)))
                        .map_err(|e| e.to_string())?;
                }
            }
            ws.flush().map_err(|e| e.to_string())?;
        }
    }
}

/// Applies a client request (`subscribe`, `unsubscribe`; others are ignored) and gives the
/// start messages owed to new subscriptions.
fn request(
    text: &str,
    subs: &mut BTreeMap<u32, u32>,
    start: &[Arc<Encoded>],
) -> Vec<(u32, Arc<Encoded>)> {
    let mut owed = Vec::new();
    let Ok(v) = serde_json::from_str::<Value>(text) else {
        return owed;
    };
    match v["op"].as_str() {
        Some("subscribe") => {
            for s in v["subscriptions"].as_array().into_iter().flatten() {
                let (Some(id), Some(ch)) = (s["id"].as_u64(), s["channelId"].as_u64()) else {
                    continue;
                };
                let (Ok(id), Ok(ch)) = (u32::try_from(id), u32::try_from(ch)) else {
                    continue;
                };
                subs.insert(id, ch);
                owed.extend(
                    start
                        .iter()
                        .filter(|m| m.channel_id == ch)
                        .map(|m| (id, m.clone())),
                );
            }
        }
        Some("unsubscribe") => {
            for id in v["subscriptionIds"].as_array().into_iter().flatten() {
                if let Some(id) = id.as_u64().and_then(|i| u32::try_from(i).ok()) {
                    subs.remove(&id);
                }
            }
        }
        _ => {}
    }
    owed
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_message_frame_is_opcode_subscription_time_payload() {
        let m = Encoded {
            channel_id: 3,
            time_ns: 1_500_000_000,
            payload: b"{}".to_vec(),
        };
        let f = frame(7, &m);
        assert_eq!(f[0], 1);
        assert_eq!(u32::from_le_bytes(f[1..5].try_into().unwrap()), 7);
        assert_eq!(
            u64::from_le_bytes(f[5..13].try_into().unwrap()),
            1_500_000_000
        );
        assert_eq!(&f[13..], b"{}");
    }

    #[test]
    fn subscribe_and_unsubscribe_keep_the_map_of_subscriptions() {
        let mut subs = BTreeMap::new();
        let start = vec![Arc::new(Encoded {
            channel_id: 4,
            time_ns: 0,
            payload: vec![],
        })];
        let owed = request(
            r#"{"op":"subscribe","subscriptions":[{"id":1,"channelId":2},{"id":5,"channelId":4}]}"#,
            &mut subs,
            &start,
        );
        assert_eq!(subs, BTreeMap::from([(1, 2), (5, 4)]));
        assert_eq!(owed.len(), 1);
        assert_eq!(owed[0].0, 5);
        request(
            r#"{"op":"unsubscribe","subscriptionIds":[1]}"#,
            &mut subs,
            &start,
        );
        assert_eq!(subs, BTreeMap::from([(5, 4)]));
    }
}
