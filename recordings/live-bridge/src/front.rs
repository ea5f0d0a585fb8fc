//! The live view's front door: accepts both names of the Foxglove WebSocket subprotocol.
//!
//! The Foxglove SDK's server (0.30) negotiates only `foxglove.sdk.v1` (and `foxglove.sdk.v1.1`) and answers
//! any other offer with HTTP 400. The same protocol was published before as `foxglove.websocket.v1`, the name
//! the official `@foxglove/ws-protocol` client (npm 0.8), Lichtblick (≤ 1.21 at least) and other older
//! clients offer; message for message the two are the same protocol today (serverInfo, advertise with inline
//! schemas, subscribe, binary message data and time frames).
//!
//! So the bridge listens on the user's port itself and relays every connection to the SDK server on a
//! private loopback port. Only the opening HTTP exchange is looked at: when a client offers
//! `foxglove.websocket.v1` and none of the SDK's names, the request is passed on offering `foxglove.sdk.v1`
//! and the server's `101 Switching Protocols` is passed back naming `foxglove.websocket.v1` (RFC 6455
//! §4.1: the server must select one of the client's offers). The `Sec-WebSocket-Accept` key does not depend
//! on the subprotocol, so the handshake stays valid. After it, bytes are copied both ways untouched.

use anyhow::{anyhow, Context, Result};
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::{TcpListener, TcpStream};

/// The subprotocol name the SDK server negotiates.
pub const SDK_SUBPROTOCOL: &str = "foxglove.sdk.v1";
/// The schema-table variant the SDK also negotiates (offered by newer Foxglove apps).
pub const SDK_SUBPROTOCOL_V1_1: &str = "foxglove.sdk.v1.1";
/// The name of the same protocol in `@foxglove/ws-protocol` and Lichtblick.
pub const LEGACY_SUBPROTOCOL: &str = "foxglove.websocket.v1";
/// Both names the live view accepts, as a client offers them.
pub const ACCEPTED_SUBPROTOCOLS: [&str; 2] = [SDK_SUBPROTOCOL, LEGACY_SUBPROTOCOL];

/// Largest HTTP head (request or response) the front door reads before giving up on a connection \[bytes\].
pub const MAX_HEAD: usize = 16 * 1024;
/// How long a client may take to send its HTTP request \[s\].
pub const HEAD_TIMEOUT_S: u64 = 10;

/// The front door's task; stops (and releases the port) when dropped.
pub struct FrontDoor {
    /// The port the viewers connect to (127.0.0.1).
    pub port: u16,
    task: tokio::task::JoinHandle<()>,
}

impl Drop for FrontDoor {
    fn drop(&mut self) {
        self.task.abort();
    }
}

/// Listen on `127.0.0.1:port` (0: any free port) and relay every connection to the SDK server on
/// `127.0.0.1:backend`.
pub async fn open(port: u16, backend: u16) -> Result<FrontDoor> {
    let listener = TcpListener::bind(("127.0.0.1", port))
        .await
        .with_context(|| format!("cannot listen on 127.0.0.1:{port} for the live view (in use?)"))?;
    let port = listener.local_addr()?.port();
    let task = tokio::spawn(async move {
        loop {
            match listener.accept().await {
                Ok((client, addr)) => {
                    tokio::spawn(async move {
                        if let Err(e) = relay(client, backend).await {
                            tracing::debug!("live view connection from {addr}: {e:#}");
                        }
                    });
                }
                Err(e) => {
                    tracing::warn!("live view: accept failed: {e}");
                    tokio::time::sleep(std::time::Duration::from_millis(100)).await;
                }
            }
        }
    });
    Ok(FrontDoor { port, task })
}

async fn relay(mut client: TcpStream, backend: u16) -> Result<()> {
    let _ = client.set_nodelay(true);
    let timeout = std::time::Duration::from_secs(HEAD_TIMEOUT_S);
    let (head, rest) = tokio::time::timeout(timeout, read_head(&mut client))
        .await
        .map_err(|_| anyhow!("no HTTP request within {HEAD_TIMEOUT_S} s"))??;
    let (head, renamed) = offer_sdk_name(&head);
    let mut server = TcpStream::connect(("127.0.0.1", backend)).await.context("connect to the SDK server")?;
    let _ = server.set_nodelay(true);
    server.write_all(&head).await?;
    server.write_all(&rest).await?;
    let (reply, rest) = tokio::time::timeout(timeout, read_head(&mut server))
        .await
        .map_err(|_| anyhow!("no HTTP reply from the SDK server within {HEAD_TIMEOUT_S} s"))??;
    let reply = if renamed { select_legacy_name(&reply) } else { reply };
    client.write_all(&reply).await?;
    client.write_all(&rest).await?;
    tokio::io::copy_bidirectional(&mut client, &mut server).await?;
    Ok(())
}

/// Read up to the end of an HTTP head (`\r\n\r\n`); returns (head, bytes read after it).
async fn read_head(stream: &mut TcpStream) -> Result<(Vec<u8>, Vec<u8>)> {
    let mut buf = Vec::with_capacity(1024);
    let mut chunk = [0u8; 2048];
    loop {
        if let Some(end) = buf.windows(4).position(|w| w == b"\r\n\r\n") {
            let rest = buf.split_off(end + 4);
            return Ok((buf, rest));
        }
        if buf.len() > MAX_HEAD {
            return Err(anyhow!("HTTP head longer than {MAX_HEAD} bytes"));
        }
        let n = stream.read(&mut chunk).await?;
        if n == 0 {
            return Err(anyhow!("connection closed during the HTTP head"));
        }
        buf.extend_from_slice(&chunk[..n]);
    }
}

