//! Fault injection on the node processes (issue 7): SIGKILL mid-run, SIGSTOP/SIGCONT (a hung node) and
//! restart of wind-node, controller-node and recorder, in lockstep and in real time. Real processes on a
//! free loopback port; every wait is bounded in time; every process is killed when its handle drops.
//!
//! Expected (docs/RELIABILITY.md): sim-server never crashes; every plant state it publishes is valid and
//! finite; in real time a lost or hung controller puts the actuators in the safe state within 200 ms and
//! control resumes when it returns (a lost wind node is bridged by the zero-order hold of its last loads,
//! counted as `missing`); in lockstep a lost node stops the run with an error naming the node and the step
//! (`run.on_node_loss = "fail"`) or is waited for (`"wait"`); the recording keeps every plant state
//! received before the fault.

use crate::common;
use crate::faults;

use std::time::{Duration, Instant};

use faults::{advances, cont, poll, recorded_states, seq_lost, sets, stop, Run, Watch};

// ------------------------------------------------------------------------------------------------
// Lockstep
// ------------------------------------------------------------------------------------------------

/// Lockstep, `on_node_loss = "fail"`: SIGKILL of wind-node, then (another run) of controller-node, mid-run.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn lockstep_a_killed_node_fails_the_run_cleanly_naming_node_and_step() {
    let started = Instant::now();
    let mut lost_total = 0;
    for victim in ["wind-node", "controller-node"] {
        let mut run = Run::start(&format!("ls-kill-{victim}"), sets("lockstep", 120.0, &["run.lockstep_timeout=1.0"]));
        let session = run.net.session().await;
        let w = Watch::new(&session, &run.net.topics()).await;
        assert!(poll(Duration::from_secs(40), || w.count() > 300), "lockstep stepping\n{}", run.logs());
        let killed_at_step = w.last().map(|s| s.step).unwrap_or(0);
        match victim {
            "wind-node" => run.wind.kill(),
            _ => run.controller.kill(),
        }
        let exit = run.server.wait_exit(Duration::from_secs(15));
        let log = run.server.log();
        let exit = exit.unwrap_or_else(|| panic!("sim-server did not stop after losing {victim}\n{}", run.logs()));
        assert!(!exit.success(), "a lost node in lockstep is a failed run\n{log}");
        assert!(exit.code().is_some(), "sim-server exited by a signal (crashed?): {exit:?}\n{log}");
        let needle = format!("lockstep: {victim} did not answer plant state step ");
        let line =
            log.lines().find(|l| l.contains(&needle)).unwrap_or_else(|| panic!("no error naming {victim}:\n{log}"));
        let step: u64 = line
            .split(&needle)
            .nth(1)
            .and_then(|r| r.split_whitespace().next())
            .and_then(|s| s.parse().ok())
            .expect("a step number");
        assert!(step >= killed_at_step, "the step named ({step}) is after the kill ({killed_at_step})");
        let st = w.status().expect("a final status");
        assert_eq!(st.state, hmc_messages::RunState::Failed, "{st:?}");
        assert!(
            st.error.as_deref().is_some_and(|e| e.contains(victim) && e.contains(&format!("step {step}"))),
            "{:?}",
            st.error
        );
        // The recorder sees the failed status, drains and closes the file: every state up to the failure.
        assert!(
            run.recorder.wait_exit(Duration::from_secs(10)).is_some(),
            "recorder exits with the run\n{}",
            run.logs()
        );
        let (states, complete) = recorded_states(&run.mcap, &run.net.topics()).expect("the recording opens");
        assert!(complete, "the recording was closed properly");
        let lost = seq_lost(&states);
        assert_eq!(lost, 0, "plant states lost in the recording");
        assert_eq!(states.first().map(|s| s.1), Some(0), "the recording starts at step 0");
        assert_eq!(
            states.iter().map(|s| s.1).max(),
            Some(step),
            "the recording holds every state up to the failed step"
        );
        assert_eq!(w.invalid.load(std::sync::atomic::Ordering::Relaxed), 0, "every published state valid");
        lost_total += lost;
    }
    faults::report(
        "faults_nodes_lockstep_kill",
        &[
            ("faults injected", 2),
            ("server crashes", 0),
            ("runs failed cleanly naming node and step", 2),
            ("recorded plant states lost", lost_total),
            ("nan states", 0),
        ],
        started.elapsed(),
    );
}

