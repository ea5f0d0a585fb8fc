//! `hmc run`: start sim-server, wind-node, controller-node and the recorder as separate processes on a free
//! loopback port, run the scenario, print the KPIs, shut everything down.
//!
//! Every child is this executable (`std::env::current_exe()`) with a node subcommand. Children stay in the
//! launcher's process group (a terminal's Ctrl-C reaches all of them), get `PR_SET_PDEATHSIG = SIGTERM`
//! (they die with the launcher even when it is SIGKILLed) and are terminated on every exit path
//! ([`Children`]'s `Drop`: SIGTERM, 3 s grace, SIGKILL).

use std::path::PathBuf;
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

use anyhow::{anyhow, bail, Context, Result};
use hmc_messages::scenario::controller::ControllerKind;
use hmc_messages::scenario::ScenarioArgs;
use hmc_messages::{Pacing, RunState, Status};

/// Which implementation runs a node.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum NodeImpl {
    /// The real node (wind field and aerodynamics; the scenario's controller).
    #[default]
    Real,
    /// `hmc null-node`: zero loads / neutral commands, to test or measure the runtime alone.
    Null,
    /// The real node's library inside sim-server's process (no process, no round trip; its topics are
    /// still published): single-host lockstep runs as fast as the plant allows (docs/runtime.md).
    InProcess,
}

/// Arguments of `hmc run` (and of plain `hmc`).
#[derive(Debug, Clone, clap::Args)]
pub struct RunArgs {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Start every node but the controller and wait for an external one on `controller/command`
    /// (sets `controller.kind = "external"`; see docs/controller-contract.md). The run starts when it has
    /// answered state 0 (within `run.startup_timeout`), in lockstep and in real time.
    #[arg(long)]
    pub external_controller: bool,
    /// Also wait for the liveliness token `alive/NODE` before publishing state 0 (repeatable), e.g. your
    /// controller's: `--external-controller --require my-controller` (passed to sim-server).
    #[arg(long = "require", value_name = "NODE")]
    pub require: Vec<String>,
    /// Do not start the recorder (no MCAP file, no KPIs).
    #[arg(long)]
    pub no_recorder: bool,
    /// Recording file (default `runs/<run-id>.mcap`). An existing file is refused unless --overwrite.
    #[arg(long, short = 'o', value_name = "FILE.mcap")]
    pub output: Option<PathBuf>,
    /// Replace an existing recording file (never one that another run is writing: the recorder locks it).
    #[arg(long)]
    pub overwrite: bool,
    /// Run id: topic prefix `hmc/<run-id>` and file name (default `<run.name>-<UTC date-time>-<pid>`, unique
    /// per process). Printed on stdout at start as `HMC_RUN=<run-id>` (with `HMC_ENDPOINT=` and `HMC_PREFIX=`).
    #[arg(long)]
    pub run_id: Option<String>,
    /// Loopback TCP port of the hub (default: a free port). Printed on stdout at start as
    /// `HMC_ENDPOINT=tcp/127.0.0.1:<port>`.
    #[arg(long)]
    pub port: Option<u16>,
    /// Zenoh JSON5 config given to every node instead of the loopback default (multi-host, see
    /// docs/runtime.md). Multicast scouting is forced off.
    #[arg(long, value_name = "FILE.json5")]
    pub zenoh_config: Option<PathBuf>,
    /// No progress bar.
    #[arg(long)]
    pub no_progress: bool,
    /// Log filter of the nodes (tracing EnvFilter syntax).
    #[arg(long, env = "HMC_LOG", default_value = "warn")]
    pub log: String,
    /// Wind node implementation (`null`: zero loads, for runtime tests and benchmarks; `in-process`: inside
    /// sim-server, the fastest single-host lockstep).
    #[arg(long, value_enum, default_value_t = NodeImpl::Real)]
    pub wind: NodeImpl,
    /// Controller implementation (`null`: neutral commands, for runtime tests and benchmarks; `in-process`:
    /// inside sim-server).
    #[arg(long, value_enum, default_value_t = NodeImpl::Real)]
    pub controller: NodeImpl,
    /// Live view: serve the run to Foxglove on ws://127.0.0.1:--live-port (from the recorder; with
    /// --no-recorder from a separate `hmc bridge`), see docs/live-view.md.
    #[arg(long)]
    pub live: bool,
    /// WebSocket port of the live view on 127.0.0.1 (0: a free port, printed at start).
    #[arg(long, default_value_t = hmc_live_bridge::DEFAULT_PORT)]
    pub live_port: u16,
}

