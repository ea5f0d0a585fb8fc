//! The study's key performance indicators (MODEL.md §7, study section 2.5 and table 5.2), computed from a
//! series of plant states.
//!
//! Every figure is a plain statistic over the states at or after `skip_before` (the study drops the first
//! 400 s of a 600 s run as start-up transient, section 5.4.2, see [`STUDY_TRANSIENT_SKIP`]):
//!
//! | KPI | definition | source |
//! |---|---|---|
//! | radial error | max and RMS of `blade_root.radial_error` = \|p_root,xz − p_hub,xz\| | eq. 2.8 |
//! | axial error | max and RMS of `blade_root.axial_error` = \|p_root,y − p_hub,y\| | eq. 2.9 |
//! | root speed | max and RMS of \|ṗ_root\| | eq. 2.10 |
//! | blade angle error | max and RMS of `blade_root.angle_error` | eq. 2.11–2.12 |
//! | actuator power | mean and max of \|P\| per actuator group (P = F v or T ω) | eq. 2.13 |
//! | actuator effort | max \|F\| (cylinders) or \|T\| (gyroscope motor) | eq. 2.13, table 5.2 |
//! | stroke | Δd = d_max − d_min per cylinder | eq. 4.70 |
//! | tugger tension | minimum over both lines | table 5.2 |
//! | UQC moment | max \|m_z\| against the slip limit m_slip | eq. 2.4 |
//! | gyroscope angle | max \|θ_gy\| | table 5.2 |
//! | flags | number of states with each flag set | — |

use std::fmt::Write as _;

use hmc_messages::PlantState;
use serde::{Deserialize, Serialize};

/// Start-up transient dropped before the KPIs are taken [s]: the study simulates 10 min and omits the first
/// 400 s (section 5.4.2, table 5.2).
pub const STUDY_TRANSIENT_SKIP: f64 = 400.0;

/// Required pin accuracy: the root must stay within this radius of the hub [m] (section 2.5, MODEL.md §7).
pub const PIN_ACCURACY: f64 = 0.060;

/// Impact speed above which the root laminate is damaged [m/s] (section 2.5, MODEL.md §7).
pub const LAMINATE_DAMAGE_SPEED: f64 = 0.63;

/// The transient to skip for a run of `duration` seconds: the study's 400 s when the run is longer than
/// that, else nothing (a short test run would otherwise have no samples at all).
pub fn default_skip(duration: f64) -> f64 {
    if duration > STUDY_TRANSIENT_SKIP {
        STUDY_TRANSIENT_SKIP
    } else {
        0.0
    }
}

/// Running max / RMS / mean of one signal.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Stat {
    /// Largest value seen (unit of the signal); −∞ before the first sample.
    pub max: f64,
    /// Smallest value seen; +∞ before the first sample.
    pub min: f64,
    /// Mean of the values.
    pub mean: f64,
    /// Root mean square of the values.
    pub rms: f64,
    #[serde(skip)]
    sum: f64,
    #[serde(skip)]
    sum_sq: f64,
    #[serde(skip)]
    n: u64,
}

impl Stat {
    fn empty() -> Self {
        Self { max: f64::NEG_INFINITY, min: f64::INFINITY, mean: f64::NAN, rms: f64::NAN, ..Default::default() }
    }
    fn push(&mut self, v: f64) {
        self.max = self.max.max(v);
        self.min = self.min.min(v);
        self.sum += v;
        self.sum_sq += v * v;
        self.n += 1;
    }
    fn finish(&mut self) {
        if self.n > 0 {
            self.mean = self.sum / self.n as f64;
            self.rms = (self.sum_sq / self.n as f64).sqrt();
        }
    }
    /// max − min: the stroke Δd of eq. 4.70 when the signal is a cylinder stroke.
    pub fn range(&self) -> f64 {
        self.max - self.min
    }
}

/// Number of states with each plant flag set.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct FlagCounts {
    /// States with at least one slack tugger.
    pub tugger_slack: u64,
    /// States with a slack main-hoist bundle.
    pub hoist_slack: u64,
    /// States with |UQC m_z| above the slip limit.
    pub uqc_slip_exceeded: u64,
    /// States with the UQC slipping.
    pub uqc_slipping: u64,
    /// States with a cylinder at its stroke limit.
    pub stroke_limit: u64,
    /// States with a cylinder at its force limit.
    pub force_limit: u64,
    /// States with the gyroscopes saturated.
    pub gyro_saturated: u64,
    /// States whose command was clamped.
    pub command_clamped: u64,
    /// States in the watchdog safe state.
    pub safe_state: u64,
    /// States with a physical fault active.
    pub fault_active: u64,
    /// States with a sensor dropout.
    pub sensor_dropout: u64,
}

