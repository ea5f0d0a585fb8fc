//! The stepping thread: lockstep and real-time pacing, the watchdog, status and clock publication.
//!
//! It runs on a plain OS thread (not a tokio worker): it blocks on the input channel in lockstep and sleeps
//! (then spins for the last [`hmc_bus::realtime::SPIN_US`] µs) to meet each step start in real time. Zenoh
//! publications are made with `Wait`, which does not need an async context.
//!
//! - this file: the [`Stepper`] (inputs, counters, the controller lock-on, advancing, pause and reset, the
//!   startup wait for the nodes' liveliness tokens, [`Stepper::run`]);
//! - `lockstep.rs`: publish state k, wait for its answers (or the node-loss policy), advance;
//! - `realtime.rs`: the wall-clock schedule, the newest answers held, the watchdog;
//! - `publish.rs`: what goes out, through the [`Outputs`] trait — sim-server's Zenoh [`Publishers`], or a
//!   capture in `pacing_tests.rs`, which checks the pacing rules on a stand-in plant without a network.

use std::collections::BTreeSet;
use std::sync::atomic::Ordering;
use std::sync::mpsc::{Receiver, RecvTimeoutError};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use hmc_bus::realtime::{set_thread_priority, set_timer_slack, sleep_until, STEPPER_PRIORITY};
use hmc_bus::InputStats;
use hmc_messages::scenario::controller::ControllerKind;
use hmc_messages::scenario::run::OnNodeLoss;
use hmc_messages::scenario::Scenario;
use hmc_messages::{
    encode, Clock, Command, HubMotion, Pacing, PlantState, RejectReason, Rejection, RunState, Status, Timing,
    WindLoads, SCHEMA_VERSION,
};
use zenoh::Wait;

use crate::control::ControlShared;
use crate::histogram::Histogram;
use crate::inputs::{Arrival, Held, Input, Verdict};
use crate::local::Local;
use crate::simulator::Simulator;

mod lockstep;
#[cfg(test)]
mod pacing_tests;
mod publish;
mod realtime;

pub use publish::{publishers, Outputs, Publishers};

/// Status and clock are published at this period (and on every change of run state) \[ms\].
pub const STATUS_PERIOD_MS: u64 = 100;

/// Wait after the last expected liveliness token appeared before publishing state 0 \[ms\].
pub const SETTLE_MS: u64 = 200;

/// First exchange: the state is sent again this often until answered (a node that subscribed late) \[ms\].
pub const REPUBLISH_MS: u64 = 1000;

/// Relative topic keys of the inputs, as counted in status.
pub const WIND_TOPIC: &str = "wind/loads";
/// See [`WIND_TOPIC`].
pub const COMMAND_TOPIC: &str = "controller/command";
/// See [`WIND_TOPIC`] (the moving hub, issue #20).
pub const HUB_TOPIC: &str = "hub/motion";

/// Who the server expects answers from.
#[derive(Debug, Clone)]
pub struct Expectations {
    /// Liveliness tokens that must be present before stepping (`wind-node`, `controller-node`, `recorder`...).
    pub alive: Vec<String>,
    /// Commands are expected (controller kind not `off`).
    pub commands: bool,
    /// Name of the controller in error messages.
    pub controller_name: String,
}

impl Expectations {
    /// From the scenario: always wind-node; controller-node when the controller kind is a built-in one (`hmc`, `power_swivel`, `wind_vanes`); an external
    /// controller is waited for by its first command (it may not declare a liveliness token). `extra` adds
    /// names (the launcher's `--require recorder`).
    pub fn from_scenario(scenario: &Scenario, extra: &[String]) -> Self {
        let mut alive = vec!["wind-node".to_string()];
        let (commands, controller_name) = match scenario.controller.kind {
            ControllerKind::Off => (false, "controller (off)".to_string()),
            ControllerKind::Hmc | ControllerKind::Fmu | ControllerKind::PowerSwivel | ControllerKind::WindVanes => {
                alive.push("controller-node".to_string());
                (true, "controller-node".to_string())
            }
            ControllerKind::External => (true, "external controller".to_string()),
        };
        for e in extra {
            if !alive.contains(e) {
                alive.push(e.clone());
            }
        }
        Self { alive, commands, controller_name }
    }
}

/// How the run ended.
#[derive(Debug)]
pub struct Outcome {
    /// The final status (state Finished, Stopped or Failed).
    pub status: Status,
}

