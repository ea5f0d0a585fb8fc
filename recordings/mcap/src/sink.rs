//! Writing a recording: one MCAP channel per key expression, JSON messages with JSON-Schema schemas
//! generated from `hmc-messages`, chunked and zstd-compressed, a chunk finished at least every
//! `flush_interval` so that a killed recorder leaves a readable file.
//!
//! The chunk is assembled in memory and written whole (`disable_seeking`), so the file on disk only ever
//! holds complete chunks, each followed by a flush to the operating system: `kill -9` loses at most the
//! messages of the chunk being assembled (≤ `flush_interval`).

use std::collections::{BTreeMap, HashMap};
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::{anyhow, Context, Result};
use hmc_messages::Topics;
use mcap::records::{MessageHeader, Metadata};
use mcap::{Compression, WriteOptions, Writer};

use crate::read::PayloadHeader;

/// Message encoding of every channel (MCAP well-known encoding).
pub const MESSAGE_ENCODING: &str = "json";
/// Schema encoding of the schemas generated from `hmc-messages` (MCAP well-known encoding).
pub const SCHEMA_ENCODING: &str = "jsonschema";
/// MCAP profile written in the header (empty = no ROS profile).
pub const PROFILE: &str = "";
/// Target chunk size before compression \[bytes\]; chunks are finished earlier by the flush interval.
pub const CHUNK_SIZE: u64 = 4 << 20;
/// zstd level of the chunks. Level 1 writes the reference run's message mix twice as fast as zstd's default
/// (3) and, on these JSON chunks, smaller: 165 k against 83 k messages/s, 8.7 against 9.9 MB per simulated minute
/// (`cargo bench -p hmc-recordings --bench recorder`), and the recorder then takes less of the cores a lockstep
/// run shares with the nodes (docs/BENCHMARKS.md, "Session 21").
pub const ZSTD_LEVEL: u32 = 1;

/// Schema of a visualisation topic `viz/<name>` (Foxglove well-known schemas), once the live bridge
/// publishes them: (schema name, schema encoding, schema data). Hook for the bridge: none are known yet, so
/// `viz/*` channels are recorded without a schema.
pub fn viz_schema(_name: &str) -> Option<(String, String, Vec<u8>)> {
    None
}

/// Sequence-number bookkeeping of one topic (every payload carries a per-publisher `seq`).
///
/// A topic can carry more than one sequence: a publisher that restarted from 0, or a second publisher (an
/// impostor, or a stray copy of an old message) interleaved with the real one. The counter follows up to
/// [`GapCounter::STREAMS`] sequences at once, so that a foreign message neither hides a loss nor invents one:
/// the real publisher's next `seq` continues its own sequence (issue #14 item 8: one foreign plant state
/// made the recording report 204 lost states that were all there).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct GapCounter {
    /// Messages received.
    pub received: u64,
    /// Messages never received: the sum of the jumps in `seq` within each sequence \[count\].
    pub lost: u64,
    /// Messages with the same `seq` as the last one of a sequence: the same message sent again (sim-server
    /// re-sends state 0, same bytes and `seq`, until it is answered; docs/messages.md). Not a gap \[count\].
    pub repeated: u64,
    /// Times a `seq` below every followed sequence arrived: a publisher that restarted from 0 (a controller
    /// killed and started again), or a second publisher on the topic. It starts a new sequence \[count\].
    pub restarts: u64,
    /// Number of separate gaps.
    pub gaps: u64,
    /// `seq` of the first message received (a publisher that started before the recorder starts above 0;
    /// that is not counted as lost).
    pub first_seq: Option<u64>,
    /// Last `seq` of each followed sequence, most recently continued last.
    heads: Vec<u64>,
}

impl GapCounter {
    /// How many interleaved sequences are followed at once (the least recently continued one is dropped).
    pub const STREAMS: usize = 8;

