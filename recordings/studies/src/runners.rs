//! The two ways a study runs a case.
//!
//! - [`InProcess`] (default, the fast path): plant, wind and controller as plain functions in one thread with
//!   the co-simulation's lockstep semantics (`hmc_plant::runner::run_closed_loop`: observe state k → wind loads k and
//!   command k → step to k + 1). Several runs go in parallel on worker threads.
//! - [`CoSim`] (`--cosim`): the full co-simulation, every node a separate process over Zenoh on loopback,
//!   started as `hmc run --scenario CASE.toml --output CASE.mcap --port PORT --no-progress` (the launcher of
//!   the root package; loopback only, a port per case so parallel cases do not meet); the
//!   plant states are then read back from the MCAP recording (`plant/state` channel, JSON messages).
//!
//! Wind loads for feed-forward controllers: in-process, the loads the wind model computed for state k are
//! handed to the controller with state k (exactly what a co-simulation controller that waits for
//! `wind/loads` k receives, since the wind node answers the same state).

use std::path::{Path, PathBuf};
use std::process::Command as Process;

use anyhow::{anyhow, bail, Context, Result};
use hmc_messages::{PlantState, WindLoads};

use crate::engine::CaseRunner;
use crate::spec::RunSpec;

/// The in-process fast path.
#[derive(Debug, Clone, Default)]
pub struct InProcess;

impl CaseRunner for InProcess {
    fn name(&self) -> &str {
        "in-process"
    }

    fn run(&self, run: &RunSpec, dir: &Path, on_state: &mut dyn FnMut(&PlantState, Option<&WindLoads>)) -> Result<()> {
        self.run_recorded(run, dir, None, on_state)
    }

    fn run_recorded(
        &self,
        run: &RunSpec,
        _dir: &Path,
        mcap: Option<&Path>,
        on_state: &mut dyn FnMut(&PlantState, Option<&WindLoads>),
    ) -> Result<()> {
        let s = &run.scenario;
        let model = hmc_plant::PlantModel::new(s).map_err(|e| anyhow!("plant: {e}"))?;
        let field = hmc_wind::WindField::from_scenario(s).map_err(|e| anyhow!("wind field: {e}"))?;
        let aero = hmc_wind::Aero::from_scenario(s).map_err(|e| anyhow!("aerodynamics: {e}"))?;
        let mut controller = hmc_control::from_scenario(s).map_err(|e| anyhow!("controller: {e}"))?;
        let mut rec = match mcap {
            Some(p) => {
                let mut sc = s.clone();
                sc.run.name = format!("study-{}", run.stem()).replace('_', "-");
                Some(crate::mcap_out::RunMcap::create(p, &sc)?)
            }
            None => None,
        };
        // The moving hub (issue #20) as the wind-node runs it: sample k + 1 advanced with the hub wind of k
        // (k ≥ 1 in sequence; state 0 is at the nominal hub, as on the bus).
        let mut hub = hub_source(s)?;
        let nominal = hmc_hub::nominal_hub(s);
        let dt = s.run.exchange_interval;
        let hub_sample = |k: u64, loads: &WindLoads| -> Option<hmc_messages::HubMotion> {
            let src = hub.as_mut()?;
            let kin = src.advance(k as f64 * dt, dt, loads.hub_wind);
            Some(hmc_hub::message(k, k, k as f64 * dt, src.name(), nominal, &kin))
        };
        // Each exchange is recorded in the order the nodes publish it: state k, wind loads k, command k, then
        // the hub sample k + 1; the final state after the run.
        hmc_plant::runner::run_closed_loop(
            &model,
            hub_sample,
            |st| aero.loads(&field, st),
            |st, l| controller.update(st, Some(l)),
            |x| {
                on_state(x.state, x.loads);
                if let Some(r) = rec.as_mut() {
                    r.state(x.state);
                    if let Some(l) = x.loads {
                        r.wind(l, x.state.sim_time);
                    }
                    if let Some(c) = x.command {
                        r.command(c, x.state.sim_time);
                    }
                    if let Some(h) = x.hub {
                        r.hub(h);
                    }
                }
            },
        )
        .map_err(|e| anyhow!("{e}"))?;
        if let Some(r) = rec {
            r.finish()?;
        }
        Ok(())
    }
}