/// Lockstep, `on_node_loss = "wait"`: hang (SIGSTOP 1.5 s, SIGCONT) and kill + restart of wind-node and
/// controller-node; the server waits each time and the run completes with every state recorded.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn lockstep_with_wait_survives_hung_and_restarted_nodes() {
    let started = Instant::now();
    let mut run =
        Run::start("ls-wait", sets("lockstep", 40.0, &["run.lockstep_timeout=0.5", "run.on_node_loss=\"wait\""]));
    let session = run.net.session().await;
    let w = Watch::new(&session, &run.net.topics()).await;
    assert!(poll(Duration::from_secs(40), || w.count() > 200), "lockstep stepping\n{}", run.logs());
    let mut faults_injected = 0;
    let mut replacements = Vec::new();
    for victim in ["wind-node", "controller-node"] {
        // Hung: no progress while stopped, progress after SIGCONT.
        {
            let p = if victim == "wind-node" { &run.wind } else { &run.controller };
            stop(p);
        }
        faults_injected += 1;
        tokio::time::sleep(Duration::from_millis(300)).await;
        let frozen = w.last().map(|s| s.step);
        tokio::time::sleep(Duration::from_millis(1200)).await;
        assert_eq!(w.last().map(|s| s.step), frozen, "lockstep must not advance without {victim}");
        assert!(run.server.running(), "sim-server waits for a hung {victim}\n{}", run.logs());
        {
            let p = if victim == "wind-node" { &run.wind } else { &run.controller };
            cont(p);
        }
        assert!(advances(&w, 100, Duration::from_secs(20)), "stepping again after SIGCONT of {victim}\n{}", run.logs());
        // Killed, then a new process of the same node.
        if victim == "wind-node" {
            run.wind.kill();
        } else {
            run.controller.kill();
        }
        faults_injected += 1;
        tokio::time::sleep(Duration::from_millis(800)).await;
        assert!(run.server.running(), "sim-server waits for a killed {victim}\n{}", run.logs());
        let frozen = w.last().map(|s| s.step);
        replacements.push(run.respawn(victim));
        assert!(
            advances(&w, 100, Duration::from_secs(30)),
            "a restarted {victim} resumes the run (frozen at {frozen:?})\n{}",
            run.logs()
        );
    }
    let exit =
        run.server.wait_exit(Duration::from_secs(90)).unwrap_or_else(|| panic!("run did not finish\n{}", run.logs()));
    assert!(exit.success(), "the run completes after every fault\n{}", run.logs());
    let log = run.server.log();
    assert!(log.contains("waiting (run.on_node_loss = wait)"), "the wait is logged\n{log}");
    assert!(run.recorder.wait_exit(Duration::from_secs(10)).is_some(), "recorder exits with the run");
    let (states, complete) = recorded_states(&run.mcap, &run.net.topics()).expect("recording");
    assert!(complete, "recording closed properly");
    let lost = seq_lost(&states);
    assert_eq!(lost, 0, "plant states lost in the recording");
    let last = states.iter().map(|s| s.1).max().unwrap_or(0);
    assert!(last >= 3999, "every state of the 40 s run (4000 exchanges) recorded, last step {last}");
    assert_eq!(w.invalid.load(std::sync::atomic::Ordering::Relaxed), 0, "every published state valid");
    drop(replacements);
    faults::report(
        "faults_nodes_lockstep_wait",
        &[
            ("faults injected", faults_injected),
            ("server crashes", 0),
            ("runs completed", 1),
            ("recorded plant states lost", lost),
            ("nan states", 0),
        ],
        started.elapsed(),
    );
}

