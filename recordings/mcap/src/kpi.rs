//! The study's key performance indicators (MODEL.md §7, study section 2.5 and table 5.2), computed from a
//! stream of plant states without keeping them: the one implementation behind `hmc report`, the studies'
//! tables (`kpis.csv`, through [`KpiRow`]), the examples and the tests.
//!
//! Every figure is a plain statistic over the states at or after `skip_before` (the study drops the first
//! 400 s of a 600 s run as start-up transient, section 5.4.2, see [`STUDY_TRANSIENT_SKIP`]; a state counts when
//! `sim_time + 1e-9 ≥ skip_before`, so that a time summed from steps is not dropped for its round-off):
//!
//! | KPI | definition | source |
//! |---|---|---|
//! | radial error | max and RMS of `blade_root.radial_error` = \|p_root,xz − p_hub,xz\| (RMS about zero, the study's "RMSE", §5.5) | eq. 2.8 |
//! | axial error | max and RMS of `blade_root.axial_error` = \|p_root,y − p_hub,y\| | eq. 2.9 |
//! | root speed | max and RMS of \|ṗ_root\| | eq. 2.10 |
//! | blade angle error | max and RMS of `blade_root.angle_error` | eq. 2.11–2.12 |
//! | actuator power | mean and max of \|P\| per actuator group (P = F v or T ω, each the plant's mean over the exchange; motoring and braking both cost energy without recovery, so the XY table sums its four cylinders' \|P\|) | eq. 2.13, §5.4.2 |
//! | actuator effort | max \|F\| (cylinders) or \|T\| (gyroscope motor, yaw drives) | eq. 2.13, table 5.2 |
//! | stroke | Δd = d_max − d_min per cylinder | eq. 4.70 |
//! | tugger tension | minimum over both lines | table 5.2 |
//! | UQC moment | max \|m_z\| against the slip limit m_slip | eq. 2.4 |
//! | gyroscope angle | max \|θ_gy\| | table 5.2 |
//! | wind loads | mean and max of the roll moment, mean yaw moment and drag force the run saw (when known) | — |
//! | mating window | fraction of the states within `[mating]`'s radial and axial tolerances, the longest such stretch, whether it reaches `window` | `[mating]` |
//! | flags | number of states with each flag set | — |
//!
//! A state whose root error or position is not finite is not counted: it marks the run diverged
//! ([`Kpis::diverged`]) and breaks the mating stretch.

use std::fmt::Write as _;

use hmc_messages::scenario::MatingParams;
use hmc_messages::{PlantState, WindLoads};
use serde::{Deserialize, Serialize};

/// Start-up transient dropped before the KPIs are taken \[s\]: the study simulates 10 min and omits the first
/// 400 s (section 5.4.2, table 5.2).
pub const STUDY_TRANSIENT_SKIP: f64 = 400.0;

