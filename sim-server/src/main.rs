//! `sim-server`: the co-simulation server as a stand-alone binary (the same as `hmc sim-server`).

use clap::Parser;

#[derive(Parser)]
#[command(name = "sim-server", version, about = "hmc-cosim co-simulation server (plant, pacing, watchdog)")]
struct Cli {
    #[command(flatten)]
    args: hmc_sim_server::SimServerArgs,
}

#[tokio::main]
async fn main() -> std::process::ExitCode {
    let cli = Cli::parse();
    hmc_bus::init_tracing(&cli.args.common.log);
    match hmc_sim_server::run(cli.args).await {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            tracing::error!("{e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}
