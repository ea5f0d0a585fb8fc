//! A recorder (`hmc recorder`) killed with SIGKILL mid-run leaves a file that opens (our reader and the PyPI
//! `mcap` reader) and holds every message but at most those of the last second.
//!
//! The test plays sim-server's hub itself (a router on a free loopback port) and publishes the plant states.

use crate::common;

use std::process::Command;
use std::time::{Duration, Instant};

use hmc_messages::*;
use hmc_recordings::Recording;
use zenoh::qos::CongestionControl;

// The plant-state payloads with only the header fields set: the recordings' test support.
use crate::recordings_support::state;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_killed_recorder_loses_at_most_the_last_second() {
    let port = common::free_port();
    let endpoint = format!("tcp/127.0.0.1:{port}");
    let run = "k9";
    let zargs = hmc_bus::ZenohArgs {
        endpoint: endpoint.clone(),
        mode: Some(hmc_bus::Mode::Router),
        zenoh_config: None,
        run: Some(run.into()),
        prefix: None,
    };
    let hub = hmc_bus::open_session(&zargs, hmc_bus::Mode::Router).await.expect("router session");
    let topics = Topics::for_run(run);
    let dir = common::target_dir().join("test-recordings").join("kill9");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch dir");
    let file = dir.join("k9.mcap");
    let args = ["recorder", "--endpoint", &endpoint, "--run", run, "--scenario-timeout", "0.2", "--log", "warn"];
    let mut args: Vec<String> = args.map(String::from).to_vec();
    args.extend(["--output".to_string(), file.display().to_string()]);
    let mut child = common::Proc::spawn("recorder-kill9", &args);
    // Wait for its liveliness token (it subscribes before declaring it).
    let deadline = Instant::now() + Duration::from_secs(30);
    loop {
        let replies = hub.liveliness().get(topics.alive("recorder")).timeout(Duration::from_millis(300)).await.unwrap();
        if let Ok(Ok(_)) = tokio::time::timeout(Duration::from_millis(400), replies.recv_async()).await {
            break;
        }
        assert!(Instant::now() < deadline, "recorder never came up; log:\n{}", child.log());
    }
    let states =
        hub.declare_publisher(topics.plant_state()).congestion_control(CongestionControl::Block).await.unwrap();
    let mut sent_at = Vec::new();
    let mut tick = tokio::time::interval(Duration::from_millis(10));
    let start = Instant::now();
    let mut k = 0u64;
    while start.elapsed() < Duration::from_secs(3) {
        tick.tick().await;
        states.put(encode(&state(k, 0.01))).await.unwrap();
        sent_at.push(Instant::now());
        k += 1;
    }
    child.signal(libc::SIGKILL);
    let killed_at = Instant::now();
    child.kill(); // reaps it

    let rec = Recording::open(&file).expect("a killed recorder's file opens");
    assert!(!rec.complete, "no footer after SIGKILL");
    assert!(rec.require_complete(false).is_err(), "commands refuse it without --allow-truncated");
    let recovered = rec.payloads("plant/state");
    assert!(!recovered.is_empty());
    // Recovered messages are exactly a prefix 0..m of what was sent (nothing lost in the middle) ...
    for (i, m) in recovered.iter().enumerate() {
        let h = hmc_recordings::read::PayloadHeader::parse(&m.data).unwrap();
        assert_eq!(h.seq, Some(i as u64));
    }
    // ... and the first one missing was sent less than one second before the kill.
    let m = recovered.len();
    if m < sent_at.len() {
        let lost_span = killed_at.duration_since(sent_at[m]);
        assert!(
            lost_span <= Duration::from_secs(1),
            "lost the last {lost_span:?} (> 1 s): {m} of {} recovered",
            sent_at.len()
        );
    }
    let py = common::check_mcap(&file, true);
    assert_eq!(py["per_topic"][format!("hmc/{run}/plant/state")].as_u64().unwrap(), m as u64, "{py}");
    assert_eq!(py["invalid"], 0);
    assert!(py["metadata"]["run"]["prefix"] == "hmc/k9", "the metadata is in the file from the start: {py}");
    // docs/recordings.md: Python's NonSeekingReader with its default `log_time_order=True` buffers every
    // message to sort them and, reaching the missing footer first, yields none of them.
    let sorted = Command::new(common::mcap_python())
        .args([
            "-c",
            "import sys\nfrom mcap.reader import NonSeekingReader\nn = 0\ntry:\n    \
             for _ in NonSeekingReader(open(sys.argv[1], 'rb')).iter_messages():\n        n += 1\n\
             except Exception as e:\n    print('error', type(e).__name__, file=sys.stderr)\nprint(n)",
        ])
        .arg(&file)
        .output()
        .expect("python");
    let n: u64 = String::from_utf8_lossy(&sorted.stdout).trim().parse().unwrap_or_else(|_| {
        panic!(
            "python printed {:?} / {:?}",
            String::from_utf8_lossy(&sorted.stdout),
            String::from_utf8_lossy(&sorted.stderr)
        )
    });
    assert_eq!(n, 0, "the default (sorted) NonSeekingReader: docs/recordings.md says 0 messages, got {n} of {m}");
}
