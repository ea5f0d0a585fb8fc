//! Reading a recording: channels, metadata, messages, and what was lost if the file is incomplete.
//!
//! The reader ([`crate::scan`]) streams the data section linearly (it never needs the summary) with every
//! allocation bounded, so a file whose recorder was killed — complete chunks, no summary, no footer — is
//! read up to its last complete chunk and reported as truncated, and a damaged file (a flipped byte, a
//! wrong size field) is read around its damaged chunks, each reported with its byte offset. Commands refuse
//! a truncated or damaged file unless given `--allow-truncated`.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::{anyhow, bail, Result};
use hmc_messages::scenario::Scenario;
use hmc_messages::PlantState;
use serde::Deserialize;

use crate::scan::{Entry, Scanner};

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

pub use crate::scan::RecordedMessage;

/// The publisher's header fields every payload carries (`seq`, and `step` / `sim_time` where present).
#[derive(Debug, Clone, Copy, Default, Deserialize)]
pub struct PayloadHeader {
    /// Per-publisher, per-topic sequence number.
    pub seq: Option<u64>,
    /// Exchange index k.
    pub step: Option<u64>,
    /// Simulation time \[s\].
    pub sim_time: Option<f64>,
}

impl PayloadHeader {
    /// Parse the header fields of a JSON payload (unknown fields are skipped); `None` if not a JSON object.
    pub fn parse(data: &[u8]) -> Option<Self> {
        serde_json::from_slice(data).ok()
    }
}

/// A recording opened for reading. Only its description is held in memory; every pass over the messages
/// streams the file again through the bounded [`Scanner`] (memory independent of the run's length).
pub struct Recording {
    /// File path.
    pub path: PathBuf,
    file_len: u64,
    /// Channels by id.
    pub channels: BTreeMap<u16, ChannelInfo>,
    /// Metadata records by name.
    pub metadata: BTreeMap<String, BTreeMap<String, String>>,
    /// Messages per channel id.
    pub counts: BTreeMap<u16, u64>,
    /// First and last log time over all messages [ns since the epoch].
    pub log_time_range: Option<(u64, u64)>,
    /// True when the footer was read and nothing was damaged: the recorder closed the file properly.
    pub complete: bool,
    /// Why reading stopped before the footer, for a file that really ends early (killed recorder).
    pub truncation: Option<String>,
    /// Damage found, each naming its byte offset: parts skipped (a bad chunk) and what ended the scan.
    pub corruption: Vec<String>,
}

/// Undecodable messages skipped on one topic.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Skipped {
    /// Messages of the topic seen.
    pub seen: u64,
    /// Of these, skipped because they do not decode.
    pub skipped: u64,
    /// The first one skipped: "#index: reason".
    pub first: Option<String>,
    /// Indexes (among the topic's messages) of those skipped, for a second pass ([`Recording::decoded_again`]).
    pub indexes: Vec<u64>,
}

impl Skipped {
    /// Warn once (with the count) when anything was skipped.
    pub fn warn(&self, path: &Path, topic: &str) {
        if self.skipped > 0 {
            tracing::warn!(
                "{}: skipped {} of {} {topic} messages that do not decode (first {}); computed from the rest",
                path.display(),
                self.skipped,
                self.seen,
                self.first.as_deref().unwrap_or("")
            );
        }
    }
    /// One line for reports, e.g. `plant/state: 1 of 6001 skipped (first #1943: …)`.
    pub fn line(&self, topic: &str) -> String {
        format!("{topic}: {} of {} skipped (first {})", self.skipped, self.seen, self.first.as_deref().unwrap_or(""))
    }
}

/// Decoded payloads of one topic, in file order; undecodable ones are skipped and counted in
/// [`Decoded::skipped`].
pub struct Decoded<T> {
    messages: Messages,
    channel: Option<u16>,
    /// Second pass: skip these indexes (sorted) and decode the others without re-validating them.
    again: Option<(Vec<u64>, usize)>,
    /// What was skipped so far.
    pub skipped: Skipped,
    _t: std::marker::PhantomData<T>,
}