/// The scenario's hub-motion source (`None`: the fixed hub), reading `hub.file` for source `file`.
pub fn hub_source(s: &hmc_messages::scenario::Scenario) -> Result<Option<hmc_hub::HubMotionSource>> {
    let text = match s.hub.source {
        hmc_messages::scenario::HubSource::File => Some(
            hmc_messages::read_text_bounded(Path::new(&s.hub.file), hmc_messages::MAX_TEXT_FILE_BYTES)
                .with_context(|| format!("cannot read the hub trajectory `{}` (hub.file)", s.hub.file))?,
        ),
        _ => None,
    };
    hmc_hub::HubMotionSource::from_scenario(s, text.as_deref()).map_err(|e| anyhow!("{e}"))
}

/// The full co-simulation: one `hmc run` process tree per case.
#[derive(Debug, Clone)]
pub struct CoSim {
    /// The `hmc` launcher binary.
    pub hmc: PathBuf,
    /// Base Zenoh port; run `i` of a worker uses `base_port + 10·slot` (each run needs its own ports).
    pub base_port: u16,
}

impl CaseRunner for CoSim {
    fn name(&self) -> &str {
        "cosim"
    }

    fn writes_mcap(&self) -> bool {
        true
    }

    fn run(&self, run: &RunSpec, dir: &Path, on_state: &mut dyn FnMut(&PlantState, Option<&WindLoads>)) -> Result<()> {
        let stem = run.stem();
        let scenario_path = dir.join(format!("{stem}.toml"));
        let mut sc = run.scenario.clone();
        sc.run.name = format!("study-{stem}").replace('_', "-");
        std::fs::write(&scenario_path, sc.to_toml())
            .with_context(|| format!("cannot write {}", scenario_path.display()))?;
        let mcap = dir.join(format!("{stem}.mcap"));
        // A port per case (derived from the case index and seed) so that parallel runs do not collide.
        let port = self.base_port as u64 + 10 * ((run.case.index as u64 * 31 + run.seed) % 2000);
        let out = Process::new(&self.hmc)
            .arg("run")
            .arg("--scenario")
            .arg(&scenario_path)
            .arg("--output")
            .arg(&mcap)
            .arg("--port")
            .arg(port.to_string())
            .arg("--no-progress")
            .output()
            .with_context(|| format!("cannot start {}", self.hmc.display()))?;
        if !out.status.success() {
            bail!(
                "`{} run` failed ({}): {}",
                self.hmc.display(),
                out.status,
                String::from_utf8_lossy(&out.stderr).lines().rev().take(5).collect::<Vec<_>>().join(" | ")
            );
        }
        read_states(&mcap, on_state)
    }
}

