//! Replay: `--max` delivers every message; `--speed 1` keeps the original timing (60 s ± 2 %); pause,
//! resume and seek over the control queryable.

use crate::support;

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use hmc_messages::*;
use hmc_recordings::replay::{replay_run, ReplayArgs, ReplayReply, Timeline};
use hmc_recordings::sink::{McapSink, RunInfo};
use support::*;

/// A recording spanning `span` seconds of receive time: plant state and wind loads at 100 Hz, status at
/// 10 Hz. Returns the number of messages.
fn synthetic(path: &Path, span: f64) -> u64 {
    let topics = Topics::for_run("orig");
    let info = RunInfo {
        run_id: "orig".into(),
        prefix: topics.prefix().into(),
        seed: 1,
        pacing: "real_time".into(),
        scenario_toml: hmc_messages::scenario::Scenario::default().to_toml(),
        scenario_source: "args".into(),
        extra: Default::default(),
    };
    let mut sink = McapSink::create(path, &topics, &info, Duration::from_millis(500)).unwrap();
    let t0 = 1_700_000_000_000_000_000u64;
    let n = (span / 0.01).round() as u64;
    for k in 0..=n {
        let log = t0 + k * 10_000_000;
        sink.write(&topics.plant_state(), &encode(&state(k, 0.01)), log).unwrap();
        sink.write(&topics.wind_loads(), &encode(&wind(k, 0.01)), log + 1000).unwrap();
        if k % 10 == 0 {
            sink.write(&topics.status(), &encode(&status(k / 10, k, 0.01, RunState::Running)), log + 2000).unwrap();
        }
    }
    let total = sink.messages();
    sink.finish().unwrap();
    total
}

struct Counter {
    count: Arc<AtomicU64>,
    first: Arc<std::sync::Mutex<Option<Instant>>>,
    last: Arc<std::sync::Mutex<Option<Instant>>>,
    _sub: zenoh::pubsub::Subscriber<()>,
}

async fn counter(session: &zenoh::Session, key: &str) -> Counter {
    let count = Arc::new(AtomicU64::new(0));
    let first = Arc::new(std::sync::Mutex::new(None));
    let last = Arc::new(std::sync::Mutex::new(None));
    let (c, f, l) = (count.clone(), first.clone(), last.clone());
    let sub = session
        .declare_subscriber(key)
        .callback(move |_s| {
            let now = Instant::now();
            c.fetch_add(1, Ordering::SeqCst);
            f.lock().unwrap().get_or_insert(now);
            *l.lock().unwrap() = Some(now);
        })
        .await
        .unwrap();
    Counter { count, first, last, _sub: sub }
}