/// The KPIs of one run (MODEL.md §7, table 5.2). SI units throughout; [`Kpis::table`] converts to the
/// study's display units (mm, kN, kW, deg).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Kpis {
    /// Transient skipped: states with `sim_time < skip_before` are ignored [s].
    pub skip_before: f64,
    /// Number of states the KPIs are taken over.
    pub samples: u64,
    /// Simulation time of the first state used [s] (NaN when no state was used).
    pub t_start: f64,
    /// Simulation time of the last state used [s].
    pub t_end: f64,
    /// Configuration name of the run (from the states).
    pub configuration: String,
    /// Radial root error e_rad (eq. 2.8) [m].
    pub radial_error: Stat,
    /// Axial root error e_ax (eq. 2.9) [m].
    pub axial_error: Stat,
    /// Root speed e_v = |ṗ_root| in G (eq. 2.10) [m/s].
    pub root_speed: Stat,
    /// Blade angle error e_∠ (eq. 2.11–2.12) [rad].
    pub angle_error: Stat,
    /// Strokes of the XY-table cylinders `[x^h, y^h]` [m]; Δd = `range()` (eq. 4.70).
    pub xy_stroke: [Stat; 2],
    /// Stroke of the COG-shifting cylinder [m].
    pub cog_stroke: Stat,
    /// Power |P| of the XY table, both cylinders summed [W].
    pub xy_power: Stat,
    /// Power |P| of the COG-shifting cylinder [W].
    pub cog_power: Stat,
    /// Power |P| of the gyroscope precession motor [W].
    pub gyro_power: Stat,
    /// Total actuator power `actuators.total_power` (sum of |P|) [W].
    pub total_power: Stat,
    /// Effort of the XY table: max over both cylinders of |F| [N].
    pub xy_effort: Stat,
    /// Effort of the COG-shifting cylinder |F| [N].
    pub cog_effort: Stat,
    /// Effort of the gyroscope precession motor |T| [N m].
    pub gyro_effort: Stat,
    /// Tension of the least-loaded tugger, min over both lines per state [N].
    pub tugger_tension: Stat,
    /// |UQC moment about z^h| [N m].
    pub uqc_moment_z: Stat,
    /// UQC slip limit m_slip (eq. 2.4) [N m] (constant for a run; min and max are kept).
    pub uqc_slip_limit: Stat,
    /// |gyroscope precession angle θ_gy| [rad].
    pub gyro_angle: Stat,
    /// Flag counts.
    pub flags: FlagCounts,
}

