//! A minimal Foxglove WebSocket client (subprotocol `foxglove.sdk.v1`, or any other offer with
//! [`FoxgloveClient::connect_with`]), for tests and scripts: connect,
//! collect the advertised channels, subscribe, receive message data and time.
//!
//! Protocol (Foxglove ws-protocol v1): the server sends JSON text frames (`serverInfo`, `advertise`,
//! `unadvertise`, `status`, …) and binary frames: opcode `0x01` message data `[u32 subscription id LE]
//! [u64 log time ns LE][payload]`, opcode `0x02` time `[u64 ns LE]`. The client subscribes with
//! `{"op":"subscribe","subscriptions":[{"id":N,"channelId":C}]}`.

use std::collections::BTreeMap;
use std::time::Duration;

use anyhow::{anyhow, Context, Result};
use futures_util::{SinkExt, StreamExt};
use serde_json::{json, Value};
use tokio_tungstenite::tungstenite::client::IntoClientRequest;
use tokio_tungstenite::tungstenite::Message;

/// The WebSocket subprotocol the client asks for.
pub const SUBPROTOCOL: &str = "foxglove.sdk.v1";

/// A channel advertised by the server.
#[derive(Debug, Clone, PartialEq)]
pub struct AdvertisedChannel {
    /// Channel id.
    pub id: u64,
    /// Topic name.
    pub topic: String,
    /// Message encoding (`json`).
    pub encoding: String,
    /// Schema name (e.g. `PlantState`, `foxglove.SceneUpdate`).
    pub schema_name: String,
    /// Schema text.
    pub schema: String,
    /// Schema encoding (`jsonschema`).
    pub schema_encoding: String,
}

/// Something the server sent.
#[derive(Debug, Clone, PartialEq)]
pub enum ServerEvent {
    /// Message data of a subscription.
    Message {
        /// Subscription id chosen by the client.
        subscription: u32,
        /// Log time \[ns\] (the bridge: simulation time).
        log_time: u64,
        /// Payload (JSON text).
        payload: Vec<u8>,
    },
    /// Server time \[ns\] (the bridge: simulation time).
    Time(u64),
    /// A JSON control message (advertisements are also recorded in [`FoxgloveClient::channels`]).
    Json(Value),
}

type Ws = tokio_tungstenite::WebSocketStream<tokio_tungstenite::MaybeTlsStream<tokio::net::TcpStream>>;

/// A connected client.
pub struct FoxgloveClient {
    ws: Ws,
    /// Channels advertised so far, by id.
    pub channels: BTreeMap<u64, AdvertisedChannel>,
    /// The negotiated subprotocol.
    pub subprotocol: Option<String>,
}

impl FoxgloveClient {
    /// Connect to `ws://127.0.0.1:<port>` with subprotocol [`SUBPROTOCOL`].
    pub async fn connect(port: u16) -> Result<Self> {
        Self::connect_with(port, SUBPROTOCOL).await
    }

    /// Connect to `ws://127.0.0.1:<port>` offering `subprotocol` (e.g. `foxglove.websocket.v1`, the name
    /// `@foxglove/ws-protocol` and Lichtblick offer; a comma-separated list offers several).
    pub async fn connect_with(port: u16, subprotocol: &str) -> Result<Self> {
        let url = format!("ws://127.0.0.1:{port}");
        let mut req = url.as_str().into_client_request().with_context(|| format!("bad url {url}"))?;
        req.headers_mut().insert("Sec-WebSocket-Protocol", subprotocol.parse().map_err(|e| anyhow!("{e}"))?);
        let (ws, resp) =
            tokio_tungstenite::connect_async(req).await.with_context(|| format!("cannot connect to {url}"))?;
        let subprotocol =
            resp.headers().get("sec-websocket-protocol").and_then(|v| v.to_str().ok()).map(str::to_string);
        Ok(Self { ws, channels: BTreeMap::new(), subprotocol })
    }

    /// The next event, waiting at most `timeout`.
    pub async fn next_event(&mut self, timeout: Duration) -> Result<ServerEvent> {
        loop {
            let msg = tokio::time::timeout(timeout, self.ws.next())
                .await
                .map_err(|_| anyhow!("no message from the server within {timeout:?}"))?
                .ok_or_else(|| anyhow!("server closed the connection"))?
                .context("websocket error")?;
            match msg {
                Message::Text(t) => {
                    let v: Value = serde_json::from_str(t.as_str()).context("server sent invalid JSON")?;
                    if v["op"] == "advertise" {
                        for c in v["channels"].as_array().into_iter().flatten() {
                            let s = |k: &str| c[k].as_str().unwrap_or_default().to_string();
                            let Some(id) = c["id"].as_u64() else { continue };
                            self.channels.insert(
                                id,
                                AdvertisedChannel {
                                    id,
                                    topic: s("topic"),
                                    encoding: s("encoding"),
                                    schema_name: s("schemaName"),
                                    schema: s("schema"),
                                    schema_encoding: s("schemaEncoding"),
                                },
                            );
                        }
                    }
                    return Ok(ServerEvent::Json(v));
                }
                Message::Binary(b) => {
                    let b: &[u8] = b.as_ref();
                    match b.first() {
                        Some(1) if b.len() >= 13 => {
                            let subscription = u32::from_le_bytes([b[1], b[2], b[3], b[4]]);
                            let mut t = [0u8; 8];
                            t.copy_from_slice(&b[5..13]);
                            return Ok(ServerEvent::Message {
                                subscription,
                                log_time: u64::from_le_bytes(t),
                                payload: b[13..].to_vec(),
                            });
                        }
                        Some(2) if b.len() >= 9 => {
                            let mut t = [0u8; 8];
                            t.copy_from_slice(&b[1..9]);
                            return Ok(ServerEvent::Time(u64::from_le_bytes(t)));
                        }
                        _ => continue,
                    }
                }
                Message::Close(_) => return Err(anyhow!("server closed the connection")),
                _ => continue,
            }
        }
    }

    /// Read events until a channel named `topic` is advertised (within `timeout` overall).
    pub async fn wait_for_channel(&mut self, topic: &str, timeout: Duration) -> Result<AdvertisedChannel> {
        let deadline = tokio::time::Instant::now() + timeout;
        loop {
            if let Some(c) = self.channels.values().find(|c| c.topic == topic) {
                return Ok(c.clone());
            }
            let left = deadline.saturating_duration_since(tokio::time::Instant::now());
            if left.is_zero() {
                let seen: Vec<&str> = self.channels.values().map(|c| c.topic.as_str()).collect();
                return Err(anyhow!("channel {topic} not advertised within {timeout:?}; seen {seen:?}"));
            }
            self.next_event(left).await.with_context(|| format!("waiting for channel {topic}"))?;
        }
    }

    /// Subscribe to `channel_id` under subscription id `subscription`.
    pub async fn subscribe(&mut self, subscription: u32, channel_id: u64) -> Result<()> {
        let msg = json!({ "op": "subscribe", "subscriptions": [{ "id": subscription, "channelId": channel_id }] });
        self.ws.send(Message::Text(msg.to_string().into())).await.context("cannot send subscribe")
    }

    /// Close the connection.
    pub async fn close(mut self) {
        let _ = self.ws.close(None).await;
    }
}
