//! `hmc replay FILE.mcap`: publish a recording back onto Zenoh under a new run prefix.
//!
//! Timing follows the recorded receive times (`--timeline log`, the original wall-clock timing) or the
//! simulation times (`--timeline sim`: a lockstep recording played at real time), scaled by `--speed`, or
//! as fast as possible with `--max`. Every put uses congestion control *block*: replay never drops a
//! message, it waits for the network instead.
//!
//! Control over Zenoh: queryable `<new prefix>/replay/control`, JSON requests
//! `{"request":"pause"}`, `{"request":"resume"}`, `{"request":"seek","time":12.5}` (seconds from the start
//! of the timeline), `{"request":"status"}`; the reply is
//! `{"ok":true,"state":"playing","time":12.5,"published":1234,"message":""}`.

use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use std::time::Duration;

use anyhow::{anyhow, bail, Result};
use hmc_bus::{Mode, ZenohArgs};
use hmc_messages::Topics;
use tokio::time::Instant;
use zenoh::qos::CongestionControl;

use crate::read::Recording;

mod control;
mod timeline;

use control::Control;
pub use control::{ReplayReply, ReplayRequest};
use timeline::load;
pub use timeline::Timeline;

/// `hmc replay`: publish a recording back onto Zenoh.
#[derive(Debug, Clone, clap::Args)]
pub struct ReplayArgs {
    /// The recording.
    pub file: PathBuf,
    /// Zenoh arguments. `--run NAME` / `--prefix P` set the new prefix (default `hmc/replay-<original run>`);
    /// the default mode is router on the endpoint, falling back to client when a router already listens.
    #[command(flatten)]
    pub zenoh: ZenohArgs,
    /// Playback speed factor (2 = twice as fast).
    #[arg(long, default_value_t = 1.0)]
    pub speed: f64,
    /// As fast as possible (no timing), still never dropping a message.
    #[arg(long)]
    pub max: bool,
    /// Timeline that paces the replay.
    #[arg(long, value_enum, default_value_t = Timeline::Log)]
    pub timeline: Timeline,
    /// Start this many seconds into the timeline.
    #[arg(long, value_name = "SECONDS")]
    pub start: Option<f64>,
    /// Stop this many seconds into the timeline.
    #[arg(long, value_name = "SECONDS")]
    pub end: Option<f64>,
    /// Start over at the end, until Ctrl-C.
    #[arg(long = "loop")]
    pub looping: bool,
    /// Replay only these topics (relative keys, e.g. `plant/state,wind/loads`; repeatable).
    #[arg(long, value_delimiter = ',')]
    pub topics: Vec<String>,
    /// Start paused (resume with a `resume` request on `<prefix>/replay/control`).
    #[arg(long)]
    pub paused: bool,
    /// Wait this long after connecting before the first message, so subscribers can connect \[s\].
    #[arg(long, default_value_t = 1.0, value_name = "SECONDS")]
    pub delay: f64,
    /// Replay the messages recovered from a truncated file.
    #[arg(long)]
    pub allow_truncated: bool,
    /// Log filter.
    #[arg(long, env = "HMC_LOG", default_value = "info")]
    pub log: String,
}

/// What a replay did.
#[derive(Debug, Clone, PartialEq)]
pub struct ReplaySummary {
    /// Messages published.
    pub published: u64,
    /// Wall time from the first to the last message \[s\].
    pub wall_time: f64,
    /// Timeline span replayed \[s\].
    pub timeline_span: f64,
    /// New prefix.
    pub prefix: String,
}

/// The new prefix for a replay of a run with prefix `orig_prefix`.
pub fn replay_prefix(args: &ZenohArgs, orig_prefix: &str) -> Topics {
    let orig_run = orig_prefix.rsplit('/').next().unwrap_or(orig_prefix);
    args.topics(&format!("replay-{orig_run}"))
}

/// `hmc replay`.
pub async fn replay(args: ReplayArgs) -> Result<()> {
    let s = replay_run(args).await?;
    println!(
        "replayed {} messages under {} in {:.3} s (timeline span {:.3} s)",
        s.published, s.prefix, s.wall_time, s.timeline_span
    );
    Ok(())
}