/// Everything the stepping thread owns.
pub struct Stepper {
    /// The scenario in force.
    pub scenario: Scenario,
    /// Run id in status.
    pub run_id: String,
    /// The plant.
    pub sim: Box<dyn Simulator>,
    /// Where the states, status and clock go (sim-server's Zenoh publishers; a test's capture).
    pub pubs: Box<dyn Outputs>,
    /// Valid inputs from the subscribers.
    pub inputs: Receiver<Input>,
    /// Input counters (shared with the subscriber callbacks and the node status).
    pub stats: InputStats,
    /// Names of nodes whose liveliness token is present.
    pub alive: Arc<Mutex<BTreeSet<String>>>,
    /// Control flags.
    pub control: Arc<ControlShared>,
    /// Who must answer.
    pub expect: Expectations,
    /// Show a progress bar (lockstep, on stderr).
    pub progress: bool,
    // --- run-time state ---
    step: u64,
    state_seq: u64,
    status_seq: u64,
    clock_seq: u64,
    wind: Held<WindLoads>,
    command: Held<Command>,
    safe_state: bool,
    last_status: Option<Instant>,
    last_state: RunState,
    run_start: Instant,
    /// When stepping began (the answers to the first state were in) and at which step: the base of
    /// `exchanges_per_s`, which must not include the wait for a late node.
    stepping_since: Option<(Instant, u64)>,
    published_at: Vec<Option<Instant>>,
    jitter: Histogram,
    latency: Histogram,
    plant_time: Histogram,
    lag_s: f64,
    lag_max_s: f64,
    overruns: u64,
    error: Option<String>,
    last_published: Vec<u8>,
    /// The `controller_id` of the first command used: the run's controller. Commands of any other id are
    /// rejected (`other_controller`) for the rest of the run.
    controller_id: Option<String>,
    /// Other controller ids seen (reported once each, at most [`MAX_REPORTED_IMPOSTORS`] kept).
    impostors: BTreeSet<String>,
    /// `hub/motion` samples when the hub moves (`[hub] source` ≠ `none`, issue #20).
    hub: Option<HubInput>,
    /// Nodes answered in this process (issue #16, item 4), and the error that stopped one.
    local: Option<Local>,
    local_failure: Option<String>,
}

/// The moving hub's samples: decoded by the subscriber, applied by step.
struct HubInput {
    rx: Receiver<HubMotion>,
    /// The newest sample received and not yet applied.
    newest: Option<HubMotion>,
}

impl HubInput {
    /// The sample for step `k`. Lockstep: wait for it up to `timeout` (the source publishes step k + 1 while
    /// answering state k, before its wind loads). Real time: the newest sample that arrived for step k or an
    /// earlier one, if any (a sample for a later step is not this state's hub: after a reset to step 0, the
    /// samples of the run before it; they are dropped).
    fn sample_for(&mut self, k: u64, lockstep: bool, timeout: Duration) -> Result<Option<HubMotion>, String> {
        let deadline = Instant::now() + timeout;
        loop {
            while let Ok(m) = self.rx.try_recv() {
                if lockstep && m.step == k {
                    self.newest = None;
                    return Ok(Some(m));
                }
                if lockstep || m.step <= k {
                    self.newest = Some(m);
                }
            }
            if !lockstep {
                return Ok(self.newest.take());
            }
            let now = Instant::now();
            if now >= deadline {
                return Err(format!(
                    "no hub/motion sample for step {k} within {:.1} s: is the hub source running (wind-node with the same [hub] section, or yours)?",
                    timeout.as_secs_f64()
                ));
            }
            match self.rx.recv_timeout(deadline - now) {
                Ok(m) if m.step == k => {
                    self.newest = None;
                    return Ok(Some(m));
                }
                Ok(m) => self.newest = Some(m),
                Err(RecvTimeoutError::Timeout) => {}
                Err(RecvTimeoutError::Disconnected) => return Err("the hub/motion subscriber closed".into()),
            }
        }
    }

    /// Forget every sample received so far (a reset to step 0: they belong to the run before it).
    fn clear(&mut self) {
        while self.rx.try_recv().is_ok() {}
        self.newest = None;
    }
}

/// How many distinct other controller ids are named in the log (the rest are only counted).
pub const MAX_REPORTED_IMPOSTORS: usize = 16;

