//! The study's key performance indicators of one run (study §2.5, §5.4, table 5.2; MODEL.md §7), accumulated
//! from the stream of plant states without keeping them.
//!
//! A thin, zenoh-free copy of what `hmc_recordings::kpi` computes (that crate depends on zenoh); the
//! definitions follow MODEL.md §7:
//! - e_rad = |p_root,xz − p_hub,xz| (eq. 2.8), e_ax = |p_root,y − p_hub,y| (eq. 2.9): max and RMS (RMS about
//!   zero, the study's "RMSE", §5.5), from `blade_root` as the plant reports them;
//! - root speed e_v = |ṗ_root| (eq. 2.10) and blade angle e_∠ (eq. 2.11–2.12): max;
//! - actuator power: the time mean of |F v| (or |T ω|) per actuator, the study's "mean power without losses"
//!   (§5.4.2; motoring and braking both cost energy in a hydraulic/electric drive without recovery);
//! - effort: max |F| or |T|; stroke Δd = d_max − d_min (eq. 4.70);
//! - minimum tugger tension, maximum |UQC moment about z^h| and the slip limit (eq. 2.4);
//! - the wind loads the runs saw: mean and max roll moment, mean yaw moment, mean drag force (when known);
//! - the mating window (scenario `[mating]`): the fraction of the analysed states with e_rad ≤
//!   `radial_tolerance` and e_ax ≤ `axial_tolerance`, the longest continuous stretch of such states (from the
//!   first to the last state of the stretch) and whether it reaches `window` seconds (a mating window exists).
//!
//! Only states with `sim_time ≥ warmup` count (study §5.4.2 drops the first 400 s of the 600 s runs).

use hmc_messages::scenario::MatingParams;
use hmc_messages::{PlantState, WindLoads};
use serde::{Deserialize, Serialize};

/// The KPIs of one run; SI units (m, m/s, rad, W, N, N m), named in [`Kpis::NAMES`] / [`Kpis::UNITS`].
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Kpis {
    /// Maximum radial root error e_rad [m] (eq. 2.8).
    pub max_radial_error: f64,
    /// RMS of e_rad about zero [m].
    pub rms_radial_error: f64,
    /// Maximum axial root error e_ax [m] (eq. 2.9).
    pub max_axial_error: f64,
    /// RMS of e_ax about zero [m].
    pub rms_axial_error: f64,
    /// Maximum root speed |ṗ_root| [m/s] (eq. 2.10).
    pub max_root_speed: f64,
    /// Maximum blade angle error e_∠ [rad] (eq. 2.11–2.12).
    pub max_angle_error: f64,
    /// Mean |power| of the XY table (both cylinders) [W].
    pub mean_power_xy: f64,
    /// Mean |power| of the COG-shift cylinder [W].
    pub mean_power_cog: f64,
    /// Mean |power| of the gyroscope motors [W].
    pub mean_power_gyro: f64,
    /// Mean |power| of power swivel and wind vanes [W].
    pub mean_power_other: f64,
    /// Mean of the plant's total actuator power Σ|P| [W].
    pub mean_power_total: f64,
    /// Maximum |force| of the XY cylinders [N].
    pub max_force_xy: f64,
    /// Maximum |force| of the COG-shift cylinder [N].
    pub max_force_cog: f64,
    /// Maximum |motor torque| of the gyroscopes [N m].
    pub max_torque_gyro: f64,
    /// Maximum |torque| of the power swivel's and the wind vanes' gearboxes [N m] (table 4.5's "actuator
    /// effort" of AM2/AM3).
    #[serde(default)]
    pub max_torque_drive: f64,
    /// XY-table stroke range in x^h, d_max − d_min [m] (eq. 4.70).
    pub stroke_xy_x: f64,
    /// XY-table stroke range in y^h [m].
    pub stroke_xy_y: f64,
    /// COG-shift stroke range [m].
    pub stroke_cog: f64,
    /// Maximum |gyroscope precession angle| [rad].
    pub max_gyro_angle: f64,
    /// Minimum tension of either tugger line [N].
    pub min_tugger_tension: f64,
    /// Maximum |UQC moment about z^h| [N m].
    pub max_uqc_moment_z: f64,
    /// UQC slip limit m_slip (eq. 2.4) [N m] (its maximum over the run).
    pub uqc_slip_limit: f64,
    /// Fraction of the analysed time with the slip limit exceeded [-].
    pub uqc_slip_fraction: f64,
    /// Fraction of the analysed time with a cylinder at its stroke or force limit [-].
    pub actuator_limit_fraction: f64,
    /// Fraction of the analysed time with the gyroscope beyond its saturation angle [-].
    pub gyro_saturated_fraction: f64,
    /// Mean wind moment about x (roll) on the blade COG, G axes [N m] (what gyroscopes and COG shift carry).
    pub mean_wind_roll_moment: f64,
    /// Maximum |wind moment about x| [N m].
    pub max_wind_roll_moment: f64,
    /// Mean wind moment about z (yaw) on the blade COG [N m] (what the HMC cannot act on, §5.5.7).
    pub mean_wind_yaw_moment: f64,
    /// Mean wind force along x on the blade [N].
    pub mean_wind_force_x: f64,
    /// Fraction of the analysed states with both root errors within the mating tolerances [-].
    pub within_tolerance_fraction: f64,
    /// Longest continuous stretch with both errors within the mating tolerances [s].
    pub longest_within_tolerance: f64,
    /// 1 when that stretch reaches `mating.window` (a mating window exists), else 0 [-].
    pub mating_window: f64,
    /// Number of states analysed [-].
    pub samples: f64,
    /// 1 when a non-finite state was seen (the run diverged), else 0 [-].
    pub diverged: f64,
}

