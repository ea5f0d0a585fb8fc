//! The pacing rules without a network: a [`Stepper`] on a stand-in plant, its outputs captured by an
//! [`Outputs`] that answers each published state the way a test's nodes would, straight into the input
//! channel. (The same rules over real Zenoh sessions are tested end to end in `tests/runtime_*.rs`.)

use std::sync::mpsc::Sender;

use hmc_messages::{decode, InputCounters};

use super::*;

/// A plant that only counts: it remembers the command it was advanced with at each step.
struct CountingPlant {
    step: u64,
    commands: Arc<Mutex<Vec<Option<Command>>>>,
}

impl Simulator for CountingPlant {
    fn reset(&mut self) {
        self.step = 0;
    }

    fn advance(&mut self, _wind: &WindLoads, command: Option<&Command>) -> Result<(), String> {
        self.step += 1;
        if let Ok(mut c) = self.commands.lock() {
            c.push(command.cloned());
        }
        Ok(())
    }

    fn observe(&self) -> PlantState {
        PlantState::default()
    }
}

/// What the test's "nodes" send when a state is published.
type Nodes = Box<dyn FnMut(&PlantState) -> Vec<Input> + Send>;

/// The stepping thread's outputs, decoded and kept; each state is answered by `nodes` before `state` returns.
struct Capture {
    states: Arc<Mutex<Vec<PlantState>>>,
    inputs: Sender<Input>,
    nodes: Nodes,
}

impl Outputs for Capture {
    fn state(&mut self, payload: Vec<u8>) -> Result<(), String> {
        let s: PlantState = decode(&payload).map_err(|e| e.to_string())?;
        for i in (self.nodes)(&s) {
            let _ = self.inputs.send(i);
        }
        if let Ok(mut v) = self.states.lock() {
            v.push(s);
        }
        Ok(())
    }

    fn status(&mut self, payload: Vec<u8>) {
        assert!(decode::<Status>(&payload).is_ok(), "every status decodes");
    }

    fn clock(&mut self, payload: Vec<u8>) {
        assert!(decode::<Clock>(&payload).is_ok(), "every clock decodes");
    }
}

fn wind(step: u64) -> Input {
    Input::Wind(Arrival {
        msg: WindLoads { schema_version: SCHEMA_VERSION, step, ..Default::default() },
        at: Instant::now(),
    })
}

fn command(step: u64) -> Input {
    let msg = Command {
        schema_version: SCHEMA_VERSION,
        seq: step,
        step,
        controller_id: "test-controller".into(),
        ..Default::default()
    };
    Input::Command(Arrival { msg, at: Instant::now() })
}

/// 20 exchanges of 10 ms with the HMC (so a controller is expected), short timeouts.
fn scenario(pacing: Pacing) -> Scenario {
    let mut s = Scenario::default();
    s.run.pacing = pacing;
    s.run.duration = 0.2;
    s.run.exchange_interval = 0.01;
    s.run.lockstep_timeout = 0.3;
    s.run.startup_timeout = 0.3;
    s.run.watchdog_timeout = 0.05;
    s.controller.kind = ControllerKind::Hmc;
    s
}

struct Ran {
    outcome: Outcome,
    states: Vec<PlantState>,
    commands: Vec<Option<Command>>,
}

impl Ran {
    fn counters(&self, topic: &str) -> InputCounters {
        self.outcome.status.inputs.iter().find(|i| i.topic == topic).cloned().unwrap_or_default()
    }
}

/// Run `s` to its end on its own thread (real-time pacing raises the thread's priority), with the nodes named
/// in `alive` present and `nodes` answering.
fn run(s: Scenario, alive: &[&str], nodes: Nodes) -> Ran {
    let (tx, rx) = std::sync::mpsc::channel();
    let states = Arc::new(Mutex::new(Vec::new()));
    let commands = Arc::new(Mutex::new(Vec::new()));
    let capture = Capture { states: states.clone(), inputs: tx, nodes };
    let plant = CountingPlant { step: 0, commands: commands.clone() };
    let alive = Arc::new(Mutex::new(alive.iter().map(|n| n.to_string()).collect::<BTreeSet<_>>()));
    let control = Arc::new(ControlShared::new(false, Status::default(), serde_json::Value::Null));
    let expect = Expectations::from_scenario(&s, &[]);
    let stepper = Stepper::new(
        s,
        "pacing-test".into(),
        Box::new(plant),
        Box::new(capture),
        rx,
        InputStats::new(),
        alive,
        control,
        expect,
        false,
    );
    let outcome = std::thread::spawn(move || stepper.run()).join().expect("the stepping thread does not panic");
    let states = states.lock().map(|v| v.clone()).unwrap_or_default();
    let commands = commands.lock().map(|v| v.clone()).unwrap_or_default();
    Ran { outcome, states, commands }
}

const NODES: [&str; 2] = ["wind-node", "controller-node"];