/// What a launched run produced.
#[derive(Debug)]
pub struct LaunchOutcome {
    /// sim-server's final status, when it wrote one.
    pub status: Option<Status>,
    /// The recording, when the recorder ran and wrote it.
    pub recording: Option<PathBuf>,
    /// Nodes that exited with an error: (name, exit status).
    pub failed: Vec<(String, String)>,
    /// The launcher was interrupted (Ctrl-C / SIGTERM).
    pub interrupted: bool,
}

impl LaunchOutcome {
    /// True when the run finished and no node failed.
    pub fn success(&self) -> bool {
        self.failed.is_empty()
            && !self.interrupted
            && self.status.as_ref().is_some_and(|s| s.state == RunState::Finished)
    }
}

/// A free TCP port on 127.0.0.1 (bound then released; the hub binds it right after).
pub fn free_port() -> Result<u16> {
    let l = std::net::TcpListener::bind("127.0.0.1:0").context("cannot bind a loopback port")?;
    Ok(l.local_addr()?.port())
}

/// `YYYYmmddTHHMMSS` in UTC, from the system clock (for run ids).
pub fn utc_stamp() -> String {
    let secs = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map(|d| d.as_secs()).unwrap_or(0);
    let (days, rem) = (secs / 86_400, secs % 86_400);
    // Civil date from days since 1970-01-01 (Howard Hinnant's algorithm).
    let z = days as i64 + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!("{y:04}{m:02}{d:02}T{:02}{:02}{:02}", rem / 3600, rem % 3600 / 60, rem % 60)
}

/// The default run id, `<name>-<UTC date-time>-<pid>`: unique per process, so two runs started in the same
/// second never share topics or a recording file.
pub fn default_run_id(name: &str) -> String {
    format!("{name}-{}-{}", utc_stamp(), std::process::id())
}

/// Child processes, terminated on drop.
pub struct Children {
    list: Vec<(String, Child, Option<ExitStatus>)>,
}

impl Children {
    fn new() -> Self {
        Self { list: Vec::new() }
    }

    fn spawn(&mut self, name: &str, args: &[String]) -> Result<()> {
        let exe = std::env::current_exe().context("cannot find the hmc executable")?;
        let mut cmd = Command::new(&exe);
        cmd.args(args).stdin(Stdio::null()).stdout(Stdio::inherit()).stderr(Stdio::inherit());
        #[cfg(target_os = "linux")]
        {
            use std::os::unix::process::CommandExt;
            // SAFETY: prctl is async-signal-safe; it only asks the kernel to signal this child when the
            // launcher thread that spawned it dies.
            unsafe {
                cmd.pre_exec(|| {
                    libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGTERM);
                    Ok(())
                });
            }
        }
        let child =
            cmd.spawn().with_context(|| format!("cannot start {name} ({} {})", exe.display(), args.join(" ")))?;
        tracing::debug!("started {name} (pid {})", child.id());
        self.list.push((name.to_string(), child, None));
        Ok(())
    }

    /// Poll every child; returns the ones that exited since the last call.
    fn poll(&mut self) -> Vec<(String, ExitStatus)> {
        let mut out = Vec::new();
        for (name, child, status) in &mut self.list {
            if status.is_none() {
                if let Ok(Some(s)) = child.try_wait() {
                    *status = Some(s);
                    out.push((name.clone(), s));
                }
            }
        }
        out
    }

    fn running(&self) -> Vec<&str> {
        self.list.iter().filter(|(_, _, s)| s.is_none()).map(|(n, _, _)| n.as_str()).collect()
    }

    fn signal_all(&self, sig: i32) {
        for (_, child, status) in &self.list {
            if status.is_none() {
                // SAFETY: kill(2) on our own child's pid.
                unsafe {
                    libc::kill(child.id() as libc::pid_t, sig);
                }
            }
        }
    }

    /// SIGTERM every running child, wait up to `grace`, then SIGKILL.
    fn terminate(&mut self, grace: Duration) -> Vec<(String, ExitStatus)> {
        self.signal_all(libc::SIGTERM);
        let end = Instant::now() + grace;
        let mut exited = Vec::new();
        while !self.running().is_empty() && Instant::now() < end {
            exited.extend(self.poll());
            std::thread::sleep(Duration::from_millis(20));
        }
        for (_, child, status) in &mut self.list {
            if status.is_none() {
                let _ = child.kill();
                *status = child.wait().ok();
            }
        }
        exited
    }
}