/// Lockstep: the recorder hung (SIGSTOP 1 s) then killed, then restarted; the run never stops for it.
/// The killed recorder's file is truncated (no footer) but keeps the states up to its last flush.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn lockstep_recorder_loss_never_stops_the_run() {
    let started = Instant::now();
    // Long enough that the run is still stepping after the hang, the flushes and the kill at any speed: the
    // waits below take ≥ 3.4 s, and an idle machine steps lockstep at ≈ 2,600 exchanges/s (60 s of it were
    // over before the kill; 150 s is 15,000 exchanges, enough up to ≈ 5,000 exchanges/s).
    let mut run = Run::start("ls-rec", sets("lockstep", 150.0, &[]));
    let session = run.net.session().await;
    let w = Watch::new(&session, &run.net.topics()).await;
    assert!(poll(Duration::from_secs(40), || w.count() > 300), "lockstep stepping\n{}", run.logs());
    stop(&run.recorder);
    tokio::time::sleep(Duration::from_millis(1000)).await;
    cont(&run.recorder);
    assert!(advances(&w, 200, Duration::from_secs(20)), "stepping after the recorder's SIGCONT\n{}", run.logs());
    // Wait for a flush (0.5 s interval) so that the recorder has something on disk, note the step, kill.
    tokio::time::sleep(Duration::from_millis(1200)).await;
    let before_kill = w.last().map(|s| s.step).unwrap_or(0);
    run.recorder.kill();
    assert!(advances(&w, 200, Duration::from_secs(20)), "stepping after the recorder's SIGKILL\n{}", run.logs());
    let mut second = run.respawn("recorder");
    let exit =
        run.server.wait_exit(Duration::from_secs(90)).unwrap_or_else(|| panic!("run did not finish\n{}", run.logs()));
    assert!(exit.success(), "the run completes without its recorder\n{}", run.logs());
    let (states, complete) =
        recorded_states(&run.mcap, &run.net.topics()).expect("a killed recorder's file still opens");
    assert!(!complete, "a SIGKILLed recorder cannot write the footer");
    let lost_before = seq_lost(&states);
    let kept = states.iter().map(|s| s.1).max().unwrap_or(0);
    // Everything up to ~one flush interval before the kill is on disk, without a hole. (The hang itself may
    // cost the states the router could not deliver while the recorder was stopped: none in practice.)
    assert!(kept + 1500 >= before_kill, "kept up to step {kept}, killed at step ≥ {before_kill}");
    assert!(second.wait_exit(Duration::from_secs(10)).is_some(), "the second recorder exits with the run");
    let (states2, complete2) =
        recorded_states(&run.dir.join("run-2.mcap"), &run.net.topics()).expect("second recording");
    assert!(complete2 && !states2.is_empty(), "the restarted recorder closes its file properly");
    assert_eq!(seq_lost(&states2), 0, "no plant state lost by the restarted recorder");
    assert_eq!(w.invalid.load(std::sync::atomic::Ordering::Relaxed), 0, "every published state valid");
    faults::report(
        "faults_nodes_lockstep_recorder",
        &[
            ("faults injected", 3),
            ("server crashes", 0),
            ("runs completed", 1),
            ("recorded plant states lost before the kill", lost_before),
            ("nan states", 0),
        ],
        started.elapsed(),
    );
}

// ------------------------------------------------------------------------------------------------
// Real time
// ------------------------------------------------------------------------------------------------