    /// Account for a message with sequence number `seq` (`None`: the payload has none). The final status of
    /// a node carries `seq` = [`hmc_messages::FINAL_STATUS_SEQ`] (see `hmc_bus::NodeHandle::close`) and is not a gap.
    ///
    /// In order: the next `seq` of a followed sequence continues it; the last `seq` again is a repeat; a
    /// `seq` above some sequence's last continues the closest of those, and the jump is lost (the fewest
    /// losses consistent with what arrived); a `seq` below every sequence starts a new one (a restart).
    pub fn push(&mut self, seq: Option<u64>) {
        self.received += 1;
        let Some(seq) = seq else { return };
        if seq == hmc_messages::FINAL_STATUS_SEQ {
            return;
        }
        if self.first_seq.is_none() {
            self.first_seq = Some(seq);
            self.heads.push(seq);
            return;
        }
        let continued = if let Some(i) = self.heads.iter().rposition(|&h| h.checked_add(1) == Some(seq)) {
            i
        } else if self.heads.contains(&seq) {
            self.repeated += 1;
            return;
        } else if let Some((i, _)) = self.heads.iter().enumerate().filter(|(_, &h)| h < seq).max_by_key(|(_, &h)| h) {
            self.lost += seq - self.heads[i] - 1;
            self.gaps += 1;
            i
        } else {
            self.restarts += 1;
            if self.heads.len() == Self::STREAMS {
                self.heads.remove(0);
            }
            self.heads.push(seq);
            return;
        };
        self.heads.remove(continued);
        self.heads.push(seq);
    }
}

/// Gap report of a recording: per relative topic.
pub type GapReport = BTreeMap<String, GapCounter>;

/// Format a gap report, one line per topic.
pub fn format_gaps(report: &GapReport) -> String {
    let mut out = String::new();
    for (topic, g) in report {
        out.push_str(&format!(
            "  {topic}: received {}, lost {} in {} gaps, repeated {}, publisher restarts {}\n",
            g.received, g.lost, g.gaps, g.repeated, g.restarts
        ));
    }
    out
}

/// Run-level facts written into the `run` metadata record.
#[derive(Debug, Clone)]
pub struct RunInfo {
    /// Run id (the run segment of the prefix, `reference`).
    pub run_id: String,
    /// Topic prefix, `hmc/reference`.
    pub prefix: String,
    /// Master seed of the scenario.
    pub seed: u64,
    /// Pacing of the scenario (`lockstep` / `real_time`).
    pub pacing: String,
    /// The scenario as TOML (every key).
    pub scenario_toml: String,
    /// Where the scenario came from (`sim-server`, `args`, or `study` for an in-process study run).
    pub scenario_source: String,
    /// Further keys of the `run` record, or keys replaced (a study run writes `runner` and a fixed
    /// `started_unix_ns` of 0, so that its file does not depend on the wall clock).
    pub extra: BTreeMap<String, String>,
}

/// What [`McapSink::open`] does with a file already at its path.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Existing {
    /// Refuse to start (the recorder's default): a recording is never overwritten silently.
    Refuse,
    /// Replace it (`--overwrite`), unless another process is writing it.
    Replace,
}

/// Take an exclusive, non-blocking `flock` on `file` (released when the file is closed). `WouldBlock` when
/// another process holds it.
fn lock_exclusive(file: &File) -> std::io::Result<()> {
    #[cfg(unix)]
    {
        use std::os::unix::io::AsRawFd;
        // SAFETY: flock(2) on a file descriptor this `File` owns for the duration of the call.
        let r = unsafe { libc::flock(file.as_raw_fd(), libc::LOCK_EX | libc::LOCK_NB) };
        if r != 0 {
            return Err(std::io::Error::last_os_error());
        }
    }
    #[cfg(not(unix))]
    let _ = file;
    Ok(())
}

/// An MCAP file being written.
pub struct McapSink {
    path: PathBuf,
    writer: Writer<BufWriter<File>>,
    topics: Topics,
    channels: HashMap<String, u16>,
    sequences: HashMap<u16, u32>,
    gaps: GapReport,
    flush_interval: Duration,
    last_flush: Instant,
    messages: u64,
    payload_bytes: u64,
}