/// Required pin accuracy: the root must stay within this radius of the hub \[m\] (section 2.5, MODEL.md §7).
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
    /// Transient skipped: states with `sim_time + 1e-9 < skip_before` are ignored \[s\].
    pub skip_before: f64,
    /// Number of states the KPIs are taken over.
    pub samples: u64,
    /// Simulation time of the first state used \[s\] (NaN when no state was used).
    pub t_start: f64,
    /// Simulation time of the last state used \[s\].
    pub t_end: f64,
    /// Configuration name of the run (from the states).
    pub configuration: String,
    /// Radial root error e_rad (eq. 2.8) \[m\].
    pub radial_error: Stat,
    /// Axial root error e_ax (eq. 2.9) \[m\].
    pub axial_error: Stat,
    /// Root speed e_v = |ṗ_root| in G (eq. 2.10) [m/s].
    pub root_speed: Stat,
    /// Blade angle error e_∠ (eq. 2.11–2.12) \[rad\].
    pub angle_error: Stat,
    /// Strokes of the XY-table cylinders `[x^h, y^h]` \[m\]; Δd = `range()` (eq. 4.70).
    pub xy_stroke: [Stat; 2],
    /// Stroke of the COG-shifting cylinder \[m\].
    pub cog_stroke: Stat,
    /// Power of the XY table, |P| of each of its four cylinders summed (both axes, blade and counterweight
    /// side; `CylinderState::drawn_power`) \[W\].
    pub xy_power: Stat,
    /// Power |P| of the COG-shifting cylinder \[W\].
    pub cog_power: Stat,
    /// Power |P| of the gyroscope precession motor \[W\].
    pub gyro_power: Stat,
    /// Total actuator power `actuators.total_power` (sum of |P|) \[W\].
    pub total_power: Stat,
    /// Effort of the XY table: max of |F| over its four cylinders, blade and counterweight side (section 5.4.2) \[N\].
    pub xy_effort: Stat,
    /// Effort of the COG-shifting cylinder |F| \[N\].
    pub cog_effort: Stat,
    /// Effort of the gyroscope precession motor |T| [N m].
    pub gyro_effort: Stat,
    /// Tension of the least-loaded tugger, min over both lines per state \[N\].
    pub tugger_tension: Stat,
    /// |UQC moment about z^h| [N m].
    pub uqc_moment_z: Stat,
    /// UQC slip limit m_slip (eq. 2.4) [N m] (constant for a run; min and max are kept).
    pub uqc_slip_limit: Stat,
    /// |gyroscope precession angle θ_gy| \[rad\].
    pub gyro_angle: Stat,
    /// Power |P| of the yaw drives (power swivel and wind vanes, summed) \[W\].
    pub drive_power: Stat,
    /// Effort of the yaw drives: max of |T| of the power swivel and of the wind vanes [N m].
    pub drive_effort: Stat,
    /// Wind roll moment about x (`wind/loads` `moment[0]`, signed) over the states whose loads are known [N m].
    pub wind_roll_moment: Stat,
    /// Wind yaw moment about z (`moment[2]`, signed) [N m].
    pub wind_yaw_moment: Stat,
    /// Wind drag force along x (`force[0]`, signed) \[N\].
    pub wind_force_x: Stat,
    /// The mating window (scenario `[mating]`).
    pub mating: MatingWindow,
    /// Flag counts.
    pub flags: FlagCounts,
    /// States with a cylinder at its stroke or force limit.
    pub actuator_limited: u64,
    /// States with |UQC m_z| above the slip limit, by the plant's flag or by the published moment and limit.
    pub uqc_over_slip_limit: u64,
    /// A state with a non-finite root error or position arrived (it and its successors' stretch not counted).
    pub diverged: bool,
}

/// The mating window (scenario `[mating]`): how long the root stays within both tolerances at a time.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MatingWindow {
    /// The tolerances and the window length asked for.
    pub params: MatingParams,
    /// States with e_rad ≤ `radial_tolerance` and e_ax ≤ `axial_tolerance`.
    pub within: u64,
    /// The longest continuous stretch of such states, from its first to its last state \[s\].
    pub longest: f64,
    /// Start time of the current stretch, if the last state was within.
    #[serde(skip)]
    stretch_start: Option<f64>,
}

impl MatingWindow {
    fn new(params: &MatingParams) -> Self {
        Self { params: params.clone(), within: 0, longest: 0.0, stretch_start: None }
    }

    fn push(&mut self, t: f64, radial: f64, axial: f64) {
        if radial <= self.params.radial_tolerance && axial <= self.params.axial_tolerance {
            self.within += 1;
            let start = *self.stretch_start.get_or_insert(t);
            self.longest = self.longest.max(t - start);
        } else {
            self.stretch_start = None;
        }
    }

    /// Whether the longest stretch reaches `window` seconds. A window of 10 s sampled every 10 ms ends on a
    /// sample 10.000 000 000 1 s after its start: the comparison allows the round-off of summed time steps.
    pub fn found(&self) -> bool {
        self.longest + 1e-9 >= self.params.window
    }
}

