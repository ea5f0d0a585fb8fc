//! `live-bridge`: the Foxglove live bridge as a stand-alone binary (the same as `hmc bridge`).

use clap::Parser;

#[derive(Parser)]
#[command(name = "live-bridge", version, about = "Serve a running hmc-cosim run to Foxglove (WebSocket on 127.0.0.1)")]
struct Cli {
    #[command(flatten)]
    args: hmc_live_bridge::BridgeArgs,
}

#[tokio::main]
async fn main() -> std::process::ExitCode {
    let cli = Cli::parse();
    match hmc_live_bridge::run(cli.args).await {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            tracing::error!("{e:#}");
            eprintln!("live-bridge: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}
