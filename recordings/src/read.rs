//! Reading a recording: channels, metadata, messages, and what was lost if the file is incomplete.
//!
//! The reader scans the data section linearly (it never needs the summary), so a file whose recorder was
//! killed — complete chunks, no summary, no footer — is read up to its last complete chunk and reported as
//! truncated. Commands refuse a truncated file unless given `--allow-truncated`.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::{anyhow, bail, Context, Result};
use hmc_messages::scenario::Scenario;
use hmc_messages::PlantState;
use mcap::read::{ChunkFlattener, Options};
use mcap::records::Record;
use serde::Deserialize;

/// Metadata record names written by the recorder.
pub mod meta {
    /// Metadata record `scenario`: keys `toml` (the scenario in force, every key), `source` (`sim-server`
    /// when it came from `sim/control get_scenario`, `args` when from the recorder's own arguments).
    pub const SCENARIO: &str = "scenario";
    /// Metadata record `run`: keys `run_id`, `prefix`, `seed`, `version`, `pacing`, `started_unix_ns`.
    pub const RUN: &str = "run";
    /// Metadata record `gaps`, written at the end: one key per topic with `received=K lost=N gaps=G repeated=R restarts=S`.
    pub const GAPS: &str = "gaps";
}

/// One channel of a recording.
#[derive(Debug, Clone)]
pub struct ChannelInfo {
    /// Channel id in the file.
    pub id: u16,
    /// Full Zenoh key expression, e.g. `hmc/reference/plant/state`.
    pub topic: String,
    /// Message encoding (`json`).
    pub message_encoding: String,
    /// Schema name (payload type, e.g. `PlantState`), if the channel has a schema.
    pub schema_name: Option<String>,
    /// Schema encoding (`jsonschema`).
    pub schema_encoding: Option<String>,
}

/// One recorded message.
#[derive(Debug, Clone)]
pub struct RecordedMessage {
    /// Channel id.
    pub channel: u16,
    /// Per-channel MCAP sequence number written by the recorder.
    pub sequence: u32,
    /// Receive time at the recorder, ns since the UNIX epoch.
    pub log_time: u64,
    /// Simulation time of the payload in ns (`sim_time`), else the receive time.
    pub publish_time: u64,
    /// The payload, as it crossed Zenoh (JSON bytes).
    pub data: Vec<u8>,
}

/// The publisher's header fields every payload carries (`seq`, and `step` / `sim_time` where present).
#[derive(Debug, Clone, Copy, Default, Deserialize)]
pub struct PayloadHeader {
    /// Per-publisher, per-topic sequence number.
    pub seq: Option<u64>,
    /// Exchange index k.
    pub step: Option<u64>,
    /// Simulation time [s].
    pub sim_time: Option<f64>,
}

impl PayloadHeader {
    /// Parse the header fields of a JSON payload (unknown fields are skipped); `None` if not a JSON object.
    pub fn parse(data: &[u8]) -> Option<Self> {
        serde_json::from_slice(data).ok()
    }
}

/// A recording opened for reading. The file's bytes are held in memory (compressed); messages are
/// decompressed on each pass.
pub struct Recording {
    /// File path.
    pub path: PathBuf,
    bytes: Vec<u8>,
    /// Channels by id.
    pub channels: BTreeMap<u16, ChannelInfo>,
    /// Metadata records by name.
    pub metadata: BTreeMap<String, BTreeMap<String, String>>,
    /// Messages per channel id.
    pub counts: BTreeMap<u16, u64>,
    /// First and last log time over all messages [ns since the epoch].
    pub log_time_range: Option<(u64, u64)>,
    /// True when the footer was read: the recorder closed the file properly.
    pub complete: bool,
    /// Why reading stopped before the footer, for an incomplete file.
    pub truncation: Option<String>,
}

impl Recording {
    /// Open and scan a recording. Fails with a clear message for a missing, empty or non-MCAP file and for
    /// a file truncated before its first message; a file truncated later opens with `complete == false`.
    pub fn open(path: &Path) -> Result<Self> {
        let bytes = std::fs::read(path).with_context(|| format!("cannot read recording {}", path.display()))?;
        if bytes.len() < mcap::MAGIC.len() || &bytes[..mcap::MAGIC.len()] != mcap::MAGIC {
            bail!(
                "{} is not an MCAP file (it does not start with the MCAP magic bytes; {} bytes)",
                path.display(),
                bytes.len()
            );
        }
        let mut rec = Recording {
            path: path.to_path_buf(),
            bytes,
            channels: BTreeMap::new(),
            metadata: BTreeMap::new(),
            counts: BTreeMap::new(),
            log_time_range: None,
            complete: false,
            truncation: None,
        };
        let mut schemas: BTreeMap<u16, (String, String)> = BTreeMap::new();
        let mut channels = BTreeMap::new();
        let mut metadata = BTreeMap::new();
        let mut counts = BTreeMap::new();
        let mut range: Option<(u64, u64)> = None;
        let mut complete = false;
        let mut truncation = None;
        let reader = ChunkFlattener::new_with_options(&rec.bytes, Options::IgnoreEndMagic.into())
            .map_err(|e| anyhow!("{}: cannot read MCAP: {e}", path.display()))?;
        for r in reader {
            match r {
                Ok(Record::Schema { header, .. }) => {
                    schemas.insert(header.id, (header.name, header.encoding));
                }
                Ok(Record::Channel(c)) => {
                    let (schema_name, schema_encoding) = match schemas.get(&c.schema_id) {
                        Some((n, e)) => (Some(n.clone()), Some(e.clone())),
                        None => (None, None),
                    };
                    channels.insert(
                        c.id,
                        ChannelInfo { id: c.id, topic: c.topic, message_encoding: c.message_encoding, schema_name, schema_encoding },
                    );
                }
                Ok(Record::Message { header, .. }) => {
                    *counts.entry(header.channel_id).or_insert(0u64) += 1;
                    range = Some(match range {
                        None => (header.log_time, header.log_time),
                        Some((a, b)) => (a.min(header.log_time), b.max(header.log_time)),
                    });
                }
                Ok(Record::Metadata(m)) => {
                    metadata.insert(m.name, m.metadata);
                }
                Ok(Record::Footer(_)) => {
                    complete = true;
                    break;
                }
                Ok(_) => {}
                Err(e) => {
                    truncation = Some(e.to_string());
                    break;
                }
            }
        }
        if !complete && truncation.is_none() {
            truncation = Some("file ends before the MCAP footer".into());
        }
        if counts.is_empty() && !complete {
            bail!(
                "{} is truncated before its first message ({}): nothing to recover",
                path.display(),
                truncation.unwrap_or_default()
            );
        }
        rec.channels = channels;
        rec.metadata = metadata;
        rec.counts = counts;
        rec.log_time_range = range;
        rec.complete = complete;
        rec.truncation = truncation;
        Ok(rec)
    }