impl Kpis {
    /// Number of KPIs.
    pub const N: usize = 34;

    /// Column names (CSV headers, chart and check keys).
    pub const NAMES: [&'static str; Kpis::N] = [
        "max_radial_error",
        "rms_radial_error",
        "max_axial_error",
        "rms_axial_error",
        "max_root_speed",
        "max_angle_error",
        "mean_power_xy",
        "mean_power_cog",
        "mean_power_gyro",
        "mean_power_other",
        "mean_power_total",
        "max_force_xy",
        "max_force_cog",
        "max_torque_gyro",
        "max_torque_drive",
        "stroke_xy_x",
        "stroke_xy_y",
        "stroke_cog",
        "max_gyro_angle",
        "min_tugger_tension",
        "max_uqc_moment_z",
        "uqc_slip_limit",
        "uqc_slip_fraction",
        "actuator_limit_fraction",
        "gyro_saturated_fraction",
        "mean_wind_roll_moment",
        "max_wind_roll_moment",
        "mean_wind_yaw_moment",
        "mean_wind_force_x",
        "within_tolerance_fraction",
        "longest_within_tolerance",
        "mating_window",
        "samples",
        "diverged",
    ];

    /// SI unit of each column of [`Kpis::NAMES`].
    pub const UNITS: [&'static str; Kpis::N] = [
        "m", "m", "m", "m", "m/s", "rad", "W", "W", "W", "W", "W", "N", "N", "N m", "N m", "m", "m", "m", "rad", "N",
        "N m", "N m", "-", "-", "-", "N m", "N m", "N m", "N", "-", "s", "-", "-", "-",
    ];

    /// The values in [`Kpis::NAMES`] order.
    pub fn values(&self) -> [f64; Kpis::N] {
        [
            self.max_radial_error,
            self.rms_radial_error,
            self.max_axial_error,
            self.rms_axial_error,
            self.max_root_speed,
            self.max_angle_error,
            self.mean_power_xy,
            self.mean_power_cog,
            self.mean_power_gyro,
            self.mean_power_other,
            self.mean_power_total,
            self.max_force_xy,
            self.max_force_cog,
            self.max_torque_gyro,
            self.max_torque_drive,
            self.stroke_xy_x,
            self.stroke_xy_y,
            self.stroke_cog,
            self.max_gyro_angle,
            self.min_tugger_tension,
            self.max_uqc_moment_z,
            self.uqc_slip_limit,
            self.uqc_slip_fraction,
            self.actuator_limit_fraction,
            self.gyro_saturated_fraction,
            self.mean_wind_roll_moment,
            self.max_wind_roll_moment,
            self.mean_wind_yaw_moment,
            self.mean_wind_force_x,
            self.within_tolerance_fraction,
            self.longest_within_tolerance,
            self.mating_window,
            self.samples,
            self.diverged,
        ]
    }

    /// The value of KPI `name`.
    pub fn get(&self, name: &str) -> Option<f64> {
        Self::NAMES.iter().position(|n| *n == name).map(|i| self.values()[i])
    }

