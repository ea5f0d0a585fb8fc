//! Full-length cases of the built-in studies (600 s, seeds 1–5, the study's 400 s warm-up), in-process,
//! checked against the figures the study prints for them. Each case costs ≈ 1.5 s per seed on one core.

use hmc_studies::{run_study, StudyArgs};

/// Run `cases` of built-in study `name` in full; every run must finish.
fn full(name: &str, cases: &[&str]) -> hmc_studies::StudyOutcome {
    let mut a = StudyArgs::new(name, false);
    a.cases = cases.iter().map(|c| c.to_string()).collect();
    a.out = Some(std::env::temp_dir().join(format!("hmc-studies-tables-{name}-{}", std::process::id())));
    a.fresh = true;
    a.jobs = Some(1);
    a.keep = hmc_studies::engine::Keep::None;
    let o = run_study(&a).unwrap_or_else(|e| panic!("study {name}: {e:#}"));
    for r in &o.results {
        assert!(r.error.is_none(), "{name}, {} seed {}: {}", r.label, r.seed, r.error.as_deref().unwrap_or(""));
    }
    let _ = std::fs::remove_dir_all(&o.out);
    o
}

#[test]
fn the_xy_table_in_the_xy_plane_draws_table_4_5_s_power() {
    // Table 4.5: the XY table alone in the XY plane draws 1.7 kW on average. Eq. 2.13, P = F v, per cylinder:
    // the table has a blade-side and a counterweight-side cylinder on each axis, separate actuators that
    // recover no energy from each other, so the KPI sums |P| of all four (`CylinderState::drawn_power`), each
    // averaged over the exchange. Measured (seeds 1–5): 1.96 kW (+15 %). Before, the net power of an axis
    // (F_blade − F_cw)·v sampled at the exchange's last plant step gave 1.29 kW (−24 %): the sides' powers
    // cancelled where one drives and the other brakes, and the last plant step of an exchange, when the piston
    // has nearly reached its stepped reference, reads ≈ 12 % low. Tolerance ±25 %, as for table 5.2's other
    // figures (docs/controller-design.md §7.6).
    let o = full("single-methods", &["xy-xy_table"]);
    let xy = o.case("xy-xy_table").expect("the case");
    let power = xy.mean_of("mean_power_xy");
    println!("XY table, XY plane: mean power {:.2} kW (table 4.5: 1.70 kW)", power / 1e3);
    assert!((power / 1700.0 - 1.0).abs() <= 0.25, "mean XY power {:.2} kW against table 4.5's 1.70 kW", power / 1e3);
    let total = xy.mean_of("mean_power_total");
    assert!((power - total).abs() <= 1e-9 * total, "the XY table is the only actuator: {power} W of {total} W");
}
