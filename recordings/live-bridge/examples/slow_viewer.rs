//! A deliberately slow Foxglove viewer for the live-view benchmark: connects to the bridge, subscribes to
//! every channel it is offered, then reads only one message every `--delay-ms` (default 1000 ms), so the
//! server's per-viewer queue fills up and the socket backs up. The bridge must drop for this viewer, never
//! slow the run.
//!
//! `cargo run --release -p hmc-live-bridge --example slow_viewer -- --port 8765 --delay-ms 1000`

use std::time::Duration;

use clap::Parser;
use hmc_live_bridge::client::FoxgloveClient;

#[derive(Parser)]
struct Args {
    /// Bridge WebSocket port on 127.0.0.1.
    #[arg(long, default_value_t = hmc_live_bridge::DEFAULT_PORT)]
    port: u16,
    /// Pause between two reads [ms].
    #[arg(long, default_value_t = 1000)]
    delay_ms: u64,
    /// Seconds to keep trying to connect.
    #[arg(long, default_value_t = 30)]
    connect_timeout: u64,
}

#[tokio::main]
async fn main() -> anyhow::Result<()> {
    let args = Args::parse();
    let deadline = tokio::time::Instant::now() + Duration::from_secs(args.connect_timeout);
    let mut c = loop {
        match FoxgloveClient::connect(args.port).await {
            Ok(c) => break c,
            Err(e) if tokio::time::Instant::now() < deadline => {
                let _ = e;
                tokio::time::sleep(Duration::from_millis(100)).await;
            }
            Err(e) => return Err(e),
        }
    };
    let mut subscribed = std::collections::BTreeSet::new();
    let mut sub_id = 0u32;
    let mut reads = 0u64;
    loop {
        match c.next_event(Duration::from_secs(60)).await {
            Ok(_) => reads += 1,
            Err(e) => {
                eprintln!("slow viewer: {e:#} after {reads} reads");
                return Ok(());
            }
        }
        let new: Vec<u64> = c.channels.keys().copied().filter(|id| !subscribed.contains(id)).collect();
        for id in new {
            c.subscribe(sub_id, id).await?;
            sub_id += 1;
            subscribed.insert(id);
        }
        // Read fast until the first subscriptions are in, then slowly.
        if subscribed.len() >= 4 {
            tokio::time::sleep(Duration::from_millis(args.delay_ms)).await;
        }
    }
}
