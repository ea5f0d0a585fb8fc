//! The launcher's helpers (`hmc_cosim::launcher`): run ids, the UTC stamp, the run's end text and when a run
//! has no KPIs, the free loopback port. Here rather than as unit tests of the library, which would compile
//! the whole launcher a second time as a test harness.

use hmc_cosim::launcher::{default_run_id, end_text, free_port, no_kpis_reason, utc_stamp};
use hmc_messages::{RunState, Status};

#[test]
fn utc_stamp_has_the_compact_iso_shape() {
    let s = utc_stamp();
    assert_eq!(s.len(), 15, "{s}");
    assert_eq!(&s[8..9], "T");
    assert!(s[..8].chars().all(|c| c.is_ascii_digit()) && s[9..].chars().all(|c| c.is_ascii_digit()));
    assert!(s.as_str() >= "20240101T000000");
}

#[test]
fn a_run_that_ended_at_step_0_has_no_kpis_and_a_finished_one_has() {
    let st = |state, step| Status { state, step, ..Default::default() };
    assert!(no_kpis_reason(Some(&st(RunState::Failed, 0))).is_some_and(|w| w.contains("failed at step 0")));
    assert!(no_kpis_reason(Some(&st(RunState::Stopped, 0))).is_some());
    assert_eq!(no_kpis_reason(Some(&st(RunState::Failed, 12))), None);
    assert_eq!(no_kpis_reason(Some(&st(RunState::Finished, 500))), None);
    assert_eq!(no_kpis_reason(None), None);
}

#[test]
fn default_run_ids_name_the_process_and_a_stop_says_why() {
    let id = default_run_id("reference");
    assert!(id.starts_with("reference-") && id.ends_with(&format!("-{}", std::process::id())), "{id}");
    let st =
        |state, error: Option<&str>| Status { state, step: 7, error: error.map(String::from), ..Default::default() };
    assert!(end_text(&st(RunState::Stopped, None))
        .ends_with("stopped on request (a `stop` on sim/control, Ctrl-C or SIGTERM)"));
    assert!(end_text(&st(RunState::Stopped, Some(""))).contains("stopped on request"));
    assert_eq!(end_text(&st(RunState::Failed, Some("plant failed"))), "run Failed at step 7: plant failed");
}

#[test]
fn a_free_port_can_be_bound_again() {
    let p = free_port().expect("port");
    assert!(p > 0);
    std::net::TcpListener::bind(("127.0.0.1", p)).expect("rebind");
}

/// `hmc bench lockstep`'s per-exchange breakdown (issue #16): every stage of a reference exchange is timed.
#[test]
fn every_stage_of_the_reference_exchange_is_timed() {
    let scenario =
        hmc_messages::scenario::Scenario::load(None, &["run.duration=10".to_string()]).expect("reference scenario");
    let b = hmc_cosim::breakdown::measure(&scenario, 5, 20).expect("breakdown");
    assert_eq!(b.exchanges, 20);
    assert!(b.state_bytes > 1000, "a plant state is a few kB of JSON: {}", b.state_bytes);
    for (what, us) in [
        ("plant", b.plant_step),
        ("state encode", b.state_encode),
        ("state decode", b.state_decode),
        ("wind", b.wind_compute),
        ("controller", b.controller_compute),
        ("answers", b.answers_decode),
        ("recorder", b.recorder_write),
    ] {
        assert!(us.is_finite() && us > 0.0, "{what}: {us} µs");
    }
    assert!(b.total_compute() > b.critical_compute());
}
