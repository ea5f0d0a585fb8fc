//! The recorder against a live Zenoh hub: every message written, none lost at the reference rate and at 10×
//! it, the file readable by the PyPI `mcap` reader with every message valid against its channel's schema.

use crate::support;

use std::time::{Duration, Instant};

use hmc_messages::*;
use hmc_recordings::record::{record_run, RecordArgs};
use hmc_recordings::Recording;
use support::*;
use zenoh::qos::CongestionControl;

async fn wait_alive(session: &zenoh::Session, key: &str) {
    let deadline = Instant::now() + Duration::from_secs(20);
    while Instant::now() < deadline {
        if let Ok(replies) = session.liveliness().get(key).timeout(Duration::from_millis(500)).await {
            if let Ok(Ok(_)) = tokio::time::timeout(Duration::from_millis(600), replies.recv_async()).await {
                return;
            }
        }
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    panic!("{key} never appeared");
}

/// Record `n` plant states and `n` wind loads published at `rate_hz` each, then a terminal status.
async fn record_at(rate_hz: f64, n: u64, run: &str) -> (std::path::PathBuf, hmc_recordings::RecordSummary) {
    let port = free_port();
    let hub = router(port).await;
    let topics = Topics::for_run(run);
    let file = scratch(run).join(format!("{run}.mcap"));
    let args = RecordArgs {
        common: common(port, run, &["run.duration=2"]),
        output: Some(file.clone()),
        overwrite: true,
        dir: scratch(run),
        flush_interval: 0.5,
        drain: 0.5,
        scenario_timeout: 0.3,
        queue: 65536,
        no_stop_at_end: false,
    };
    let recorder = tokio::spawn(record_run(args));
    wait_alive(&hub, &topics.alive("recorder")).await;
    let states =
        hub.declare_publisher(topics.plant_state()).congestion_control(CongestionControl::Block).await.unwrap();
    let winds = hub.declare_publisher(topics.wind_loads()).congestion_control(CongestionControl::Block).await.unwrap();
    let status = hub.declare_publisher(topics.status()).congestion_control(CongestionControl::Block).await.unwrap();
    let dt = 0.01;
    let mut tick = tokio::time::interval(Duration::from_secs_f64(1.0 / rate_hz));
    tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Burst);
    for k in 0..n {
        tick.tick().await;
        states.put(encode(&state(k, dt))).await.unwrap();
        winds.put(encode(&wind(k, dt))).await.unwrap();
    }
    status.put(encode(&support::status(0, n, dt, RunState::Finished))).await.unwrap();
    let summary = tokio::time::timeout(Duration::from_secs(30), recorder)
        .await
        .expect("recorder stops at the end of the run")
        .unwrap()
        .unwrap();
    (file, summary)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn nothing_is_lost_at_the_reference_rate_and_at_ten_times_it() {
    // Reference: 100 exchanges/s, 2 s. Ten times: 1000 exchanges/s, 2 s. Both topics each.
    for (rate, n, run) in [(100.0, 200u64, "rec-ref"), (1000.0, 2000u64, "rec-10x")] {
        let (file, summary) = record_at(rate, n, run).await;
        let g = &summary.gaps["plant/state"];
        assert_eq!((g.received, g.lost, g.repeated, g.restarts), (n, 0, 0, 0), "{run}: {g:?}");
        let g = &summary.gaps["wind/loads"];
        assert_eq!((g.received, g.lost, g.repeated, g.restarts), (n, 0, 0, 0), "{run}: {g:?}");

        let rec = Recording::open(&file).unwrap();
        assert!(rec.complete, "{run}: file closed properly");
        let id = rec.channel_id("plant/state").unwrap();
        assert_eq!(rec.counts[&id], n);
        assert_eq!(rec.channels[&id].schema_name.as_deref(), Some("PlantState"));
        assert_eq!(rec.channels[&id].message_encoding, "json");
        assert_eq!(rec.meta("run", "prefix"), Some(format!("hmc/{run}").as_str()));
        assert_eq!(rec.meta("run", "seed"), Some("1"));
        assert_eq!(rec.scenario().unwrap().run.duration, 2.0, "the recorder's scenario arguments are recorded");
        // Publish time = sim time of the payload; log time = receive time (increasing).
        let msgs = rec.payloads("plant/state");
        for (k, m) in msgs.iter().enumerate() {
            assert_eq!(m.publish_time, (k as f64 * 0.01 * 1e9).round() as u64);
        }
        assert!(msgs.windows(2).all(|w| w[0].log_time <= w[1].log_time));

        let py = python_check(&file, false);
        assert_eq!(py["invalid"], 0, "{run}: {}", py["errors"]);
        assert_eq!(py["per_topic"][format!("hmc/{run}/plant/state")], n);
        assert_eq!(py["per_topic"][format!("hmc/{run}/wind/loads")], n);
        assert_eq!(py["messages"].as_u64().unwrap(), rec.total_messages());
        assert!(py["metadata"]["scenario"]["toml"].as_str().unwrap().contains("[run]"));
        assert!(
            py["per_topic"][format!("hmc/{run}/heartbeat/recorder")].as_u64().unwrap() > 0,
            "the recorder records its own heartbeat"
        );
    }
}
