//! `hmc resim FILE.mcap`: re-simulate a recording in-process and compare with the recorded states.
//!
//! A fresh plant is built from the scenario in the recording's metadata; for every step k the recorded
//! wind loads of step k and the recorded command of step k (none ⇒ watchdog safe state, as on the server)
//! are fed to `step_exchange`, and `encode(observe(state))` is compared byte for byte with the recorded
//! `plant/state` payload of the step. The fields sim-server stamps itself — `seq` (transport counter),
//! `step`, `sim_time`, `schema_version` and `flags.safe_state` (the server owns the watchdog) — are taken
//! from the recording; everything the plant computes is compared. Lockstep
//! recordings are bit-identical; a real-time recording (zero-order hold of whatever arrived in time) or a
//! tampered one diverges, and the first divergence is reported with the field that differs most.

use std::collections::BTreeMap;
use std::path::PathBuf;

use anyhow::{anyhow, bail, Result};
use hmc_messages::{Command, PlantState, WindLoads};
use serde_json::Value;

use crate::read::Recording;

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
    /// Its simulation time [s].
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
    /// Steps with no recorded wind loads (the previous loads were held) [count].
    pub wind_missing: u64,
    /// Steps with no recorded command (stepped in the watchdog safe state) [count].
    pub command_missing: u64,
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

/// Re-simulate an opened recording.
pub fn resim_recording(rec: &Recording, keep_going: bool) -> Result<ResimOutcome> {
    let scenario = rec.scenario()?;
    let model = hmc_plant::PlantModel::new(&scenario).map_err(|e| anyhow!("cannot build the plant from the recorded scenario: {e}"))?;
    let pacing = rec.meta(crate::read::meta::RUN, "pacing").unwrap_or("unknown").to_string();

    // Recorded inputs by step: the first valid message of each step is the one the server used.
    let mut wind: BTreeMap<u64, WindLoads> = BTreeMap::new();
    for (i, m) in rec.payloads("wind/loads").iter().enumerate() {
        let w = hmc_messages::decode::<WindLoads>(&m.data).map_err(|e| anyhow!("wind/loads message #{i} does not decode: {e}"))?;
        wind.entry(w.step).or_insert(w);
    }
    let mut commands: BTreeMap<u64, Command> = BTreeMap::new();
    for m in rec.payloads("controller/command") {
        // An invalid command was rejected by the server too: skip it like the server did.
        if let Ok(c) = hmc_messages::decode::<Command>(&m.data) {
            commands.entry(c.step).or_insert(c);
        }
    }
    let states = rec.payloads("plant/state");
    if states.is_empty() {
        bail!("{} holds no plant/state messages to compare with", rec.path.display());
    }

    let dt = scenario.run.exchange_interval;
    let has_controller = !commands.is_empty();
    let mut state = model.initial_state();
    let mut out = ResimOutcome {
        steps_compared: 0,
        steps_identical: 0,
        first_divergence: None,
        wind_missing: 0,
        command_missing: 0,
        pacing,
    };
    let mut last_wind = WindLoads::default();
    let mut k_model = model.observe(&state).step;
    for (i, m) in states.iter().enumerate() {
        let head = crate::read::PayloadHeader::parse(&m.data).unwrap_or_default();
        let (Some(step), Some(seq)) = (head.step, head.seq) else {
            bail!("plant/state message #{i} has no step/seq: not a PlantState");
        };
        if step < k_model {
            // A repeated state (e.g. re-published after a pause): compare only the first.
            continue;
        }
        // Advance to the recorded step (a real-time recording may have missed a publication).
        while k_model < step {
            let w = match wind.get(&k_model) {
                Some(w) => {
                    last_wind = w.clone();
                    w.clone()
                }
                None => {
                    out.wind_missing += 1;
                    last_wind.clone()
                }
            };
            let command = match commands.get(&k_model) {
                Some(c) => Some(c.clone()),
                None => {
                    out.command_missing += 1;
                    // Real time: the server holds the last command until the watchdog times out.
                    commands
                        .range(..k_model)
                        .next_back()
                        .filter(|(k, _)| (k_model - **k) as f64 * dt <= scenario.run.watchdog_timeout && has_controller)
                        .map(|(_, c)| c.clone())
                }
            };
            model
                .step_exchange(&mut state, &hmc_plant::Inputs { wind: w, command })
                .map_err(|e| anyhow!("re-simulation stopped at step {k_model}: {e}"))?;
            k_model += 1;
        }
        let mut observed = model.observe(&state);
        // Fields the server stamps (sim-server `publish_state`): transport counter, clock and watchdog flag.
        if let Ok(recorded) = serde_json::from_slice::<PlantState>(&m.data) {
            observed.schema_version = recorded.schema_version;
            observed.sim_time = recorded.sim_time;
            observed.flags.safe_state = recorded.flags.safe_state;
        }
        observed.seq = seq;
        observed.step = step;
        out.steps_compared += 1;
        if hmc_messages::encode(&observed) == m.data {
            out.steps_identical += 1;
        } else if out.first_divergence.is_none() {
            out.first_divergence = Some(divergence(&m.data, &observed).unwrap_or(Divergence {
                step,
                sim_time: observed.sim_time,
                field: "(byte encoding)".into(),
                recorded: String::new(),
                recomputed: String::new(),
                max_abs_diff: 0.0,
                fields_differing: 0,
            }));
            if !keep_going {
                break;
            }
        }
    }
    Ok(out)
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