/// Split an HTTP head into lines (without `\r\n`); `None` when it is not ASCII-compatible text.
fn lines(head: &[u8]) -> Option<Vec<&str>> {
    let text = std::str::from_utf8(head).ok()?;
    Some(text.trim_end_matches("\r\n").split("\r\n").collect())
}

fn join(lines: &[String]) -> Vec<u8> {
    let mut out = lines.join("\r\n");
    out.push_str("\r\n\r\n");
    out.into_bytes()
}

fn header_value<'a>(line: &'a str, name: &str) -> Option<&'a str> {
    let (k, v) = line.split_once(':')?;
    k.trim().eq_ignore_ascii_case(name).then_some(v.trim())
}

/// The request as the SDK server must see it: a client that offers `foxglove.websocket.v1` but none of the
/// SDK's names is passed on offering `foxglove.sdk.v1`. Returns the head and whether it was renamed.
pub fn offer_sdk_name(head: &[u8]) -> (Vec<u8>, bool) {
    let Some(ls) = lines(head) else { return (head.to_vec(), false) };
    let offered: Vec<String> = ls
        .iter()
        .filter_map(|l| header_value(l, "sec-websocket-protocol"))
        .flat_map(|v| v.split(','))
        .map(|t| t.trim().to_string())
        .collect();
    let has_sdk = offered.iter().any(|t| t == SDK_SUBPROTOCOL || t == SDK_SUBPROTOCOL_V1_1);
    if has_sdk || !offered.iter().any(|t| t == LEGACY_SUBPROTOCOL) {
        return (head.to_vec(), false);
    }
    let out: Vec<String> = ls
        .iter()
        .map(|l| match header_value(l, "sec-websocket-protocol") {
            Some(v) => {
                let tokens: Vec<&str> = v
                    .split(',')
                    .map(str::trim)
                    .map(|t| if t == LEGACY_SUBPROTOCOL { SDK_SUBPROTOCOL } else { t })
                    .collect();
                format!("Sec-WebSocket-Protocol: {}", tokens.join(", "))
            }
            None => l.to_string(),
        })
        .collect();
    (join(&out), true)
}

/// The SDK server's reply as the legacy client must see it: `foxglove.sdk.v1` selected becomes
/// `foxglove.websocket.v1`.
pub fn select_legacy_name(head: &[u8]) -> Vec<u8> {
    let Some(ls) = lines(head) else { return head.to_vec() };
    let out: Vec<String> = ls
        .iter()
        .map(|l| match header_value(l, "sec-websocket-protocol") {
            Some(v) if v == SDK_SUBPROTOCOL => format!("Sec-WebSocket-Protocol: {LEGACY_SUBPROTOCOL}"),
            _ => l.to_string(),
        })
        .collect();
    join(&out)
}

#[cfg(test)]
mod tests {
    use super::*;

    const REQ: &str = "GET / HTTP/1.1\r\nHost: 127.0.0.1:8765\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n\
                       Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n";

    #[test]
    fn a_legacy_offer_is_passed_on_as_the_sdk_name_and_answered_with_the_legacy_name() {
        let req = format!("{REQ}sec-websocket-protocol: foxglove.websocket.v1\r\n\r\n");
        let (out, renamed) = offer_sdk_name(req.as_bytes());
        assert!(renamed);
        let out = String::from_utf8(out).unwrap();
        assert!(out.contains("Sec-WebSocket-Protocol: foxglove.sdk.v1\r\n"), "{out}");
        assert!(out.contains("Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\n") && out.ends_with("\r\n\r\n"), "{out}");
        let reply =
            "HTTP/1.1 101 Switching Protocols\r\nsec-websocket-protocol: foxglove.sdk.v1\r\nupgrade: websocket\r\n\r\n";
        let back = String::from_utf8(select_legacy_name(reply.as_bytes())).unwrap();
        assert!(
            back.contains("Sec-WebSocket-Protocol: foxglove.websocket.v1\r\n") && back.ends_with("\r\n\r\n"),
            "{back}"
        );
        assert!(back.starts_with("HTTP/1.1 101 Switching Protocols\r\n"));
    }

    #[test]
    fn an_sdk_offer_or_no_offer_is_passed_on_untouched() {
        for p in ["foxglove.sdk.v1", "foxglove.websocket.v1, foxglove.sdk.v1", "foxglove.sdk.v1.1"] {
            let req = format!("{REQ}Sec-WebSocket-Protocol: {p}\r\n\r\n");
            assert_eq!(offer_sdk_name(req.as_bytes()), (req.clone().into_bytes(), false), "{p}");
        }
        let req = format!("{REQ}\r\n");
        assert!(!offer_sdk_name(req.as_bytes()).1);
        let req = format!("{REQ}Sec-WebSocket-Protocol: something.else\r\n\r\n");
        assert!(!offer_sdk_name(req.as_bytes()).1, "an unknown offer is refused by the SDK, not here");
    }
}