    /// Size of the file [bytes].
    pub fn file_len(&self) -> u64 {
        self.bytes.len() as u64
    }

    /// Error for an incomplete file unless `allow_truncated`.
    pub fn require_complete(&self, allow_truncated: bool) -> Result<()> {
        if self.complete || allow_truncated {
            if !self.complete {
                tracing::warn!(
                    "{} is truncated ({}); using the {} messages recovered",
                    self.path.display(),
                    self.truncation.as_deref().unwrap_or(""),
                    self.total_messages()
                );
            }
            return Ok(());
        }
        Err(anyhow!(
            "{} is truncated ({}; {} messages recovered up to there). The recorder did not close it — \
             killed? Pass --allow-truncated to use what was recovered.",
            self.path.display(),
            self.truncation.as_deref().unwrap_or("no footer"),
            self.total_messages()
        ))
    }

    /// Total number of messages.
    pub fn total_messages(&self) -> u64 {
        self.counts.values().sum()
    }

    /// Every message in file order. Reading stops silently at the truncation point (already reported by
    /// [`Recording::open`]).
    pub fn messages(&self) -> impl Iterator<Item = RecordedMessage> + '_ {
        let reader = ChunkFlattener::new_with_options(&self.bytes, Options::IgnoreEndMagic.into()).ok();
        reader.into_iter().flatten().map_while(|r| r.ok()).filter_map(|r| match r {
            Record::Message { header, data } => Some(RecordedMessage {
                channel: header.channel_id,
                sequence: header.sequence,
                log_time: header.log_time,
                publish_time: header.publish_time,
                data: data.into_owned(),
            }),
            _ => None,
        })
    }

    /// The run prefix of the recording (metadata `run.prefix`), else guessed from the `plant/state` topic.
    pub fn prefix(&self) -> Option<String> {
        if let Some(p) = self.metadata.get(meta::RUN).and_then(|m| m.get("prefix")) {
            return Some(p.clone());
        }
        self.channels
            .values()
            .find_map(|c| c.topic.strip_suffix("/plant/state").map(str::to_string))
    }

    /// Topic relative to the run prefix (`plant/state`), or the full topic if it is outside the prefix.
    pub fn relative_topic<'a>(&self, topic: &'a str) -> &'a str {
        match self.prefix() {
            Some(p) => topic.strip_prefix(p.as_str()).and_then(|r| r.strip_prefix('/')).unwrap_or(topic),
            None => topic,
        }
    }

    /// Id of the channel whose topic is `rel` under the run prefix.
    pub fn channel_id(&self, rel: &str) -> Option<u16> {
        let suffix = format!("/{rel}");
        let prefix = self.prefix();
        self.channels
            .values()
            .find(|c| match &prefix {
                Some(p) => c.topic == format!("{p}/{rel}"),
                None => c.topic.ends_with(&suffix),
            })
            .map(|c| c.id)
    }

    /// Payloads of topic `rel` (relative key), in file order.
    pub fn payloads(&self, rel: &str) -> Vec<RecordedMessage> {
        match self.channel_id(rel) {
            Some(id) => self.messages().filter(|m| m.channel == id).collect(),
            None => Vec::new(),
        }
    }

    /// Every recorded plant state, decoded and validated. A payload that does not decode is an error
    /// naming its position.
    pub fn plant_states(&self) -> Result<Vec<PlantState>> {
        let msgs = self.payloads("plant/state");
        if msgs.is_empty() {
            bail!("{} holds no plant/state messages", self.path.display());
        }
        msgs.iter()
            .enumerate()
            .map(|(i, m)| {
                hmc_messages::decode::<PlantState>(&m.data)
                    .map_err(|e| anyhow!("{}: plant/state message #{i} does not decode: {e}", self.path.display()))
            })
            .collect()
    }

    /// The scenario recorded in the metadata.
    pub fn scenario(&self) -> Result<Scenario> {
        let text = self
            .metadata
            .get(meta::SCENARIO)
            .and_then(|m| m.get("toml"))
            .ok_or_else(|| anyhow!("{} has no `scenario` metadata record (not written by hmc recorder?)", self.path.display()))?;
        Scenario::from_toml(text).map_err(|e| anyhow!("{}: the recorded scenario is invalid: {e}", self.path.display()))
    }

    /// A metadata value.
    pub fn meta(&self, record: &str, key: &str) -> Option<&str> {
        self.metadata.get(record).and_then(|m| m.get(key)).map(String::as_str)
    }
}