impl<T: serde::de::DeserializeOwned + hmc_messages::Validate> Iterator for Decoded<T> {
    type Item = T;
    fn next(&mut self) -> Option<T> {
        let id = self.channel?;
        for m in self.messages.by_ref() {
            if m.channel != id {
                continue;
            }
            let i = self.skipped.seen;
            self.skipped.seen += 1;
            let res = match &mut self.again {
                Some((skip, next)) => {
                    if skip.get(*next) == Some(&i) {
                        *next += 1;
                        Err("skipped in the first pass".to_string())
                    } else {
                        serde_json::from_slice::<T>(&m.data).map_err(|e| e.to_string())
                    }
                }
                None => hmc_messages::decode::<T>(&m.data).map_err(|e| e.to_string()),
            };
            match res {
                Ok(v) => return Some(v),
                Err(e) => {
                    self.skipped.skipped += 1;
                    self.skipped.indexes.push(i);
                    if self.skipped.first.is_none() {
                        self.skipped.first = Some(format!("#{i}: {e}"));
                    }
                }
            }
        }
        None
    }
}

/// Every message of a recording in file order, streamed.
pub struct Messages {
    scanner: Option<Scanner>,
}

impl Iterator for Messages {
    type Item = RecordedMessage;
    fn next(&mut self) -> Option<RecordedMessage> {
        let s = self.scanner.as_mut()?;
        loop {
            match s.next_entry()? {
                Entry::Message(m) => return Some(m),
                _ => continue,
            }
        }
    }
}

impl Recording {
    /// Open and scan a recording. Fails with a clear message for a missing, empty, non-regular or non-MCAP
    /// file and for a file with no readable message; a file truncated or damaged later opens with
    /// `complete == false` (see [`Recording::require_complete`]).
    pub fn open(path: &Path) -> Result<Self> {
        let mut scanner = Scanner::open(path)?;
        let mut schemas: BTreeMap<u16, (String, String)> = BTreeMap::new();
        let mut channels = BTreeMap::new();
        let mut metadata = BTreeMap::new();
        let mut counts = BTreeMap::new();
        let mut range: Option<(u64, u64)> = None;
        for e in scanner.by_ref() {
            match e {
                Entry::Schema { id, name, encoding } => {
                    schemas.insert(id, (name, encoding));
                }
                Entry::Channel { id, schema_id, topic, message_encoding } => {
                    let (schema_name, schema_encoding) = match schemas.get(&schema_id) {
                        Some((n, e)) => (Some(n.clone()), Some(e.clone())),
                        None => (None, None),
                    };
                    channels.insert(id, ChannelInfo { id, topic, message_encoding, schema_name, schema_encoding });
                }
                Entry::Message(m) => {
                    *counts.entry(m.channel).or_insert(0u64) += 1;
                    range = Some(match range {
                        None => (m.log_time, m.log_time),
                        Some((a, b)) => (a.min(m.log_time), b.max(m.log_time)),
                    });
                }
                Entry::Metadata { name, metadata: m } => {
                    metadata.insert(name, m);
                }
                Entry::Footer => break,
            }
        }
        let mut corruption: Vec<String> = scanner.skipped.iter().map(ToString::to_string).collect();
        let mut truncation = None;
        match &scanner.stopped {
            Some(p) if p.is_truncation() => truncation = Some(p.to_string()),
            Some(p) => corruption.push(p.to_string()),
            None => {}
        }
        let complete = scanner.footer && corruption.is_empty() && truncation.is_none();
        if counts.is_empty() && !complete {
            if let Some(t) = truncation.filter(|_| corruption.is_empty()) {
                bail!("{} is truncated before its first message ({t}): nothing to recover", path.display());
            }
            bail!("{} has no readable message: {}", path.display(), corruption.join("; "));
        }
        Ok(Recording {
            path: path.to_path_buf(),
            file_len: scanner.file_len(),
            channels,
            metadata,
            counts,
            log_time_range: range,
            complete,
            truncation,
            corruption,
        })
    }

    /// Size of the file \[bytes\].
    pub fn file_len(&self) -> u64 {
        self.file_len
    }

