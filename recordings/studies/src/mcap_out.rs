//! MCAP recordings of in-process runs, in the recorder's layout (`hmc_recordings::sink`), so that `hmc info`,
//! `hmc report`, `hmc resim` and Foxglove open a study's run like a co-simulation's: one channel per key
//! `hmc/<run>/plant/state`, `…/wind/loads`, `…/controller/command` (and `…/hub/motion` when the hub moves,
//! issue #20: samples 0..=N, the one of step 0 being the hub of state 0), JSON messages with the JSON Schemas of
//! `hmc-messages`, zstd chunks, the `scenario` (`toml`, `source`), `run` and `gaps` metadata records.
//!
//! What differs from a recorder's file: log and publish times are the simulated time (a run takes a second
//! of wall time; its timeline in Foxglove is the simulated one), and `scenario.source` is `study`. The
//! payloads are the messages the nodes would publish: `seq` of every topic equals the step (a lockstep
//! sim-server publishes each state once, in order, from seq 0), so a re-simulation reproduces every state
//! bit for bit. (A copy of the recorder's conventions rather than its sink: that crate depends on zenoh,
//! which this crate keeps out; crate redesign issue #15 may share it.)

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use anyhow::{anyhow, Context, Result};
use hmc_messages::{Command, HubMotion, PlantState, Topics, WindLoads};
use mcap::records::{MessageHeader, Metadata};
use mcap::{Compression, WriteOptions, Writer};

/// Chunk size before compression [bytes], as the recorder's.
const CHUNK_SIZE: u64 = 4 << 20;

/// An MCAP file being written for one in-process run. Written to `<path>.tmp` and renamed on
/// [`RunMcap::finish`], so an interrupted run leaves no file that looks complete.
pub struct RunMcap {
    path: PathBuf,
    tmp: PathBuf,
    writer: Writer<BufWriter<File>>,
    state: u16,
    wind: u16,
    command: u16,
    /// `hub/motion`, when the scenario moves the hub.
    hub: Option<u16>,
    counts: [u64; 4],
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
        let file = File::create(&tmp).with_context(|| format!("cannot create recording {}", tmp.display()))?;
        let mut writer = WriteOptions::new()
            .profile("")
            .library(format!("hmc-studies {}", env!("CARGO_PKG_VERSION")))
            .compression(Some(Compression::Zstd))
            .chunk_size(Some(CHUNK_SIZE))
            .create(BufWriter::new(file))
            .map_err(|e| anyhow!("cannot start MCAP file {}: {e}", tmp.display()))?;
        let topics = Topics::for_run(&scenario.run.name);
        let scen =
            BTreeMap::from([("toml".to_string(), scenario.to_toml()), ("source".to_string(), "study".to_string())]);
        writer
            .write_metadata(&Metadata { name: "scenario".into(), metadata: scen })
            .map_err(|e| anyhow!("write metadata: {e}"))?;
        let run_meta = BTreeMap::from([
            ("run_id".to_string(), scenario.run.name.clone()),
            ("prefix".to_string(), topics.prefix().to_string()),
            ("seed".to_string(), scenario.run.seed.to_string()),
            ("version".to_string(), env!("CARGO_PKG_VERSION").to_string()),
            ("schema_version".to_string(), hmc_messages::SCHEMA_VERSION.to_string()),
            ("pacing".to_string(), "lockstep".to_string()),
            ("started_unix_ns".to_string(), "0".to_string()),
            ("runner".to_string(), "in-process (hmc study)".to_string()),
        ]);
        writer
            .write_metadata(&Metadata { name: "run".into(), metadata: run_meta })
            .map_err(|e| anyhow!("write metadata: {e}"))?;
        let mut channel = |key: String, ty: &str| -> Result<u16> {
            let schema = hmc_messages::schema_json(ty).with_context(|| format!("no schema for {ty}"))?;
            let sid =
                writer.add_schema(ty, "jsonschema", schema.as_bytes()).map_err(|e| anyhow!("add schema {ty}: {e}"))?;
            writer.add_channel(sid, &key, "json", &BTreeMap::new()).map_err(|e| anyhow!("add channel {key}: {e}"))
        };
        let state = channel(topics.plant_state(), "PlantState")?;
        let wind = channel(topics.wind_loads(), "WindLoads")?;
        let command = channel(topics.command(), "Command")?;
        let hub = match scenario.hub.source {
            hmc_messages::scenario::HubSource::None => None,
            _ => Some(channel(topics.hub_motion(), "HubMotion")?),
        };
        Ok(Self { path: path.to_path_buf(), tmp, writer, state, wind, command, hub, counts: [0; 4], error: None })
    }

    fn write(&mut self, i: usize, channel: u16, t: f64, data: &[u8]) {
        if self.error.is_some() {
            return;
        }
        let h = MessageHeader {
            channel_id: channel,
            sequence: self.counts[i] as u32,
            log_time: ns(t),
            publish_time: ns(t),
        };
        if let Err(e) = self.writer.write_to_known_channel(&h, data) {
            self.error = Some(anyhow!("write {}: {e}", self.tmp.display()));
        }
        self.counts[i] += 1;
    }

    /// Record plant state k as sim-server publishes it (`seq` = k).
    pub fn state(&mut self, s: &PlantState) {
        let mut s = s.clone();
        s.seq = s.step;
        let data = hmc_messages::encode(&s);
        self.write(0, self.state, s.sim_time, &data);
    }

    /// Record the wind loads answering state k (`seq` = k).
    pub fn wind(&mut self, l: &WindLoads, t: f64) {
        let mut l = l.clone();
        l.seq = l.step;
        let data = hmc_messages::encode(&l);
        self.write(1, self.wind, t, &data);
    }

    /// Record the controller's command answering state k (`seq` = k).
    pub fn command(&mut self, c: &Command, t: f64) {
        let mut c = c.clone();
        c.seq = c.step;
        let data = hmc_messages::encode(&c);
        self.write(2, self.command, t, &data);
    }

    /// Record the hub-motion sample of step k (`seq` = k), when the hub moves.
    pub fn hub(&mut self, h: &HubMotion) {
        if let Some(channel) = self.hub {
            let mut h = h.clone();
            h.seq = h.step;
            let data = hmc_messages::encode(&h);
            self.write(3, channel, h.sim_time, &data);
        }
    }

    /// Close the file (summary, gap metadata) and move it into place.
    pub fn finish(mut self) -> Result<PathBuf> {
        if let Some(e) = self.error.take() {
            return Err(e);
        }
        let hub = self.hub.map(|_| ("hub/motion", 3));
        let gaps: BTreeMap<String, String> = [("plant/state", 0), ("wind/loads", 1), ("controller/command", 2)]
            .into_iter()
            .chain(hub)
            .map(|(t, i)| (t.to_string(), format!("received={} lost=0 gaps=0 repeated=0 restarts=0", self.counts[i])))
            .collect();
        self.writer
            .write_metadata(&Metadata { name: "gaps".into(), metadata: gaps })
            .map_err(|e| anyhow!("write gap metadata: {e}"))?;
        self.writer.finish().map_err(|e| anyhow!("finish {}: {e}", self.tmp.display()))?;
        let mut inner = self.writer.into_inner();
        use std::io::Write;
        inner.flush().with_context(|| format!("flush {}", self.tmp.display()))?;
        drop(inner);
        std::fs::rename(&self.tmp, &self.path)
            .with_context(|| format!("cannot rename {} to {}", self.tmp.display(), self.path.display()))?;
        Ok(self.path)
    }
}