impl Drop for Children {
    fn drop(&mut self) {
        if !self.running().is_empty() {
            self.terminate(Duration::from_secs(3));
        }
    }
}

/// Launch a run and wait for it.
pub async fn launch(args: &RunArgs) -> Result<LaunchOutcome> {
    let mut scenario_args = args.scenario.clone();
    if args.external_controller {
        scenario_args.overrides.push("controller.kind=\"external\"".into());
    }
    // Validate here, once, with a clear error, before starting anything.
    let scenario = scenario_args.load().map_err(|e| anyhow!("{e}"))?;
    let run_id = args.run_id.clone().unwrap_or_else(|| default_run_id(&scenario.run.name));
    if run_id.is_empty() || !run_id.chars().all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_') {
        bail!("run id `{run_id}` must be ASCII letters, digits, '-' or '_' (it is a topic segment and a file name)");
    }
    let port = match args.port {
        Some(p) => p,
        None => free_port()?,
    };
    let endpoint = format!("tcp/127.0.0.1:{port}");
    // Every node gets the same Zenoh, run, scenario and log arguments.
    let common = hmc_bus::CommonArgs {
        zenoh: hmc_bus::ZenohArgs {
            endpoint: endpoint.clone(),
            mode: None,
            zenoh_config: args.zenoh_config.clone(),
            run: Some(run_id.clone()),
            prefix: None,
        },
        scenario_args,
        log: args.log.clone(),
    }
    .to_argv();
    let summary = std::env::temp_dir().join(format!("hmc-{run_id}-{}-status.json", std::process::id()));
    let _ = std::fs::remove_file(&summary);
    let recording = (!args.no_recorder)
        .then(|| args.output.clone().unwrap_or_else(|| PathBuf::from("runs").join(format!("{run_id}.mcap"))));
    if let Some(r) = &recording {
        if let Some(dir) = r.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
        }
        // Said here, before anything starts; the recorder checks again when it creates the file (and locks
        // it), which settles a race between two launchers given the same --output.
        if r.exists() && !args.overwrite {
            bail!(
                "recording {} already exists and is not overwritten: choose another --output, remove the file, \
                 or pass --overwrite",
                r.display()
            );
        }
    }

    let live_port = if args.live {
        let p = if args.live_port == 0 { free_port()? } else { args.live_port };
        // Fail here, with a clear message, rather than in the recorder once the run is starting.
        std::net::TcpListener::bind(("127.0.0.1", p)).with_context(|| {
            format!(
                "the live-view port 127.0.0.1:{p} is in use (another `hmc run --live`?); choose one with --live-port"
            )
        })?;
        Some(p)
    } else {
        None
    };

    eprintln!(
        "hmc: run {run_id}: {:?}, {} s, controller {:?}, hub {endpoint}{}",
        scenario.run.pacing,
        scenario.run.duration,
        scenario.controller.kind,
        recording.as_ref().map(|r| format!(", recording {}", r.display())).unwrap_or_default()
    );

    // For scripts and for the user's controller: one `NAME=value` line each, on stdout, before anything
    // else is started (the variables hmc's own nodes read: HMC_ENDPOINT, HMC_RUN).
    match &args.zenoh_config {
        Some(cfg) => stdout_line(&format!("HMC_ZENOH_CONFIG={}", cfg.display())),
        None => stdout_line(&format!("HMC_ENDPOINT={endpoint}")),
    }
    stdout_line(&format!("HMC_RUN={run_id}"));
    stdout_line(&format!("HMC_PREFIX=hmc/{run_id}"));

    if let Some(p) = live_port {
        eprintln!(
            "hmc: live view on ws://127.0.0.1:{p} — in Foxglove: Open connection → Foxglove WebSocket → \
             ws://127.0.0.1:{p} (layout: docs/foxglove-layout.json){}",
            if scenario.run.pacing == Pacing::Lockstep {
                "; lockstep runs faster than real time, use --set run.pacing='\"real_time\"' to watch at real speed"
            } else {
                ""
            }
        );
    }

    let mut children = Children::new();
    let mut server = vec!["sim-server".to_string()];
    server.extend(common.iter().cloned());
    server.extend(["--summary-json".into(), summary.display().to_string(), "--run-id".into(), run_id.clone()]);
    if recording.is_some() {
        server.extend(["--require".into(), "recorder".into()]);
    } else if live_port.is_some() {
        server.extend(["--require".into(), hmc_live_bridge::NODE_NAME.into()]);
    }
    for name in &args.require {
        server.extend(["--require".into(), name.clone()]);
    }
    if args.wind == NodeImpl::InProcess {
        server.extend(["--in-process".into(), "wind".into()]);
    }
    if args.controller == NodeImpl::InProcess {
        if scenario.controller.kind == ControllerKind::External {
            bail!("--controller in-process with an external controller: choose one (the external one is on the bus)");
        }
        server.extend(["--in-process".into(), "controller".into()]);
    }
    if scenario.run.pacing == Pacing::Lockstep && !args.no_progress {
        server.push("--progress".into());
    }
    children.spawn("sim-server", &server)?;
    let node = |sub: &[&str]| -> Vec<String> {
        let mut v: Vec<String> = sub.iter().map(|s| s.to_string()).collect();
        v.extend(common.iter().cloned());
        v
    };
    if let Some(r) = &recording {
        let mut a = node(&["recorder"]);
        a.extend(["--output".into(), r.display().to_string()]);
        if args.overwrite {
            a.push("--overwrite".into());
        }
        if let Some(p) = live_port {
            a.extend(["--live".into(), "--live-port".into(), p.to_string()]);
        }
        children.spawn("recorder", &a)?;
    } else if let Some(p) = live_port {
        // No recorder: the stand-alone bridge serves the run (the scene is not published on the bus).
        let mut a = node(&["bridge", "--exit-with-run", "--no-viz-on-bus"]);
        a.extend(["--port".into(), p.to_string()]);
        children.spawn(hmc_live_bridge::NODE_NAME, &a)?;
    }
    match args.wind {
        NodeImpl::Real => children.spawn("wind-node", &node(&["wind-node"]))?,
        NodeImpl::Null => children.spawn("wind-node", &node(&["null-node", "--role", "wind"]))?,
        NodeImpl::InProcess => {}
    }
    match (scenario.controller.kind, args.controller) {
        (ControllerKind::External, _) => eprintln!(
            "hmc: waiting for an external controller{} to answer plant state 0 on hmc/{run_id}/controller/command \
             (hub {endpoint}, within run.startup_timeout = {} s; see docs/controller-contract.md)",
            if args.require.is_empty() { String::new() } else { format!(" (alive/{})", args.require.join(", alive/")) },
            scenario.run.startup_timeout
        ),
        (_, NodeImpl::Real) => children.spawn("controller-node", &node(&["controller-node"]))?,
        (_, NodeImpl::Null) => children.spawn("controller-node", &node(&["null-node", "--role", "controller"]))?,
        (_, NodeImpl::InProcess) => {}
    }

    // Wait for sim-server; a node that fails first ends the run.
    let mut failed: Vec<(String, String)> = Vec::new();
    let mut interrupted = false;
    let signal = hmc_bus::shutdown_signal();
    tokio::pin!(signal);
    let mut server_done = false;
    let mut end_deadline: Option<Instant> = None;
    loop {
        for (name, st) in children.poll() {
            if !st.success() {
                failed.push((name.clone(), st.to_string()));
                if name != "sim-server" && !server_done {
                    eprintln!("hmc: {name} failed ({st}); stopping the run");
                    children.signal_all(libc::SIGTERM);
                }
            }
            if name == "sim-server" {
                server_done = true;
                // Give the nodes time to see the final status and the recorder to close its file.
                end_deadline = Some(Instant::now() + Duration::from_secs(10));
                #[cfg(unix)]
                {
                    use std::os::unix::process::ExitStatusExt;
                    if let Some(sig) = st.signal() {
                        // Killed: no final status will come. SIGTERM closes the recording and ends the nodes now.
                        eprintln!("hmc: sim-server was killed (signal {sig}); stopping every node");
                        children.signal_all(libc::SIGTERM);
                    }
                }
            }
        }
        if children.running().is_empty() {
            break;
        }
        if end_deadline.is_some_and(|d| Instant::now() >= d) {
            eprintln!("hmc: {} still running 10 s after the run ended; terminating", children.running().join(", "));
            for (name, st) in children.terminate(Duration::from_secs(3)) {
                if !st.success() {
                    failed.push((name, st.to_string()));
                }
            }
            break;
        }
        tokio::select! {
            _ = tokio::time::sleep(Duration::from_millis(50)) => {}
            _ = &mut signal, if !interrupted => {
                interrupted = true;
                eprintln!("hmc: interrupted; stopping every node");
                children.signal_all(libc::SIGINT);
                end_deadline = Some(Instant::now() + Duration::from_secs(10));
            }
        }
    }
    drop(children);

    let status: Option<Status> = std::fs::read(&summary).ok().and_then(|b| serde_json::from_slice(&b).ok());
    let _ = std::fs::remove_file(&summary);
    let recording = recording.filter(|r| r.exists());
    Ok(LaunchOutcome { status, recording, failed, interrupted })
}

