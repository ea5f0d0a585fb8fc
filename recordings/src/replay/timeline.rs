//! What a replay publishes, and when: the recording's messages on one timeline (recorded receive times or
//! simulation times), filtered by topic and window. Plain MCAP reading, no network.

use std::collections::{BTreeSet, HashMap};

use anyhow::{bail, Result};

use super::ReplayArgs;
use crate::read::{PayloadHeader, Recording};

/// Which recorded time paces the replay.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Timeline {
    /// Recorder receive times: the run's original wall-clock timing.
    Log,
    /// Simulation times of the payloads (messages without one keep their place between them).
    Sim,
}

/// One message to publish: its time on the timeline \[s\], its topic (an index into the relative keys), its
/// payload.
pub(super) struct Item {
    pub(super) t: f64,
    pub(super) key: usize,
    pub(super) data: Vec<u8>,
}

/// Load the messages to replay: (items sorted by time, relative keys).
pub(super) fn load(rec: &Recording, args: &ReplayArgs) -> Result<(Vec<Item>, Vec<String>)> {
    let filter: BTreeSet<&str> =
        args.topics.iter().map(|s| s.trim().trim_matches('/')).filter(|s| !s.is_empty()).collect();
    let mut keys: Vec<String> = Vec::new();
    let mut key_index: HashMap<u16, Option<usize>> = HashMap::new();
    for (id, c) in &rec.channels {
        let rel = rec.relative_topic(&c.topic).to_string();
        let wanted = filter.is_empty() || filter.contains(rel.as_str());
        // The recorder's and the original nodes' presence is not replayed as if it were theirs: keep it, it
        // is data of the run, but only when asked for all topics.
        key_index.insert(
            *id,
            wanted.then(|| {
                keys.push(rel);
                keys.len() - 1
            }),
        );
    }
    if let Some(unknown) = filter.iter().find(|f| !keys.iter().any(|k| k == *f)) {
        let known: Vec<String> = rec.channels.values().map(|c| rec.relative_topic(&c.topic).to_string()).collect();
        bail!("topic `{unknown}` is not in {} (topics: {})", rec.path.display(), known.join(", "));
    }
    let mut items = Vec::new();
    let mut t0: Option<u64> = None;
    let mut last_sim: Option<f64> = None;
    let mut sim0: Option<f64> = None;
    for m in rec.messages() {
        let t = match args.timeline {
            Timeline::Log => {
                let base = *t0.get_or_insert(m.log_time);
                m.log_time.saturating_sub(base) as f64 * 1e-9
            }
            Timeline::Sim => {
                let h = PayloadHeader::parse(&m.data).unwrap_or_default();
                if let Some(s) = h.sim_time.filter(|s| s.is_finite()) {
                    // Status and clock messages carry the sim time as well; a state/loads step defines it.
                    last_sim = Some(last_sim.map_or(s, |l: f64| l.max(s)));
                }
                let s = last_sim.unwrap_or(0.0);
                s - *sim0.get_or_insert(s)
            }
        };
        if let Some(Some(k)) = key_index.get(&m.channel) {
            items.push(Item { t, key: *k, data: m.data });
        }
    }
    // Receive times of different topics may interleave by a few µs; a stable sort keeps per-topic order.
    items.sort_by(|a, b| a.t.total_cmp(&b.t));
    let lo = args.start.unwrap_or(f64::NEG_INFINITY);
    let hi = args.end.unwrap_or(f64::INFINITY);
    items.retain(|i| i.t >= lo && i.t <= hi);
    if items.is_empty() {
        bail!("nothing to replay from {} (check --topics / --start / --end)", rec.path.display());
    }
    Ok((items, keys))
}