impl Kpis {
    /// KPIs over the states with `sim_time >= skip_before`. An empty series gives `samples == 0` and
    /// NaN / ±∞ statistics (the table prints them as `n/a`).
    pub fn from_states<'a>(states: impl Iterator<Item = &'a PlantState>, skip_before: f64) -> Kpis {
        let mut k = Kpis::new(skip_before);
        for s in states {
            k.push(s);
        }
        k.finish()
    }

    /// An empty accumulator: [`Kpis::push`] every state, then [`Kpis::finish`] (streaming, O(1) memory).
    pub fn new(skip_before: f64) -> Kpis {
        Kpis {
            skip_before,
            samples: 0,
            t_start: f64::NAN,
            t_end: f64::NAN,
            configuration: String::new(),
            radial_error: Stat::empty(),
            axial_error: Stat::empty(),
            root_speed: Stat::empty(),
            angle_error: Stat::empty(),
            xy_stroke: [Stat::empty(), Stat::empty()],
            cog_stroke: Stat::empty(),
            xy_power: Stat::empty(),
            cog_power: Stat::empty(),
            gyro_power: Stat::empty(),
            total_power: Stat::empty(),
            xy_effort: Stat::empty(),
            cog_effort: Stat::empty(),
            gyro_effort: Stat::empty(),
            tugger_tension: Stat::empty(),
            uqc_moment_z: Stat::empty(),
            uqc_slip_limit: Stat::empty(),
            gyro_angle: Stat::empty(),
            flags: FlagCounts::default(),
        }
    }

    /// Add one state (ignored when `sim_time < skip_before`).
    pub fn push(&mut self, s: &PlantState) {
        let k = self;
        {
            if s.sim_time < k.skip_before {
                return;
            }
            if k.samples == 0 {
                k.t_start = s.sim_time;
                k.configuration = s.configuration.clone();
            }
            k.t_end = s.sim_time;
            k.samples += 1;
            let r = &s.blade_root;
            k.radial_error.push(r.radial_error);
            k.axial_error.push(r.axial_error);
            k.root_speed.push(norm(&r.velocity));
            k.angle_error.push(r.angle_error);
            let a = &s.actuators;
            for i in 0..2 {
                k.xy_stroke[i].push(a.xy_table[i].stroke);
            }
            k.cog_stroke.push(a.cog_shift.stroke);
            k.xy_power.push(a.xy_table[0].power.abs() + a.xy_table[1].power.abs());
            k.cog_power.push(a.cog_shift.power.abs());
            k.gyro_power.push(a.gyroscope.power.abs());
            k.total_power.push(a.total_power);
            k.xy_effort.push(a.xy_table[0].force.abs().max(a.xy_table[1].force.abs()));
            k.cog_effort.push(a.cog_shift.force.abs());
            k.gyro_effort.push(a.gyroscope.motor_torque.abs());
            k.tugger_tension.push(s.lines.tuggers[0].min(s.lines.tuggers[1]));
            k.uqc_moment_z.push(s.uqc.moment[2].abs());
            k.uqc_slip_limit.push(s.uqc.slip_limit);
            k.gyro_angle.push(a.gyroscope.angle.abs());
            let f = &s.flags;
            let fc = &mut k.flags;
            fc.tugger_slack += u64::from(f.tugger_slack[0] || f.tugger_slack[1]);
            fc.hoist_slack += u64::from(f.hoist_slack);
            fc.uqc_slip_exceeded += u64::from(f.uqc_slip_exceeded);
            fc.uqc_slipping += u64::from(f.uqc_slipping);
            fc.stroke_limit += u64::from(f.stroke_limit);
            fc.force_limit += u64::from(f.force_limit);
            fc.gyro_saturated += u64::from(f.gyro_saturated);
            fc.command_clamped += u64::from(f.command_clamped);
            fc.safe_state += u64::from(f.safe_state);
            fc.fault_active += u64::from(f.fault_active);
            fc.sensor_dropout += u64::from(f.sensor_dropout);
        }
    }

    /// The statistics of the states pushed.
    pub fn finish(mut self) -> Kpis {
        let k = &mut self;
        for st in [
            &mut k.radial_error,
            &mut k.axial_error,
            &mut k.root_speed,
            &mut k.angle_error,
            &mut k.cog_stroke,
            &mut k.xy_power,
            &mut k.cog_power,
            &mut k.gyro_power,
            &mut k.total_power,
            &mut k.xy_effort,
            &mut k.cog_effort,
            &mut k.gyro_effort,
            &mut k.tugger_tension,
            &mut k.uqc_moment_z,
            &mut k.uqc_slip_limit,
            &mut k.gyro_angle,
        ] {
            st.finish();
        }
        for st in &mut k.xy_stroke {
            st.finish();
        }
        self
    }

    /// The rows of the table, in display units: (label, unit, value).
    pub fn rows(&self) -> Vec<(&'static str, &'static str, f64)> {
        let deg = 180.0 / std::f64::consts::PI;
        vec![
            ("Max. radial error", "mm", self.radial_error.max * 1e3),
            ("RMS radial error", "mm", self.radial_error.rms * 1e3),
            ("Max. axial error", "mm", self.axial_error.max * 1e3),
            ("RMS axial error", "mm", self.axial_error.rms * 1e3),
            ("Max. root velocity", "m/s", self.root_speed.max),
            ("RMS root velocity", "m/s", self.root_speed.rms),
            ("Max. blade angle error", "deg", self.angle_error.max * deg),
            ("RMS blade angle error", "deg", self.angle_error.rms * deg),
            ("Min. tugger tension", "kN", self.tugger_tension.min / 1e3),
            ("Max. z moment UQC", "kNm", self.uqc_moment_z.max / 1e3),
            ("Allowable z moment UQC", "kNm", self.uqc_slip_limit.min / 1e3),
            ("Stroke length XY table (x)", "m", self.xy_stroke[0].range()),
            ("Stroke length XY table (y)", "m", self.xy_stroke[1].range()),
            ("Stroke length COG shifting", "m", self.cog_stroke.range()),
            ("Max. angle gyroscopes", "deg", self.gyro_angle.max * deg),
            ("Mean power XY table", "kW", self.xy_power.mean / 1e3),
            ("Mean power COG shifting", "kW", self.cog_power.mean / 1e3),
            ("Mean power gyroscopes", "kW", self.gyro_power.mean / 1e3),
            ("Mean total power", "kW", self.total_power.mean / 1e3),
            ("Max. total power", "kW", self.total_power.max / 1e3),
            ("Max. effort XY table", "kN", self.xy_effort.max / 1e3),
            ("Max. effort COG shifting", "kN", self.cog_effort.max / 1e3),
            ("Max. effort gyroscopes", "kNm", self.gyro_effort.max / 1e3),
        ]
    }

    /// A Markdown table like the study's table 5.2. With a baseline: columns baseline, this run and the
    /// reduction `(baseline − run) / |baseline| · 100 %` (positive = smaller than the baseline; for the
    /// tugger tension a negative "reduction" is an increase, i.e. more margin).
    pub fn table(&self, baseline: Option<&Kpis>) -> String {
        let mut out = String::new();
        let window = |k: &Kpis| {
            if k.samples == 0 {
                "no samples".to_string()
            } else {
                format!("{} states, t = {:.2}–{:.2} s", k.samples, k.t_start, k.t_end)
            }
        };
        match baseline {
            None => {
                let _ = writeln!(
                    out,
                    "KPIs over {} ({}; first {} s skipped)\n",
                    window(self),
                    self.configuration,
                    self.skip_before
                );
                let _ = writeln!(out, "| KPI | {} | unit |", label(&self.configuration));
                let _ = writeln!(out, "|---|---:|---|");
                for (name, unit, v) in self.rows() {
                    let _ = writeln!(out, "| {name} | {} | [{unit}] |", fmt(v));
                }
            }
            Some(b) => {
                let _ = writeln!(
                    out,
                    "KPIs over {} ({}) against the baseline over {} ({}); first {} s skipped\n",
                    window(self),
                    self.configuration,
                    window(b),
                    b.configuration,
                    self.skip_before
                );
                let _ = writeln!(
                    out,
                    "| KPI | baseline ({}) | {} | reduction [%] | unit |",
                    label(&b.configuration),
                    label(&self.configuration)
                );
                let _ = writeln!(out, "|---|---:|---:|---:|---|");
                for ((name, unit, v), (_, _, bv)) in self.rows().into_iter().zip(b.rows()) {
                    let _ = writeln!(
                        out,
                        "| {name} | {} | {} | {} | [{unit}] |",
                        fmt(bv),
                        fmt(v),
                        fmt_pct(reduction(bv, v))
                    );
                }
            }
        }
        let f = &self.flags;
        let _ = writeln!(
            out,
            "\nFlags (states): tugger slack {}, hoist slack {}, UQC slip limit exceeded {}, UQC slipping {}, stroke limit {}, \
             force limit {}, gyro saturated {}, command clamped {}, safe state {}, fault active {}, sensor dropout {}",
            f.tugger_slack, f.hoist_slack, f.uqc_slip_exceeded, f.uqc_slipping, f.stroke_limit, f.force_limit, f.gyro_saturated,
            f.command_clamped, f.safe_state, f.fault_active, f.sensor_dropout
        );
        out
    }
}

