//! The Python virtual environments of the Python-side tests, created from PyPI under the cargo target
//! directory on first use and reused after: nothing to install by hand, nothing assumed on the machine but
//! `python3` with its `venv` module.
//!
//! Several test processes (and several tests of one process) may ask for the same venv at once: a lock
//! directory serialises its creation, and a `.ready` file marks it complete (a venv whose `pip install` was
//! interrupted is made again).

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Duration;

/// What one venv holds.
#[derive(Debug, Clone, Copy)]
pub struct Spec {
    /// Folder name under the target directory.
    pub dir: &'static str,
    /// `pip install` arguments (with their dependencies).
    pub packages: &'static [&'static str],
    /// Python statements that must succeed in the finished venv (e.g. `import zenoh`).
    pub check: &'static str,
}

/// eclipse-zenoh, the version of the Rust nodes' Zenoh (the Python controllers of the contract tests).
pub const ZENOH: Spec = Spec { dir: "pyenv", packages: &["eclipse-zenoh==1.10.2"], check: "import zenoh" };

/// The PyPI `mcap` reader and `jsonschema` (the recordings' independent reference reader).
pub const MCAP: Spec = Spec { dir: "pyenv-rec", packages: &["mcap", "jsonschema"], check: "import mcap, jsonschema" };

/// How long a test waits for another process that is creating the same venv.
const WAIT_FOR_OTHER: Duration = Duration::from_secs(300);
const POLL: Duration = Duration::from_millis(250);

/// The python of venv `spec` under `target` (the cargo target directory), created if needed.
pub fn venv(target: &Path, spec: &Spec) -> Result<PathBuf, String> {
    let dir = target.join(spec.dir);
    let py = dir.join("bin").join("python");
    let ready = dir.join(".ready");
    let lock = target.join(format!("{}.lock", spec.dir));
    let waited = std::time::Instant::now();
    loop {
        if ready.exists() && imports(&py, spec.check) {
            return Ok(py);
        }
        match std::fs::create_dir(&lock) {
            Ok(()) => {
                let made = create(&dir, &py, spec);
                let _ = std::fs::remove_dir(&lock);
                made?;
                std::fs::write(&ready, "ok").map_err(|e| format!("mark {} ready: {e}", dir.display()))?;
                return Ok(py);
            }
            Err(_) if waited.elapsed() < WAIT_FOR_OTHER => std::thread::sleep(POLL),
            Err(_) => {
                return Err(format!(
                    "waited {} s for {} (held by another test process?); remove it if no test runs",
                    WAIT_FOR_OTHER.as_secs(),
                    lock.display()
                ))
            }
        }
    }
}

fn create(dir: &Path, py: &Path, spec: &Spec) -> Result<(), String> {
    let _ = std::fs::remove_file(dir.join(".ready"));
    let st =
        Command::new("python3").args(["-m", "venv"]).arg(dir).status().map_err(|e| format!("python3 -m venv: {e}"))?;
    if !st.success() {
        return Err(format!(
            "python3 -m venv {} failed ({st}): is python3 with its venv module installed?",
            dir.display()
        ));
    }
    let st = Command::new(py)
        .args(["-m", "pip", "install", "--quiet", "--disable-pip-version-check"])
        .args(spec.packages)
        .status()
        .map_err(|e| format!("pip: {e}"))?;
    if !st.success() || !imports(py, spec.check) {
        return Err(format!("pip install {} into {} failed ({st})", spec.packages.join(" "), dir.display()));
    }
    Ok(())
}

fn imports(py: &Path, check: &str) -> bool {
    Command::new(py).args(["-c", check]).stdout(Stdio::null()).stderr(Stdio::null()).status().is_ok_and(|s| s.success())
}

/// Run the recordings' independent reference reader `script` (`recordings/tools/check_mcap.py`: the PyPI
/// `mcap` reader and the channels' JSON Schemas) on `file` with the [`MCAP`] venv under `target`, returning
/// its stdout (a JSON report). Panics with the reader's stderr if it fails: it is a test's assertion.
pub fn check_mcap(target: &Path, script: &Path, file: &Path, allow_truncated: bool) -> Vec<u8> {
    let py = venv(target, &MCAP).unwrap_or_else(|e| panic!("{e}"));
    let mut cmd = Command::new(py);
    cmd.arg(script).arg(file);
    if allow_truncated {
        cmd.arg("--allow-truncated");
    }
    let out = cmd.output().unwrap_or_else(|e| panic!("run {}: {e}", script.display()));
    assert!(out.status.success(), "check_mcap.py failed: {}", String::from_utf8_lossy(&out.stderr));
    out.stdout
}