    /// Error for an incomplete (truncated or damaged) file unless `allow_truncated`.
    pub fn require_complete(&self, allow_truncated: bool) -> Result<()> {
        if self.complete || allow_truncated {
            if !self.complete {
                tracing::warn!(
                    "{} is {}; using the {} messages recovered",
                    self.path.display(),
                    self.defect(),
                    self.total_messages()
                );
            }
            return Ok(());
        }
        if !self.corruption.is_empty() {
            return Err(anyhow!(
                "{} is damaged: {}; {} messages readable. Pass --allow-truncated to use them.",
                self.path.display(),
                self.defect(),
                self.total_messages()
            ));
        }
        Err(anyhow!(
            "{} is truncated ({}; {} messages recovered up to there). The recorder did not close it — \
             killed? Pass --allow-truncated to use what was recovered.",
            self.path.display(),
            self.truncation.as_deref().unwrap_or("no footer"),
            self.total_messages()
        ))
    }

    /// What is wrong with an incomplete file, in one phrase.
    pub fn defect(&self) -> String {
        match (self.corruption.as_slice(), &self.truncation) {
            ([], Some(t)) => format!("truncated ({t})"),
            ([], None) => "complete".into(),
            ([one], _) => one.clone(),
            (many, _) => format!("{} (and {} more damaged part(s))", many[0], many.len() - 1),
        }
    }

    /// Total number of messages.
    pub fn total_messages(&self) -> u64 {
        self.counts.values().sum()
    }

    /// Every message in file order, streamed from the file. Damaged parts are skipped and reading stops
    /// at the truncation point, as reported by [`Recording::open`].
    pub fn messages(&self) -> Messages {
        Messages { scanner: Scanner::open(&self.path).ok() }
    }

    /// The payloads of topic `rel` decoded as `T`, streamed; undecodable ones are skipped and counted.
    pub fn decoded<T>(&self, rel: &str) -> Decoded<T> {
        Decoded {
            messages: self.messages(),
            channel: self.channel_id(rel),
            again: None,
            skipped: Skipped::default(),
            _t: std::marker::PhantomData,
        }
    }

    /// A second pass over what [`Recording::decoded`] gave: the same messages (those it skipped, by
    /// `first.indexes`, are skipped again), parsed without re-validating (half the cost).
    pub fn decoded_again<T>(&self, rel: &str, first: &Skipped) -> Decoded<T> {
        Decoded {
            messages: self.messages(),
            channel: self.channel_id(rel),
            again: Some((first.indexes.clone(), 0)),
            skipped: Skipped::default(),
            _t: std::marker::PhantomData,
        }
    }

    /// The run prefix of the recording (metadata `run.prefix`), else guessed from the `plant/state` topic.
    pub fn prefix(&self) -> Option<String> {
        if let Some(p) = self.metadata.get(meta::RUN).and_then(|m| m.get("prefix")) {
            return Some(p.clone());
        }
        self.channels.values().find_map(|c| c.topic.strip_suffix("/plant/state").map(str::to_string))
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

    /// Every recorded plant state that decodes and validates, in file order (held in memory: for long runs
    /// prefer [`Recording::decoded`]). Undecodable states are skipped, counted and warned about once; no
    /// decodable state at all is an error.
    pub fn plant_states(&self) -> Result<Vec<PlantState>> {
        let mut it = self.decoded::<PlantState>("plant/state");
        let states: Vec<PlantState> = it.by_ref().collect();
        it.skipped.warn(&self.path, "plant/state");
        if states.is_empty() {
            bail!(
                "{} holds no decodable plant/state messages ({})",
                self.path.display(),
                it.skipped.line("plant/state")
            );
        }
        Ok(states)
    }

    /// The scenario recorded in the metadata.
    pub fn scenario(&self) -> Result<Scenario> {
        let text = self.metadata.get(meta::SCENARIO).and_then(|m| m.get("toml")).ok_or_else(|| {
            anyhow!("{} has no `scenario` metadata record (not written by hmc recorder?)", self.path.display())
        })?;
        Scenario::from_toml(text).map_err(|e| anyhow!("{}: the recorded scenario is invalid: {e}", self.path.display()))
    }

    /// A metadata value.
    pub fn meta(&self, record: &str, key: &str) -> Option<&str> {
        self.metadata.get(record).and_then(|m| m.get(key)).map(String::as_str)
    }
}