/// Reduction of `run` against `baseline` in percent, `(b − r)/|b|·100`; `None` when the baseline is zero or
/// either value is not finite.
pub fn reduction(baseline: f64, run: f64) -> Option<f64> {
    if baseline.is_finite() && run.is_finite() && baseline != 0.0 {
        Some((baseline - run) / baseline.abs() * 100.0)
    } else {
        None
    }
}

fn label(configuration: &str) -> &str {
    if configuration.is_empty() {
        "run"
    } else {
        configuration
    }
}

/// Below this magnitude, in the table's display unit (mm, kN, kW, deg, m …), a KPI prints as `0`: a
/// millionth of the unit (1 µm, 1 mW, 1 N) is far below anything the study reports (table 5.2 gives three
/// significant digits of values ≥ 0.01), and such values are rounding residue — a mean power of 5.87e-239 kW
/// is an actuator that never moved (denormal products of zero velocities).
pub const DISPLAY_RESOLUTION: f64 = 1e-6;

fn fmt(v: f64) -> String {
    if !v.is_finite() {
        return "n/a".into();
    }
    // Three significant digits like the study's table, without scientific notation for ordinary values.
    let a = v.abs();
    if a < DISPLAY_RESOLUTION {
        "0".into()
    } else if a >= 100.0 {
        format!("{v:.0}")
    } else if a >= 10.0 {
        format!("{v:.1}")
    } else if a >= 1.0 {
        format!("{v:.2}")
    } else if a >= 1e-3 {
        format!("{v:.4}")
    } else {
        format!("{v:.3e}")
    }
}

