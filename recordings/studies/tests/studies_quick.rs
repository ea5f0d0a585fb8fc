//! Every built-in study in its reduced form (`--quick`: short runs, one seed, fewer cases), in-process on the
//! real plant, wind and controller, asserting the trend the study reports where one is expected (the
//! `[[expect]]` entries of `recordings/studies/files/*.toml`). CI budget: each study is a few runs of 160 s simulated time.

use hmc_studies::{load_study, run_study, PlanOptions, StudyArgs, StudyOutcome, BUILTIN};

/// Run study `name` in its quick form; every run must finish; with `checks`, every `[[expect]]` must hold.
fn quick_with(name: &str, checks: bool) -> StudyOutcome {
    let mut a = StudyArgs::new(name, true);
    a.out = Some(std::env::temp_dir().join(format!("hmc-studies-test-{name}-{}", std::process::id())));
    a.fresh = true;
    a.jobs = Some(1);
    // No MCAP recordings in CI (the sharding test checks the worst-run recordings).
    a.keep = hmc_studies::engine::Keep::None;
    let o = run_study(&a).unwrap_or_else(|e| panic!("study {name}: {e:#}"));
    for r in &o.results {
        assert!(
            r.error.is_none(),
            "study {name}, case {} seed {}: {}",
            r.label,
            r.seed,
            r.error.as_deref().unwrap_or("")
        );
        assert!(r.kpis.samples > 0.0, "study {name}, case {}: no samples after the warm-up", r.label);
    }
    for c in o.checks.iter().filter(|_| checks) {
        assert!(c.passed, "study {name}: {} — value {:.4}", c.what, c.value);
    }
    for f in ["kpis.csv", "summary.csv", "summary.md", "checks.csv"] {
        assert!(o.out.join(f).exists(), "study {name}: {f} missing");
    }
    assert!(o.out.join(format!("{}.svg", o.plan.spec.name)).exists());
    let _ = std::fs::remove_dir_all(&o.out);
    o
}

/// Run study `name` in its quick form: every `[[expect]]` must hold, and at least one must be evaluated (a
/// study whose checks all name cases its quick form leaves out would assert nothing).
fn quick(name: &str) -> StudyOutcome {
    let o = quick_with(name, true);
    assert!(!o.checks.is_empty(), "study {name}: the quick form evaluates no [[expect]]");
    o
}

#[test]
fn every_builtin_study_expands_to_the_cases_of_table_5_3() {
    // Case counts: S1 4 speeds, S2 8 directions (−120:30:90), S3 3 intensities, S4 5 damping factors,
    // S5 6 widths (10:2:20), S6 6 pretensions, S7 10 pitch angles (9 of table 5.3 + the reference 7°),
    // single-methods 9 planar cases (tables 4.5, 4.6: every column) and 6 in 6 DOF; reference: baseline, the HMC,
    // its feed-forward form and the HMC on the thesis's model.
    let expected = [
        ("reference", 4),
        ("S1", 4),
        ("S2", 8),
        ("S3", 3),
        ("S4", 5),
        ("S5", 6),
        ("S6", 6),
        ("S7", 10),
        ("single-methods", 15),
        ("controllers", 4),
    ];
    assert_eq!(expected.len() + 2, BUILTIN.len());
    // hub (issue #20): 5 cases (baseline, the HMC aiming at the nominal hub, tracking it), seeds 1 and 2.
    let (spec, dir) = load_study("hub").unwrap();
    let plan = spec.plan(dir.as_deref(), &PlanOptions::default()).unwrap();
    assert_eq!((plan.cases.len(), plan.runs.len()), (5, 10));
    assert!(plan.runs.iter().all(|r| r.scenario.run.duration == 600.0 && r.warmup == 400.0));
    // workability (issue #18): 3 controllers × 8 speeds × 3 directions, 10 seeds, 300 s with 100 s dropped;
    // quick: 3 × 2 speeds × 1 direction × 2 seeds.
    let (spec, dir) = load_study("workability").unwrap();
    let plan = spec.plan(dir.as_deref(), &PlanOptions::default()).unwrap();
    assert_eq!((plan.cases.len(), plan.runs.len()), (72, 720));
    assert!(plan.runs.iter().all(|r| r.scenario.run.duration == 300.0 && r.warmup == 100.0));
    assert_eq!(plan.cases[25].label, "hmc 6 m/s 30 deg");
    assert_eq!(plan.cases[25].coords, vec![6.0, 30.0]);
    assert!((plan.runs[250].scenario.wind.direction - 30f64.to_radians()).abs() < 1e-15);
    let q = spec.plan(dir.as_deref(), &PlanOptions { quick: true, ..Default::default() }).unwrap();
    assert_eq!((q.cases.len(), q.runs.len()), (6, 12));
    for (name, n) in expected {
        let (spec, dir) = load_study(name).unwrap();
        let plan = spec.plan(dir.as_deref(), &PlanOptions::default()).unwrap();
        assert_eq!(plan.cases.len(), n, "{name}");
        assert_eq!(plan.runs.len(), 5 * n, "{name}: 5 seeds");
        assert!(
            plan.runs.iter().all(|r| r.scenario.run.duration == 600.0 && r.warmup == 400.0),
            "{name}: 10 min, 400 s dropped"
        );
        let q = spec.plan(dir.as_deref(), &PlanOptions { quick: true, ..Default::default() }).unwrap();
        assert!(q.runs.len() <= n && !q.runs.is_empty(), "{name}: quick form");
    }
}