/// Read every `plant/state` message of an MCAP recording, in file order, with the `wind/loads` of the
/// same step when the recording has them before the state's successor. The file is streamed through the
/// bounded reader of `hmc-mcap` ([`hmc_mcap::scan`]): a damaged
/// chunk is an error naming its byte offset, never an abort; a message that does not decode is skipped and
/// counted (warned about once).
pub fn read_states(path: &Path, on_state: &mut dyn FnMut(&PlantState, Option<&WindLoads>)) -> Result<()> {
    let mut scanner = hmc_mcap::scan::Scanner::open(path)?;
    let mut topics: std::collections::HashMap<u16, String> = std::collections::HashMap::new();
    let (mut n, mut skipped, mut first_bad) = (0u64, 0u64, None::<String>);
    // A state is reported once the next state arrives (its loads are published after it).
    let mut pending: Option<PlantState> = None;
    let mut loads: Option<WindLoads> = None;
    while let Some(e) = scanner.next_entry() {
        let m = match e {
            hmc_mcap::scan::Entry::Channel { id, topic, .. } => {
                topics.insert(id, topic);
                continue;
            }
            hmc_mcap::scan::Entry::Message(m) => m,
            _ => continue,
        };
        let topic = topics.get(&m.channel).map(String::as_str).unwrap_or("");
        if topic.ends_with("wind/loads") {
            loads = serde_json::from_slice(&m.data).ok();
            continue;
        }
        if !topic.ends_with("plant/state") {
            continue;
        }
        let s: PlantState = match serde_json::from_slice(&m.data) {
            Ok(s) => s,
            Err(e) => {
                skipped += 1;
                first_bad.get_or_insert_with(|| format!("#{}: {e}", n + skipped - 1));
                continue;
            }
        };
        if let Some(p) = pending.take() {
            let l = loads.as_ref().filter(|l| l.step == p.step);
            on_state(&p, l);
        }
        pending = Some(s);
        n += 1;
    }
    if let Some(p) = scanner.stopped.as_ref().or(scanner.skipped.first()) {
        if !p.is_truncation() || n == 0 {
            bail!("recording {}: {p}", path.display());
        }
        tracing::warn!("recording {}: {p}; using the {n} states before it", path.display());
    }
    if let Some(p) = pending.take() {
        let l = loads.as_ref().filter(|l| l.step == p.step);
        on_state(&p, l);
    }
    if skipped > 0 {
        tracing::warn!(
            "recording {}: skipped {skipped} plant/state messages that do not decode (first {})",
            path.display(),
            first_bad.unwrap_or_default()
        );
    }
    if n == 0 {
        bail!("recording {} holds no plant/state message", path.display());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plant_states_are_read_back_from_an_mcap_recording_in_order() {
        // A recording as the recorder writes it: JSON messages on `<prefix>/plant/state` and other topics.
        let path = std::env::temp_dir().join(format!("hmc-studies-read-{}.mcap", std::process::id()));
        {
            let f = std::io::BufWriter::new(std::fs::File::create(&path).unwrap());
            let mut w = mcap::Writer::new(f).unwrap();
            let meta = std::collections::BTreeMap::new();
            let state = w.add_channel(0, "hmc/t/plant/state", "json", &meta).unwrap();
            let other = w.add_channel(0, "hmc/t/wind/loads", "json", &meta).unwrap();
            for k in 0..5u64 {
                let s = PlantState { step: k, sim_time: k as f64 * 0.01, ..Default::default() };
                let h = mcap::records::MessageHeader {
                    channel_id: state,
                    sequence: k as u32,
                    log_time: 2 * k,
                    publish_time: 2 * k,
                };
                w.write_to_known_channel(&h, &serde_json::to_vec(&s).unwrap()).unwrap();
                if k < 4 {
                    let l = WindLoads { step: k, moment: [k as f64, 0.0, 0.0], ..Default::default() };
                    let h = mcap::records::MessageHeader {
                        channel_id: other,
                        sequence: k as u32,
                        log_time: 2 * k + 1,
                        publish_time: 2 * k + 1,
                    };
                    w.write_to_known_channel(&h, &serde_json::to_vec(&l).unwrap()).unwrap();
                }
            }
            w.finish().unwrap();
        }
        let mut steps = Vec::new();
        read_states(&path, &mut |s, l| steps.push((s.step, l.map(|l| l.moment[0])))).unwrap();
        // Each state with the loads of its own step; the last state (no loads recorded) with none.
        assert_eq!(steps, vec![(0, Some(0.0)), (1, Some(1.0)), (2, Some(2.0)), (3, Some(3.0)), (4, None)]);
        std::fs::write(&path, b"not an mcap").unwrap();
        let e = read_states(&path, &mut |_, _| {}).unwrap_err();
        assert!(format!("{e:#}").contains("MCAP"), "{e:#}");
        std::fs::remove_file(&path).ok();
    }
}