/// Real time: the controller hung (SIGSTOP) and killed; the safe state within 200 ms each time, control
/// back when it continues or a new one starts.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn realtime_hung_or_killed_controller_trips_the_safe_state_within_200ms_and_recovers() {
    let started = Instant::now();
    let mut run = Run::start("rt-ctrl", sets("real_time", 600.0, &[]));
    let (session, w) = run.under_control().await;
    let mut worst = Duration::ZERO;
    // Hung.
    let t = Instant::now();
    stop(&run.controller);
    assert!(
        poll(Duration::from_secs(2), || w.first_after(t, true).is_some()),
        "safe state after SIGSTOP\n{}",
        run.logs()
    );
    let d = w.first_after(t, true).map(|s| s.at - t).unwrap_or_default();
    worst = worst.max(d);
    // Watchdog 100 ms (run.watchdog_timeout) + one 10 ms exchange + delivery to this test: goal 200 ms.
    assert!(d <= Duration::from_millis(200), "safe state {d:?} after SIGSTOP");
    tokio::time::sleep(Duration::from_millis(800)).await;
    let t = Instant::now();
    cont(&run.controller);
    assert!(
        poll(Duration::from_secs(5), || w.first_after(t, false).is_some()),
        "control back after SIGCONT\n{}",
        run.logs()
    );
    // Killed, then restarted.
    assert!(poll(Duration::from_secs(5), || w.last().is_some_and(|s| !s.safe)), "steady control");
    let t = Instant::now();
    run.controller.kill();
    assert!(
        poll(Duration::from_secs(2), || w.first_after(t, true).is_some()),
        "safe state after SIGKILL\n{}",
        run.logs()
    );
    let d = w.first_after(t, true).map(|s| s.at - t).unwrap_or_default();
    worst = worst.max(d);
    assert!(d <= Duration::from_millis(200), "safe state {d:?} after SIGKILL");
    let t = Instant::now();
    let _second = run.respawn("controller-node");
    assert!(
        poll(Duration::from_secs(20), || w.first_after(t, false).is_some()),
        "control back with a new controller\n{}",
        run.logs()
    );
    assert!(run.server.running(), "sim-server never exits on a controller loss\n{}", run.logs());
    assert!(common::control(&session, &run.net.topics(), "stop").await.ok);
    let exit = run.server.wait_exit(Duration::from_secs(10)).expect("stopped");
    assert!(exit.success(), "{}", run.logs());
    assert!(run.recorder.wait_exit(Duration::from_secs(10)).is_some());
    let (states, complete) = recorded_states(&run.mcap, &run.net.topics()).expect("recording");
    assert!(complete, "recording closed properly");
    let lost = seq_lost(&states);
    assert_eq!(w.invalid.load(std::sync::atomic::Ordering::Relaxed), 0, "every published state valid");
    faults::report(
        "faults_nodes_realtime_controller",
        &[
            ("faults injected", 2),
            ("server crashes", 0),
            ("safe state entered", 2),
            ("worst safe-state delay ms", worst.as_millis() as u64),
            ("recorded plant states lost", lost),
            ("nan states", 0),
        ],
        started.elapsed(),
    );
}

/// Real time: wind-node hung then killed and restarted; the recorder hung then killed. The server keeps
/// its schedule throughout (zero-order hold of the last loads, counted as `missing`), the wind loads come
/// back with the node, and no actuator safe state is triggered by a wind or recorder loss.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn realtime_wind_and_recorder_losses_never_stop_the_schedule() {
    let started = Instant::now();
    let mut run = Run::start("rt-wind", sets("real_time", 600.0, &[]));
    let (session, w) = run.under_control().await;
    let accepted = |w: &Watch| w.input("wind/loads").map(|i| i.accepted).unwrap_or(0);
    let missing = |w: &Watch| w.input("wind/loads").map(|i| i.missing).unwrap_or(0);

    // Hung wind-node: the schedule goes on (≥ 80 of the 100 exchanges of a second), loads held.
    stop(&run.wind);
    tokio::time::sleep(Duration::from_millis(200)).await;
    let m0 = missing(&w);
    assert!(advances(&w, 80, Duration::from_millis(1500)), "schedule kept with a hung wind-node\n{}", run.logs());
    assert!(poll(Duration::from_secs(2), || missing(&w) >= m0 + 50), "missing wind loads counted");
    cont(&run.wind);
    let a0 = accepted(&w);
    assert!(poll(Duration::from_secs(5), || accepted(&w) >= a0 + 100), "wind loads back after SIGCONT\n{}", run.logs());
    // Killed and restarted wind-node.
    run.wind.kill();
    assert!(advances(&w, 80, Duration::from_millis(1500)), "schedule kept without wind-node\n{}", run.logs());
    let _wind2 = run.respawn("wind-node");
    let a0 = accepted(&w);
    assert!(
        poll(Duration::from_secs(20), || accepted(&w) >= a0 + 100),
        "wind loads back with a new wind-node\n{}",
        run.logs()
    );
    // Hung, then killed recorder.
    stop(&run.recorder);
    assert!(advances(&w, 80, Duration::from_millis(1500)), "schedule kept with a hung recorder\n{}", run.logs());
    cont(&run.recorder);
    tokio::time::sleep(Duration::from_millis(1200)).await;
    run.recorder.kill();
    assert!(advances(&w, 80, Duration::from_millis(1500)), "schedule kept without recorder\n{}", run.logs());
    // Neither loss touched the actuators: no safe state since control was established.
    let safe_states = w.states.lock().map(|g| g.iter().skip(100).filter(|s| s.safe).count()).unwrap_or(0);
    assert_eq!(safe_states, 0, "a wind or recorder loss must not trip the command watchdog");
    assert!(run.server.running(), "{}", run.logs());
    assert!(common::control(&session, &run.net.topics(), "stop").await.ok);
    let exit = run.server.wait_exit(Duration::from_secs(10)).expect("stopped");
    assert!(exit.success(), "{}", run.logs());
    let (states, complete) = recorded_states(&run.mcap, &run.net.topics()).expect("the killed recorder's file opens");
    assert!(!complete && !states.is_empty(), "truncated but readable");
    assert_eq!(w.invalid.load(std::sync::atomic::Ordering::Relaxed), 0, "every published state valid");
    // Real time publishes with congestion control Drop: a hung recorder may miss states (reported, not
    // asserted: the file keeps what it received).
    let lost = seq_lost(&states);
    faults::report(
        "faults_nodes_realtime_wind_recorder",
        &[
            ("faults injected", 4),
            ("server crashes", 0),
            ("safe states from wind/recorder loss", 0),
            ("plant states missed by the hung recorder (real time, Drop)", lost),
            ("nan states", 0),
        ],
        started.elapsed(),
    );
}