/// Ring of publication instants, indexed by step modulo its length (for the latency of late answers).
const PUBLISHED_RING: usize = 256;

/// What became of an input offered in lockstep ([`Stepper::offer_lockstep`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Offered {
    Wind(Verdict),
    Command(Verdict),
    /// A command of another controller, refused by [`Stepper::admit_command`].
    Refused,
}

/// Why stepping stopped early.
enum Halt {
    Stop,
    Fail(String),
}

impl Stepper {
    /// A stepper at step 0.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        scenario: Scenario,
        run_id: String,
        sim: Box<dyn Simulator>,
        pubs: Box<dyn Outputs>,
        inputs: Receiver<Input>,
        stats: InputStats,
        alive: Arc<Mutex<BTreeSet<String>>>,
        control: Arc<ControlShared>,
        expect: Expectations,
        progress: bool,
    ) -> Self {
        Self {
            scenario,
            run_id,
            sim,
            pubs,
            inputs,
            stats,
            alive,
            control,
            expect,
            progress,
            step: 0,
            state_seq: 0,
            status_seq: 0,
            clock_seq: 0,
            wind: Held::new(),
            command: Held::new(),
            safe_state: false,
            last_status: None,
            last_state: RunState::Idle,
            run_start: Instant::now(),
            stepping_since: None,
            published_at: vec![None; PUBLISHED_RING],
            jitter: Histogram::new(),
            latency: Histogram::new(),
            plant_time: Histogram::new(),
            lag_s: 0.0,
            lag_max_s: 0.0,
            overruns: 0,
            error: None,
            last_published: Vec::new(),
            controller_id: None,
            impostors: BTreeSet::new(),
            hub: None,
            local: None,
            local_failure: None,
        }
    }

    /// Answer every published state with the in-process nodes ([`crate::local`]) before waiting for the
    /// others.
    pub fn with_local(mut self, local: Local) -> Self {
        self.local = Some(local);
        self
    }

    /// Take the moving hub from `rx` (`hub/motion`, decoded and validated): before advancing from step k the
    /// plant gets the sample of step k + 1 (lockstep: waited for like the answers; real time: the newest).
    pub fn with_hub_input(mut self, rx: Receiver<HubMotion>) -> Self {
        self.hub = Some(HubInput { rx, newest: None });
        self
    }

    fn dt(&self) -> f64 {
        self.scenario.run.exchange_interval
    }

    fn sim_time(&self) -> f64 {
        self.step as f64 * self.dt()
    }

    /// Exchanges per second of wall time since stepping began (0 before).
    fn exchanges_per_s(&self) -> f64 {
        match self.stepping_since {
            Some((at, step)) => {
                let wall = at.elapsed().as_secs_f64();
                if wall > 0.0 {
                    self.step.saturating_sub(step) as f64 / wall
                } else {
                    0.0
                }
            }
            None => 0.0,
        }
    }

    /// Build the current status.
    pub fn status(&self, state: RunState) -> Status {
        Status {
            schema_version: SCHEMA_VERSION,
            seq: self.status_seq,
            run_id: self.run_id.clone(),
            pacing: self.scenario.run.pacing,
            state,
            step: self.step,
            sim_time: self.sim_time(),
            duration: self.scenario.run.duration,
            real_time_factor: self.scenario.run.real_time_factor,
            safe_state: self.safe_state,
            nodes_alive: self.alive.lock().map(|a| a.iter().cloned().collect()).unwrap_or_default(),
            inputs: self.stats.snapshot(),
            timing: Timing {
                jitter_p50_us: self.jitter.quantile_us(0.5),
                jitter_p99_us: self.jitter.quantile_us(0.99),
                jitter_max_us: self.jitter.max_us(),
                lag_s: self.lag_s,
                overruns: self.overruns,
                exchanges_per_s: self.exchanges_per_s(),
                plant_step_us: self.plant_time.mean_us(),
                lag_max_s: self.lag_max_s,
                command_latency_p50_us: self.latency.quantile_us(0.5),
                command_latency_p99_us: self.latency.quantile_us(0.99),
                command_latency_max_us: self.latency.max_us(),
            },
            error: self.error.clone(),
        }
    }

    fn record_latency(&mut self, c: &Arrival<Command>) {
        if let Some(at) = self.published_at[(c.msg.step as usize) % PUBLISHED_RING] {
            // Only an answer to a state already published and still in the ring: a command for a future
            // step (wrong_step) would otherwise be timed against an old publication of its ring slot.
            let s = c.msg.step;
            if s <= self.step && s.saturating_add(PUBLISHED_RING as u64) > self.step && c.at >= at {
                self.latency.record(c.at - at);
            }
        }
    }

    /// Count a valid message once its verdict is known: accepted (fresh or late), stale or wrong_step,
    /// each together with `received` (the subscriber callbacks only count what they reject).
    fn count(&self, topic: &str, verdict: Verdict, step: u64) {
        match verdict {
            Verdict::Fresh => self.stats.received_accepted(topic, false),
            Verdict::Late => self.stats.received_accepted(topic, true),
            Verdict::Stale => self.stats.received_stale(topic),
            Verdict::Future => self.stats.received_rejected(
                topic,
                &Rejection::new(
                    if topic == WIND_TOPIC { "WindLoads" } else { "Command" },
                    RejectReason::WrongStep,
                    format!("answers step {step}, but the plant is at step {}", self.step),
                ),
            ),
        }
    }

    /// Take every input waiting in the channel without using it (the run is not stepping): each counts
    /// as received and stale.
    fn drain_unused(&self) {
        while let Ok(input) = self.inputs.try_recv() {
            self.stats.received_stale(match input {
                Input::Wind(_) => WIND_TOPIC,
                Input::Command(_) => COMMAND_TOPIC,
            });
        }
    }

    /// The controller lock: false (and counted `other_controller`, the id named once in the log) for a
    /// command whose `controller_id` is not the run's controller and that would otherwise be used (one for
    /// a past or future step is left to be counted stale or wrong_step as any other). The run's controller
    /// is the first whose command is used ([`Stepper::lock_controller`]); before that, every valid command
    /// may compete.
    fn admit_command(&mut self, c: &Arrival<Command>) -> bool {
        let Some(locked) = &self.controller_id else { return true };
        if &c.msg.controller_id == locked {
            return true;
        }
        let would_use = match self.scenario.run.pacing {
            Pacing::Lockstep => self.command.would_use_lockstep(c.msg.step, self.step),
            Pacing::RealTime => self.command.would_use_realtime(c.msg.step, self.step),
        };
        if !would_use {
            return true;
        }
        let other = &c.msg.controller_id;
        if self.impostors.len() < MAX_REPORTED_IMPOSTORS && self.impostors.insert(other.clone()) {
            tracing::warn!(
                "controller/command from controller_id `{other}` at step {}: refused, this run's controller is                  `{locked}` (every further command of another id is counted in rejected.other_controller; on a                  shared bus any client can publish, docs/security.md)",
                self.step
            );
        }
        self.stats.received_rejected(
            COMMAND_TOPIC,
            &Rejection::new(
                "Command",
                RejectReason::OtherController,
                format!("controller_id `{other}` is not this run's controller `{locked}`"),
            ),
        );
        false
    }

    /// After a command was used: the first one locks the run onto its `controller_id`.
    fn lock_controller(&mut self, verdict: Verdict) {
        if self.controller_id.is_none() && matches!(verdict, Verdict::Fresh | Verdict::Late) {
            if let Some(id) = self.command.get().map(|c| c.controller_id.clone()) {
                tracing::info!("controller `{id}` answered step {}: the run is locked onto it", self.step);
                self.controller_id = Some(id);
            }
        }
    }

    /// Inputs that arrive while the run is paused (or not started). Before the first state and in real
    /// time they are not used (counted stale; real time re-anchors its clock and holds the newest command
    /// again on resume); in lockstep, once a state is out, each is classified against it as in
    /// [`Stepper::wait_for_answers`], so a fresh answer is held for the exchange that resumes.
    fn absorb_while_paused(&mut self) {
        if self.scenario.run.pacing != Pacing::Lockstep || self.last_published.is_empty() {
            self.drain_unused();
            return;
        }
        let k = self.step;
        while let Ok(input) = self.inputs.try_recv() {
            self.offer_lockstep(input, k);
        }
    }

    /// Lockstep: classify one input against state `k` — hold a fresh answer, count every verdict, lock onto
    /// the controller — as the wait for answers and the pause both do.
    fn offer_lockstep(&mut self, input: Input, k: u64) -> Offered {
        match input {
            Input::Wind(a) => {
                let s = a.msg.step;
                let v = self.wind.offer_lockstep(a, k);
                self.count(WIND_TOPIC, v, s);
                Offered::Wind(v)
            }
            Input::Command(a) => {
                if !self.admit_command(&a) {
                    return Offered::Refused;
                }
                let s = a.msg.step;
                if s == k {
                    self.record_latency(&a);
                }
                let v = self.command.offer_lockstep(a, k);
                self.count(COMMAND_TOPIC, v, s);
                self.lock_controller(v);
                Offered::Command(v)
            }
        }
    }

    fn advance(&mut self) -> Result<(), Halt> {
        if let Some(e) = self.local_failure.take() {
            return Err(Halt::Fail(e));
        }
        let wind = self.wind.get().cloned().unwrap_or_else(|| WindLoads {
            schema_version: SCHEMA_VERSION,
            step: self.step,
            sim_time: self.sim_time(),
            ..Default::default()
        });
        let command = if self.safe_state || !self.expect.commands { None } else { self.command.get().cloned() };
        if let Some(hub) = self.hub.as_mut() {
            let lockstep = self.scenario.run.pacing == Pacing::Lockstep;
            let timeout = Duration::from_secs_f64(self.scenario.run.lockstep_timeout);
            match hub.sample_for(self.step + 1, lockstep, timeout) {
                Ok(Some(m)) => self.sim.set_hub(&m),
                Ok(None) => {}
                Err(e) => return Err(Halt::Fail(e)),
            }
        }
        let t = Instant::now();
        let r = self.sim.advance(&wind, command.as_ref());
        self.plant_time.record(t.elapsed());
        match r {
            Ok(()) => {
                self.step += 1;
                Ok(())
            }
            Err(e) => Err(Halt::Fail(format!(
                "plant failed advancing step {} (t = {:.3} s): {e}; the last good state was published",
                self.step,
                self.sim_time()
            ))),
        }
    }

    fn handle_reset(&mut self) {
        if self.control.reset.swap(false, Ordering::SeqCst) {
            self.sim.reset();
            self.step = 0;
            self.wind.clear();
            self.command.clear();
            // State 0 is at the nominal hub again; a sample held from before the reset is not its hub.
            if let Some(hub) = self.hub.as_mut() {
                hub.clear();
            }
            self.safe_state = false;
            tracing::info!("reset to step 0 (paused)");
            self.publish_state();
        }
    }

    /// Wait while paused (or not started), publishing status; false when a stop was requested.
    fn hold_while_paused(&mut self) -> bool {
        loop {
            self.handle_reset();
            if self.control.stop_requested() {
                return false;
            }
            let started = self.control.started.load(Ordering::SeqCst);
            let paused = self.control.paused.load(Ordering::SeqCst);
            if started && !paused {
                return true;
            }
            let state = if started { RunState::Paused } else { RunState::Idle };
            self.publish_status(state, false);
            // Take inputs meanwhile so that the channel never grows. In lockstep the answers to the state
            // just published (or to state 0 after a reset) are kept: the nodes answered it before or during
            // the pause and will not answer it again, so the exchange completes on resume.
            self.absorb_while_paused();
            std::thread::sleep(Duration::from_millis(10));
        }
    }

    /// Wait until every expected liveliness token is present.
    fn wait_for_nodes(&mut self) -> Result<(), Halt> {
        let timeout = Duration::from_secs_f64(self.scenario.run.startup_timeout);
        let start = Instant::now();
        let mut logged = false;
        loop {
            let missing: Vec<String> = {
                let alive = self.alive.lock().map(|a| a.clone()).unwrap_or_default();
                self.expect.alive.iter().filter(|n| !alive.contains(*n)).cloned().collect()
            };
            if missing.is_empty() {
                tracing::info!("nodes alive: {}", self.expect.alive.join(", "));
                // A node declares its subscribers around the time of its token; give the declarations
                // time to reach this router so that state 0 is not missed (and then re-sent).
                std::thread::sleep(Duration::from_millis(SETTLE_MS));
                return Ok(());
            }
            if self.control.stop_requested() {
                return Err(Halt::Stop);
            }
            if start.elapsed() >= timeout {
                // hmc's own nodes are started as `hmc <name>`; any other name is a node of the user's
                // (an external controller given to --require), whose token may also have been dropped
                // by an access-control list (the HIL configs allow only hmc's node names).
                let own = ["wind-node", "controller-node", "recorder", "live-bridge"];
                let hint = match missing.iter().find(|n| own.contains(&n.as_str())) {
                    Some(n) => format!("start {} (e.g. `hmc {n}`)", if missing.len() == 1 { "it" } else { "them" }),
                    None => "is the node running with this run prefix, and does it declare its liveliness token \
                             alive/<name>? (an access-control list may drop tokens of other names, \
                             docs/controller-contract.md)"
                        .to_string(),
                };
                return Err(Halt::Fail(format!(
                    "startup: {} not alive after {:.1} s (run.startup_timeout); {hint}",
                    missing.join(", "),
                    timeout.as_secs_f64(),
                )));
            }
            if !logged && start.elapsed() > Duration::from_millis(500) {
                tracing::info!("waiting for {}", missing.join(", "));
                logged = true;
            }
            self.publish_status(RunState::Idle, false);
            self.drain_unused();
            std::thread::sleep(Duration::from_millis(5));
        }
    }

    /// Run to the end. Never panics on bad input; the outcome's status says how it ended.
    pub fn run(mut self) -> Outcome {
        self.run_start = Instant::now();
        self.publish_status(RunState::Idle, true);
        let result = self.wait_for_nodes().and_then(|()| {
            if !self.hold_while_paused() {
                return Err(Halt::Stop);
            }
            self.run_start = Instant::now();
            match self.scenario.run.pacing {
                Pacing::Lockstep => self.run_lockstep(),
                Pacing::RealTime => self.run_realtime(),
            }
        });
        let state = match result {
            Ok(()) => RunState::Finished,
            Err(Halt::Stop) => RunState::Stopped,
            Err(Halt::Fail(e)) => {
                tracing::error!("{e}");
                self.error = Some(e);
                RunState::Failed
            }
        };
        if self.progress {
            eprintln!();
        }
        // What is still queued was never used: count it, so that the final counters add up.
        self.drain_unused();
        self.publish_status(state, true);
        Outcome { status: self.status(state) }
    }

    fn progress_bar(&self) -> Option<indicatif::ProgressBar> {
        if !self.progress {
            return None;
        }
        let n = self.scenario.run.exchanges();
        let pb = indicatif::ProgressBar::new(n);
        pb.set_draw_target(indicatif::ProgressDrawTarget::stderr_with_hz(10));
        if let Ok(style) = indicatif::ProgressStyle::with_template(
            "{spinner} sim {msg} [{bar:40}] {percent:>3}% elapsed {elapsed_precise} eta {eta}",
        ) {
            pb.set_style(style.progress_chars("=> "));
        }
        Some(pb)
    }

    // --------------------------------------------------------------------------------------------
    // Lockstep
    // --------------------------------------------------------------------------------------------
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(step: u64) -> HubMotion {
        HubMotion { schema_version: SCHEMA_VERSION, seq: step, step, source: "file".into(), ..Default::default() }
    }

    #[test]
    fn real_time_takes_no_hub_sample_of_a_later_step_and_a_reset_forgets_the_held_one() {
        let (tx, rx) = std::sync::mpsc::channel();
        let mut hub = HubInput { rx, newest: None };
        let wait = Duration::from_millis(1);
        // Samples of the run before a reset (steps 537, 538) are not the hub of step 1.
        tx.send(sample(537)).unwrap();
        tx.send(sample(538)).unwrap();
        assert_eq!(hub.sample_for(1, false, wait).unwrap(), None);
        // The newest sample of the step or an earlier one is taken.
        tx.send(sample(1)).unwrap();
        tx.send(sample(2)).unwrap();
        assert_eq!(hub.sample_for(2, false, wait).unwrap().map(|m| m.step), Some(2));
        assert_eq!(hub.sample_for(3, false, wait).unwrap(), None, "none new: the plant holds the last");
        // A reset forgets what arrived before it, in either pacing.
        tx.send(sample(4)).unwrap();
        hub.clear();
        assert_eq!(hub.sample_for(4, false, wait).unwrap(), None);
        tx.send(sample(7)).unwrap();
        hub.clear();
        assert!(hub.sample_for(7, true, wait).is_err(), "lockstep waits for a sample sent after the reset");
        // Lockstep takes exactly its step.
        tx.send(sample(9)).unwrap();
        tx.send(sample(8)).unwrap();
        assert_eq!(hub.sample_for(8, true, wait).unwrap().map(|m| m.step), Some(8));
    }
}
