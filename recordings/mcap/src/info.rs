//! `hmc info FILE.mcap`: topics, counts, rates, duration, sequence gaps, metadata.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::PathBuf;

use anyhow::Result;

use crate::read::{PayloadHeader, Recording};
use crate::sink::{GapCounter, GapReport};

/// `hmc info`: describe a recording.
#[derive(Debug, Clone, clap::Args)]
pub struct InfoArgs {
    /// The recording.
    pub file: PathBuf,
    /// Describe a truncated file (killed recorder) instead of failing.
    #[arg(long)]
    pub allow_truncated: bool,
}

/// Per-topic figures of a recording.
#[derive(Debug, Clone)]
pub struct TopicInfo {
    /// Topic relative to the run prefix.
    pub topic: String,
    /// Schema name, if any.
    pub schema: Option<String>,
    /// Messages.
    pub count: u64,
    /// Receive-time span first → last message \[s\].
    pub span: f64,
    /// Mean rate over the span [1/s] (count − 1)/span; 0 for fewer than two messages.
    pub rate: f64,
    /// Sequence-number check of the recorded payloads.
    pub gaps: GapCounter,
}

/// What `info` finds in a recording.
#[derive(Debug, Clone)]
pub struct RecordingInfo {
    /// File size \[bytes\].
    pub file_bytes: u64,
    /// Total messages.
    pub messages: u64,
    /// Receive-time span of the whole file \[s\].
    pub duration: f64,
    /// Simulation time of the last plant state \[s\], if any.
    pub sim_duration: Option<f64>,
    /// Per topic, sorted by topic.
    pub topics: Vec<TopicInfo>,
    /// Metadata records.
    pub metadata: BTreeMap<String, BTreeMap<String, String>>,
    /// The file was closed properly.
    pub complete: bool,
    /// Why reading stopped early (truncated file).
    pub truncation: Option<String>,
    /// Damage found (each naming its byte offset).
    pub corruption: Vec<String>,
}

impl RecordingInfo {
    /// Messages lost over all topics (by sequence numbers).
    pub fn lost(&self) -> u64 {
        self.topics.iter().map(|t| t.gaps.lost).sum()
    }
}

/// Scan a recording.
pub fn describe(rec: &Recording) -> RecordingInfo {
    let mut times: BTreeMap<u16, (u64, u64)> = BTreeMap::new();
    let mut gaps: BTreeMap<u16, GapCounter> = BTreeMap::new();
    let mut sim_duration = None;
    let state_id = rec.channel_id("plant/state");
    for m in rec.messages() {
        let e = times.entry(m.channel).or_insert((m.log_time, m.log_time));
        e.0 = e.0.min(m.log_time);
        e.1 = e.1.max(m.log_time);
        let h = PayloadHeader::parse(&m.data).unwrap_or_default();
        gaps.entry(m.channel).or_default().push(h.seq);
        if Some(m.channel) == state_id {
            sim_duration = h.sim_time.or(sim_duration);
        }
    }
    let mut topics: Vec<TopicInfo> = rec
        .channels
        .values()
        .map(|c| {
            let count = rec.counts.get(&c.id).copied().unwrap_or(0);
            let span = times.get(&c.id).map(|(a, b)| (b - a) as f64 * 1e-9).unwrap_or(0.0);
            TopicInfo {
                topic: rec.relative_topic(&c.topic).to_string(),
                schema: c.schema_name.clone(),
                count,
                span,
                rate: if count > 1 && span > 0.0 { (count - 1) as f64 / span } else { 0.0 },
                gaps: gaps.get(&c.id).cloned().unwrap_or_default(),
            }
        })
        .collect();
    topics.sort_by(|a, b| a.topic.cmp(&b.topic));
    RecordingInfo {
        file_bytes: rec.file_len(),
        messages: rec.total_messages(),
        duration: rec.log_time_range.map(|(a, b)| (b - a) as f64 * 1e-9).unwrap_or(0.0),
        sim_duration,
        topics,
        metadata: rec.metadata.clone(),
        complete: rec.complete,
        truncation: rec.truncation.clone(),
        corruption: rec.corruption.clone(),
    }
}

/// Human-readable text of [`RecordingInfo`].
pub fn format_info(path: &std::path::Path, info: &RecordingInfo) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "file:      {} ({:.2} MB)", path.display(), info.file_bytes as f64 / 1e6);
    let status = if info.complete {
        "complete".to_string()
    } else if !info.corruption.is_empty() {
        format!("DAMAGED ({} damaged part(s); the messages around them are counted)", info.corruption.len())
    } else {
        format!("TRUNCATED ({})", info.truncation.as_deref().unwrap_or("no footer"))
    };
    let _ = writeln!(out, "status:    {status}");
    for c in &info.corruption {
        let _ = writeln!(out, "  {c}");
    }
    if let Some(run) = info.metadata.get(crate::read::meta::RUN) {
        for k in ["run_id", "prefix", "seed", "pacing", "version"] {
            if let Some(v) = run.get(k) {
                let _ = writeln!(out, "{:<10} {v}", format!("{k}:"));
            }
        }
    }
    if let Some(src) = info.metadata.get(crate::read::meta::SCENARIO).and_then(|m| m.get("source")) {
        let _ = writeln!(out, "scenario:  recorded (from {src})");
    }
    let _ = writeln!(out, "messages:  {}", info.messages);
    let _ = writeln!(out, "duration:  {:.3} s wall", info.duration);
    if let Some(t) = info.sim_duration {
        let _ = writeln!(out, "sim time:  {t:.3} s (last plant state)");
    }
    let _ = writeln!(out, "lost:      {} (sequence-number gaps)", info.lost());
    let _ = writeln!(
        out,
        "\n{:<32} {:<12} {:>9} {:>10} {:>6} {:>6} {:>8}",
        "topic", "schema", "count", "rate [Hz]", "lost", "repeat", "restarts"
    );
    for t in &info.topics {
        let _ = writeln!(
            out,
            "{:<32} {:<12} {:>9} {:>10.2} {:>6} {:>6} {:>8}",
            t.topic,
            t.schema.as_deref().unwrap_or("-"),
            t.count,
            t.rate,
            t.gaps.lost,
            t.gaps.repeated,
            t.gaps.restarts
        );
    }
    if let Some(g) = info.metadata.get(crate::read::meta::GAPS) {
        let _ = writeln!(out, "\nrecorder's gap report:");
        for (t, v) in g {
            let _ = writeln!(out, "  {t}: {v}");
        }
    }
    out
}

/// Gap report of a recording computed from its payloads' sequence numbers.
pub fn gap_report(info: &RecordingInfo) -> GapReport {
    info.topics.iter().map(|t| (t.topic.clone(), t.gaps.clone())).collect()
}

/// `hmc info`: print the description of a recording. A truncated file is described, then reported as an
/// error unless `--allow-truncated`.
pub fn info(args: InfoArgs) -> Result<RecordingInfo> {
    let rec = Recording::open(&args.file)?;
    let info = describe(&rec);
    print!("{}", format_info(&args.file, &info));
    rec.require_complete(args.allow_truncated)?;
    Ok(info)
}
