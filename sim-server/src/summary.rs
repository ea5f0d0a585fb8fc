//! The end-of-run summary sim-server prints: state, rate, jitter, round trip, each input's counters, the nodes
//! left on the bus.

use hmc_messages::Status;

/// Print the end-of-run summary (stdout).
pub fn print_summary(s: &Status) {
    let t = &s.timing;
    println!(
        "sim-server: run {} {:?} at step {} (t = {:.2} s of {:.2} s), {:?}",
        s.run_id, s.state, s.step, s.sim_time, s.duration, s.pacing
    );
    if let Some(e) = &s.error {
        println!("  error: {e}");
    }
    println!("  exchanges/s {:.0}, plant step {:.1} µs/exchange", t.exchanges_per_s, t.plant_step_us);
    if s.pacing == hmc_messages::Pacing::RealTime {
        println!(
            "  step-start jitter p50 {:.0} µs, p99 {:.0} µs, max {:.0} µs; overruns {}; lag now {:.6} s, max {:.6} s",
            t.jitter_p50_us, t.jitter_p99_us, t.jitter_max_us, t.overruns, t.lag_s, t.lag_max_s
        );
    }
    println!(
        "  state→command round trip p50 {:.0} µs, p99 {:.0} µs, max {:.0} µs",
        t.command_latency_p50_us, t.command_latency_p99_us, t.command_latency_max_us
    );
    for i in &s.inputs {
        let rejected: u64 = i.rejected.values().sum();
        println!(
            "  {}: received {}, accepted {}, rejected {} {:?}, late {}, missing {}, stale {}",
            i.topic, i.received, i.accepted, rejected, i.rejected, i.late, i.missing, i.stale
        );
    }
    println!("  nodes alive at the end: {}", s.nodes_alive.join(", "));
}