/// Write one line on stdout, ignoring a closed pipe (a script that read what it needed must not make the
/// launcher panic).
fn stdout_line(line: &str) {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    let _ = writeln!(out, "{line}");
    let _ = out.flush();
}

/// Why a run has no KPIs worth printing: it did not complete one exchange (failed or stopped at step 0),
/// so the table would only show the start pose (all zeros).
pub fn no_kpis_reason(status: Option<&Status>) -> Option<String> {
    let s = status?;
    (s.step == 0 && s.state != RunState::Finished).then(|| {
        let state = format!("{:?}", s.state).to_lowercase();
        format!("no KPIs: the run ended {state} at step 0, before any exchange completed")
    })
}

/// The launcher's last line for a run that did not finish: its state, step and why (sim-server's error, or
/// what a stop without one means).
pub fn end_text(s: &Status) -> String {
    let why = match (&s.error, s.state) {
        (Some(e), _) if !e.trim().is_empty() => e.clone(),
        (_, RunState::Stopped) => "stopped on request (a `stop` on sim/control, Ctrl-C or SIGTERM)".to_string(),
        (_, RunState::Failed) => "sim-server reported no reason (see its log above)".to_string(),
        _ => "sim-server ended before finishing, without a reason".to_string(),
    };
    format!("run {:?} at step {}: {why}", s.state, s.step)
}

