//! `hmc`: the launcher and command-line interface of hmc-cosim (the library `hmc_cosim`, [`hmc_cosim::cli`]).

fn main() -> std::process::ExitCode {
    hmc_cosim::cli::main()
}
