//! The scenario arguments of every command that runs or inspects a scenario (feature `cli`, clap): one
//! declaration of `--scenario FILE.toml` and `--set KEY=VALUE`, Zenoh-free, so that the nodes (through
//! `hmc_bus::CommonArgs`), `hmc run`, `hmc design`, `hmc export-fmu`, `hmc bench` and `hmc scenario` read a
//! scenario the same way.

use std::path::PathBuf;

use super::{Scenario, ScenarioError};

/// `--scenario FILE.toml` and `--set KEY=VALUE` (repeatable); flatten it into a command's arguments.
#[derive(Debug, Clone, Default, PartialEq, Eq, clap::Args)]
pub struct ScenarioArgs {
    /// Scenario TOML file (default: the embedded reference scenario).
    #[arg(id = "scenario", long = "scenario", value_name = "FILE.toml")]
    pub file: Option<PathBuf>,
    /// Override one scenario key, e.g. `--set wind.mean_speed=12` (repeatable; after the file).
    #[arg(id = "overrides", long = "set", value_name = "KEY=VALUE")]
    pub overrides: Vec<String>,
}

impl ScenarioArgs {
    /// The scenario: the file (or the embedded default) with the overrides applied, validated.
    pub fn load(&self) -> Result<Scenario, ScenarioError> {
        Scenario::load(self.file.as_deref(), &self.overrides)
    }

    /// Whether the user named a scenario at all (a file or an override).
    pub fn is_given(&self) -> bool {
        self.file.is_some() || !self.overrides.is_empty()
    }

    /// The same arguments as a child process's command line (`--scenario F --set K=V …`): what the launcher
    /// passes on to every node.
    pub fn to_argv(&self) -> Vec<String> {
        let mut argv = Vec::new();
        if let Some(f) = &self.file {
            argv.extend(["--scenario".to_string(), f.display().to_string()]);
        }
        for o in &self.overrides {
            argv.extend(["--set".to_string(), o.clone()]);
        }
        argv
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Parser)]
    struct Cli {
        #[command(flatten)]
        scenario: ScenarioArgs,
    }

    #[test]
    fn parsed_arguments_load_the_scenario_and_go_back_to_the_same_command_line() {
        let argv = ["x", "--set", "run.duration=12", "--set", "wind.mean_speed=9"];
        let a = Cli::parse_from(argv).scenario;
        assert_eq!(a.overrides, vec!["run.duration=12", "wind.mean_speed=9"]);
        assert!(a.is_given() && a.file.is_none());
        let s = a.load().unwrap();
        assert_eq!((s.run.duration, s.wind.mean_speed), (12.0, 9.0));
        assert_eq!(Cli::parse_from(std::iter::once("x".to_string()).chain(a.to_argv())).scenario, a);
        let f = Cli::parse_from(["x", "--scenario", "/nonexistent/s.toml"]).scenario;
        assert_eq!(f.to_argv(), vec!["--scenario", "/nonexistent/s.toml"]);
        let e = f.load().unwrap_err().to_string();
        assert!(e.contains("/nonexistent/s.toml"), "{e}");
        assert!(!Cli::parse_from(["x"]).scenario.is_given());
    }
}
