//! `hmc resim FILE.mcap`: re-simulate a recording in-process and compare with the recorded states.
//!
//! A fresh plant is built from the scenario in the recording's metadata; for every step k the recorded
//! wind loads of step k and the recorded command of step k (none ⇒ watchdog safe state, as on the server)
//! are fed to `step_exchange`, and, when the hub moves (`[hub] source` ≠ `none`, issue #20), the recorded
//! `hub/motion` sample of step k + 1 is set first, as sim-server does (state 0 at the nominal hub; a step
//! without a sample holds the previous hub, as sim-server does in real time; lockstep waits for it; an
//! in-process study's recording made before 2026-12-21 holds a sample of step 0 and started state 0 from it),
//! and `encode(observe(state))` is compared byte for byte with the recorded
//! `plant/state` payload of the step. The fields sim-server stamps itself — `seq` (transport counter),
//! `step`, `sim_time`, `schema_version` and `flags.safe_state` (the server owns the watchdog) — are taken
//! from the recording; everything the plant computes is compared. Lockstep
//! recordings are bit-identical; a real-time recording (zero-order hold of whatever arrived in time) or a
//! tampered one diverges, and the first divergence is reported with the field that differs most.

use std::collections::{BTreeMap, VecDeque};
use std::path::PathBuf;

use anyhow::{anyhow, bail, Result};
use hmc_messages::scenario::HubSource;
use hmc_messages::{Command, HubMotion, PlantState, WindLoads};
use serde_json::Value;

use crate::read::{Recording, Skipped};

/// `hmc resim`: re-simulate a recording.
#[derive(Debug, Clone, clap::Args)]
pub struct ResimArgs {
    /// The recording.
    pub file: PathBuf,
    /// Use the messages recovered from a truncated file.
    #[arg(long)]
    pub allow_truncated: bool,
    /// Keep stepping after the first divergence (counting diverged steps) instead of stopping there.
    #[arg(long)]
    pub keep_going: bool,
}

/// The first step at which the recomputed state differs from the recorded one.
#[derive(Debug, Clone, PartialEq)]
pub struct Divergence {
    /// Exchange index k of the first differing state.
    pub step: u64,
    /// Its simulation time \[s\].
    pub sim_time: f64,
    /// JSON path of the numeric field with the largest absolute difference (or of the first non-numeric
    /// difference), e.g. `blade_root.position[0]`.
    pub field: String,
    /// Recorded value of that field.
    pub recorded: String,
    /// Recomputed value of that field.
    pub recomputed: String,
    /// Largest absolute difference over all numeric fields (unit of that field; NaN if only non-numeric
    /// fields differ).
    pub max_abs_diff: f64,
    /// Number of fields that differ.
    pub fields_differing: usize,
}

/// Result of a re-simulation.
#[derive(Debug, Clone, PartialEq)]
pub struct ResimOutcome {
    /// Recorded plant states compared.
    pub steps_compared: u64,
    /// Of these, byte-identical.
    pub steps_identical: u64,
    /// First divergence, if any.
    pub first_divergence: Option<Divergence>,
    /// Steps with no recorded wind loads (the previous loads were held) \[count\].
    pub wind_missing: u64,
    /// Steps with no recorded command (stepped in the watchdog safe state) \[count\].
    pub command_missing: u64,
    /// Steps k with no recorded `hub/motion` sample for the state k + 1 they land on, when the hub moves (the
    /// previous hub was held) \[count\]. A lockstep sim-server never steps without one: in a lockstep
    /// recording each is a sample the recorder lost or a tampered file.
    pub hub_missing: u64,
    /// Pacing of the recorded run (`lockstep`, `real_time`).
    pub pacing: String,
}

impl ResimOutcome {
    /// True when every compared state is bit-identical.
    pub fn identical(&self) -> bool {
        self.first_divergence.is_none() && self.steps_compared > 0 && self.steps_identical == self.steps_compared
    }