    /// Unit of KPI `name`.
    pub fn unit(name: &str) -> &'static str {
        Self::NAMES.iter().position(|n| *n == name).map(|i| Self::UNITS[i]).unwrap_or("")
    }
}

/// Streaming accumulator of [`Kpis`].
#[derive(Debug, Clone)]
pub struct KpiAccumulator {
    warmup: f64,
    n: u64,
    sum_rad2: f64,
    sum_ax2: f64,
    sum_p: [f64; 5],
    limited: u64,
    slip: u64,
    n_wind: u64,
    sum_wind: [f64; 3],
    sat: u64,
    xy_x: (f64, f64),
    xy_y: (f64, f64),
    cog: (f64, f64),
    mating: MatingParams,
    within: u64,
    /// Start time of the current stretch within tolerance, if the last state was within.
    stretch_start: Option<f64>,
    k: Kpis,
}

fn range_push(r: &mut (f64, f64), v: f64) {
    r.0 = r.0.min(v);
    r.1 = r.1.max(v);
}

fn span(r: (f64, f64)) -> f64 {
    if r.1 >= r.0 {
        r.1 - r.0
    } else {
        0.0
    }
}

fn norm(v: &[f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

impl KpiAccumulator {
    /// Drop states before `warmup` [s]; the mating window with the default `[mating]` tolerances.
    pub fn new(warmup: f64) -> Self {
        Self::with_mating(warmup, &MatingParams::default())
    }

    /// Drop states before `warmup` [s]; the mating window with the tolerances of `mating`.
    pub fn with_mating(warmup: f64, mating: &MatingParams) -> Self {
        let empty = (f64::INFINITY, f64::NEG_INFINITY);
        Self {
            warmup,
            n: 0,
            sum_rad2: 0.0,
            sum_ax2: 0.0,
            sum_p: [0.0; 5],
            limited: 0,
            slip: 0,
            n_wind: 0,
            sum_wind: [0.0; 3],
            sat: 0,
            xy_x: empty,
            xy_y: empty,
            cog: empty,
            mating: mating.clone(),
            within: 0,
            stretch_start: None,
            k: Kpis { min_tugger_tension: f64::INFINITY, ..Default::default() },
        }
    }

    /// Add one state with the wind loads computed for it (None when not known, e.g. the final state).
    pub fn push(&mut self, s: &PlantState, loads: Option<&WindLoads>) {
        if s.sim_time + 1e-9 < self.warmup {
            return;
        }
        let r = &s.blade_root;
        let a = &s.actuators;
        let finite =
            r.radial_error.is_finite() && r.axial_error.is_finite() && r.position.iter().all(|v| v.is_finite());
        if !finite {
            self.k.diverged = 1.0;
            self.stretch_start = None;
            return;
        }
        if r.radial_error <= self.mating.radial_tolerance && r.axial_error <= self.mating.axial_tolerance {
            self.within += 1;
            let start = *self.stretch_start.get_or_insert(s.sim_time);
            let len = s.sim_time - start;
            if len > self.k.longest_within_tolerance {
                self.k.longest_within_tolerance = len;
            }
        } else {
            self.stretch_start = None;
        }
        let k = &mut self.k;
        self.n += 1;
        k.max_radial_error = k.max_radial_error.max(r.radial_error);
        k.max_axial_error = k.max_axial_error.max(r.axial_error);
        self.sum_rad2 += r.radial_error * r.radial_error;
        self.sum_ax2 += r.axial_error * r.axial_error;
        k.max_root_speed = k.max_root_speed.max(norm(&r.velocity));
        k.max_angle_error = k.max_angle_error.max(r.angle_error.abs());
        self.sum_p[0] += a.xy_table[0].power.abs() + a.xy_table[1].power.abs();
        self.sum_p[1] += a.cog_shift.power.abs();
        self.sum_p[2] += a.gyroscope.power.abs();
        self.sum_p[3] += a.power_swivel.power.abs() + a.wind_vanes.power.abs();
        self.sum_p[4] += a.total_power.abs();
        k.max_force_xy = k.max_force_xy.max(a.xy_table[0].force.abs()).max(a.xy_table[1].force.abs());
        k.max_force_cog = k.max_force_cog.max(a.cog_shift.force.abs());
        k.max_torque_gyro = k.max_torque_gyro.max(a.gyroscope.motor_torque.abs());
        k.max_torque_drive = k.max_torque_drive.max(a.power_swivel.torque.abs()).max(a.wind_vanes.torque.abs());
        range_push(&mut self.xy_x, a.xy_table[0].stroke);
        range_push(&mut self.xy_y, a.xy_table[1].stroke);
        range_push(&mut self.cog, a.cog_shift.stroke);
        k.max_gyro_angle = k.max_gyro_angle.max(a.gyroscope.angle.abs());
        k.min_tugger_tension = k.min_tugger_tension.min(s.lines.tuggers[0]).min(s.lines.tuggers[1]);
        k.max_uqc_moment_z = k.max_uqc_moment_z.max(s.uqc.moment[2].abs());
        k.uqc_slip_limit = k.uqc_slip_limit.max(s.uqc.slip_limit);
        let f = &s.flags;
        self.limited += (f.stroke_limit || f.force_limit) as u64;
        self.slip += (f.uqc_slip_exceeded || s.uqc.moment[2].abs() > s.uqc.slip_limit) as u64;
        self.sat += f.gyro_saturated as u64;
        if let Some(l) = loads.filter(|l| l.moment.iter().chain(l.force.iter()).all(|v| v.is_finite())) {
            self.n_wind += 1;
            self.sum_wind[0] += l.moment[0];
            self.sum_wind[1] += l.moment[2];
            self.sum_wind[2] += l.force[0];
            self.k.max_wind_roll_moment = self.k.max_wind_roll_moment.max(l.moment[0].abs());
        }
    }

    /// The KPIs so far.
    pub fn finish(&self) -> Kpis {
        let mut k = self.k.clone();
        let n = self.n.max(1) as f64;
        k.rms_radial_error = (self.sum_rad2 / n).sqrt();
        k.rms_axial_error = (self.sum_ax2 / n).sqrt();
        k.mean_power_xy = self.sum_p[0] / n;
        k.mean_power_cog = self.sum_p[1] / n;
        k.mean_power_gyro = self.sum_p[2] / n;
        k.mean_power_other = self.sum_p[3] / n;
        k.mean_power_total = self.sum_p[4] / n;
        k.stroke_xy_x = span(self.xy_x);
        k.stroke_xy_y = span(self.xy_y);
        k.stroke_cog = span(self.cog);
        if !k.min_tugger_tension.is_finite() {
            k.min_tugger_tension = 0.0;
        }
        k.uqc_slip_fraction = self.slip as f64 / n;
        k.actuator_limit_fraction = self.limited as f64 / n;
        k.gyro_saturated_fraction = self.sat as f64 / n;
        let nw = self.n_wind.max(1) as f64;
        k.mean_wind_roll_moment = self.sum_wind[0] / nw;
        k.mean_wind_yaw_moment = self.sum_wind[1] / nw;
        k.mean_wind_force_x = self.sum_wind[2] / nw;
        k.within_tolerance_fraction = self.within as f64 / n;
        // A window of 10 s sampled every 10 ms ends on a sample 10.000 000 000 1 s after its start: the
        // comparison allows the round-off of summed time steps.
        k.mating_window = (self.n > 0 && k.longest_within_tolerance + 1e-9 >= self.mating.window) as u8 as f64;
        k.samples = self.n as f64;
        k
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn state(t: f64, e_rad: f64, e_ax: f64) -> PlantState {
        let mut s = PlantState { sim_time: t, ..Default::default() };
        s.blade_root.radial_error = e_rad;
        s.blade_root.axial_error = e_ax;
        s.lines.tuggers = [40e3, 40e3 + t];
        s.actuators.xy_table[0].stroke = t.sin();
        s.actuators.xy_table[0].power = -2.0;
        s.actuators.total_power = 2.0;
        s
    }

    #[test]
    fn a_sine_error_gives_its_analytic_max_and_rms() {
        // e_rad = A |sin ωt| sampled over whole periods: max A, RMS A/√2 (exact for a uniform sampling of
        // whole periods up to the sampling error 1e-12); the warm-up (first 10 s) holds a larger error that
        // must not count.
        let a = 0.3;
        let mut acc = KpiAccumulator::new(10.0);
        for k in 0..=20_000 {
            let t = k as f64 * 0.001;
            let e = if t < 10.0 { 5.0 } else { a * (2.0 * std::f64::consts::PI * t).sin().abs() };
            acc.push(
                &state(t, e, 0.5 * e),
                Some(&WindLoads { moment: [-2e6, 0.0, 3e5], force: [1e5, 0.0, 0.0], ..Default::default() }),
            );
        }
        let kp = acc.finish();
        assert!((kp.max_radial_error - a).abs() < 1e-6, "{}", kp.max_radial_error);
        // Sampling 10 001 points over 10 periods: RMS within 1e-4 of A/√2 (one extra endpoint sample).
        assert!((kp.rms_radial_error - a / 2f64.sqrt()).abs() < 1e-4, "{}", kp.rms_radial_error);
        assert!((kp.rms_axial_error - 0.5 * a / 2f64.sqrt()).abs() < 1e-4);
        assert_eq!(kp.samples, 10_001.0);
        // Power: mean |P| = 2 W whatever its sign; tugger minimum 40 kN; stroke span of sin over whole periods = 2.
        assert!((kp.mean_power_xy - 2.0).abs() < 1e-12 && (kp.mean_power_total - 2.0).abs() < 1e-12);
        assert_eq!(kp.min_tugger_tension, 40e3);
        assert!((kp.stroke_xy_x - 2.0).abs() < 1e-6);
        assert_eq!(kp.diverged, 0.0);
        assert_eq!((kp.mean_wind_roll_moment, kp.max_wind_roll_moment, kp.mean_wind_yaw_moment), (-2e6, 2e6, 3e5));
        assert_eq!(kp.mean_wind_force_x, 1e5);
        assert_eq!(Kpis::NAMES.len(), kp.values().len());
        assert_eq!(kp.get("max_radial_error"), Some(kp.max_radial_error));
    }

    #[test]
    fn the_mating_window_is_the_longest_stretch_within_both_tolerances() {
        // 100 Hz; radial error 50 mm (within 60 mm) except 0.1 m at t ∈ [20, 21) s and an axial 0.07 m at
        // t = 40 s: stretches [5, 20) → 14.99 s, [21, 40) → 18.99 s, (40, 50] → 9.99 s. Fraction within:
        // (4501 − 100 − 1) / 4501.
        let m = MatingParams { window: 18.0, ..MatingParams::default() };
        let mut acc = KpiAccumulator::with_mating(5.0, &m);
        for k in 0..=5000 {
            let t = k as f64 * 0.01;
            let e_rad = if (2000..2100).contains(&k) { 0.1 } else { 0.05 };
            let e_ax = if k == 4000 { 0.07 } else { 0.001 };
            acc.push(&state(t, e_rad, e_ax), None);
        }
        let kp = acc.finish();
        assert_eq!(kp.samples, 4501.0);
        assert!((kp.longest_within_tolerance - 18.99).abs() < 1e-9, "{}", kp.longest_within_tolerance);
        assert!((kp.within_tolerance_fraction - 4400.0 / 4501.0).abs() < 1e-12);
        assert_eq!(kp.mating_window, 1.0);
        // Without the axial spike the stretch [21, 50] s is 29 s long: a 30 s window does not fit, the default
        // 10 s one does.
        let mut acc = KpiAccumulator::with_mating(5.0, &MatingParams { window: 30.0, ..m.clone() });
        let mut dflt = KpiAccumulator::new(5.0);
        for k in 0..=5000 {
            let t = k as f64 * 0.01;
            let e_rad = if (2000..2100).contains(&k) { 0.1 } else { 0.05 };
            acc.push(&state(t, e_rad, 0.0), None);
            dflt.push(&state(t, e_rad, 0.0), None);
        }
        assert_eq!(acc.finish().mating_window, 0.0);
        assert_eq!(dflt.finish().mating_window, 1.0);
        // A non-finite state breaks the stretch.
        let mut acc = KpiAccumulator::with_mating(0.0, &MatingParams { window: 1.0, ..m });
        for k in 0..=150 {
            let t = k as f64 * 0.01;
            acc.push(&state(t, if k == 75 { f64::NAN } else { 0.0 }, 0.0), None);
        }
        let kp = acc.finish();
        assert!((kp.longest_within_tolerance - 0.74).abs() < 1e-9 && kp.mating_window == 0.0, "{kp:?}");
    }

    #[test]
    fn a_non_finite_state_marks_the_run_diverged() {
        let mut acc = KpiAccumulator::new(0.0);
        acc.push(&state(0.0, 0.1, 0.0), None);
        acc.push(&state(0.01, f64::NAN, 0.0), None);
        let k = acc.finish();
        assert_eq!(k.diverged, 1.0);
        assert_eq!(k.samples, 1.0);
    }
}