fn fmt_pct(p: Option<f64>) -> String {
    match p {
        Some(p) => format!("{p:.1}"),
        None => "—".into(),
    }
}

fn norm(v: &[f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

/// KPIs of the plant states recorded in an MCAP file, skipping [`default_skip`] of the recorded duration.
pub fn kpis_from_mcap(path: impl AsRef<std::path::Path>) -> anyhow::Result<Kpis> {
    kpis_from_mcap_with(path, None, false)
}

/// KPIs of the plant states recorded in an MCAP file, skipping `skip_before` seconds (default: the study's
/// rule, [`default_skip`] of the recorded duration). `allow_truncated` accepts a file without its footer
/// (e.g. from a killed recorder) and uses the messages recovered.
pub fn kpis_from_mcap_with(
    path: impl AsRef<std::path::Path>,
    skip_before: Option<f64>,
    allow_truncated: bool,
) -> anyhow::Result<Kpis> {
    let rec = crate::read::Recording::open(path.as_ref())?;
    rec.require_complete(allow_truncated)?;
    Ok(kpis_of_recording(&rec, skip_before)?.0)
}

/// KPIs of an opened recording in one streaming pass (memory independent of the run's length), and what
/// was skipped as undecodable on `plant/state` (warned about once). Without `skip_before` the study's rule
/// [`default_skip`] of the last state's time applies: it is either 0 or [`STUDY_TRANSIENT_SKIP`], so both
/// are accumulated and the right one kept at the end.
pub fn kpis_of_recording(
    rec: &crate::read::Recording,
    skip_before: Option<f64>,
) -> anyhow::Result<(Kpis, crate::read::Skipped)> {
    let mut states = rec.decoded::<PlantState>("plant/state");
    let skips: Vec<f64> = match skip_before {
        Some(s) => vec![s],
        None => vec![0.0, STUDY_TRANSIENT_SKIP],
    };
    let mut acc: Vec<Kpis> = skips.iter().map(|&s| Kpis::new(s)).collect();
    let mut last: Option<f64> = None;
    for s in states.by_ref() {
        last = Some(s.sim_time);
        for k in &mut acc {
            k.push(&s);
        }
    }
    states.skipped.warn(&rec.path, "plant/state");
    let Some(duration) = last else {
        anyhow::bail!(
            "{} holds no decodable plant/state messages ({})",
            rec.path.display(),
            states.skipped.line("plant/state")
        );
    };
    let skip = skip_before.unwrap_or_else(|| default_skip(duration));
    let k = acc
        .into_iter()
        .find(|k| k.skip_before == skip)
        .ok_or_else(|| anyhow::anyhow!("default_skip gave {skip} s, not 0 or {STUDY_TRANSIENT_SKIP} s"))?;
    Ok((k.finish(), states.skipped))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_below_the_display_resolution_print_as_zero_and_small_ones_readably() {
        assert_eq!(fmt(5.87e-239), "0", "a denormal mean power");
        assert_eq!(fmt(-3e-12), "0");
        assert_eq!(fmt(0.0), "0");
        assert_eq!(fmt(2.35e-4), "2.350e-4");
        assert_eq!(fmt(0.0123), "0.0123");
        assert_eq!(fmt(123.4), "123");
        assert_eq!(fmt(f64::NAN), "n/a");
    }

    /// A state whose root moves on a circle of radius `a` at angular rate `w` in the XZ plane around the hub.
    fn circle_state(t: f64, a: f64, w: f64) -> PlantState {
        let mut s = PlantState { sim_time: t, configuration: "hmc".into(), ..Default::default() };
        let (sn, cs) = (w * t).sin_cos();
        s.blade_root.error = [a * cs, 0.0, a * sn];
        s.blade_root.radial_error = a;
        s.blade_root.axial_error = 0.01 * sn.abs();
        s.blade_root.velocity = [-a * w * sn, 0.0, a * w * cs];
        s.actuators.xy_table[0].stroke = 0.3 * sn;
        s.actuators.xy_table[1].stroke = 0.1 * cs;
        s.actuators.xy_table[0].power = 1000.0 * sn;
        s.actuators.total_power = 1000.0 * sn.abs();
        s.lines.tuggers = [20e3 + 5e3 * sn, 20e3 - 5e3 * sn];
        s.uqc.moment = [0.0, 0.0, -1e5 * cs];
        s.uqc.slip_limit = 2.95e5;
        s.actuators.gyroscope.angle = 0.5 * sn;
        s
    }

    #[test]
    fn kpis_of_a_circular_root_motion_match_the_closed_form() {
        // Root on a circle of radius a at rate w, sampled at 100 Hz over whole periods (T = 2π/w = 10 s):
        // e_rad ≡ a, |v| ≡ a·w, stroke x ∈ [−0.3, 0.3] ⇒ Δd = 0.6 m, RMS of 1000·|sin| = 1000/√2 W for the
        // total and mean |1000 sin| = 2000/π W. Sampling a whole number of periods makes the discrete means
        // equal the continuous ones to ~1e-12; the max of a sampled sine hits 1 only when a sample falls on
        // the crest: at 100 Hz and T = 10 s the crest t = 2.5 s is a sample, so 1e-9 covers rounding.
        let (a, w) = (0.08, 2.0 * std::f64::consts::PI / 10.0);
        let states: Vec<PlantState> = (0..1000).map(|k| circle_state(k as f64 * 0.01, a, w)).collect();
        let k = Kpis::from_states(states.iter(), 0.0);
        assert_eq!(k.samples, 1000);
        assert!((k.radial_error.max - a).abs() < 1e-12 && (k.radial_error.rms - a).abs() < 1e-12);
        assert!((k.root_speed.max - a * w).abs() < 1e-12);
        assert!((k.xy_stroke[0].range() - 0.6).abs() < 1e-9, "{}", k.xy_stroke[0].range());
        assert!((k.xy_stroke[1].range() - 0.2).abs() < 1e-9);
        assert!((k.total_power.rms - 1000.0 / 2f64.sqrt()).abs() < 1e-6);
        assert!((k.xy_power.mean - 2000.0 / std::f64::consts::PI).abs() < 0.05, "{}", k.xy_power.mean);
        assert!((k.tugger_tension.min - 15e3).abs() < 1e-6);
        assert!((k.uqc_moment_z.max - 1e5).abs() < 1e-6);
        assert!((k.gyro_angle.max - 0.5).abs() < 1e-9);
        assert_eq!(k.configuration, "hmc");
    }

    #[test]
    fn the_transient_is_skipped() {
        // A large error before t = 1 s and a small one after: with skip_before = 1 only the small one counts.
        let mut states: Vec<PlantState> = (0..200).map(|k| circle_state(k as f64 * 0.01, 0.02, 1.0)).collect();
        for s in states.iter_mut().take(100) {
            s.blade_root.radial_error = 0.7;
        }
        let k = Kpis::from_states(states.iter(), 1.0);
        assert_eq!(k.samples, 100);
        assert_eq!(k.t_start, 1.0);
        assert_eq!(k.radial_error.max, 0.02);
        let all = Kpis::from_states(states.iter(), 0.0);
        assert_eq!(all.radial_error.max, 0.7);
        assert_eq!(default_skip(600.0), STUDY_TRANSIENT_SKIP);
        assert_eq!(default_skip(60.0), 0.0);
    }

    #[test]
    fn the_table_shows_the_study_units_and_the_reduction() {
        // Study table 5.2: 691 mm → 99.9 mm is an 85.5 % reduction ((691 − 99.9)/691).
        let mut base = circle_state(0.0, 0.691, 1.0);
        base.configuration = "baseline".into();
        let hmc = circle_state(0.0, 0.0999, 1.0);
        let kb = Kpis::from_states(std::iter::once(&base), 0.0);
        let kh = Kpis::from_states(std::iter::once(&hmc), 0.0);
        let t = kh.table(Some(&kb));
        assert!(t.contains("| Max. radial error | 691 | 99.9 | 85.5 | [mm] |"), "{t}");
        assert!((reduction(691.0, 99.9).unwrap() - 85.54).abs() < 0.01);
        assert_eq!(reduction(0.0, 1.0), None);
        let empty = Kpis::from_states(std::iter::empty(), 0.0);
        assert_eq!(empty.samples, 0);
        assert!(empty.table(None).contains("n/a"));
    }
}
