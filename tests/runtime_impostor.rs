//! A second controller and a forged `sim/status` on an unauthenticated bus (issue #14, item 7), with real
//! processes over real Zenoh on loopback: sim-server locks onto the first controller whose command it used,
//! refuses and counts every other (`rejected.other_controller`), and no node stops on a "finished" that
//! sim-server did not send (it stays on the bus): the run goes on to its end and every node exits with it.

use crate::common;

use std::time::{Duration, Instant};

use common::{wait_until, Net};
use hmc_messages::{encode, RunState, Status};

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_impostor_controller_is_refused_and_a_forged_finished_stops_nobody() {
    let net = Net::new("impostor");
    let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("impostor-{}", net.port));
    std::fs::create_dir_all(&dir).expect("scratch dir");
    let summary = dir.join("summary.json");
    let _ = std::fs::remove_file(&summary);
    let summary_arg = summary.display().to_string();
    // Real time, 4 s at 100 Hz: the wall clock sets the run's length, so the impostor and the forged status
    // land in the middle of it whatever the machine's speed.
    let sets = ["--set", "run.pacing=\"real_time\"", "--set", "run.duration=4"];
    let mut server_args = vec!["sim-server", "--summary-json", summary_arg.as_str()];
    server_args.extend(sets);
    let mut server = net.spawn("sim-server", &server_args);
    let mut wind_args = vec!["null-node", "--role", "wind"];
    wind_args.extend(sets);
    let mut wind = net.spawn("wind", &wind_args);
    let mut ctrl_args = vec!["controller-node"];
    ctrl_args.extend(sets);
    let mut ctrl = net.spawn("controller-node", &ctrl_args);
    let session = net.session().await;
    let topics = net.topics();
    let status_sub = session.declare_subscriber(topics.status()).await.expect("subscribe status");
    // Wait until the run is stepping under controller-node's commands.
    let real = tokio::time::timeout(Duration::from_secs(40), async {
        loop {
            let s = status_sub.recv_async().await.expect("status");
            if let Ok(st) = hmc_messages::decode::<Status>(&s.payload().to_bytes()) {
                if st.state == RunState::Running && st.step > 30 {
                    break st;
                }
            }
        }
    })
    .await
    .unwrap_or_else(|_| panic!("never stepping:\n{}", server.log()));
    // A second controller (null-node answers every state with controller_id "null-node").
    let mut impostor_args = vec!["null-node", "--role", "controller"];
    impostor_args.extend(sets);
    let mut impostor = net.spawn("impostor", &impostor_args);
    wait_until(Duration::from_secs(10), "the impostor answering", || impostor.log().contains("null-node standing in"));
    tokio::time::sleep(Duration::from_millis(500)).await;
    // A forged "finished" long before the run's 4 s, from a client that is not sim-server: a real status
    // with its state, step and time changed (valid in every field, so the nodes decode it).
    let forged = Status { state: RunState::Finished, step: 10, sim_time: 0.1, seq: real.seq + 1, ..real };
    session.put(topics.status(), encode(&forged)).await.expect("publish the forged status");
    let forged_at = Instant::now();
    let status = server
        .wait_exit(Duration::from_secs(30))
        .unwrap_or_else(|| panic!("sim-server did not finish:\n{}", server.log()));
    assert!(
        forged_at.elapsed() > Duration::from_millis(500),
        "the run went on after the forged status (it ended {:?} after it)",
        forged_at.elapsed()
    );
    let log = server.log();
    assert!(status.success(), "the run must finish despite the impostor ({status}):\n{log}");
    let st: Status =
        serde_json::from_slice(&std::fs::read(&summary).expect("summary written")).expect("summary is a Status");
    assert_eq!(st.state, RunState::Finished, "{log}");
    assert_eq!(st.step, 400, "every step of the run: {log}");
    let cmd = st.inputs.iter().find(|c| c.topic == "controller/command").expect("command counters");
    let refused = cmd.rejected.get("other_controller").copied().unwrap_or(0);
    eprintln!(
        "impostor: other_controller {refused}, command {:?}, run went on {:.2} s after the forged status",
        cmd,
        forged_at.elapsed().as_secs_f64()
    );
    assert!(refused > 50, "the impostor's commands refused and counted (other_controller {refused}): {cmd:?}\n{log}");
    assert!(log.contains("controller_id `null-node`") && log.contains("refused"), "the impostor named once:\n{log}");
    assert_eq!(log.matches("controller_id `null-node` at step").count(), 1, "named once, then counted:\n{log}");
    // The nodes stayed until the real end (they answered to the last step) and exit with the run.
    for p in [&mut ctrl, &mut wind, &mut impostor] {
        let s = p
            .wait_exit(Duration::from_secs(10))
            .unwrap_or_else(|| panic!("{} still running after the run:\n{}", p.name, p.log()));
        assert!(s.success(), "{} exit status {s}:\n{}", p.name, p.log());
    }
    let clog = ctrl.log();
    assert!(clog.contains("suspect sim/status"), "controller-node reports the forged status as suspect:\n{clog}");
    let _ = std::fs::remove_dir_all(&dir);
}