#[test]
fn lockstep_advances_once_per_answered_state_with_that_states_command() {
    let r = run(scenario(Pacing::Lockstep), &NODES, Box::new(|s| vec![wind(s.step), command(s.step)]));
    assert_eq!(r.outcome.status.state, RunState::Finished, "{:?}", r.outcome.status.error);
    assert_eq!(r.outcome.status.step, 20);
    // States 0..=20, each once, seq consecutive (none was re-sent: every one was answered at once).
    let steps: Vec<u64> = r.states.iter().map(|s| s.step).collect();
    assert_eq!(steps, (0..=20).collect::<Vec<_>>());
    assert!(r.states.iter().enumerate().all(|(i, s)| s.seq == i as u64));
    // Advance k used the command answering state k.
    assert_eq!(r.commands.len(), 20);
    for (k, c) in r.commands.iter().enumerate() {
        assert_eq!(c.as_ref().map(|c| c.step), Some(k as u64), "advance {k}");
    }
    let (w, c) = (r.counters(WIND_TOPIC), r.counters(COMMAND_TOPIC));
    assert_eq!((w.received, w.accepted, c.received, c.accepted), (21, 21, 21, 21));
    assert_eq!((c.stale, c.late, c.missing), (0, 0, 0));
}

#[test]
fn lockstep_refuses_answers_to_other_steps_and_waits_for_the_right_one() {
    // Each state gets a command for two steps ahead (refused: wrong_step), a repeat of the previous command
    // (stale), then the right one.
    let nodes = Box::new(|s: &PlantState| {
        let mut v = vec![command(s.step + 2)];
        if s.step > 0 {
            v.push(command(s.step - 1));
        }
        v.extend([wind(s.step), command(s.step)]);
        v
    });
    let r = run(scenario(Pacing::Lockstep), &NODES, nodes);
    assert_eq!(r.outcome.status.state, RunState::Finished, "{:?}", r.outcome.status.error);
    assert!(r.commands.iter().enumerate().all(|(k, c)| c.as_ref().map(|c| c.step) == Some(k as u64)));
    let c = r.counters(COMMAND_TOPIC);
    assert_eq!(c.accepted, 21);
    assert_eq!(c.rejected.get("wrong_step").copied(), Some(21), "{c:?}");
    // The repeats of the answer to state k − 1, sent while the plant waits at k: stale, states 1..=20.
    assert_eq!(c.stale, 20, "{c:?}");
    assert_eq!(c.received, c.accepted + c.stale + 21, "the counters partition what was received: {c:?}");
}

#[test]
fn lockstep_fails_naming_the_silent_node_and_the_step() {
    // The controller stops answering at step 7: the run fails after run.lockstep_timeout, at step 7.
    let nodes =
        Box::new(|s: &PlantState| if s.step < 7 { vec![wind(s.step), command(s.step)] } else { vec![wind(s.step)] });
    let r = run(scenario(Pacing::Lockstep), &NODES, nodes);
    assert_eq!(r.outcome.status.state, RunState::Failed);
    let e = r.outcome.status.error.clone().unwrap_or_default();
    assert!(e.contains("controller-node") && e.contains("step 7"), "{e}");
    assert_eq!(r.outcome.status.step, 7);
    assert_eq!(r.commands.len(), 7, "the plant did not advance without the command");
}

#[test]
fn a_node_missing_at_startup_fails_the_run_before_state_0_naming_it() {
    let r = run(scenario(Pacing::Lockstep), &["controller-node"], Box::new(|s| vec![wind(s.step), command(s.step)]));
    assert_eq!(r.outcome.status.state, RunState::Failed);
    let e = r.outcome.status.error.clone().unwrap_or_default();
    assert!(e.contains("wind-node not alive") && e.contains("run.startup_timeout"), "{e}");
    assert!(r.states.is_empty(), "no state published before every node is up");
}

#[test]
fn real_time_trips_the_safe_state_when_the_controller_falls_silent_and_keeps_stepping() {
    // Commands for steps 0..5 only; the watchdog (50 ms = 5 exchanges) then trips the safe state, and the
    // run goes on to its end (50 exchanges, 0.5 s on the wall clock) with the wind alone. Only what no
    // scheduling delay can change is asserted: where the trip falls depends on the wall clock.
    let mut sc = scenario(Pacing::RealTime);
    sc.run.duration = 0.5;
    let nodes =
        Box::new(|s: &PlantState| if s.step < 5 { vec![wind(s.step), command(s.step)] } else { vec![wind(s.step)] });
    let r = run(sc, &NODES, nodes);
    assert_eq!(r.outcome.status.state, RunState::Finished, "{:?}", r.outcome.status.error);
    assert_eq!(r.outcome.status.step, 50);
    assert!(r.outcome.status.safe_state, "the run ends in the safe state");
    let first_safe = r.states.iter().position(|s| s.flags.safe_state).expect("a state in the safe state");
    assert!(first_safe > 0, "state 0 answers with a command");
    assert!(r.states[first_safe..].iter().all(|s| s.flags.safe_state), "no command came back: it stays tripped");
    // The plant got the controller's command first and the safe state (no command) at the end.
    assert!(r.commands.first().is_some_and(|c| c.as_ref().is_some_and(|c| c.step == 0)));
    assert!(r.commands.last().is_some_and(|c| c.is_none()), "safe state: the plant holds its safe references");
    assert!(r.counters(COMMAND_TOPIC).missing > 0, "the silent exchanges are counted missing");
}
