//! Which nodes are on the bus: sim-server's view of the other nodes' liveliness tokens (`alive/<node>`), for
//! the lockstep wait at the start, the node-loss policy and the status's `nodes_alive`; and, at the end, the
//! wait until they have left (sim-server routes their final messages).

use std::collections::BTreeSet;
use std::sync::{Arc, Mutex};
use std::time::Duration;

use anyhow::{anyhow, Result};
use hmc_messages::Topics;
use zenoh::sample::SampleKind;

use crate::NODE_NAME;

/// Period of the authoritative liveliness query that corrects the token set \[ms\].
pub const ALIVE_REFRESH_MS: u64 = 500;

/// At most this long sim-server stays on the bus after the run, waiting for the other nodes to leave \[ms\].
pub const HUB_LINGER_MAX_MS: u64 = 3000;

/// Poll period of that wait \[ms\].
const HUB_POLL_MS: u64 = 200;

/// The names of the nodes whose tokens are up, kept current by a liveliness subscriber (logging "node up",
/// "node gone") and corrected every [`ALIVE_REFRESH_MS`] by a liveliness query: two tokens of one name (a
/// node restarted before its old session was cleaned up) would otherwise make a Delete hide the new node.
pub struct Presence {
    alive: Arc<Mutex<BTreeSet<String>>>,
    _subscriber: zenoh::pubsub::Subscriber<()>,
    refresh: tokio::task::JoinHandle<()>,
}

impl Presence {
    /// Start following the tokens under `topics`.
    pub async fn track(session: &zenoh::Session, topics: &Topics) -> Result<Self> {
        let alive: Arc<Mutex<BTreeSet<String>>> = Arc::default();
        let subscriber = {
            let alive = alive.clone();
            let topics2 = topics.clone();
            session
                .liveliness()
                .declare_subscriber(topics.alive_all())
                .history(true)
                .callback(move |sample| {
                    let key = sample.key_expr().as_str();
                    let Some(name) = topics2.relative(key).and_then(|r| r.strip_prefix("alive/")) else { return };
                    if let Ok(mut a) = alive.lock() {
                        match sample.kind() {
                            SampleKind::Put => {
                                if a.insert(name.to_string()) {
                                    tracing::info!("node up: {name}");
                                }
                            }
                            SampleKind::Delete => {
                                if a.remove(name) && name != NODE_NAME {
                                    tracing::info!("node gone: {name}");
                                }
                            }
                        }
                    }
                })
                .await
                .map_err(|e| anyhow!("liveliness subscriber {}: {e}", topics.alive_all()))?
        };
        let refresh = {
            let alive = alive.clone();
            let session = session.clone();
            let topics = topics.clone();
            tokio::spawn(async move {
                let mut tick = tokio::time::interval(Duration::from_millis(ALIVE_REFRESH_MS));
                loop {
                    tick.tick().await;
                    let Ok(replies) =
                        session.liveliness().get(topics.alive_all()).timeout(Duration::from_millis(500)).await
                    else {
                        continue;
                    };
                    let mut now = BTreeSet::new();
                    while let Ok(r) = replies.recv_async().await {
                        if let Ok(sample) = r.result() {
                            if let Some(name) =
                                topics.relative(sample.key_expr().as_str()).and_then(|r| r.strip_prefix("alive/"))
                            {
                                now.insert(name.to_string());
                            }
                        }
                    }
                    if let Ok(mut a) = alive.lock() {
                        for n in now.difference(&a) {
                            tracing::info!("node up: {n}");
                        }
                        *a = now;
                    }
                }
            })
        };
        Ok(Self { alive, _subscriber: subscriber, refresh })
    }

    /// The set, shared with the stepping thread.
    pub fn alive(&self) -> Arc<Mutex<BTreeSet<String>>> {
        self.alive.clone()
    }
}

impl Drop for Presence {
    fn drop(&mut self) {
        self.refresh.abort();
    }
}

/// sim-server is the hub every other node routes through: once its own token is gone, the nodes leave
/// after sending their final status, and that status reaches the recorder only while this session still
/// routes. Stay on the bus until no other node's liveliness token is left, at most [`HUB_LINGER_MAX_MS`].
pub async fn wait_for_nodes_to_leave(session: &zenoh::Session, topics: &Topics) {
    let end = tokio::time::Instant::now() + Duration::from_millis(HUB_LINGER_MAX_MS);
    while tokio::time::Instant::now() < end {
        let Ok(replies) = session.liveliness().get(topics.alive("*")).timeout(Duration::from_millis(HUB_POLL_MS)).await
        else {
            return;
        };
        let mut others = 0;
        while let Ok(r) = replies.recv_async().await {
            others += usize::from(r.result().is_ok());
        }
        if others == 0 {
            return;
        }
        tokio::time::sleep(Duration::from_millis(HUB_POLL_MS / 4)).await;
    }
    tracing::debug!("nodes still on the bus {HUB_LINGER_MAX_MS} ms after the run ended; leaving");
}