/// The replay as a library call.
pub async fn replay_run(args: ReplayArgs) -> Result<ReplaySummary> {
    if !(args.max || args.speed > 0.0 && args.speed.is_finite()) {
        bail!("--speed must be a positive number (or use --max)");
    }
    let rec = Recording::open(&args.file)?;
    rec.require_complete(args.allow_truncated)?;
    let orig_prefix =
        rec.prefix().ok_or_else(|| anyhow!("{}: no run prefix found (not an hmc recording?)", rec.path.display()))?;
    let topics = replay_prefix(&args.zenoh, &orig_prefix);
    if topics.prefix() == orig_prefix {
        bail!(
            "the replay prefix {} equals the recorded run's: choose another --run/--prefix so it cannot collide",
            orig_prefix
        );
    }
    let (items, keys) = load(&rec, &args)?;
    drop(rec);

    let session = match args.zenoh.mode {
        Some(m) => hmc_bus::open_session(&args.zenoh, m).await?,
        None => match hmc_bus::open_session(&args.zenoh, Mode::Router).await {
            Ok(s) => s,
            Err(e) => {
                tracing::info!(
                    "cannot listen on {} ({e}); joining the running router as a client",
                    args.zenoh.endpoint
                );
                hmc_bus::open_session(&args.zenoh, Mode::Client).await?
            }
        },
    };
    let mut publishers = Vec::with_capacity(keys.len());
    for k in &keys {
        let key = format!("{}/{}", topics.prefix(), k);
        let p = session
            .declare_publisher(key.clone())
            .congestion_control(CongestionControl::Block)
            .await
            .map_err(|e| anyhow!("declare publisher {key}: {e}"))?;
        publishers.push(p);
    }
    let control = Arc::new(Mutex::new(Control::new(args.paused, items[0].t)));
    let span = items.last().map(|i| i.t).unwrap_or(0.0) - items[0].t;
    let queryable = {
        let control = control.clone();
        session
            .declare_queryable(format!("{}/replay/control", topics.prefix()))
            .callback(move |query| {
                let req =
                    query.payload().map(|p| p.to_bytes().to_vec()).ok_or_else(|| "empty request".to_string()).and_then(
                        |b| serde_json::from_slice::<ReplayRequest>(&b).map_err(|e| format!("bad request: {e}")),
                    );
                let reply = control.lock().unwrap_or_else(|p| p.into_inner()).answer(req);
                let key = query.key_expr().clone();
                let body = serde_json::to_vec(&reply).unwrap_or_default();
                tokio::spawn(async move {
                    let _ = query.reply(key, body).await;
                });
            })
            .await
            .map_err(|e| anyhow!("declare replay control queryable: {e}"))?
    };
    tracing::info!(prefix = topics.prefix(), messages = items.len(), "replaying {}", args.file.display());
    tokio::time::sleep(Duration::from_secs_f64(args.delay.max(0.0))).await;

    let speed = if args.max { f64::INFINITY } else { args.speed };
    let run = async {
        let mut published = 0u64;
        let mut first_wall: Option<Instant> = None;
        let mut last_wall = Instant::now();
        loop {
            let mut i = 0usize;
            // Anchor: wall instant at which timeline time `anchor_t` is due.
            let mut anchor: Option<(Instant, f64)> = None;
            while i < items.len() {
                // Control: pause / seek.
                let (paused, seek) = {
                    let mut c = control.lock().unwrap_or_else(|p| p.into_inner());
                    (c.paused, c.seek.take())
                };
                if let Some(t) = seek {
                    i = items.partition_point(|it| it.t < t);
                    anchor = None;
                    continue;
                }
                if paused {
                    anchor = None;
                    tokio::time::sleep(Duration::from_millis(10)).await;
                    continue;
                }
                let it = &items[i];
                if speed.is_finite() {
                    let (w0, t0) = *anchor.get_or_insert((Instant::now(), it.t));
                    let due = w0 + Duration::from_secs_f64(((it.t - t0) / speed).max(0.0));
                    let now = Instant::now();
                    if due > now {
                        // Sleep in slices so that pause / seek act within 50 ms.
                        tokio::time::sleep_until(due.min(now + Duration::from_millis(50))).await;
                        if due > Instant::now() {
                            continue;
                        }
                    }
                }
                publishers[it.key].put(it.data.clone()).await.map_err(|e| anyhow!("publish {}: {e}", keys[it.key]))?;
                published += 1;
                let now = Instant::now();
                first_wall.get_or_insert(now);
                last_wall = now;
                {
                    let mut c = control.lock().unwrap_or_else(|p| p.into_inner());
                    c.published = published;
                    c.time = it.t;
                }
                i += 1;
            }
            if !args.looping {
                break;
            }
        }
        control.lock().unwrap_or_else(|p| p.into_inner()).finished = true;
        let wall = first_wall.map(|f| last_wall.duration_since(f).as_secs_f64()).unwrap_or(0.0);
        Ok::<_, anyhow::Error>((published, wall))
    };
    let (published, wall_time) = tokio::select! {
        r = run => r?,
        _ = hmc_bus::shutdown_signal() => {
            let c = control.lock().unwrap_or_else(|p| p.into_inner());
            (c.published, 0.0)
        }
    };
    drop(queryable);
    drop(publishers);
    // Let the last puts leave before the session closes.
    tokio::time::sleep(Duration::from_millis(200)).await;
    let _ = session.close().await;
    Ok(ReplaySummary { published, wall_time, timeline_span: span, prefix: topics.prefix().to_string() })
}