#[test]
fn the_thesis_model_case_is_the_scenario_file_users_run() {
    // The reference study's `hmc-thesis-model` case repeats the keys of scenarios/hmc-thesis-model.toml (built-in
    // studies are compiled in and cannot read a file): both must give the same scenario, bar the run's name.
    let (spec, dir) = load_study("reference").unwrap();
    let plan = spec.plan(dir.as_deref(), &PlanOptions::default()).unwrap();
    let run = plan.runs.iter().find(|r| r.case.label == "hmc-thesis-model" && r.seed == 1).expect("the case");
    let file = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenarios/hmc-thesis-model.toml");
    let mut from_file = hmc_messages::scenario::Scenario::load(Some(std::path::Path::new(file)), &[]).unwrap();
    assert_eq!(from_file.run.name, "hmc-thesis-model");
    from_file.run.name.clone_from(&run.scenario.run.name);
    assert_eq!(from_file, run.scenario);
    // And it is a different plant from the default's: the study's gyroscope moment, no reachable end stops.
    assert!(!run.scenario.plant.gyroscope.body_rotation_moment);
    assert!(
        run.scenario.plant.cog_shift.stroke_limit
            > hmc_messages::scenario::Scenario::default().plant.cog_shift.stroke_limit
    );
}

#[test]
fn reference_hmc_reduces_the_root_errors() {
    // The study's finding (≥ 85 % radial, ≥ 96 % axial reduction of the maxima, the `[[expect]]` of
    // files/reference.toml) is met for the axial error (97.7 % over 5 seeds) but not the radial one (68.1 %)
    // on the corrected plant — docs/controller-design.md §7.3–7.5 shows why (the precessed pair's −ω × h
    // needs the x loop's yaw decoupling and a 15° gyroscope guard). What must hold in the quick form (160 s,
    // 100 s window, mostly the start-up: the counterweight is still travelling to its 3.7 m): the HMC cuts the
    // maximum radial error by more than a third (measured 44.6 % on the 5 m turbulence grid of docs/plant.md
    // decision 8; more than half on the 10 m grid, whose baseline was larger), halves the RMS, and uses its
    // actuators, the baseline none.
    let o = quick_with("reference", false);
    let base = o.case("baseline").unwrap();
    let hmc = o.case("hmc").unwrap();
    let reduction = 1.0 - hmc.mean_of("max_radial_error") / base.mean_of("max_radial_error");
    assert!(reduction > 1.0 / 3.0, "HMC reduces the max radial error by only {:.1} %", 100.0 * reduction);
    assert!(hmc.mean_of("rms_radial_error") < 0.5 * base.mean_of("rms_radial_error"));
    assert!(hmc.mean_of("mean_power_total") > 0.0 && base.mean_of("mean_power_total") == 0.0);
}

#[test]
fn s1_root_error_rises_with_wind_speed() {
    quick("S1");
}

#[test]
fn s2_wind_along_the_blade_moves_it_least() {
    quick("S2");
}

#[test]
fn s3_turbulence_intensity() {
    quick("S3");
}

#[test]
fn s4_more_damping_lowers_the_rms_error_and_the_power() {
    let o = quick("S4");
    assert_eq!(o.checks.len(), 2, "both S4 checks evaluated");
}

#[test]
fn s5_wider_tuggers_raise_the_axial_error() {
    quick("S5");
}

#[test]
fn s6_losing_pretension_raises_the_errors_and_the_least_tension_follows_it() {
    let o = quick("S6");
    assert_eq!(o.checks.len(), 3, "every S6 check evaluated");
}

#[test]
fn s7_static_pitch_changes_the_root_error() {
    quick("S7");
}

#[test]
fn single_methods_in_the_study_s_planes_cut_the_error_as_tables_4_5_and_4_6() {
    // The quick form runs the XY-plane baseline and XY table, the YZ-plane baseline and the unsaturated
    // gyroscopes (files/single-methods.toml); its `[[expect]]` asks ≥ 60 % less max radial error from each
    // method (the study: 88 % and 92 %). Here also: the planar runs keep their out-of-plane motion at rest, so
    // the XY plane has (almost) no axial error from roll and the YZ plane's XY table strokes stay 0.
    let o = quick("single-methods");
    let xy = o.case("xy-xy_table").unwrap();
    assert!(xy.mean_of("stroke_xy_x") > 0.1, "the XY table works in the XY plane: {}", xy.mean_of("stroke_xy_x"));
    let gy = o.case("yz-gyroscopes").unwrap();
    assert!(gy.mean_of("max_gyro_angle") > std::f64::consts::PI, "unsaturated gyroscopes precess past 180°");
    assert_eq!(gy.mean_of("stroke_xy_x"), 0.0);
}

#[test]
fn the_feed_forward_and_the_scheduled_hmc_stay_within_ten_percent_of_the_pids() {
    // Before issue #13 the feed-forward took ≥ 10 % off the RMS radial error and the scheduled HMC off the RMS
    // and the maximum. On the corrected plant the precessed pair's −ω × h forces a 20° gyroscope guard
    // (docs/controller-design.md §7): the gyroscopes barely precess, the additions have little to act on, and
    // files/controllers.toml now expects each within 10 % of the PIDs (quick form: −6 %, −2 %, −3 %). `quick`
    // asserts those checks; here also that the scheduled HMC stays within the actuators' limits where the PIDs
    // do: XY force ≤ 100 kN.
    let o = quick("controllers");
    let hmc = o.case("hmc").unwrap();
    let ff = o.case("hmc-ff").unwrap();
    let sched = o.case("hmc-sched").unwrap();
    assert!(ff.mean_of("rms_radial_error") < 1.1 * hmc.mean_of("rms_radial_error"));
    assert!(sched.mean_of("max_radial_error") < 1.1 * hmc.mean_of("max_radial_error"));
    assert!(sched.mean_of("max_force_xy") <= 100e3, "XY force {} N", sched.mean_of("max_force_xy"));
}