fn args(file: PathBuf, port: u16) -> ReplayArgs {
    ReplayArgs {
        file,
        zenoh: hmc_bus::ZenohArgs {
            endpoint: format!("tcp/127.0.0.1:{port}"),
            mode: Some(hmc_bus::Mode::Client),
            zenoh_config: None,
            run: None,
            prefix: None,
        },
        speed: 1.0,
        max: false,
        timeline: Timeline::Log,
        start: None,
        end: None,
        looping: false,
        topics: vec![],
        paused: false,
        delay: 0.5,
        allow_truncated: false,
        log: "warn".into(),
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn replay_at_max_speed_delivers_every_message_under_the_new_prefix() {
    let dir = scratch("replay-max");
    let file = dir.join("orig.mcap");
    let total = synthetic(&file, 60.0);
    let port = free_port();
    let hub = router(port).await;
    let all = counter(&hub, "hmc/replay-orig/**").await;
    let live = counter(&hub, "hmc/orig/**").await;
    let mut a = args(file.clone(), port);
    a.max = true;
    let s = replay_run(a).await.unwrap();
    tokio::time::sleep(Duration::from_millis(500)).await;
    assert_eq!(s.published, total);
    assert_eq!(all.count.load(Ordering::SeqCst), total, "every message delivered");
    assert_eq!(live.count.load(Ordering::SeqCst), 0, "nothing on the original prefix");

    // Only some topics, a time window.
    let states = counter(&hub, "hmc/win/plant/state").await;
    let mut a = args(file, port);
    a.max = true;
    a.zenoh.run = Some("win".into());
    a.topics = vec!["plant/state".into()];
    a.start = Some(10.0);
    a.end = Some(20.0);
    let s = replay_run(a).await.unwrap();
    tokio::time::sleep(Duration::from_millis(300)).await;
    assert_eq!(s.published, 1001, "t = 10.00 … 20.00 s at 100 Hz");
    assert_eq!(states.count.load(Ordering::SeqCst), 1001);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn replay_at_speed_one_of_a_60_s_recording_takes_60_s() {
    let dir = scratch("replay-rt");
    let file = dir.join("orig.mcap");
    let total = synthetic(&file, 60.0);
    let port = free_port();
    let hub = router(port).await;
    let c = counter(&hub, "hmc/replay-orig/**").await;
    let s = replay_run(args(file, port)).await.unwrap();
    tokio::time::sleep(Duration::from_millis(300)).await;
    assert_eq!(c.count.load(Ordering::SeqCst), total);
    let span = c.last.lock().unwrap().unwrap().duration_since(c.first.lock().unwrap().unwrap()).as_secs_f64();
    // The recording's receive times span 60.000002 s; ±2 % as required.
    assert!((span - 60.0).abs() <= 1.2, "subscriber saw {span:.3} s");
    assert!((s.wall_time - 60.0).abs() <= 1.2, "replay reports {:.3} s", s.wall_time);
}

async fn control(session: &zenoh::Session, req: &str) -> ReplayReply {
    let replies =
        session.get("hmc/ctl/replay/control").payload(req.to_string()).timeout(Duration::from_secs(2)).await.unwrap();
    let r = replies.recv_async().await.expect("reply");
    serde_json::from_slice(&r.result().expect("ok reply").payload().to_bytes()).unwrap()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn pause_resume_and_seek_over_the_control_queryable() {
    let dir = scratch("replay-ctl");
    let file = dir.join("orig.mcap");
    synthetic(&file, 20.0);
    let port = free_port();
    let hub = router(port).await;
    let c = counter(&hub, "hmc/ctl/plant/state").await;
    let mut a = args(file, port);
    a.zenoh.run = Some("ctl".into());
    a.paused = true;
    a.speed = 10.0; // 20 s of recording in 2 s
    a.topics = vec!["plant/state".into()];
    let task = tokio::spawn(replay_run(a));
    tokio::time::sleep(Duration::from_millis(1000)).await;
    let r = control(&hub, r#"{"request":"status"}"#).await;
    assert_eq!((r.state.as_str(), r.published), ("paused", 0));
    assert_eq!(c.count.load(Ordering::SeqCst), 0, "paused: nothing published");
    assert!(control(&hub, r#"{"request":"resume"}"#).await.ok);
    tokio::time::sleep(Duration::from_millis(500)).await;
    assert!(control(&hub, r#"{"request":"pause"}"#).await.ok);
    tokio::time::sleep(Duration::from_millis(200)).await;
    let n1 = c.count.load(Ordering::SeqCst);
    assert!(n1 > 100 && n1 < 1000, "≈0.5 s at 10× of 100 Hz ≈ 500 messages, got {n1}");
    tokio::time::sleep(Duration::from_millis(300)).await;
    assert_eq!(c.count.load(Ordering::SeqCst), n1, "still paused");
    let bad = control(&hub, r#"{"request":"explode"}"#).await;
    assert!(!bad.ok && bad.message.contains("bad request"));
    assert!(control(&hub, r#"{"request":"seek","time":19.0}"#).await.ok);
    assert!(control(&hub, r#"{"request":"resume"}"#).await.ok);
    let s = tokio::time::timeout(Duration::from_secs(10), task).await.unwrap().unwrap().unwrap();
    tokio::time::sleep(Duration::from_millis(300)).await;
    // After the seek only t ∈ [19, 20] s remains: 101 states.
    assert_eq!(c.count.load(Ordering::SeqCst), n1 + 101);
    assert_eq!(s.published, n1 + 101);
}
