//! The recorder's writer thread: takes every sample off the subscriber's queue, writes it to the MCAP file
//! (and through the tap), feeds the end-of-run rule ([`crate::run_end::RunEnd`]) the statuses that arrive,
//! and closes the file when the rule says so, when asked to stop, or when the subscriber closes.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use hmc_bus::InputStats;
use hmc_messages::scenario::Scenario;
use hmc_messages::{Status, Topics};

use super::{RecordSummary, RecordTap, NODE_NAME};
use crate::run_end::{Next, RunEnd};
use crate::sink::{wall_ns, McapSink};

/// The subscriber's queue of `<prefix>/**`.
pub(super) type Queue = zenoh::pubsub::Subscriber<zenoh::handlers::FifoChannelHandler<zenoh::sample::Sample>>;

/// What the liveliness subscriber knows of sim-server's token.
pub(super) struct ServerPresence {
    /// The token was seen at least once.
    pub(super) seen: Arc<AtomicBool>,
    /// The token is gone (sim-server left the bus).
    pub(super) gone: Arc<AtomicBool>,
}

/// Everything the writer thread owns.
pub(super) struct Writer {
    pub(super) subscriber: Queue,
    pub(super) sink: McapSink,
    pub(super) tap: Option<Box<dyn RecordTap>>,
    /// The scenario the recording carries (given to the tap).
    pub(super) scenario: Scenario,
    pub(super) topics: Topics,
    /// The recorder node's input counters.
    pub(super) stats: InputStats,
    pub(super) server: ServerPresence,
    /// Set by the node to close the file (a signal).
    pub(super) stop: Arc<AtomicBool>,
    /// [`RunEnd`]'s drain and `--no-stop-at-end`.
    pub(super) drain: Duration,
    pub(super) stop_at_end: bool,
    pub(super) flush_interval: Duration,
}

/// Start the writer thread. It returns the summary of the file and whether the run's end closed it.
pub(super) fn spawn(w: Writer) -> Result<std::thread::JoinHandle<Result<(RecordSummary, bool)>>> {
    std::thread::Builder::new()
        .name("mcap-writer".into())
        .spawn(move || w.run())
        .context("cannot start the writer thread")
}

impl Writer {
    fn run(mut self) -> Result<(RecordSummary, bool)> {
        let start = Instant::now();
        let mut extra: Vec<(String, Vec<u8>)> = Vec::new();
        if let Some(t) = self.tap.as_mut() {
            t.begin(&self.scenario);
        }
        let status_key = self.topics.status();
        let mut run_end = RunEnd::new(self.drain, self.stop_at_end);
        let mut run_ended = false;
        loop {
            if self.stop.load(Ordering::Relaxed) {
                break;
            }
            if run_end.poll(Instant::now(), self.server.gone.load(Ordering::SeqCst)) == Next::Close {
                run_ended = true;
                break;
            }
            let wait = self.flush_interval.min(Duration::from_millis(100));
            match self.subscriber.recv_timeout(wait) {
                Ok(Some(sample)) => {
                    let log_time = wall_ns();
                    let key = sample.key_expr().as_str().to_string();
                    let payload = sample.payload().to_bytes();
                    let rel = self.topics.relative(&key).unwrap_or(&key).to_string();
                    self.stats.received(&rel);
                    self.stats.accepted(&rel);
                    if let Some(node) =
                        rel.strip_prefix("node/").and_then(|r| r.strip_suffix("/status")).filter(|n| *n != NODE_NAME)
                    {
                        if let Ok(ns) = hmc_messages::decode::<hmc_messages::NodeStatus>(&payload) {
                            run_end.node_status(node, ns.seq);
                        }
                    }
                    self.write(&key, &payload, log_time, &mut extra)?;
                    if key == status_key {
                        if let Ok(st) = hmc_messages::decode::<Status>(&payload) {
                            run_end.sim_status(&st, self.server.seen.load(Ordering::SeqCst), Instant::now());
                        }
                    }
                }
                Ok(None) => self.sink.maybe_flush()?,
                Err(_) => break,
            }
        }
        // Drain what is already queued, then close the file.
        while let Ok(Some(sample)) = self.subscriber.try_recv() {
            let key = sample.key_expr().as_str().to_string();
            let payload = sample.payload().to_bytes();
            self.write(&key, &payload, wall_ns(), &mut extra)?;
        }
        if let Some(t) = self.tap.as_mut() {
            let mut late = Vec::new();
            t.finish(&mut late);
            for (k, p, log_time) in late {
                self.sink.write(&k, &p, log_time)?;
            }
        }
        let Writer { sink, tap, .. } = self;
        drop(tap);
        let path = sink.path().to_path_buf();
        let (messages, payload_bytes) = (sink.messages(), sink.payload_bytes());
        let gaps = sink.finish()?;
        let file_bytes = std::fs::metadata(&path).map(|m| m.len()).unwrap_or(0);
        let wall_time = start.elapsed().as_secs_f64();
        Ok((RecordSummary { path, messages, payload_bytes, file_bytes, gaps, wall_time }, run_ended))
    }

    /// Write one received message, then what the tap makes of it (same log time).
    fn write(&mut self, key: &str, payload: &[u8], log_time: u64, extra: &mut Vec<(String, Vec<u8>)>) -> Result<()> {
        self.sink.write(key, payload, log_time)?;
        if let Some(t) = self.tap.as_mut() {
            t.message(key, payload, extra);
            for (k, p) in extra.drain(..) {
                self.sink.write(&k, &p, log_time)?;
            }
        }
        Ok(())
    }
}
