//! Re-simulation: a lockstep recording is reproduced bit for bit; one corrupted wind message is found at
//! the step it first affects.

use crate::support;

use hmc_recordings::resim::resim_recording;
use hmc_recordings::Recording;
use support::*;

#[test]
fn resim_of_a_lockstep_recording_reports_zero_difference() {
    let file = scratch("resim-ok").join("lock.mcap");
    let sc = write_lockstep(&file, 1.0, None);
    let rec = Recording::open(&file).unwrap();
    let out = resim_recording(&rec, false).unwrap();
    let n = sc.run.exchanges() + 1;
    assert_eq!(out.steps_compared, n, "{}", out.summary());
    assert!(out.identical(), "{}", out.summary());
    assert_eq!(out.steps_identical, n);
    assert_eq!((out.wind_missing, out.command_missing), (0, 0));
}

#[test]
fn a_corrupted_wind_message_is_reported_at_the_step_it_affects() {
    // Wind loads of step 37 apply from step 37 to 38: state 38 is the first that differs.
    let file = scratch("resim-bad").join("lock.mcap");
    write_lockstep(&file, 1.0, Some(37));
    let rec = Recording::open(&file).unwrap();
    let out = resim_recording(&rec, false).unwrap();
    let d = out.first_divergence.clone().unwrap_or_else(|| panic!("divergence expected: {}", out.summary()));
    assert_eq!(d.step, 38, "{}", out.summary());
    assert_eq!(out.steps_identical, 38, "states 0..=37 still identical");
    assert!(d.max_abs_diff > 0.0 && d.fields_differing > 0, "{d:?}");
    assert!(out.summary().contains("FIRST DIVERGENCE at step 38"));
}
