//! Real-time treatment of a process: SCHED_FIFO priority for its threads, 1 µs timer slack, the
//! sleep-then-spin wait of the stepping thread, and the busy-poll option for HIL rigs (issue #16, item 3).
//!
//! A state→command round trip in real time crosses five sleeping threads: sim-server's Zenoh TX thread,
//! the node's RX thread, the node's task, its TX thread and sim-server's RX thread. Two things make each
//! wake-up slow on a loaded or virtual machine: a thread of normal priority waits behind whatever else runs
//! on its CPU, and a CPU that went idle takes tens to hundreds of µs to come back (on a VM, a halted vCPU
//! is woken by the hypervisor). [`promote_threads`] answers the first: every thread of the process (Zenoh's
//! I/O threads included) goes under SCHED_FIFO, so a wake-up preempts at once. [`BusyPoll`] answers the
//! second: a spinning thread of the lowest priority there is (SCHED_IDLE) keeps one CPU out of idle, so a
//! wake-up is a preemption of that spinner, not an idle exit. It gives way to every other thread, real-time
//! or not, but it costs one core per process: an option for HIL rigs (`run.busy_poll`), off by default.
//!
//! Everything here is best effort: without the privilege (root, CAP_SYS_NICE or an rtprio limit) or off
//! Linux, the functions say so and the run goes on with the normal scheduler.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use hmc_messages::scenario::run::RunParams;
use hmc_messages::Pacing;

/// SCHED_FIFO priority of sim-server's real-time stepping thread (1–99; 50 leaves room above for the
/// kernel's IRQ threads). The nodes' threads run below it ([`RunParams::realtime_priority`]).
pub const STEPPER_PRIORITY: i32 = 50;

/// A sleeping thread wakes this long before its deadline and spins the rest \[µs\]. Linux wakes a sleeping
/// thread 50–100 µs late (timer slack, scheduling); spinning the last 300 µs keeps the p99 start jitter
/// well under the 200 µs goal at the cost of ~3 % of a core at 100 Hz.
pub const SPIN_US: u64 = 300;

/// Sleep until `due`: a thread sleep to [`SPIN_US`] before it, then a spin.
pub fn sleep_until(due: Instant) {
    let now = Instant::now();
    if due <= now {
        return;
    }
    let spin = Duration::from_micros(SPIN_US);
    let left = due - now;
    if left > spin {
        std::thread::sleep(left - spin);
    }
    while Instant::now() < due {
        std::hint::spin_loop();
    }
}

/// Put the calling thread under SCHED_FIFO at `priority`.
pub fn set_thread_priority(priority: i32) -> Result<(), String> {
    set_policy(0, libc_policy::FIFO, priority)
}

/// Ask Linux for 1 µs timer slack on the calling thread (default 50 µs), so sleeps end closer to their
/// deadline.
pub fn set_timer_slack() {
    #[cfg(target_os = "linux")]
    // SAFETY: prctl(PR_SET_TIMERSLACK) takes an integer argument and only affects the calling thread.
    unsafe {
        libc::prctl(libc::PR_SET_TIMERSLACK, 1 as libc::c_ulong, 0, 0, 0);
    }
}

/// Put every thread of this process that is not real-time yet under SCHED_FIFO at `priority` (threads
/// already SCHED_FIFO or SCHED_RR keep theirs, so sim-server's stepping thread stays above). Threads
/// created later inherit the policy of the thread that creates them. Returns how many were promoted.
pub fn promote_threads(priority: i32) -> Result<usize, String> {
    #[cfg(target_os = "linux")]
    {
        let tasks = std::fs::read_dir("/proc/self/task").map_err(|e| format!("cannot list /proc/self/task: {e}"))?;
        let mut promoted = 0;
        let mut first_error = None;
        for entry in tasks.flatten() {
            let Some(tid) = entry.file_name().to_str().and_then(|s| s.parse::<libc::pid_t>().ok()) else { continue };
            // SAFETY: sched_getscheduler takes a thread id and reads nothing else.
            let policy = unsafe { libc::sched_getscheduler(tid) };
            if policy == libc::SCHED_FIFO || policy == libc::SCHED_RR || policy < 0 {
                continue;
            }
            match set_policy(tid, libc_policy::FIFO, priority) {
                Ok(()) => promoted += 1,
                Err(e) => {
                    first_error.get_or_insert(e);
                }
            }
        }
        match (promoted, first_error) {
            (0, Some(e)) => Err(e),
            (n, _) => Ok(n),
        }
    }
    #[cfg(not(target_os = "linux"))]
    {
        let _ = priority;
        Err("not Linux".into())
    }
}