    /// One-paragraph summary.
    pub fn summary(&self) -> String {
        let mut s = format!(
            "re-simulated {} steps ({} recording): {} bit-identical",
            self.steps_compared, self.pacing, self.steps_identical
        );
        if let Some(d) = &self.first_divergence {
            s.push_str(&format!(
                "; FIRST DIVERGENCE at step {} (t = {:.3} s): {} field(s) differ, largest |Δ| = {:.6e} in `{}` (recorded {}, recomputed {})",
                d.step, d.sim_time, d.fields_differing, d.max_abs_diff, d.field, d.recorded, d.recomputed
            ));
        } else if self.identical() {
            s.push_str(" — zero difference");
        }
        if self.wind_missing > 0 || self.command_missing > 0 {
            s.push_str(&format!(
                "; {} steps without wind loads (held), {} without a command (safe state)",
                self.wind_missing, self.command_missing
            ));
        }
        if self.hub_missing > 0 {
            s.push_str(&format!(
                "; {} steps without a hub/motion sample (the previous hub held{})",
                self.hub_missing,
                if self.pacing == "lockstep" {
                    ": a lockstep run never steps without one, so the file lost them"
                } else {
                    ""
                }
            ));
        }
        s
    }
}

/// Compare two JSON documents: (path, recorded, recomputed, |Δ| for numbers) of every differing leaf.
fn diff(path: &str, a: &Value, b: &Value, out: &mut Vec<(String, String, String, f64)>) {
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => {
            let keys: std::collections::BTreeSet<&String> = x.keys().chain(y.keys()).collect();
            for k in keys {
                let p = if path.is_empty() { k.clone() } else { format!("{path}.{k}") };
                diff(&p, x.get(k).unwrap_or(&Value::Null), y.get(k).unwrap_or(&Value::Null), out);
            }
        }
        (Value::Array(x), Value::Array(y)) if x.len() == y.len() => {
            for (i, (u, v)) in x.iter().zip(y).enumerate() {
                diff(&format!("{path}[{i}]"), u, v, out);
            }
        }
        (Value::Number(x), Value::Number(y)) => {
            let (u, v) = (x.as_f64().unwrap_or(f64::NAN), y.as_f64().unwrap_or(f64::NAN));
            if u.to_bits() != v.to_bits() || x != y {
                out.push((path.to_string(), x.to_string(), y.to_string(), (u - v).abs()));
            }
        }
        _ if a != b => out.push((path.to_string(), a.to_string(), b.to_string(), f64::NAN)),
        _ => {}
    }
}

/// Describe how `recomputed` differs from the `recorded` payload bytes (None if they are equal as JSON).
pub fn divergence(recorded: &[u8], recomputed: &PlantState) -> Option<Divergence> {
    let a: Value = serde_json::from_slice(recorded).unwrap_or(Value::Null);
    let b = serde_json::to_value(recomputed).unwrap_or(Value::Null);
    let mut d = Vec::new();
    diff("", &a, &b, &mut d);
    if d.is_empty() {
        return None;
    }
    let worst = d
        .iter()
        .filter(|x| x.3.is_finite())
        .max_by(|x, y| x.3.total_cmp(&y.3))
        .or_else(|| d.first())
        .cloned()
        .unwrap_or_default();
    let max_abs = d.iter().filter(|x| x.3.is_finite()).map(|x| x.3).fold(f64::NAN, f64::max);
    Some(Divergence {
        step: recomputed.step,
        sim_time: recomputed.sim_time,
        field: worst.0,
        recorded: worst.1,
        recomputed: worst.2,
        max_abs_diff: max_abs,
        fields_differing: d.len(),
    })
}

/// The moving hub's topic, relative to the run prefix (sim-server `stepper::HUB_TOPIC`).
const HUB_TOPIC: &str = "hub/motion";

/// The scenario spelling of a hub source (`tower`, `file`).
fn source_name(source: HubSource) -> String {
    format!("{source:?}").to_lowercase()
}

