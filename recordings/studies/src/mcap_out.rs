//! MCAP recordings of in-process runs, written by the recorder's own writer ([`hmc_mcap::sink::McapSink`]), so
//! that `hmc info`, `hmc report`, `hmc resim` and Foxglove open a study's run like a co-simulation's: one channel
//! per key `hmc/<run>/plant/state`, `…/wind/loads`, `…/controller/command` (and `…/hub/motion` when the hub
//! moves, issue #20: samples 1..=N), JSON messages with the JSON Schemas of `hmc-messages`, zstd chunks, the
//! `scenario` (`toml`, `source`), `run` and `gaps` metadata records.
//!
//! What differs from a recorder's file: log and publish times are the simulated time (a run takes a second
//! of wall time; its timeline in Foxglove is the simulated one), `scenario.source` is `study`, and the `run`
//! record names the runner (`in-process (hmc study)`) with `started_unix_ns = 0`, so the file does not depend
//! on the wall clock. The payloads are the messages the nodes would publish: `seq` of every topic equals the
//! step (a lockstep sim-server publishes each state once, in order, from seq 0), so a re-simulation reproduces
//! every state bit for bit.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Duration;

use anyhow::{Context, Result};
use hmc_mcap::sink::{McapSink, RunInfo};
use hmc_messages::{Command, HubMotion, PlantState, Topics, WindLoads};

/// An MCAP file being written for one in-process run. Written to `<path>.tmp` and renamed on
/// [`RunMcap::finish`], so an interrupted run leaves no file that looks complete.
pub struct RunMcap {
    path: PathBuf,
    sink: McapSink,
    topics: Topics,
    /// The scenario moves the hub: `hub/motion` is recorded.
    hub: bool,
    error: Option<anyhow::Error>,
}

fn ns(t: f64) -> u64 {
    if t.is_finite() && t > 0.0 {
        (t * 1e9).round() as u64
    } else {
        0
    }
}

impl RunMcap {
    /// Start the recording of `scenario` (its `run.name` is the run id of the topics) at `path`.
    pub fn create(path: &Path, scenario: &hmc_messages::scenario::Scenario) -> Result<Self> {
        let tmp = path.with_extension("mcap.tmp");
        let topics = Topics::for_run(&scenario.run.name);
        let info = RunInfo {
            run_id: scenario.run.name.clone(),
            prefix: topics.prefix().to_string(),
            seed: scenario.run.seed,
            pacing: "lockstep".into(),
            scenario_toml: scenario.to_toml(),
            scenario_source: "study".into(),
            extra: BTreeMap::from([
                ("started_unix_ns".to_string(), "0".to_string()),
                ("runner".to_string(), "in-process (hmc study)".to_string()),
            ]),
        };
        // Chunks are finished by size only: a study run is not read while it is written.
        let sink = McapSink::create(&tmp, &topics, &info, Duration::MAX)?;
        let hub = scenario.hub.source != hmc_messages::scenario::HubSource::None;
        Ok(Self { path: path.to_path_buf(), sink, topics, hub, error: None })
    }

    fn write(&mut self, key: String, t: f64, data: &[u8]) {
        if self.error.is_none() {
            if let Err(e) = self.sink.write(&key, data, ns(t)) {
                self.error = Some(e);
            }
        }
    }

    /// Record plant state k as sim-server publishes it (`seq` = k).
    pub fn state(&mut self, s: &PlantState) {
        let s = PlantState { seq: s.step, ..s.clone() };
        self.write(self.topics.plant_state(), s.sim_time, &hmc_messages::encode(&s));
    }

    /// Record the wind loads answering state k (`seq` = k).
    pub fn wind(&mut self, l: &WindLoads, t: f64) {
        let l = WindLoads { seq: l.step, ..l.clone() };
        self.write(self.topics.wind_loads(), t, &hmc_messages::encode(&l));
    }

    /// Record the controller's command answering state k (`seq` = k).
    pub fn command(&mut self, c: &Command, t: f64) {
        let c = Command { seq: c.step, ..c.clone() };
        self.write(self.topics.command(), t, &hmc_messages::encode(&c));
    }

    /// Record the hub-motion sample of step k (`seq` = k), when the hub moves.
    pub fn hub(&mut self, h: &HubMotion) {
        if self.hub {
            let h = HubMotion { seq: h.step, ..h.clone() };
            self.write(self.topics.hub_motion(), h.sim_time, &hmc_messages::encode(&h));
        }
    }

    /// Close the file (summary, gap metadata) and move it into place.
    pub fn finish(self) -> Result<PathBuf> {
        if let Some(e) = self.error {
            return Err(e);
        }
        let tmp = self.sink.path().to_path_buf();
        self.sink.finish()?;
        std::fs::rename(&tmp, &self.path)
            .with_context(|| format!("cannot rename {} to {}", tmp.display(), self.path.display()))?;
        Ok(self.path)
    }
}
