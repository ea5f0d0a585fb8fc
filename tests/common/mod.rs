//! Shared helpers of the root integration tests: start `hmc` processes on a free loopback port, wait with
//! bounded timeouts, and kill every process when its handle drops (also when a test panics).
//!
//! ```ignore
//! mod common;
//! let net = common::Net::new("my-test");                       // free port + unique run prefix
//! let server = net.spawn("sim-server", &["sim-server", "--set", "run.duration=5"]);
//! let session = net.session().await;                           // a Zenoh client of that hub
//! common::wait_until(Duration::from_secs(10), "server up", || server.log().contains("sim-server on"));
//! let status = server.wait_exit(Duration::from_secs(20)).expect("exited");
//! ```
//!
//! Every process's stdout and stderr go to files under `CARGO_TARGET_TMPDIR`; [`Proc::log`] reads them
//! (assertion messages should include it).
#![allow(dead_code)]

pub mod fmpy;

use std::path::PathBuf;
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

/// The `hmc` binary under test.
pub fn hmc() -> PathBuf {
    PathBuf::from(env!("CARGO_BIN_EXE_hmc"))
}

pub use hmc_test_kit::free_port;

/// One test's network: a free port for the hub and a unique run name (topic prefix `hmc/<run>`).
#[derive(Debug, Clone)]
pub struct Net {
    /// Hub port.
    pub port: u16,
    /// `tcp/127.0.0.1:<port>`.
    pub endpoint: String,
    /// Run name.
    pub run: String,
}

impl Net {
    /// A new network for test `tag`.
    pub fn new(tag: &str) -> Self {
        let port = free_port();
        Self { port, endpoint: format!("tcp/127.0.0.1:{port}"), run: format!("{tag}-{}-{port}", std::process::id()) }
    }

    /// `--endpoint EP --run RUN`, to append to a node subcommand.
    pub fn args(&self) -> Vec<String> {
        vec!["--endpoint".into(), self.endpoint.clone(), "--run".into(), self.run.clone()]
    }

    /// Start `hmc <args> --endpoint EP --run RUN` as process `name`.
    pub fn spawn(&self, name: &str, args: &[&str]) -> Proc {
        let mut all: Vec<String> = args.iter().map(|s| s.to_string()).collect();
        all.extend(self.args());
        Proc::spawn(name, &all)
    }

    /// The run's topic keys.
    pub fn topics(&self) -> hmc_messages::Topics {
        hmc_messages::Topics::for_run(&self.run)
    }

    /// A Zenoh client session connected to the hub (waits for it, retrying for up to 30 s).
    pub async fn session(&self) -> zenoh::Session {
        let args = hmc_bus::ZenohArgs {
            endpoint: self.endpoint.clone(),
            mode: Some(hmc_bus::Mode::Client),
            zenoh_config: None,
            run: Some(self.run.clone()),
            prefix: None,
        };
        hmc_bus::open_session(&args, hmc_bus::Mode::Client).await.expect("zenoh client session")
    }
}

/// A child process, killed (SIGKILL) and reaped on drop.
pub struct Proc {
    /// Name in messages.
    pub name: String,
    child: Option<Child>,
    log: PathBuf,
}

impl Proc {
    /// Start `hmc <args>`, stdout and stderr into one log file.
    pub fn spawn(name: &str, args: &[String]) -> Self {
        let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR"));
        let _ = std::fs::create_dir_all(&dir);
        let log = dir.join(format!("{name}-{}-{}.log", std::process::id(), free_port()));
        let out = std::fs::File::create(&log).expect("log file");
        let err = out.try_clone().expect("log file");
        let child = Command::new(hmc())
            .args(args)
            .env("HMC_LOG", "info")
            .env("NO_COLOR", "1")
            .stdin(Stdio::null())
            .stdout(out)
            .stderr(err)
            .spawn()
            .unwrap_or_else(|e| panic!("cannot start {name}: {e}"));
        Self { name: name.to_string(), child: Some(child), log }
    }

    /// Process id.
    pub fn pid(&self) -> u32 {
        self.child.as_ref().map(|c| c.id()).unwrap_or(0)
    }

    /// Everything the process printed so far.
    pub fn log(&self) -> String {
        std::fs::read_to_string(&self.log).unwrap_or_default()
    }

    /// True while the process runs.
    pub fn running(&mut self) -> bool {
        matches!(self.child.as_mut().map(|c| c.try_wait()), Some(Ok(None)))
    }

    /// Wait up to `timeout` for the process to exit.
    pub fn wait_exit(&mut self, timeout: Duration) -> Option<ExitStatus> {
        let end = Instant::now() + timeout;
        let child = self.child.as_mut()?;
        loop {
            if let Ok(Some(s)) = child.try_wait() {
                return Some(s);
            }
            if Instant::now() >= end {
                return None;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
    }

    /// SIGKILL the process and reap it.
    pub fn kill(&mut self) {
        if let Some(c) = self.child.as_mut() {
            let _ = c.kill();
            let _ = c.wait();
        }
    }

    /// Send a signal (e.g. `libc::SIGINT`).
    pub fn signal(&self, sig: i32) {
        if let Some(c) = &self.child {
            // SAFETY: kill(2) on our own child.
            unsafe {
                libc::kill(c.id() as libc::pid_t, sig);
            }
        }
    }
}

impl Drop for Proc {
    fn drop(&mut self) {
        self.kill();
    }
}

/// The cargo target directory (target/, or `CARGO_TARGET_DIR`).
pub fn target_dir() -> PathBuf {
    fmpy::target()
}

/// Python with the PyPI `mcap` reader and `jsonschema`, in a venv under target/ (hmc-test-kit's, shared with
/// hmc-recordings' tests; created once, its creation locked across tests and processes).
pub fn mcap_python() -> PathBuf {
    hmc_test_kit::python::venv(&target_dir(), &hmc_test_kit::python::MCAP).unwrap_or_else(|e| panic!("{e}"))
}

/// Run the independent reference reader (`recordings/tools/check_mcap.py`, the PyPI `mcap` reader and the
/// channels' JSON Schemas) on `file`, returning its JSON report.
pub fn check_mcap(file: &std::path::Path, allow_truncated: bool) -> serde_json::Value {
    let script = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("recordings/tools/check_mcap.py");
    let out = hmc_test_kit::python::check_mcap(&target_dir(), &script, file, allow_truncated);
    serde_json::from_slice(&out).expect("check_mcap.py prints JSON")
}

/// Poll `f` every 10 ms until it is true; panics naming `what` after `timeout`.
pub fn wait_until(timeout: Duration, what: &str, mut f: impl FnMut() -> bool) {
    let end = Instant::now() + timeout;
    while !f() {
        assert!(Instant::now() < end, "timed out after {timeout:?} waiting for {what}");
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// Send a control request to sim-server's `sim/control` and decode the reply (bounded by 5 s).
pub async fn control(
    session: &zenoh::Session,
    topics: &hmc_messages::Topics,
    request: &str,
) -> hmc_messages::ControlReply {
    let replies = session
        .get(topics.control())
        .payload(format!("{{\"request\":\"{request}\"}}"))
        .timeout(Duration::from_secs(5))
        .await
        .expect("control query");
    let reply = tokio::time::timeout(Duration::from_secs(6), replies.recv_async())
        .await
        .expect("a control reply within 6 s")
        .expect("a control reply");
    let sample = reply.result().expect("an ok reply");
    hmc_messages::decode(&sample.payload().to_bytes()).expect("a ControlReply")
}