/// `hmc run`: launch, print the KPIs, map the outcome to an exit code.
pub async fn run(args: RunArgs) -> Result<()> {
    let out = launch(&args).await?;
    let mut kpi_error: Option<String> = None;
    if let Some(path) = &out.recording {
        match no_kpis_reason(out.status.as_ref()) {
            Some(why) => eprintln!("hmc: {why}"),
            None => match hmc_recordings::kpi::kpis_from_mcap_with(path, None, out.interrupted) {
                Ok(k) => {
                    stdout_line(&format!("\nKPIs of {} (study section 2.5 / table 5.2):", path.display()));
                    stdout_line(&k.table(None));
                }
                Err(e) => {
                    eprintln!("hmc: no KPIs from {}: {e:#}", path.display());
                    kpi_error = Some(format!("{e:#}"));
                }
            },
        }
        stdout_line(&format!("recording: {}", path.display()));
    }
    for (name, st) in &out.failed {
        eprintln!("hmc: {name} failed: {st}");
    }
    if out.interrupted {
        bail!("interrupted");
    }
    match &out.status {
        None => bail!("sim-server wrote no final status"),
        Some(s) if s.state != RunState::Finished => bail!("{}", end_text(s)),
        Some(_) if !out.failed.is_empty() => bail!("{} node(s) failed", out.failed.len()),
        Some(_) => match kpi_error {
            // The run finished but its recording does not give the KPIs: the run's result is not there.
            Some(e) => bail!("the run finished but its KPIs cannot be computed from the recording: {e}"),
            None => Ok(()),
        },
    }
}