/// Steps a recorded state waits, in file order, for the inputs of the steps before it (a real-time
/// recording may receive the wind loads of step k after the state of step k + 1). 64 steps are 0.64 s at
/// the study's 100 Hz, far more than any reordering on one host, and bound the memory held.
const INPUT_LAG_STEPS: u64 = 64;

/// Re-simulate an opened recording, streaming it (memory independent of the run's length). Messages
/// that do not decode are skipped and counted per topic (warned about once); an invalid command was
/// rejected by the server too.
pub fn resim_recording(rec: &Recording, keep_going: bool) -> Result<ResimOutcome> {
    let scenario = rec.scenario()?;
    let model = hmc_plant::PlantModel::new(&scenario)
        .map_err(|e| anyhow!("cannot build the plant from the recorded scenario: {e}"))?;
    let pacing = rec.meta(crate::read::meta::RUN, "pacing").unwrap_or("unknown").to_string();
    let (wind_id, command_id, state_id) =
        (rec.channel_id("wind/loads"), rec.channel_id("controller/command"), rec.channel_id("plant/state"));
    if state_id.is_none() {
        bail!("{} holds no plant/state messages to compare with", rec.path.display());
    }
    // The moving hub (issue #20): the plant's target comes from `hub/motion`, which a fixed hub cannot stand in for.
    let hub_id = match scenario.hub.source {
        HubSource::None => None,
        source => Some(rec.channel_id(HUB_TOPIC).ok_or_else(|| {
            anyhow!(
                "{}: the recorded scenario moves the hub ([hub] source = \"{}\") but the file holds no {HUB_TOPIC} \
                 messages, so the plant's target cannot be re-simulated (a fixed hub would diverge from step 1); \
                 record every topic of the run (`hmc recorder` records hmc/<run>/**)",
                rec.path.display(),
                source_name(source)
            )
        })?),
    };
    let dt = scenario.run.exchange_interval;
    // Commands older than the watchdog timeout are never held: keep no more than that behind the model.
    let hold_steps = (scenario.run.watchdog_timeout / dt).ceil().max(0.0) as u64 + 1;

    let mut r = Resim {
        model: &model,
        scenario: &scenario,
        state: model.initial_state(),
        wind: BTreeMap::new(),
        commands: BTreeMap::new(),
        any_command: false,
        last_wind: WindLoads::default(),
        hub: hub_id.map(|_| BTreeMap::new()),
        // `hmc study` (recordings/studies mcap_out) writes `runner = in-process (hmc study)`.
        hub_at_start: rec.meta(crate::read::meta::RUN, "runner").is_some_and(|r| r.starts_with("in-process")),
        started: false,
        k_model: 0,
        out: ResimOutcome {
            steps_compared: 0,
            steps_identical: 0,
            first_divergence: None,
            wind_missing: 0,
            command_missing: 0,
            hub_missing: 0,
            pacing,
        },
        keep_going,
        stop: false,
    };
    r.k_model = model.observe(&r.state).step;
    let (mut wind_skip, mut command_skip, mut state_skip, mut hub_skip) =
        (Skipped::default(), Skipped::default(), Skipped::default(), Skipped::default());
    let note = |sk: &mut Skipped, e: String| {
        let i = sk.seen;
        sk.seen += 1;
        sk.skipped += 1;
        if sk.first.is_none() {
            sk.first = Some(format!("#{i}: {e}"));
        }
    };
    // Recorded states waiting for their inputs: (decoded, payload).
    let mut pending: VecDeque<(PlantState, Vec<u8>)> = VecDeque::new();
    let mut max_step = 0u64;
    for m in rec.messages() {
        if r.stop {
            break;
        }
        if Some(m.channel) == wind_id {
            // The first valid message of each step is the one the server used.
            match hmc_messages::decode::<WindLoads>(&m.data) {
                Ok(w) => {
                    wind_skip.seen += 1;
                    if w.step >= r.k_model {
                        r.wind.entry(w.step).or_insert(w);
                    }
                }
                Err(e) => note(&mut wind_skip, e.to_string()),
            }
        } else if hub_id.is_some() && Some(m.channel) == hub_id {
            // Decoded and validated as sim-server's subscriber does (an invalid sample never reaches the
            // plant); the first valid sample of each step is the one a lockstep server used.
            match hmc_messages::decode::<HubMotion>(&m.data) {
                Ok(h) => {
                    hub_skip.seen += 1;
                    if let Some(hub) = r.hub.as_mut() {
                        if h.step >= r.k_model {
                            hub.entry(h.step).or_insert(h);
                        }
                    }
                }
                Err(e) => note(&mut hub_skip, e.to_string()),
            }
        } else if Some(m.channel) == command_id {
            match hmc_messages::decode::<Command>(&m.data) {
                Ok(c) => {
                    command_skip.seen += 1;
                    r.any_command = true;
                    r.commands.entry(c.step).or_insert(c);
                }
                Err(e) => note(&mut command_skip, e.to_string()),
            }
        } else if Some(m.channel) == state_id {
            // A payload that is not a plant state (no step/seq, or not decodable) was not published by the
            // server's plant: skip it.
            // Plain serde here (the recorded bytes are compared with the re-encoding byte for byte anyway,
            // so a non-canonical payload diverges): half the cost of the validating decode.
            match serde_json::from_slice::<PlantState>(&m.data) {
                Ok(s) => {
                    state_skip.seen += 1;
                    max_step = max_step.max(s.step);
                    pending.push_back((s, m.data));
                }
                Err(e) => note(&mut state_skip, e.to_string()),
            }
            while pending.front().is_some_and(|p| p.0.step.saturating_add(INPUT_LAG_STEPS) <= max_step) && !r.stop {
                if let Some((s, data)) = pending.pop_front() {
                    r.compare(&s, &data)?;
                }
                r.prune(hold_steps);
            }
        }
    }
    while let Some((s, data)) = pending.pop_front() {
        if r.stop {
            break;
        }
        r.compare(&s, &data)?;
    }
    wind_skip.warn(&rec.path, "wind/loads");
    command_skip.warn(&rec.path, "controller/command");
    state_skip.warn(&rec.path, "plant/state");
    if hub_id.is_some() {
        hub_skip.warn(&rec.path, HUB_TOPIC);
        if hub_skip.seen == hub_skip.skipped && r.out.steps_compared > 1 {
            bail!(
                "{}: the hub moves ([hub] source = \"{}\") but no recorded {HUB_TOPIC} message is valid ({}), so \
                 the plant's target cannot be re-simulated",
                rec.path.display(),
                source_name(scenario.hub.source),
                hub_skip.line(HUB_TOPIC)
            );
        }
    }
    if r.out.steps_compared == 0 && state_skip.seen == 0 {
        bail!(
            "{} holds no decodable plant/state messages to compare with ({})",
            rec.path.display(),
            state_skip.line("plant/state")
        );
    }
    Ok(r.out)
}

