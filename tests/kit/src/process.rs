//! A test's child processes, stopped the way a user stops them: SIGTERM first, so that nodes close their
//! Zenoh sessions and the recorder its file, SIGKILL if they are still running after a grace period, and
//! always reaped (no zombie outlives the test).

use std::process::Child;
use std::time::{Duration, Instant};

/// Stop every child of `children`: SIGTERM to those still running, then up to `grace` for all of them to
/// exit, then SIGKILL to the rest; each one is reaped.
pub fn terminate_all(children: &mut [Child], grace: Duration) {
    for c in children.iter_mut() {
        if let Ok(None) = c.try_wait() {
            // SAFETY: kill(2) on the pid of our own child, which has not been reaped yet.
            unsafe {
                libc::kill(c.id() as libc::pid_t, libc::SIGTERM);
            }
        }
    }
    let end = Instant::now() + grace;
    for c in children.iter_mut() {
        while matches!(c.try_wait(), Ok(None)) && Instant::now() < end {
            std::thread::sleep(Duration::from_millis(50));
        }
        if let Ok(None) = c.try_wait() {
            let _ = c.kill();
        }
        let _ = c.wait();
    }
}

/// [`terminate_all`] for one child.
pub fn terminate(child: &mut Child, grace: Duration) {
    terminate_all(std::slice::from_mut(child), grace);
}

/// Children stopped with [`terminate_all`] (5 s of grace) when the guard is dropped: a test that fails
/// half-way leaves no process behind.
pub struct Guard(pub Vec<Child>);

impl Drop for Guard {
    fn drop(&mut self) {
        terminate_all(&mut self.0, Duration::from_secs(5));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_child_that_ignores_sigterm_is_killed_after_the_grace_and_reaped() {
        let start = Instant::now();
        let mut c = std::process::Command::new("sh").args(["-c", "trap '' TERM; sleep 30"]).spawn().expect("sh");
        std::thread::sleep(Duration::from_millis(200)); // let the trap be set
        terminate(&mut c, Duration::from_millis(300));
        assert!(c.try_wait().expect("reaped").is_some(), "the child is gone");
        assert!(start.elapsed() < Duration::from_secs(10), "killed, not waited for: {:?}", start.elapsed());
    }

    #[test]
    fn a_child_that_stops_on_sigterm_is_not_killed() {
        let mut c = std::process::Command::new("sleep").arg("30").spawn().expect("sleep");
        terminate(&mut c, Duration::from_secs(5));
        let status = c.try_wait().expect("reaped").expect("exited");
        use std::os::unix::process::ExitStatusExt;
        assert_eq!(status.signal(), Some(libc::SIGTERM), "{status:?}");
    }
}