impl Kpis {
    /// KPIs over the states with `sim_time >= skip_before`. An empty series gives `samples == 0` and
    /// NaN / ±∞ statistics (the table prints them as `n/a`).
    pub fn from_states<'a>(states: impl Iterator<Item = &'a PlantState>, skip_before: f64) -> Kpis {
        let mut k = Kpis::new(skip_before);
        for s in states {
            k.push(s, None);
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
            drive_power: Stat::empty(),
            drive_effort: Stat::empty(),
            wind_roll_moment: Stat::empty(),
            wind_yaw_moment: Stat::empty(),
            wind_force_x: Stat::empty(),
            mating: MatingWindow::new(&MatingParams::default()),
            flags: FlagCounts::default(),
            actuator_limited: 0,
            uqc_over_slip_limit: 0,
            diverged: false,
        }
    }

    /// [`Kpis::new`] with the mating window of `mating` (default: `[mating]`'s defaults).
    pub fn with_mating(mut self, mating: &MatingParams) -> Kpis {
        self.mating = MatingWindow::new(mating);
        self
    }

    /// Add one state with the wind loads computed for it (`None` when not known, e.g. the final state).
    /// Ignored when `sim_time + 1e-9 < skip_before`; a non-finite root error or position sets
    /// [`Kpis::diverged`] and is not counted.
    pub fn push(&mut self, s: &PlantState, loads: Option<&WindLoads>) {
        let k = self;
        {
            if s.sim_time + 1e-9 < k.skip_before {
                return;
            }
            let r = &s.blade_root;
            if !(r.radial_error.is_finite() && r.axial_error.is_finite() && r.position.iter().all(|v| v.is_finite())) {
                k.diverged = true;
                k.mating.stretch_start = None;
                return;
            }
            k.mating.push(s.sim_time, r.radial_error, r.axial_error);
            if k.samples == 0 {
                k.t_start = s.sim_time;
                k.configuration = s.configuration.clone();
            }
            k.t_end = s.sim_time;
            k.samples += 1;
            k.radial_error.push(r.radial_error);
            k.axial_error.push(r.axial_error);
            k.root_speed.push(norm(&r.velocity));
            k.angle_error.push(r.angle_error.abs());
            let a = &s.actuators;
            for i in 0..2 {
                k.xy_stroke[i].push(a.xy_table[i].stroke);
            }
            k.cog_stroke.push(a.cog_shift.stroke);
            k.xy_power.push(a.xy_table[0].drawn_power() + a.xy_table[1].drawn_power());
            k.cog_power.push(a.cog_shift.power.abs());
            k.gyro_power.push(a.gyroscope.power.abs());
            k.total_power.push(a.total_power.abs());
            // The most heavily loaded of the four cylinders, blade and counterweight side (section 5.4.2).
            k.xy_effort
                .push(a.xy_table.iter().map(|c| c.force.abs().max(c.counterweight_force.abs())).fold(0.0, f64::max));
            k.cog_effort.push(a.cog_shift.force.abs());
            k.gyro_effort.push(a.gyroscope.motor_torque.abs());
            k.tugger_tension.push(s.lines.tuggers[0].min(s.lines.tuggers[1]));
            k.uqc_moment_z.push(s.uqc.moment[2].abs());
            k.uqc_slip_limit.push(s.uqc.slip_limit);
            k.gyro_angle.push(a.gyroscope.angle.abs());
            k.drive_power.push(a.power_swivel.power.abs() + a.wind_vanes.power.abs());
            k.drive_effort.push(a.power_swivel.torque.abs().max(a.wind_vanes.torque.abs()));
            if let Some(l) = loads.filter(|l| l.moment.iter().chain(l.force.iter()).all(|v| v.is_finite())) {
                k.wind_roll_moment.push(l.moment[0]);
                k.wind_yaw_moment.push(l.moment[2]);
                k.wind_force_x.push(l.force[0]);
            }
            let f = &s.flags;
            k.actuator_limited += u64::from(f.stroke_limit || f.force_limit);
            k.uqc_over_slip_limit += u64::from(f.uqc_slip_exceeded || s.uqc.moment[2].abs() > s.uqc.slip_limit);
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
            &mut k.drive_power,
            &mut k.drive_effort,
            &mut k.wind_roll_moment,
            &mut k.wind_yaw_moment,
            &mut k.wind_force_x,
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

/// The KPIs of one run as one row of a study's `kpis.csv`: plain numbers in SI units (m, m/s, rad, W, N, N m),
/// named in [`KpiRow::NAMES`] / [`KpiRow::UNITS`], taken from [`Kpis`] by [`Kpis::row`] (an empty run gives
/// 0, not NaN).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct KpiRow {
    /// Maximum radial root error e_rad \[m\] (eq. 2.8).
    pub max_radial_error: f64,
    /// RMS of e_rad about zero \[m\].
    pub rms_radial_error: f64,
    /// Maximum axial root error e_ax \[m\] (eq. 2.9).
    pub max_axial_error: f64,
    /// RMS of e_ax about zero \[m\].
    pub rms_axial_error: f64,
    /// Maximum root speed |ṗ_root| [m/s] (eq. 2.10).
    pub max_root_speed: f64,
    /// Maximum blade angle error e_∠ \[rad\] (eq. 2.11–2.12).
    pub max_angle_error: f64,
    /// Mean power of the XY table, |P| summed over its four cylinders \[W\].
    pub mean_power_xy: f64,
    /// Mean |power| of the COG-shift cylinder \[W\].
    pub mean_power_cog: f64,
    /// Mean |power| of the gyroscope motors \[W\].
    pub mean_power_gyro: f64,
    /// Mean |power| of power swivel and wind vanes \[W\].
    pub mean_power_other: f64,
    /// Mean of the plant's total actuator power Σ|P| \[W\].
    pub mean_power_total: f64,
    /// Maximum |force| of the XY cylinders, blade and counterweight side: the most heavily loaded of the four
    /// (the study's "max. effort XY table", section 5.4.2) \[N\].
    pub max_force_xy: f64,
    /// Maximum |force| of the COG-shift cylinder \[N\].
    pub max_force_cog: f64,
    /// Maximum |motor torque| of the gyroscopes [N m].
    pub max_torque_gyro: f64,
    /// Maximum |torque| of the power swivel's and the wind vanes' gearboxes [N m] (table 4.5's "actuator
    /// effort" of AM2/AM3).
    #[serde(default)]
    pub max_torque_drive: f64,
    /// XY-table stroke range in x^h, d_max − d_min \[m\] (eq. 4.70).
    pub stroke_xy_x: f64,
    /// XY-table stroke range in y^h \[m\].
    pub stroke_xy_y: f64,
    /// COG-shift stroke range \[m\].
    pub stroke_cog: f64,
    /// Maximum |gyroscope precession angle| \[rad\].
    pub max_gyro_angle: f64,
    /// Minimum tension of either tugger line \[N\].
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
    /// Mean wind force along x on the blade \[N\].
    pub mean_wind_force_x: f64,
    /// Fraction of the analysed states with both root errors within the mating tolerances [-].
    pub within_tolerance_fraction: f64,
    /// Longest continuous stretch with both errors within the mating tolerances \[s\].
    pub longest_within_tolerance: f64,
    /// 1 when that stretch reaches `mating.window` (a mating window exists), else 0 [-].
    pub mating_window: f64,
    /// Number of states analysed [-].
    pub samples: f64,
    /// 1 when a non-finite state was seen (the run diverged), else 0 [-].
    pub diverged: f64,
}

impl KpiRow {
    /// Number of KPIs.
    pub const N: usize = 34;

    /// Column names (CSV headers, chart and check keys).
    pub const NAMES: [&'static str; KpiRow::N] = [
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

    /// SI unit of each column of [`KpiRow::NAMES`].
    pub const UNITS: [&'static str; KpiRow::N] = [
        "m", "m", "m", "m", "m/s", "rad", "W", "W", "W", "W", "W", "N", "N", "N m", "N m", "m", "m", "m", "rad", "N",
        "N m", "N m", "-", "-", "-", "N m", "N m", "N m", "N", "-", "s", "-", "-", "-",
    ];

    /// The values in [`KpiRow::NAMES`] order.
    pub fn values(&self) -> [f64; KpiRow::N] {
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

impl Kpis {
    /// The KPIs as one row of a study's table (see [`KpiRow`] for each column's definition).
    pub fn row(&self) -> KpiRow {
        let n = self.samples.max(1) as f64;
        // Statistics of an empty series are ±∞ / NaN here; the row holds 0 for them.
        let or0 = |st: &Stat, v: f64| if st.n == 0 { 0.0 } else { v };
        let w = &self.wind_roll_moment;
        KpiRow {
            max_radial_error: or0(&self.radial_error, self.radial_error.max),
            rms_radial_error: or0(&self.radial_error, self.radial_error.rms),
            max_axial_error: or0(&self.axial_error, self.axial_error.max),
            rms_axial_error: or0(&self.axial_error, self.axial_error.rms),
            max_root_speed: or0(&self.root_speed, self.root_speed.max),
            max_angle_error: or0(&self.angle_error, self.angle_error.max),
            mean_power_xy: or0(&self.xy_power, self.xy_power.mean),
            mean_power_cog: or0(&self.cog_power, self.cog_power.mean),
            mean_power_gyro: or0(&self.gyro_power, self.gyro_power.mean),
            mean_power_other: or0(&self.drive_power, self.drive_power.mean),
            mean_power_total: or0(&self.total_power, self.total_power.mean),
            max_force_xy: or0(&self.xy_effort, self.xy_effort.max),
            max_force_cog: or0(&self.cog_effort, self.cog_effort.max),
            max_torque_gyro: or0(&self.gyro_effort, self.gyro_effort.max),
            max_torque_drive: or0(&self.drive_effort, self.drive_effort.max),
            stroke_xy_x: or0(&self.xy_stroke[0], self.xy_stroke[0].range()),
            stroke_xy_y: or0(&self.xy_stroke[1], self.xy_stroke[1].range()),
            stroke_cog: or0(&self.cog_stroke, self.cog_stroke.range()),
            max_gyro_angle: or0(&self.gyro_angle, self.gyro_angle.max),
            min_tugger_tension: or0(&self.tugger_tension, self.tugger_tension.min),
            max_uqc_moment_z: or0(&self.uqc_moment_z, self.uqc_moment_z.max),
            uqc_slip_limit: or0(&self.uqc_slip_limit, self.uqc_slip_limit.max),
            uqc_slip_fraction: self.uqc_over_slip_limit as f64 / n,
            actuator_limit_fraction: self.actuator_limited as f64 / n,
            gyro_saturated_fraction: self.flags.gyro_saturated as f64 / n,
            mean_wind_roll_moment: or0(w, w.mean),
            max_wind_roll_moment: or0(w, w.max.max(-w.min)),
            mean_wind_yaw_moment: or0(&self.wind_yaw_moment, self.wind_yaw_moment.mean),
            mean_wind_force_x: or0(&self.wind_force_x, self.wind_force_x.mean),
            within_tolerance_fraction: self.mating.within as f64 / n,
            longest_within_tolerance: self.mating.longest,
            mating_window: u8::from(self.samples > 0 && self.mating.found()) as f64,
            samples: self.samples as f64,
            diverged: u8::from(self.diverged) as f64,
        }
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
            k.push(&s, None);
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
        // The counterweight side brakes while the blade side drives: each costs its own |P| (eq. 2.13 per
        // cylinder), so the axis draws 1500 |sin|, where the net of the two would be 500 |sin|.
        s.actuators.xy_table[0].counterweight_power = -500.0 * sn;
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
        // total; the XY table's mean |1000 sin| + |−500 sin| = 3000/π W. Sampling a whole number of periods makes the discrete means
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
        assert!((k.xy_power.mean - 3000.0 / std::f64::consts::PI).abs() < 0.05, "{}", k.xy_power.mean);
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

    // The study-table view (KpiRow), checked against closed forms.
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
        let mut acc = Kpis::new(10.0);
        for k in 0..=20_000 {
            let t = k as f64 * 0.001;
            let e = if t < 10.0 { 5.0 } else { a * (2.0 * std::f64::consts::PI * t).sin().abs() };
            acc.push(
                &state(t, e, 0.5 * e),
                Some(&WindLoads { moment: [-2e6, 0.0, 3e5], force: [1e5, 0.0, 0.0], ..Default::default() }),
            );
        }
        let kp = acc.finish().row();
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
        assert_eq!(KpiRow::NAMES.len(), kp.values().len());
        assert_eq!(kp.get("max_radial_error"), Some(kp.max_radial_error));
    }

    #[test]
    fn the_mating_window_is_the_longest_stretch_within_both_tolerances() {
        // 100 Hz; radial error 50 mm (within 60 mm) except 0.1 m at t ∈ [20, 21) s and an axial 0.07 m at
        // t = 40 s: stretches [5, 20) → 14.99 s, [21, 40) → 18.99 s, (40, 50] → 9.99 s. Fraction within:
        // (4501 − 100 − 1) / 4501.
        let m = MatingParams { window: 18.0, ..MatingParams::default() };
        let mut acc = Kpis::new(5.0).with_mating(&m);
        for k in 0..=5000 {
            let t = k as f64 * 0.01;
            let e_rad = if (2000..2100).contains(&k) { 0.1 } else { 0.05 };
            let e_ax = if k == 4000 { 0.07 } else { 0.001 };
            acc.push(&state(t, e_rad, e_ax), None);
        }
        let kp = acc.finish().row();
        assert_eq!(kp.samples, 4501.0);
        assert!((kp.longest_within_tolerance - 18.99).abs() < 1e-9, "{}", kp.longest_within_tolerance);
        assert!((kp.within_tolerance_fraction - 4400.0 / 4501.0).abs() < 1e-12);
        assert_eq!(kp.mating_window, 1.0);
        // Without the axial spike the stretch [21, 50] s is 29 s long: a 30 s window does not fit, the default
        // 10 s one does.
        let mut acc = Kpis::new(5.0).with_mating(&MatingParams { window: 30.0, ..m.clone() });
        let mut dflt = Kpis::new(5.0);
        for k in 0..=5000 {
            let t = k as f64 * 0.01;
            let e_rad = if (2000..2100).contains(&k) { 0.1 } else { 0.05 };
            acc.push(&state(t, e_rad, 0.0), None);
            dflt.push(&state(t, e_rad, 0.0), None);
        }
        assert_eq!(acc.finish().row().mating_window, 0.0);
        assert_eq!(dflt.finish().row().mating_window, 1.0);
        // A non-finite state breaks the stretch.
        let mut acc = Kpis::new(0.0).with_mating(&MatingParams { window: 1.0, ..m });
        for k in 0..=150 {
            let t = k as f64 * 0.01;
            acc.push(&state(t, if k == 75 { f64::NAN } else { 0.0 }, 0.0), None);
        }
        let kp = acc.finish().row();
        assert!((kp.longest_within_tolerance - 0.74).abs() < 1e-9 && kp.mating_window == 0.0, "{kp:?}");
    }

    #[test]
    fn a_non_finite_state_marks_the_run_diverged() {
        let mut acc = Kpis::new(0.0);
        acc.push(&state(0.0, 0.1, 0.0), None);
        acc.push(&state(0.01, f64::NAN, 0.0), None);
        let k = acc.finish().row();
        assert_eq!(k.diverged, 1.0);
        assert_eq!(k.samples, 1.0);
    }
}