/// Lockstep: the built-in nodes answer in their subscriber callbacks (issue #16), and what runs on the
/// node's task still works — a `controller/control` reset query mid-run is carried out (the reply says so,
/// the run goes on), and the nodes' statuses count what the callbacks received and published.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn lockstep_a_controller_reset_query_mid_run_is_answered_and_the_run_goes_on() {
    let run = Run::start("ctl-reset", sets("lockstep", 600.0, &[]));
    let (session, w) = run.under_control().await;
    let key = format!("{}/{}", run.net.topics().prefix(), hmc_controller_node::CONTROL_KEY);
    let replies = session
        .get(&key)
        .payload(hmc_messages::encode(&hmc_messages::ControlRequest::Reset))
        .timeout(Duration::from_secs(10))
        .await
        .expect("query controller/control");
    let reply = replies.recv_async().await.expect("a reply from controller-node");
    let bytes = reply.result().expect("an ok reply").payload().to_bytes();
    let reply: hmc_messages::ControlReply = serde_json::from_slice(&bytes).expect("a ControlReply");
    assert!(reply.ok && reply.message.contains("controller reset"), "{reply:?}\n{}", run.logs());
    assert!(advances(&w, 200, Duration::from_secs(30)), "the run goes on after the reset\n{}", run.logs());
    // The statuses (1 Hz) count the callbacks' work: every state received was accepted and answered.
    assert!(
        poll(Duration::from_secs(5), || {
            let (Some(c), Some(wn)) = (w.node("controller-node"), w.node("wind-node")) else { return false };
            let state_in = |s: &hmc_messages::NodeStatus| {
                s.inputs.iter().find(|i| i.topic == "plant/state").map(|i| (i.received, i.accepted))
            };
            let out = |s: &hmc_messages::NodeStatus, t: &str| s.published.get(t).copied().unwrap_or(0);
            matches!(state_in(&c), Some((r, a)) if r > 100 && a == r)
                && matches!(state_in(&wn), Some((r, a)) if r > 100 && a == r)
                && out(&c, "controller/command") > 100
                && out(&wn, "wind/loads") > 100
                && out(&wn, "wind/hub") > 100
        }),
        "node statuses count the states and the answers: {:?} / {:?}",
        w.node("controller-node"),
        w.node("wind-node")
    );
    assert!(!run.server.log().contains("ERROR"), "{}", run.logs());
}