fn now_ns() -> u64 {
    std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map(|d| d.as_nanos() as u64).unwrap_or(0)
}

/// Current wall time in ns since the UNIX epoch (the log time of a received message).
pub fn wall_ns() -> u64 {
    now_ns()
}

impl McapSink {
    /// Create `path` (parent folders included), replacing a file that is there and not in use by another
    /// recorder, and write the header and the `scenario` and `run` metadata.
    pub fn create(path: &Path, topics: &Topics, run: &RunInfo, flush_interval: Duration) -> Result<Self> {
        Self::open(path, topics, run, flush_interval, Existing::Replace)
    }

    /// [`McapSink::create`], with the choice of what to do when `path` exists. Either way the file is locked
    /// (`flock`, exclusive) while it is written, so two recorders never share one file.
    pub fn open(
        path: &Path,
        topics: &Topics,
        run: &RunInfo,
        flush_interval: Duration,
        existing: Existing,
    ) -> Result<Self> {
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).with_context(|| format!("cannot create folder {}", dir.display()))?;
        }
        let mut options = std::fs::OpenOptions::new();
        options.write(true);
        match existing {
            Existing::Refuse => options.create_new(true),
            // Not truncated before the lock is ours: a file another recorder is writing stays whole.
            Existing::Replace => options.create(true).truncate(false),
        };
        let file = options.open(path).map_err(|e| {
            if e.kind() == std::io::ErrorKind::AlreadyExists {
                anyhow!(
                    "recording {} already exists and is not overwritten: choose another --output, remove the file, \
                     or pass --overwrite",
                    path.display()
                )
            } else {
                anyhow!("cannot create recording {}: {e}", path.display())
            }
        })?;
        lock_exclusive(&file).map_err(|e| {
            if e.kind() == std::io::ErrorKind::WouldBlock {
                anyhow!(
                    "recording {} is being written by another process (another recorder or `hmc run` with the same \
                     --output); it is left alone: choose another --output",
                    path.display()
                )
            } else {
                anyhow!("cannot lock recording {}: {e}", path.display())
            }
        })?;
        if existing == Existing::Replace {
            file.set_len(0).with_context(|| format!("cannot truncate recording {}", path.display()))?;
        }
        let options = WriteOptions::new()
            .profile(PROFILE)
            .library(format!("hmc-recordings {}", env!("CARGO_PKG_VERSION")))
            .compression(Some(Compression::Zstd))
            .compression_level(ZSTD_LEVEL)
            .chunk_size(Some(CHUNK_SIZE))
            .disable_seeking(true);
        let mut writer = options
            .create(BufWriter::new(file))
            .map_err(|e| anyhow!("cannot start MCAP file {}: {e}", path.display()))?;
        let scenario = BTreeMap::from([
            ("toml".to_string(), run.scenario_toml.clone()),
            ("source".to_string(), run.scenario_source.clone()),
        ]);
        writer
            .write_metadata(&Metadata { name: crate::read::meta::SCENARIO.into(), metadata: scenario })
            .map_err(|e| anyhow!("write metadata: {e}"))?;
        let run_meta = BTreeMap::from([
            ("run_id".to_string(), run.run_id.clone()),
            ("prefix".to_string(), run.prefix.clone()),
            ("seed".to_string(), run.seed.to_string()),
            ("version".to_string(), env!("CARGO_PKG_VERSION").to_string()),
            ("schema_version".to_string(), hmc_messages::SCHEMA_VERSION.to_string()),
            ("pacing".to_string(), run.pacing.clone()),
            ("started_unix_ns".to_string(), now_ns().to_string()),
        ]);
        let mut run_meta = run_meta;
        run_meta.extend(run.extra.clone());
        writer
            .write_metadata(&Metadata { name: crate::read::meta::RUN.into(), metadata: run_meta })
            .map_err(|e| anyhow!("write metadata: {e}"))?;
        writer.flush().map_err(|e| anyhow!("flush {}: {e}", path.display()))?;
        Ok(Self {
            path: path.to_path_buf(),
            writer,
            topics: topics.clone(),
            channels: HashMap::new(),
            sequences: HashMap::new(),
            gaps: GapReport::new(),
            flush_interval,
            last_flush: Instant::now(),
            messages: 0,
            payload_bytes: 0,
        })
    }

    fn channel(&mut self, key: &str) -> Result<u16> {
        if let Some(&id) = self.channels.get(key) {
            return Ok(id);
        }
        let rel = self.topics.relative(key).unwrap_or(key).to_string();
        let schema = if let Some(name) = self.topics.payload_type(key) {
            hmc_messages::schema_json(name).map(|s| (name.to_string(), SCHEMA_ENCODING.to_string(), s.into_bytes()))
        } else if let Some(v) = rel.strip_prefix("viz/") {
            viz_schema(v)
        } else {
            None
        };
        let schema_id = match schema {
            Some((name, enc, data)) => {
                self.writer.add_schema(&name, &enc, &data).map_err(|e| anyhow!("add schema {name}: {e}"))?
            }
            None => 0,
        };
        let id = self
            .writer
            .add_channel(schema_id, key, MESSAGE_ENCODING, &BTreeMap::new())
            .map_err(|e| anyhow!("add channel {key}: {e}"))?;
        self.channels.insert(key.to_string(), id);
        Ok(id)
    }

    /// Write one message received on `key` at `log_time` (ns since the epoch). The publish time is the
    /// payload's `sim_time` in ns when it has one, else the receive time. Checks the payload's `seq` for
    /// gaps. Finishes the chunk when `flush_interval` has passed since the last one.
    pub fn write(&mut self, key: &str, payload: &[u8], log_time: u64) -> Result<()> {
        let id = self.channel(key)?;
        let header = PayloadHeader::parse(payload).unwrap_or_default();
        let publish_time = match header.sim_time {
            Some(t) if t.is_finite() && t >= 0.0 => (t * 1e9).round() as u64,
            _ => log_time,
        };
        let seq = self.sequences.entry(id).or_insert(0);
        let sequence = *seq;
        *seq = seq.wrapping_add(1);
        let rel = self.topics.relative(key).unwrap_or(key).to_string();
        self.gaps.entry(rel).or_default().push(header.seq);
        self.writer
            .write_to_known_channel(&MessageHeader { channel_id: id, sequence, log_time, publish_time }, payload)
            .map_err(|e| anyhow!("write to {}: {e}", self.path.display()))?;
        self.messages += 1;
        self.payload_bytes += payload.len() as u64;
        self.maybe_flush()
    }

    /// Finish the current chunk and flush it to the OS if `flush_interval` has passed.
    pub fn maybe_flush(&mut self) -> Result<()> {
        if self.last_flush.elapsed() >= self.flush_interval {
            self.flush()?;
        }
        Ok(())
    }

    /// Finish the current chunk and flush it to the OS now.
    pub fn flush(&mut self) -> Result<()> {
        self.writer.flush().map_err(|e| anyhow!("flush {}: {e}", self.path.display()))?;
        self.last_flush = Instant::now();
        Ok(())
    }

    /// The gap report so far.
    pub fn gaps(&self) -> &GapReport {
        &self.gaps
    }

    /// Messages written.
    pub fn messages(&self) -> u64 {
        self.messages
    }

    /// Payload bytes written (before compression).
    pub fn payload_bytes(&self) -> u64 {
        self.payload_bytes
    }

    /// Path of the file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Write the `gaps` metadata record and the summary, close the file. Returns the gap report.
    pub fn finish(mut self) -> Result<GapReport> {
        let gaps: BTreeMap<String, String> = self
            .gaps
            .iter()
            .map(|(t, g)| {
                (
                    t.clone(),
                    format!(
                        "received={} lost={} gaps={} repeated={} restarts={}",
                        g.received, g.lost, g.gaps, g.repeated, g.restarts
                    ),
                )
            })
            .collect();
        self.writer
            .write_metadata(&Metadata { name: crate::read::meta::GAPS.into(), metadata: gaps })
            .map_err(|e| anyhow!("write gap metadata: {e}"))?;
        self.writer.finish().map_err(|e| anyhow!("finish {}: {e}", self.path.display()))?;
        let mut inner = self.writer.into_inner();
        use std::io::Write;
        inner.flush().with_context(|| format!("flush {}", self.path.display()))?;
        Ok(self.gaps)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn count(seqs: &[u64]) -> GapCounter {
        let mut g = GapCounter::default();
        for &s in seqs {
            g.push(Some(s));
        }
        g
    }

    #[test]
    fn a_nodes_final_status_is_neither_a_gap_nor_a_restart() {
        // node/<name>/status: seq 0, 1, 2 at 1 Hz, then the final status as the node closes.
        let g = count(&[0, 1, 2, hmc_messages::FINAL_STATUS_SEQ]);
        assert_eq!((g.received, g.lost, g.gaps, g.repeated, g.restarts), (4, 0, 0, 0, 0), "{g:?}");
    }

    #[test]
    fn a_re_sent_message_is_a_repeat_not_a_gap() {
        // sim-server re-sends state 0 (same seq) until it is answered, then goes on.
        let g = count(&[0, 0, 0, 1, 2, 3]);
        assert_eq!((g.received, g.lost, g.gaps, g.repeated, g.restarts), (6, 0, 0, 2, 0));
    }

    #[test]
    fn a_restarted_publisher_is_one_restart_and_counting_resumes() {
        // A controller killed after 3000 commands and started again from seq 0.
        let mut seqs: Vec<u64> = (0..3000).collect();
        seqs.extend(0..3000);
        let g = count(&seqs);
        assert_eq!((g.lost, g.gaps, g.repeated, g.restarts), (0, 0, 0, 1), "{g:?}");
        // A gap after the restart is still seen: 5 continues the closer sequence (…, 2), so 3 and 4 are lost
        // (the fewest losses consistent with what arrived).
        let g = count(&[0, 1, 2, 0, 1, 5]);
        assert_eq!((g.lost, g.gaps, g.restarts), (2, 1, 1), "{g:?}");
        let g = count(&[0, 1, 2, 3, 4, 0, 1, 2, 3, 4, 5, 6, 9]);
        assert_eq!((g.lost, g.gaps, g.restarts), (2, 1, 1), "{g:?}");
    }

    #[test]
    fn a_foreign_message_in_the_sequence_neither_hides_nor_invents_a_loss() {
        // Issue #14 item 8: a copy of state 200 (its seq) published again while the server is at 400.
        let mut seqs: Vec<u64> = (0..=400).collect();
        seqs.push(200);
        seqs.extend(401..=600);
        let g = count(&seqs);
        assert_eq!((g.received, g.lost, g.gaps, g.repeated, g.restarts), (602, 0, 0, 0, 1), "{g:?}");
        // A foreign seq far ahead (seq + 5) costs the jump once, not the real sequence's continuation.
        let mut seqs: Vec<u64> = (0..=400).collect();
        seqs.push(405);
        seqs.extend(401..=600);
        let g = count(&seqs);
        assert_eq!((g.lost, g.gaps, g.restarts), (4, 1, 1), "{g:?}");
        // A real loss next to a foreign message is still counted.
        let mut seqs: Vec<u64> = (0..=400).collect();
        seqs.push(200);
        seqs.extend(410..=600);
        let g = count(&seqs);
        assert_eq!((g.lost, g.gaps, g.restarts), (9, 1, 1), "{g:?}");
    }

    #[test]
    fn lost_messages_are_the_sum_of_the_jumps() {
        let g = count(&[5, 6, 9, 10, 12]);
        assert_eq!((g.first_seq, g.lost, g.gaps, g.repeated, g.restarts), (Some(5), 3, 2, 0, 0));
    }
}
