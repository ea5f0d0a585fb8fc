//! What a bridge counts — the stand-alone bridge's and the recorder's live view's alike — readable while it
//! runs.

use std::sync::atomic::{AtomicU64, Ordering};

/// Counters of a bridge, readable while it runs.
#[derive(Debug, Default)]
pub struct BridgeCounters {
    /// Samples received from Zenoh.
    pub received: AtomicU64,
    /// Samples dropped because the bridge's queue was full (the bridge fell behind).
    pub dropped: AtomicU64,
    /// Messages logged to the Foxglove channels (bus topics and scene).
    pub logged: AtomicU64,
    /// Plant states turned into a scene.
    pub scenes: AtomicU64,
    /// Plant states that did not decode (counted, not served as scene).
    pub rejected: AtomicU64,
}

/// A snapshot of [`BridgeCounters`].
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct BridgeSummary {
    /// Samples received from Zenoh.
    pub received: u64,
    /// Samples dropped (queue full).
    pub dropped: u64,
    /// Messages logged to Foxglove channels.
    pub logged: u64,
    /// Scenes built.
    pub scenes: u64,
    /// Plant states rejected.
    pub rejected: u64,
}

impl BridgeCounters {
    /// Snapshot.
    pub fn summary(&self) -> BridgeSummary {
        BridgeSummary {
            received: self.received.load(Ordering::Relaxed),
            dropped: self.dropped.load(Ordering::Relaxed),
            logged: self.logged.load(Ordering::Relaxed),
            scenes: self.scenes.load(Ordering::Relaxed),
            rejected: self.rejected.load(Ordering::Relaxed),
        }
    }
}