struct Resim<'a> {
    model: &'a hmc_plant::PlantModel,
    scenario: &'a hmc_messages::scenario::Scenario,
    state: hmc_plant::PlantState,
    wind: BTreeMap<u64, WindLoads>,
    commands: BTreeMap<u64, Command>,
    any_command: bool,
    last_wind: WindLoads,
    /// Recorded `hub/motion` samples by step, when the hub moves.
    hub: Option<BTreeMap<u64, HubMotion>>,
    /// State 0 takes the recorded hub sample of step 0 (an in-process run recorded before 2026-12-21, when
    /// `run_with_hub` started from it), not the nominal hub (sim-server, which never uses a sample of step 0;
    /// the in-process runner now neither, and records none).
    hub_at_start: bool,
    /// The initial state has been set up.
    started: bool,
    k_model: u64,
    out: ResimOutcome,
    keep_going: bool,
    stop: bool,
}

impl Resim<'_> {
    /// Drop inputs the model has passed (commands: beyond the watchdog hold).
    fn prune(&mut self, hold_steps: u64) {
        let k = self.k_model;
        self.wind = self.wind.split_off(&k);
        self.commands = self.commands.split_off(&k.saturating_sub(hold_steps));
        if let Some(hub) = self.hub.as_mut() {
            *hub = hub.split_off(&k);
        }
    }

    /// Step the model to the recorded `step` and compare its state with the recorded payload.
    fn compare(&mut self, recorded: &PlantState, data: &[u8]) -> Result<()> {
        let (step, seq) = (recorded.step, recorded.seq);
        let dt = self.scenario.run.exchange_interval;
        if !self.started {
            self.started = true;
            if let (true, 0, Some(h)) = (self.hub_at_start, self.k_model, self.hub.as_ref().and_then(|h| h.get(&0))) {
                self.state = self.model.initial_state_with_hub(h);
            }
        }
        if step < self.k_model {
            // A repeated state (e.g. re-published after a pause): compare only the first.
            return Ok(());
        }
        // Advance to the recorded step (a real-time recording may have missed a publication).
        while self.k_model < step {
            let k = self.k_model;
            let w = match self.wind.get(&k) {
                Some(w) => {
                    self.last_wind = w.clone();
                    w.clone()
                }
                None => {
                    self.out.wind_missing += 1;
                    self.last_wind.clone()
                }
            };
            let command = match self.commands.get(&k) {
                Some(c) => Some(c.clone()),
                None => {
                    self.out.command_missing += 1;
                    // Real time: the server holds the last command until the watchdog times out.
                    self.commands
                        .range(..k)
                        .next_back()
                        .filter(|(j, _)| {
                            (k - **j) as f64 * dt <= self.scenario.run.watchdog_timeout && self.any_command
                        })
                        .map(|(_, c)| c.clone())
                }
            };
            // sim-server's stepper: before advancing from k, the hub of the state k + 1 it lands on.
            if let Some(hub) = self.hub.as_ref() {
                match hub.get(&(k + 1)) {
                    Some(h) => self.model.set_hub(&mut self.state, h),
                    None => self.out.hub_missing += 1,
                }
            }
            self.model
                .step_exchange(&mut self.state, &hmc_plant::Inputs { wind: w, command })
                .map_err(|e| anyhow!("re-simulation stopped at step {k}: {e}"))?;
            self.k_model += 1;
        }
        let mut observed = self.model.observe(&self.state);
        // Fields the server stamps (sim-server `publish_state`): transport counter, clock and watchdog flag.
        observed.schema_version = recorded.schema_version;
        observed.sim_time = recorded.sim_time;
        observed.flags.safe_state = recorded.flags.safe_state;
        observed.seq = seq;
        observed.step = step;
        self.out.steps_compared += 1;
        if hmc_messages::encode(&observed) == data {
            self.out.steps_identical += 1;
        } else if self.out.first_divergence.is_none() {
            self.out.first_divergence = Some(divergence(data, &observed).unwrap_or(Divergence {
                step,
                sim_time: observed.sim_time,
                field: "(byte encoding)".into(),
                recorded: String::new(),
                recomputed: String::new(),
                max_abs_diff: 0.0,
                fields_differing: 0,
            }));
            if !self.keep_going {
                self.stop = true;
            }
        }
        Ok(())
    }
}

/// `hmc resim`: print and return the outcome. A divergence is not an error (it is the answer); a file
/// that cannot be read, or a plant that fails, is.
pub fn resim(args: ResimArgs) -> Result<ResimOutcome> {
    let rec = Recording::open(&args.file)?;
    rec.require_complete(args.allow_truncated)?;
    let out = resim_recording(&rec, args.keep_going)?;
    println!("{}", out.summary());
    Ok(out)
}