/// A thread that spins at the lowest priority (SCHED_IDLE) until dropped, keeping one CPU out of idle.
#[derive(Debug)]
pub struct BusyPoll {
    stop: Arc<AtomicBool>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl BusyPoll {
    /// Start the spinner; `who` names it in the thread name and the log.
    pub fn start(who: &str) -> std::io::Result<Self> {
        let stop = Arc::new(AtomicBool::new(false));
        let flag = stop.clone();
        let name = format!("{who}-busy-poll");
        let thread = std::thread::Builder::new().name(name).spawn(move || {
            // A thread inherits its creator's policy: drop to SCHED_IDLE first, or it would starve the
            // process's real-time threads.
            if let Err(e) = set_policy(0, libc_policy::IDLE, 0) {
                tracing::warn!("busy-poll thread: cannot take SCHED_IDLE ({e}); not spinning");
                return;
            }
            while !flag.load(Ordering::Relaxed) {
                std::hint::spin_loop();
            }
        })?;
        Ok(Self { stop, thread: Some(thread) })
    }
}

impl Drop for BusyPoll {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// What [`prepare`] did, kept for the process's lifetime (the busy-poll spinner stops when it is dropped).
#[derive(Debug, Default)]
pub struct RealTime {
    /// Threads put under SCHED_FIFO.
    pub promoted: usize,
    /// The spinner, when `run.busy_poll` is on.
    pub busy_poll: Option<BusyPoll>,
}

/// The real-time treatment of a node's receive path, as the scenario asks: nothing in lockstep; in real
/// time every thread of the process under SCHED_FIFO at `run.realtime_priority` (0: not asked) and, with
/// `run.busy_poll`, a [`BusyPoll`] spinner. Call it once the Zenoh session is open and the subscribers are
/// declared (so Zenoh's I/O threads exist). Logged either way, once; never an error.
pub fn prepare(run: &RunParams, who: &str) -> RealTime {
    let mut rt = RealTime::default();
    if run.pacing != Pacing::RealTime {
        return rt;
    }
    if run.realtime_priority > 0 {
        match promote_threads(run.realtime_priority) {
            Ok(n) => {
                rt.promoted = n;
                tracing::info!(
                    "{who}: {n} threads under SCHED_FIFO priority {} (run.realtime_priority)",
                    run.realtime_priority
                );
            }
            Err(e) => tracing::info!(
                "{who}: no real-time priority ({e}; needs root, CAP_SYS_NICE or an rtprio limit): the receive path \
                 keeps the normal scheduler and the round trip depends on the machine's load"
            ),
        }
    }
    if run.busy_poll {
        match BusyPoll::start(who) {
            Ok(b) => {
                tracing::info!("{who}: busy-poll on (one CPU kept out of idle by a SCHED_IDLE spinner, run.busy_poll)");
                rt.busy_poll = Some(b);
            }
            Err(e) => tracing::warn!("{who}: cannot start the busy-poll thread: {e}"),
        }
    }
    rt
}

mod libc_policy {
    #[cfg(target_os = "linux")]
    pub const FIFO: i32 = libc::SCHED_FIFO;
    #[cfg(target_os = "linux")]
    pub const IDLE: i32 = libc::SCHED_IDLE;
    #[cfg(not(target_os = "linux"))]
    pub const FIFO: i32 = 1;
    #[cfg(not(target_os = "linux"))]
    pub const IDLE: i32 = 5;
}

/// sched_setscheduler(tid, policy, priority); tid 0 is the calling thread.
fn set_policy(tid: i32, policy: i32, priority: i32) -> Result<(), String> {
    #[cfg(target_os = "linux")]
    {
        let param = libc::sched_param { sched_priority: priority };
        // SAFETY: `param` is a valid sched_param; the call reads it and the thread id only.
        let r = unsafe { libc::sched_setscheduler(tid, policy, &param) };
        if r == 0 {
            Ok(())
        } else {
            Err(std::io::Error::last_os_error().to_string())
        }
    }
    #[cfg(not(target_os = "linux"))]
    {
        let _ = (tid, policy, priority);
        Err("not Linux".into())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sleep_until_never_wakes_early() {
        for us in [0u64, 50, 400, 2_000] {
            let due = Instant::now() + Duration::from_micros(us);
            sleep_until(due);
            assert!(Instant::now() >= due, "woke before a {us} µs deadline");
        }
    }

    #[test]
    fn lockstep_asks_for_nothing() {
        let run = RunParams { busy_poll: true, ..RunParams::default() };
        let rt = prepare(&run, "test");
        assert_eq!(rt.promoted, 0);
        assert!(rt.busy_poll.is_none());
    }

    #[cfg(target_os = "linux")]
    #[test]
    fn the_busy_poll_thread_runs_at_the_lowest_priority_and_stops_when_dropped() {
        let b = BusyPoll::start("test").expect("spawn");
        // Find the spinner by name and read its policy (SCHED_IDLE = 5).
        let deadline = Instant::now() + Duration::from_secs(5);
        let policy = loop {
            let found = std::fs::read_dir("/proc/self/task").expect("tasks").flatten().find_map(|e| {
                let comm = std::fs::read_to_string(e.path().join("comm")).ok()?;
                let tid: i32 = e.file_name().to_str()?.parse().ok()?;
                // SAFETY: reads the policy of a thread id.
                (comm.trim() == "test-busy-poll").then(|| unsafe { libc::sched_getscheduler(tid) })
            });
            match found {
                Some(p) if p == libc::SCHED_IDLE => break p,
                _ if Instant::now() > deadline => panic!("no SCHED_IDLE spinner found: {found:?}"),
                _ => std::thread::sleep(Duration::from_millis(5)),
            }
        };
        assert_eq!(policy, libc::SCHED_IDLE);
        drop(b);
        let left = std::fs::read_dir("/proc/self/task")
            .expect("tasks")
            .flatten()
            .filter(|e| std::fs::read_to_string(e.path().join("comm")).is_ok_and(|c| c.trim() == "test-busy-poll"))
            .count();
        assert_eq!(left, 0, "the spinner outlived its guard");
    }
}
