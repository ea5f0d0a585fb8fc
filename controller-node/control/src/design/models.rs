//! The study's 1-DOF linear models (chapter 3, appendix C), built from the parameters of table C.1 plus the
//! actuator inner loops of §3.3 / appendix B, and the study's PID for each (tables 3.5, 3.8, 3.11, 3.14, 3.17).
//!
//! Each model is the appendix-C matrix transcribed as printed (signs and all), with the actuator inner loop
//! (first order, eq. 3.17 / 3.23) put in series with the control input as an extra state, the way the study's
//! pole tables list it (e.g. the −31.4 valve pole of table 3.4). Where the appendix is wrong or missing, the
//! choice is stated on the model:
//! - XY table: the B matrix of eq. C.1 has its entries one row too high (7 rows for 8 states); the simplified
//!   B of eq. C.3 (d₂ = −d₁ = d) is used, entries in the acceleration rows.
//! - COG shifting: appendix C has no C.5; the model is assembled from eq. 3.83–3.89. Taken literally, the
//!   coupling equations 3.81 (m_cog ∋ L_cog M_b ẍ_h) and 3.82 (F_cog = I ẍ_b/L_cog) make the mass matrix
//!   singular (det [[I, L M],[I/L, M]] = 0). Here the coupling is one way: m_cog = M_b g (x_h − x_lb) + L_cog F_h
//!   with F_h the cylinder force on the blade (= M_b ẍ_h without F_cog), and F_cog = 0. The other readings of
//!   the coupling are variants ([`ModelKind::CogShiftingFcog`], [`ModelKind::CogShiftingBoth`]).
//!
//! The `*_t3x` variants are the readings under which the study's own pole tables (3.4, 3.10, 3.13) come out of
//! table C.1's numbers; docs/controller-design.md ("Audit against appendix C") gives the evidence for each.

use nalgebra::DMatrix;

use super::{PidGains, StateSpace};

/// Standard gravity g [m/s²] (MODEL.md §5).
pub const GRAVITY: f64 = 9.81;

/// The 1-DOF models of the study.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ModelKind {
    /// XY table, translation along x (study §3.4.2, eq. 3.32, C.1/C.3).
    XyTable,
    /// UQC power swivel, rotation about z (§3.4.3, eq. 3.46, C.4).
    PowerSwivel,
    /// Wind vanes, rotation about z (§3.4.4, eq. 3.55, C.6).
    WindVanes,
    /// Gyroscopes, rotation about x (§3.4.5, eq. 3.74, C.8 as printed: the drive acts on the gyroscope
    /// only through the damper c_gb θ̇_m, the spring term k_gb θ_m of eq. 3.77 is missing).
    Gyroscopes,
    /// Gyroscopes with the drive of eq. 3.77 in full, F_gb = k_gb (x_gy − θ_m) + c_gb (ẋ_gy − θ̇_m): the motor
    /// angle θ_m = ∫θ̇_m is a state, so the precession rate follows the reference.
    GyroscopesEq377,
    /// COG shifting, rotation about x coupled with translation along y (§3.4.6, eq. 3.83).
    CogShifting,
    /// XY table as table 3.3/3.4 evidently computed it: both tugger lines in parallel along x (2 k_t, 2 c_t;
    /// table C.1's k_t is one line's) and the crane's x-direction equivalent mass M_c,x = 3.65e5 kg (E.3)
    /// instead of C.1's 2.86e5 kg (the y-direction value). Reproduces every pole and mode amplitude of
    /// tables 3.3/3.4 to the printed digits.
    XyTableT34,
    /// Wind vanes with the vane drive of table 3.10: inertia M_v alone (no J_gb) on half the gearbox stiffness,
    /// k_gb/2; gives the study's −1.14 ± 22.80i, and C.1's c_gb = 3.57e4 is exactly eq. 3.27's 5 % for it.
    WindVanesT310,
    /// Gyroscopes, eq. 3.77 in full, with the hoist roll damping table 3.13's poles need (c_l = 2 × C.1,
    /// ζ = 10 %) and the gearbox damping of eq. 3.27 with the drive's whole inertia (J_gb + M_gy).
    GyroscopesT313,
    /// COG shifting with only eq. 3.82 as coupling: F_cog = (I_b* + I_lb) ẍ_b / L_cog on the blade's
    /// translation, m_cog = m_g (no L_cog M_b* ẍ_h term).
    CogShiftingFcog,
    /// COG shifting with both coupling equations, each evaluated with the other sub-model's uncoupled
    /// acceleration (eq. 3.81 with ẍ_h = F_h/M_b*, eq. 3.82 with ẍ_b from the rotational equation without
    /// m_cog's acceleration term) — the explicit way to avoid the singular mass matrix.
    CogShiftingBoth,
}

impl ModelKind {
    /// All five models and their variants.
    pub const ALL: [ModelKind; 11] = [
        ModelKind::XyTable,
        ModelKind::XyTableT34,
        ModelKind::PowerSwivel,
        ModelKind::WindVanes,
        ModelKind::WindVanesT310,
        ModelKind::Gyroscopes,
        ModelKind::GyroscopesEq377,
        ModelKind::GyroscopesT313,
        ModelKind::CogShifting,
        ModelKind::CogShiftingFcog,
        ModelKind::CogShiftingBoth,
    ];

    /// The model as appendix C prints it (or, for COG shifting, as assembled from eq. 3.83–3.89) that this
    /// kind is a variant of.
    pub fn base(&self) -> ModelKind {
        match self {
            ModelKind::XyTable | ModelKind::XyTableT34 => ModelKind::XyTable,
            ModelKind::PowerSwivel => ModelKind::PowerSwivel,
            ModelKind::WindVanes | ModelKind::WindVanesT310 => ModelKind::WindVanes,
            ModelKind::Gyroscopes | ModelKind::GyroscopesEq377 | ModelKind::GyroscopesT313 => ModelKind::Gyroscopes,
            ModelKind::CogShifting | ModelKind::CogShiftingFcog | ModelKind::CogShiftingBoth => ModelKind::CogShifting,
        }
    }

    /// Short name used on the command line and in file names.
    pub fn name(&self) -> &'static str {
        match self {
            ModelKind::XyTable => "xy_table",
            ModelKind::PowerSwivel => "power_swivel",
            ModelKind::WindVanes => "wind_vanes",
            ModelKind::Gyroscopes => "gyroscopes",
            ModelKind::GyroscopesEq377 => "gyroscopes_eq377",
            ModelKind::CogShifting => "cog_shifting",
            ModelKind::XyTableT34 => "xy_table_t34",
            ModelKind::WindVanesT310 => "wind_vanes_t310",
            ModelKind::GyroscopesT313 => "gyroscopes_t313",
            ModelKind::CogShiftingFcog => "cog_shifting_fcog",
            ModelKind::CogShiftingBoth => "cog_shifting_both",
        }
    }

    /// Parse a short name.
    pub fn from_name(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|m| m.name() == s)
    }

    /// The study's PID for this model (tables 3.5, 3.8, 3.11, 3.14, 3.17), ideal derivative as in eq. 3.90.
    pub fn study_pid(&self) -> PidGains {
        let inf = f64::INFINITY;
        match self.base() {
            ModelKind::XyTable => PidGains { kp: 1.0, ti: 0.2, td: 0.15, n: inf },
            ModelKind::PowerSwivel => PidGains { kp: 0.45, ti: 11.8, td: 2.0, n: inf },
            ModelKind::WindVanes => PidGains { kp: 10.0, ti: 0.5, td: 10.0, n: inf },
            ModelKind::Gyroscopes => PidGains { kp: 9.5, ti: 0.465, td: 0.8, n: inf },
            _ => PidGains { kp: 3.0, ti: 0.02, td: 0.0, n: inf },
        }
    }

    /// The study's reported poles (tables 3.4, 3.7, 3.10, 3.13, 3.16), upper-half-plane members only [1/s].
    pub fn study_poles(&self) -> &'static [(f64, f64)] {
        match self.base() {
            ModelKind::XyTable => &[(-0.05, 1.47), (-0.42, 7.46), (-1.64, 11.10), (-3.38, 15.60), (-31.4, 0.0)],
            ModelKind::PowerSwivel => &[(-0.03, 0.0), (-0.01, 0.45), (-0.22, 4.25), (-1.39, 5.62)],
            ModelKind::WindVanes => &[(-0.01, 0.60), (-1.11, 0.0), (-0.17, 4.50), (-1.14, 22.80)],
            ModelKind::Gyroscopes => &[(-0.19, 2.46), (-0.13, 3.21), (-10.0, 0.0), (-1.35, 27.0)],
            _ => &[
                (-0.02, 0.63),
                (-1.51, 0.0),
                (-0.18, 2.64),
                (-0.18, 3.27),
                (-0.29, 3.52),
                (-1.78, 11.8),
                (-31.40, 0.0),
            ],
        }
    }

    /// The study's margins for its PID: (GM \[dB\] or None = ∞, PM \[deg\], BW \[Hz\]).
    pub fn study_margins(&self) -> (Option<f64>, f64, f64) {
        match self.base() {
            ModelKind::XyTable => (None, 60.0, 3.67),
            ModelKind::PowerSwivel => (Some(6.6), 61.0, 0.0043),
            ModelKind::WindVanes => (Some(55.5), 62.0, 0.102),
            ModelKind::Gyroscopes => (Some(22.3), 61.0, 0.464),
            _ => (Some(8.4), 81.0, 0.104),
        }
    }

    /// The study's table of gains and margins for this model.
    pub fn study_table(&self) -> &'static str {
        match self.base() {
            ModelKind::XyTable => "3.5",
            ModelKind::PowerSwivel => "3.8",
            ModelKind::WindVanes => "3.11",
            ModelKind::Gyroscopes => "3.14",
            _ => "3.17",
        }
    }

    /// The position coordinates whose amplitudes the eigenmode tables list.
    pub fn coordinates(&self) -> &'static [&'static str] {
        match self {
            ModelKind::GyroscopesEq377 | ModelKind::GyroscopesT313 => &["x_b", "x_c", "x_gy", "theta_m", "gearbox"],
            _ => match self.base() {
                ModelKind::XyTable => &["x_b", "x_cw", "x_lb", "x_c", "valve"],
                ModelKind::PowerSwivel => &["x_b", "x_lb", "x_c", "gearbox"],
                ModelKind::WindVanes => &["x_b", "x_c", "x_v", "gearbox"],
                ModelKind::Gyroscopes => &["x_b", "x_c", "x_gy", "gearbox"],
                _ => &["x_b", "x_c", "x_h", "x_lb", "x_bm", "valve"],
            },
        }
    }

    /// Build the model from `p`. Inputs: 0 = the actuator reference, 1 = the wind disturbance; output x_b.
    pub fn build(&self, p: &LinearParams) -> StateSpace {
        match self {
            ModelKind::XyTable => xy_table(p),
            ModelKind::PowerSwivel => power_swivel(p),
            ModelKind::WindVanes => wind_vanes(p),
            ModelKind::Gyroscopes => gyroscopes(p),
            ModelKind::GyroscopesEq377 => gyroscopes_eq377(p),
            ModelKind::CogShifting => cog_shifting(p),
            ModelKind::XyTableT34 => xy_table_t34(p),
            ModelKind::WindVanesT310 => wind_vanes_t310(p),
            ModelKind::GyroscopesT313 => gyroscopes_t313(p),
            ModelKind::CogShiftingFcog => cog_shifting_with(p, CogCoupling::TranslationOnly),
            ModelKind::CogShiftingBoth => cog_shifting_with(p, CogCoupling::BothExplicit),
        }
    }
}

/// Parameters of the linear models: study table C.1 (the values the study's state-space models used),
/// tugger geometry (eq. 3.29–3.31), actuator inner loops (§3.3, appendix B). Units: SI; for the rotational
/// models masses are inertias [kg m²], stiffnesses [N m/rad], dampings [N m s/rad].
#[derive(Debug, Clone, PartialEq)]
pub struct LinearParams {
    /// XY table (column "XY table" of table C.1): M_c, M_b*, M_lb, M_cw \[kg\].
    pub xy_masses: [f64; 4],
    /// XY table: k_c, k_l, k_t, k_h [N/m].
    pub xy_stiffness: [f64; 4],
    /// XY table: c_c, c_l, c_t, c_h [N s/m].
    pub xy_damping: [f64; 4],
    /// Power swivel (table C.1): I_c, I_b*, I_lb [kg m²].
    pub swivel_inertias: [f64; 3],
    /// Power swivel: k_c, k_l, k_t, k_gb [N m/rad].
    pub swivel_stiffness: [f64; 4],
    /// Power swivel: c_c, c_l, c_t, c_gb [N m s/rad].
    pub swivel_damping: [f64; 4],
    /// Wind vanes (table C.1): I_c, I_b*+lb, I_v [kg m²].
    pub vane_inertias: [f64; 3],
    /// Wind vanes: k_c, k_l, k_t, k_gb [N m/rad].
    pub vane_stiffness: [f64; 4],
    /// Wind vanes: c_c, c_l, c_t, c_gb [N m s/rad].
    pub vane_damping: [f64; 4],
    /// Gyroscopes (table C.1): I_c, I_b*, I_gy [kg m²].
    pub gyro_inertias: [f64; 3],
    /// Gyroscopes: k_c, k_l, k_gb, k_g [N m/rad].
    pub gyro_stiffness: [f64; 4],
    /// Gyroscopes: c_c, c_l, c_gb [N m s/rad].
    pub gyro_damping: [f64; 3],
    /// COG shifting (table C.1): I_c, I_b*+I_lb [kg m²]; M_bm (the "M_c" entry), M_b*, M_lb \[kg\].
    pub cog_masses: [f64; 5],
    /// COG shifting: k_c, k_l, k_g [N m/rad]; k_h, k_bm, k_p [N/m].
    pub cog_stiffness: [f64; 6],
    /// COG shifting: c_c, c_l [N m s/rad]; c_h, c_bm, c_p [N s/m].
    pub cog_damping: [f64; 5],
    /// Vertical offset between LB and blade COG, L_cog \[m\] (MODEL.md §3: 9.45 m).
    pub l_cog: f64,
    /// Crane tip height H_c \[m\] (eq. 4.29–4.31, MODEL.md §3: 168.34 m).
    pub crane_tip_height: f64,
    /// Tugger pad-eye height H_pd \[m\] (MODEL.md §3: 32.5 m).
    pub tugger_height: f64,
    /// Main hoist length L_mh \[m\] (MODEL.md §3: 33.89 m).
    pub hoist_length: f64,
    /// Motor-gearbox rotational inertia at the output J_gb = 2 J_m N² [kg m²] (eq. 3.26, MODEL.md §4: 5.4e3).
    pub gearbox_inertia: f64,
    /// Servo-valve inner-loop bandwidth \[Hz\] (§3.3.1: 5 Hz ⇒ τ = 1/(2π·5)).
    pub valve_bandwidth_hz: f64,
    /// Inner-loop time constants of the motor drives \[s\]: power swivel 39.6, vanes 0.896, gyroscope 0.098
    /// (tables B.2, B.3).
    pub drive_time_constants: [f64; 3],
    /// Gyroscopes: number n and spin momentum H_s per wheel [N m s] (MODEL.md §4: 2, 5.92e6; K_gy = n H_s).
    pub gyro_count: f64,
    /// Spin momentum of one gyroscope H_s [N m s].
    pub gyro_spin_momentum: f64,
    /// Wind vanes: count n, height H_v \[m\], width W_v \[m\], arm r_v \[m\] (MODEL.md §4: 2, 7, 6, 20).
    pub vane_geometry: [f64; 4],
    /// Air density ρ [kg/m³] (1.225) and mean wind U [m/s] (15) for the vane gain K_v (eq. 3.60).
    pub air_density: f64,
    /// Mean wind speed U [m/s] for the vane gain.
    pub mean_wind: f64,
    /// Put the actuator inner loops (valve, motor drives) in series with the control input (§3.3; the study's
    /// pole tables list them). `false` closes the loop on the actuator position itself (a reading of the audit).
    pub actuator_lag: bool,
    /// Crane equivalent mass along x, M_c,x \[kg\] (E.3: M_c = diag{3.65e5, …}; eq. 3.7). Table C.1's XY column
    /// lists 2.86e5, the y-direction value (E.3's second entry, eq. 3.11); used by `xy_table_t34`.
    pub crane_mass_x: f64,
    /// Number of tugger lines acting in parallel along x [-] (E.3: two lines at y = ±5 m). Table C.1's k_t is
    /// one line's: its power-swivel k_t,rot = W_lb² k_t/2 = 2.34e7 (eq. 3.45, W_lb = 10 m) with k_t = 4.74e5.
    pub tugger_lines: f64,
    /// Gearbox damping ratio ζ_gb [-] (§3.3.2, eq. 3.27: 5 %).
    pub gearbox_damping_ratio: f64,
    /// Roll damping of the main hoist for `gyroscopes_t313` [N m s/rad]: 2 × table C.1's 1.40e7 (ζ = 10 %
    /// instead of §3.4.5's 5 %), the value table 3.13's roll poles −0.19 ± 2.46i, −0.13 ± 3.21i need: the
    /// trace of the blade/crane roll block is the sum of its four eigenvalues, −(c_l/I_b + (c_l + c_c)/I_c)
    /// = 2·(−0.19 − 0.13) ⇒ c_l ≈ 2.7e7 from the rounded table; 2.80e7 reproduces its digits.
    pub gyro_hoist_damping_t313: f64,
    /// Stiffness factor of the vane drive for `wind_vanes_t310` [-]: ½, with the drive inertia M_v alone —
    /// the only reading of C.1's numbers that gives table 3.10's −1.14 ± 22.80i (ζ 0.05):
    /// c_gb/M_v = 2.29 ⇒ −1.14, (k_gb/2)/M_v = 522 ⇒ 22.8 rad/s, and 2·0.05·√(M_v k_gb/2) = 3.57e4 = C.1's c_gb.
    pub vane_drive_stiffness_factor_t310: f64,
}

impl Default for LinearParams {
    fn default() -> Self {
        Self {
            xy_masses: [286e3, 114e3, 234e3, 125e3],
            xy_stiffness: [19.5e6, 1.37e5, 4.74e5, 1.51e7],
            xy_damping: [2.67e5, 1.02e4, 1.89e4, 3.93e5],
            swivel_inertias: [9.06e6, 4.68e7, 1.30e6],
            swivel_stiffness: [1.65e8, 1.67e6, 2.34e7, 1.63e7],
            swivel_damping: [1.55e6, 3.58e5, 1.34e6, 2.76e6],
            vane_inertias: [9.06e6, 6.21e7, 1.56e4],
            vane_stiffness: [1.65e8, 1.89e6, 2.34e7, 1.63e7],
            vane_damping: [1.55e6, 4.34e5, 1.52e6, 3.57e4],
            gyro_inertias: [1.06e9, 5.53e7, 1.64e4],
            gyro_stiffness: [1.01e10, 3.56e8, 1.63e7, 9.96e6],
            gyro_damping: [1.31e8, 1.40e7, 5.16e4],
            cog_masses: [1.06e9, 4.94e7, 286e3, 114e3, 191e3],
            cog_stiffness: [1.01e10, 4.02e8, 1.06e7, 1.51e7, 2.72e6, 8.81e4],
            cog_damping: [1.31e8, 1.41e7, 3.93e5, 3.53e4, 6.55e3],
            l_cog: 9.45,
            crane_tip_height: 168.34,
            tugger_height: 32.5,
            hoist_length: 33.89,
            gearbox_inertia: 5.4e3,
            valve_bandwidth_hz: 5.0,
            drive_time_constants: [39.6, 0.896, 0.098],
            gyro_count: 2.0,
            gyro_spin_momentum: 5.92e6,
            vane_geometry: [2.0, 7.0, 6.0, 20.0],
            air_density: 1.225,
            mean_wind: 15.0,
            actuator_lag: true,
            crane_mass_x: 3.65e5,
            tugger_lines: 2.0,
            gearbox_damping_ratio: 0.05,
            gyro_hoist_damping_t313: 2.80e7,
            vane_drive_stiffness_factor_t310: 0.5,
        }
    }
}

impl LinearParams {
    /// Tugger lever ratio φ_t = L₁/(L₁ + L₂), L₁ = H_c − H_pd − L_mh, L₂ = L_mh (eq. 3.29–3.31).
    pub fn phi_t(&self) -> f64 {
        let l1 = self.crane_tip_height - self.tugger_height - self.hoist_length;
        l1 / (l1 + self.hoist_length)
    }
    /// Servo-valve time constant τ = 1/(2π f_bw) \[s\].
    pub fn valve_tau(&self) -> f64 {
        1.0 / (2.0 * std::f64::consts::PI * self.valve_bandwidth_hz)
    }
    /// Vane gain K_v = 2 n ρ U² H_v W_v r_v / π [N m/rad] (eq. 3.54, 3.60).
    pub fn vane_gain(&self) -> f64 {
        let [n, hv, wv, rv] = self.vane_geometry;
        2.0 * n * self.air_density * self.mean_wind.powi(2) * hv * wv * rv / std::f64::consts::PI
    }
    /// Gyroscope gain K_gy = n H_s [N m s/rad] (eq. 3.73, 3.79).
    pub fn gyro_gain(&self) -> f64 {
        self.gyro_count * self.gyro_spin_momentum
    }
}

/// The actuator's inner loop in series with the control input, when the parameters ask for it.
trait WithLagIf {
    fn with_lag_if(self, p: &LinearParams, tau: f64, name: &str, input_name: &str) -> StateSpace;
}

impl WithLagIf for StateSpace {
    fn with_lag_if(self, p: &LinearParams, tau: f64, name: &str, input_name: &str) -> StateSpace {
        if p.actuator_lag {
            self.with_input_lag(0, tau, name, input_name)
        } else {
            self
        }
    }
}

fn names(v: &[&str]) -> Vec<String> {
    v.iter().map(|s| s.to_string()).collect()
}

fn first_output(n: usize) -> DMatrix<f64> {
    let mut c = DMatrix::zeros(1, n);
    c[(0, 0)] = 1.0;
    c
}

/// XY table, eq. C.1 with the B of eq. C.3; states [x_b, ẋ_b, x_cw, ẋ_cw, x_lb, ẋ_lb, x_c, ẋ_c] + valve.
pub fn xy_table(p: &LinearParams) -> StateSpace {
    xy_table_with(p, p.xy_masses[0], 1.0)
}

/// XY table as tables 3.3/3.4 evidently computed it: `tugger_lines` × (k_t, c_t) and M_c = `crane_mass_x`.
pub fn xy_table_t34(p: &LinearParams) -> StateSpace {
    xy_table_with(p, p.crane_mass_x, p.tugger_lines)
}

fn xy_table_with(p: &LinearParams, mc: f64, tuggers: f64) -> StateSpace {
    let [_, mb, mlb, mcw] = p.xy_masses;
    let [kc, kl, kt, kh] = p.xy_stiffness;
    let [cc, cl, ct, ch] = p.xy_damping;
    let (kt, ct) = (kt * tuggers, ct * tuggers);
    let ph = p.phi_t();
    #[rustfmt::skip]
    let a = DMatrix::from_row_slice(8, 8, &[
        0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
        -kh / mb, -ch / mb, 0.0, 0.0, kh / mb, ch / mb, 0.0, 0.0,
        0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0,
        0.0, 0.0, -kh / mcw, -ch / mcw, kh / mcw, ch / mcw, 0.0, 0.0,
        0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0,
        kh / mlb, ch / mlb, kh / mlb, ch / mlb, (-2.0 * kh - kt - kl) / mlb, (-2.0 * ch - ct - cl) / mlb, (ph * kt + kl) / mlb, (ph * ct + cl) / mlb,
        0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0,
        0.0, 0.0, 0.0, 0.0, (kt + kl) / mc, (ct + cl) / mc, (-ph * kt - kl - kc) / mc, (-ph * ct - cl - cc) / mc,
    ]);
    let mut b = DMatrix::zeros(8, 2);
    b[(1, 0)] = kh / mb;
    b[(3, 0)] = -kh / mcw;
    b[(1, 1)] = 1.0 / mb;
    StateSpace {
        a,
        b,
        c: first_output(8),
        d: DMatrix::zeros(1, 2),
        states: names(&["x_b", "x_b_dot", "x_cw", "x_cw_dot", "x_lb", "x_lb_dot", "x_c", "x_c_dot"]),
        inputs: names(&["d [m]", "F_w [N]"]),
        outputs: names(&["x_b [m]"]),
    }
    .with_lag_if(p, p.valve_tau(), "valve", "d_ref [m]")
}

/// Power swivel, eq. C.4; states [x_b, ẋ_b, x_lb, ẋ_lb, x_c, ẋ_c] + motor inner loop (τ = 39.6 s).
pub fn power_swivel(p: &LinearParams) -> StateSpace {
    let [ic, ib, ilb] = p.swivel_inertias;
    let [kc, kl, kt, kgb] = p.swivel_stiffness;
    let [cc, cl, ct, cgb] = p.swivel_damping;
    let ph = p.phi_t();
    let mb = ib + p.gearbox_inertia;
    #[rustfmt::skip]
    let a = DMatrix::from_row_slice(6, 6, &[
        0.0, 1.0, 0.0, 0.0, 0.0, 0.0,
        -kgb / mb, -cgb / mb, kgb / mb, cgb / mb, 0.0, 0.0,
        0.0, 0.0, 0.0, 1.0, 0.0, 0.0,
        kgb / ilb, cgb / ilb, (-kgb - kt - kl) / ilb, (-cgb - ct - cl) / ilb, (ph * kt + kl) / ilb, (ph * ct + cl) / ilb,
        0.0, 0.0, 0.0, 0.0, 0.0, 1.0,
        0.0, 0.0, (kt + kl) / ic, (ct + cl) / ic, (-ph * kt - kl - kc) / ic, (-ph * ct - cl - cc) / ic,
    ]);
    let mut b = DMatrix::zeros(6, 2);
    b[(1, 0)] = kgb / mb;
    b[(3, 0)] = -kgb / ilb;
    b[(1, 1)] = 1.0 / mb;
    StateSpace {
        a,
        b,
        c: first_output(6),
        d: DMatrix::zeros(1, 2),
        states: names(&["x_b", "x_b_dot", "x_lb", "x_lb_dot", "x_c", "x_c_dot"]),
        inputs: names(&["theta_m [rad]", "M_w [N m]"]),
        outputs: names(&["x_b [rad]"]),
    }
    .with_lag_if(p, p.drive_time_constants[0], "gearbox", "theta_m_ref [rad]")
}

/// Wind vanes, eq. C.6; states [x_b, ẋ_b, x_c, ẋ_c, x_v, ẋ_v] + motor inner loop (τ = 0.896 s).
pub fn wind_vanes(p: &LinearParams) -> StateSpace {
    wind_vanes_with(p, p.gearbox_inertia + p.vane_inertias[2], p.vane_stiffness[3])
}

/// Wind vanes with the vane drive of table 3.10: inertia M_v alone, stiffness k_gb/2 (see [`ModelKind`]).
pub fn wind_vanes_t310(p: &LinearParams) -> StateSpace {
    wind_vanes_with(p, p.vane_inertias[2], p.vane_stiffness[3] * p.vane_drive_stiffness_factor_t310)
}

fn wind_vanes_with(p: &LinearParams, mv: f64, kgb: f64) -> StateSpace {
    let [ic, ib, _] = p.vane_inertias;
    let [kc, kl, kt, _] = p.vane_stiffness;
    let [cc, cl, ct, cgb] = p.vane_damping;
    let ph = p.phi_t();
    let kv = p.vane_gain();
    #[rustfmt::skip]
    let a = DMatrix::from_row_slice(6, 6, &[
        0.0, 1.0, 0.0, 0.0, 0.0, 0.0,
        (-kt - kl) / ib, (-ct - cl) / ib, (ph * kt + kl) / ib, (ph * ct + cl) / ib, kv / ib, 0.0,
        0.0, 0.0, 0.0, 1.0, 0.0, 0.0,
        (kt + kl) / ic, (ct + cl) / ic, (-ph * kt - kl - kc) / ic, (-ph * ct - cl - cc) / ic, 0.0, 0.0,
        0.0, 0.0, 0.0, 0.0, 0.0, 1.0,
        0.0, 0.0, 0.0, 0.0, -kgb / mv, -cgb / mv,
    ]);
    let mut b = DMatrix::zeros(6, 2);
    b[(5, 0)] = kgb / mv;
    b[(1, 1)] = 1.0 / ib;
    StateSpace {
        a,
        b,
        c: first_output(6),
        d: DMatrix::zeros(1, 2),
        states: names(&["x_b", "x_b_dot", "x_c", "x_c_dot", "x_v", "x_v_dot"]),
        inputs: names(&["theta_m [rad]", "M_w [N m]"]),
        outputs: names(&["x_b [rad]"]),
    }
    .with_lag_if(p, p.drive_time_constants[1], "gearbox", "theta_m_ref [rad]")
}

/// Gyroscopes, eq. C.8; states [x_b, ẋ_b, x_c, ẋ_c, x_gy, ẋ_gy] + speed inner loop (τ = 0.098 s).
pub fn gyroscopes(p: &LinearParams) -> StateSpace {
    gyroscopes_with(p, p.gyro_damping[1], p.gyro_damping[2])
}

fn gyroscopes_with(p: &LinearParams, cl: f64, cgb: f64) -> StateSpace {
    let [ic, ib, igy] = p.gyro_inertias;
    let [kc, kl, kgb, kg] = p.gyro_stiffness;
    let [cc, _, _] = p.gyro_damping;
    let kgy = p.gyro_gain();
    let mb = ib + p.gearbox_inertia;
    let mg = p.gearbox_inertia + igy;
    #[rustfmt::skip]
    let a = DMatrix::from_row_slice(6, 6, &[
        0.0, 1.0, 0.0, 0.0, 0.0, 0.0,
        (-kl - kg) / mb, -cl / mb, kl / mb, cl / mb, 0.0, kgy / mb,
        0.0, 0.0, 0.0, 1.0, 0.0, 0.0,
        kl / ic, cl / ic, (-kl - kc) / ic, (-cl - cc) / ic, 0.0, 0.0,
        0.0, 0.0, 0.0, 0.0, 0.0, 1.0,
        0.0, 0.0, 0.0, 0.0, -kgb / mg, -cgb / mg,
    ]);
    let mut b = DMatrix::zeros(6, 2);
    b[(5, 0)] = cgb / mg;
    b[(1, 1)] = 1.0 / mb;
    StateSpace {
        a,
        b,
        c: first_output(6),
        d: DMatrix::zeros(1, 2),
        states: names(&["x_b", "x_b_dot", "x_c", "x_c_dot", "x_gy", "x_gy_dot"]),
        inputs: names(&["theta_m_dot [rad/s]", "M_w [N m]"]),
        outputs: names(&["x_b [rad]"]),
    }
    .with_lag_if(p, p.drive_time_constants[2], "gearbox", "theta_m_dot_ref [rad/s]")
}

/// Gyroscopes with eq. 3.77 in full; states [x_b, ẋ_b, x_c, ẋ_c, x_gy, ẋ_gy, θ_m] + speed inner loop
/// (the inner-loop state is the actual motor rate θ̇_m).
pub fn gyroscopes_eq377(p: &LinearParams) -> StateSpace {
    with_eq377(p, gyroscopes(p))
}

/// Gyroscopes as table 3.13 evidently computed them: eq. 3.77 in full, c_l = `gyro_hoist_damping_t313` and
/// c_gb = 2 ζ_gb √(k_gb (J_gb + M_gy)) (eq. 3.27 with the drive's whole inertia; C.1's 5.16e4 is 5 % of
/// √(k_gb M_gy) alone).
pub fn gyroscopes_t313(p: &LinearParams) -> StateSpace {
    let [_, _, igy] = p.gyro_inertias;
    let [_, _, kgb, _] = p.gyro_stiffness;
    let cgb = 2.0 * p.gearbox_damping_ratio * (kgb * (p.gearbox_inertia + igy)).sqrt();
    with_eq377(p, gyroscopes_with(p, p.gyro_hoist_damping_t313, cgb))
}

/// Adds θ_m = ∫θ̇_m as a state and the spring k_gb θ_m of eq. 3.77 to a C.8 model.
fn with_eq377(p: &LinearParams, lit: StateSpace) -> StateSpace {
    // Literal model: 7 states, the last the inner-loop rate w = θ̇_m with ẍ_gy ∋ c_gb/M_g · w (without the
    // inner loop, θ̇_m is the input itself and θ̇_m = u).
    let n = lit.order();
    let mut a = DMatrix::zeros(n + 1, n + 1);
    a.view_mut((0, 0), (n, n)).copy_from(&lit.a);
    let [_, _, igy] = p.gyro_inertias;
    let [_, _, kgb, _] = p.gyro_stiffness;
    let mg = p.gearbox_inertia + igy;
    a[(5, n)] = kgb / mg; // spring on θ_m
    let mut b = DMatrix::zeros(n + 1, lit.b.ncols());
    b.view_mut((0, 0), (n, lit.b.ncols())).copy_from(&lit.b);
    if p.actuator_lag {
        a[(n, n - 1)] = 1.0; // θ̇_m = w
    } else {
        b[(n, 0)] = 1.0; // θ̇_m = u
    }
    let mut c = DMatrix::zeros(1, n + 1);
    c[(0, 0)] = 1.0;
    let mut states = lit.states.clone();
    states.push("theta_m".into());
    StateSpace { a, b, c, d: lit.d.clone(), states, inputs: lit.inputs.clone(), outputs: lit.outputs.clone() }
}

/// How the COG-shifting sub-models are coupled (eq. 3.81, 3.82 cannot both hold with accelerations on both
/// sides: the mass matrix [[I, L M],[I/L, M]] is singular).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CogCoupling {
    /// Eq. 3.81 only: m_cog = m_g + L_cog M_b* ẍ_h with M_b* ẍ_h = F_h (F_cog = 0). The toolkit's default.
    RotationOnly,
    /// Eq. 3.82 only: F_cog = (I_b* + I_lb) ẍ_b / L_cog on the blade's translation, m_cog = m_g.
    TranslationOnly,
    /// Both, each with the other sub-model's acceleration computed without the coupling term.
    BothExplicit,
}

/// COG shifting, eq. 3.83–3.89 with the one-way coupling described in the module docs; states
/// [x_b, ẋ_b, x_c, ẋ_c (rotations), x_h, ẋ_h, x_lb, ẋ_lb, x_bm, ẋ_bm (translations)] + valve.
pub fn cog_shifting(p: &LinearParams) -> StateSpace {
    cog_shifting_with(p, CogCoupling::RotationOnly)
}

/// COG shifting with the coupling `coupling`; states as [`cog_shifting`].
pub fn cog_shifting_with(p: &LinearParams, coupling: CogCoupling) -> StateSpace {
    let [ic, irot, mbm, mb, mlb] = p.cog_masses;
    let [kc, kl, kg, kh, kbm, kp] = p.cog_stiffness;
    let [cc, cl, ch, cbm, cp] = p.cog_damping;
    let l = p.l_cog;
    // Gravity as a force along −z: F_g,b* = −M_b* g (with +M_b* g the loop has the opposite DC sign and the
    // study's PI of table 3.17 is unstable).
    let w = -mb * GRAVITY;
    // Generalised forces as rows over [10 states, d, M_w] (eq. 3.84–3.89; F_h is the cylinder force on the
    // blade, −(F_s,h + F_d,h)).
    const N: usize = 12;
    type Row = [f64; N];
    const D: usize = 10;
    const MW: usize = 11;
    let (xb, vb, xc, vc, xh, vh, xl, vl, xm, vm) = (0, 1, 2, 3, 4, 5, 6, 7, 8, 9);
    let row = |terms: &[(usize, f64)]| {
        let mut r = [0.0; N];
        for &(i, v) in terms {
            r[i] += v;
        }
        r
    };
    let lin = |terms: &[(f64, &Row)]| {
        let mut r = [0.0; N];
        for (c, t) in terms {
            for i in 0..N {
                r[i] += c * t[i];
            }
        }
        r
    };
    let f_h = row(&[(xh, -kh), (xl, kh), (D, kh), (vh, -ch), (vl, ch)]);
    let f_p = row(&[(xl, kp), (xm, -kp), (vl, cp), (vm, -cp)]);
    let f_bm = row(&[(xm, kbm), (vm, cbm)]);
    // Rotational forces other than m_cog: −M_w − k_l (x_b − x_c) − c_l (ẋ_b − ẋ_c) − k_g x_b.
    let r_rot = row(&[(MW, -1.0), (xb, -kl - kg), (xc, kl), (vb, -cl), (vc, cl)]);
    let m_g = row(&[(xh, w), (xl, -w)]);
    let r_crane = row(&[(xc, -kl - kc), (xb, kl), (vc, -cl - cc), (vb, cl)]);
    // Uncoupled accelerations.
    let acc_b_unc = lin(&[(1.0 / irot, &r_rot), (-1.0 / irot, &m_g)]);
    let acc_h_unc = lin(&[(1.0 / mb, &f_h)]);
    // I ẍ_b = R − m_cog, m_cog = m_g + L M_b ẍ_h; M_b ẍ_h = F_h − F_cog, F_cog = I ẍ_b / L.
    let (acc_b, acc_h) = match coupling {
        CogCoupling::RotationOnly => (lin(&[(1.0, &acc_b_unc), (-l * mb / irot, &acc_h_unc)]), acc_h_unc),
        CogCoupling::TranslationOnly => (acc_b_unc, lin(&[(1.0, &acc_h_unc), (-irot / (l * mb), &acc_b_unc)])),
        CogCoupling::BothExplicit => (
            lin(&[(1.0, &acc_b_unc), (-l * mb / irot, &acc_h_unc)]),
            lin(&[(1.0, &acc_h_unc), (-irot / (l * mb), &acc_b_unc)]),
        ),
    };
    let acc_c = lin(&[(1.0 / ic, &r_crane)]);
    let acc_l = lin(&[(-1.0 / mlb, &f_h), (-1.0 / mlb, &f_p)]);
    let acc_m = lin(&[(1.0 / mbm, &f_p), (-1.0 / mbm, &f_bm)]);
    let mut a = DMatrix::zeros(10, 10);
    let mut b = DMatrix::zeros(10, 2);
    for (pos, acc) in [(xb, acc_b), (xc, acc_c), (xh, acc_h), (xl, acc_l), (xm, acc_m)] {
        a[(pos, pos + 1)] = 1.0;
        for j in 0..10 {
            a[(pos + 1, j)] = acc[j];
        }
        b[(pos + 1, 0)] = acc[D];
        b[(pos + 1, 1)] = acc[MW];
    }
    StateSpace {
        a,
        b,
        c: first_output(10),
        d: DMatrix::zeros(1, 2),
        states: names(&["x_b", "x_b_dot", "x_c", "x_c_dot", "x_h", "x_h_dot", "x_lb", "x_lb_dot", "x_bm", "x_bm_dot"]),
        inputs: names(&["d [m]", "M_w [N m]"]),
        outputs: names(&["x_b [rad]"]),
    }
    .with_lag_if(p, p.valve_tau(), "valve", "d_ref [m]")
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Complex;

    /// Characteristic polynomial by Faddeev–LeVerrier (no eigen-solver involved), roots by Durand–Kerner:
    /// an eigenvalue computation independent of the Schur decomposition used by `StateSpace::poles`.
    fn independent_eigenvalues(a: &DMatrix<f64>) -> Vec<Complex<f64>> {
        let n = a.nrows();
        // Scale A by s so the roots are O(1) and the coefficients stay well-conditioned.
        let s = a.abs().max().max(1.0);
        let a = a / s;
        let mut coeffs = vec![1.0; n + 1]; // p(λ) = λⁿ + c₁ λⁿ⁻¹ + … + cₙ
        let mut m = DMatrix::<f64>::zeros(n, n);
        let id = DMatrix::<f64>::identity(n, n);
        for k in 1..=n {
            m = &a * &m + &id * coeffs[k - 1];
            let am = &a * &m;
            coeffs[k] = -am.trace() / k as f64;
        }
        let eval = |z: Complex<f64>| coeffs.iter().fold(Complex::new(0.0, 0.0), |acc, &c| acc * z + c);
        let mut roots: Vec<Complex<f64>> = (0..n).map(|k| Complex::new(0.4, 0.9).powi(k as i32)).collect();
        for _ in 0..5000 {
            let mut delta = 0.0;
            for i in 0..n {
                let mut den = Complex::new(1.0, 0.0);
                for j in 0..n {
                    if i != j {
                        den *= roots[i] - roots[j];
                    }
                }
                let step = eval(roots[i]) / den;
                roots[i] -= step;
                delta += step.norm();
            }
            if delta < 1e-15 {
                break;
            }
        }
        roots.into_iter().map(|r| r * s).collect()
    }

    #[test]
    fn xy_table_poles_match_an_independent_eigenvalue_computation_of_c1() {
        let p = LinearParams::default();
        let ss = ModelKind::XyTable.build(&p);
        // Appendix C.1 typed in again directly from table C.1 (φ_t = 101.95/135.84), plus the valve row.
        let (mc, mb, mlb, mcw) = (286e3, 114e3, 234e3, 125e3);
        let (kc, kl, kt, kh) = (19.5e6, 1.37e5, 4.74e5, 1.51e7);
        let (cc, cl, ct, ch) = (2.67e5, 1.02e4, 1.89e4, 3.93e5);
        let ph = (168.34 - 32.5 - 33.89) / (168.34 - 32.5);
        let tau = 1.0 / (2.0 * std::f64::consts::PI * 5.0);
        let mut a = DMatrix::<f64>::zeros(9, 9);
        a[(0, 1)] = 1.0;
        a[(1, 0)] = -kh / mb;
        a[(1, 1)] = -ch / mb;
        a[(1, 4)] = kh / mb;
        a[(1, 5)] = ch / mb;
        a[(1, 8)] = kh / mb;
        a[(2, 3)] = 1.0;
        a[(3, 2)] = -kh / mcw;
        a[(3, 3)] = -ch / mcw;
        a[(3, 4)] = kh / mcw;
        a[(3, 5)] = ch / mcw;
        a[(3, 8)] = -kh / mcw;
        a[(4, 5)] = 1.0;
        a[(5, 0)] = kh / mlb;
        a[(5, 1)] = ch / mlb;
        a[(5, 2)] = kh / mlb;
        a[(5, 3)] = ch / mlb;
        a[(5, 4)] = (-2.0 * kh - kt - kl) / mlb;
        a[(5, 5)] = (-2.0 * ch - ct - cl) / mlb;
        a[(5, 6)] = (ph * kt + kl) / mlb;
        a[(5, 7)] = (ph * ct + cl) / mlb;
        a[(6, 7)] = 1.0;
        a[(7, 4)] = (kt + kl) / mc;
        a[(7, 5)] = (ct + cl) / mc;
        a[(7, 6)] = (-ph * kt - kl - kc) / mc;
        a[(7, 7)] = (-ph * ct - cl - cc) / mc;
        a[(8, 8)] = -1.0 / tau;
        let mut indep = independent_eigenvalues(&a);
        let poles = ss.poles();
        assert_eq!(poles.len(), 9);
        // Every toolkit pole has an independent root within 1e-6 relative (Durand–Kerner on a degree-9
        // polynomial with simple roots converges to ~1e-12; 1e-6 leaves room for the coefficient rounding).
        for p in &poles {
            let (i, d) = indep
                .iter()
                .enumerate()
                .map(|(i, r)| (i, (r - p.value).norm()))
                .min_by(|a, b| a.1.partial_cmp(&b.1).unwrap())
                .unwrap();
            assert!(d < 1e-6 * p.value.norm().max(1.0), "pole {} unmatched (closest {})", p.value, indep[i]);
            indep.remove(i);
        }
        // Against table 3.4: the valve pole (31.4 rad/s) is exact by construction and the cylinder modes
        // (11.10, 15.60 rad/s) are within 5 %; the pendulum (1.47 in the table, 1.12 here) and the crane
        // mode (7.46 vs 8.36) differ — docs/controller-design.md explains why.
        let upper: Vec<f64> = poles.iter().filter(|p| p.value.im >= 0.0).map(|p| p.value.norm()).collect();
        for study in [31.4, 11.10, 15.60] {
            assert!(upper.iter().any(|w| (w - study).abs() < 0.05 * study), "{study} not in {upper:?}");
        }
    }

    #[test]
    fn every_model_is_stabilisable_and_controls_the_blade() {
        let p = LinearParams::default();
        for m in ModelKind::ALL {
            let ss = m.build(&p);
            let h = ss.hautus(&[0]);
            assert!(h.stabilisable, "{}: not stabilisable", m.name());
            // No pole in the open right half plane (the full gyroscope model has the neutral precession
            // angle, a pole at 0 to rounding).
            assert!(ss.poles().iter().all(|p| p.value.re < 1e-9), "{}: open-loop unstable", m.name());
            let modes = ss.eigenmodes(m.coordinates()).unwrap();
            assert!(!modes.is_empty());
            for mode in &modes {
                assert!(mode.amplitudes.iter().any(|(_, a)| (*a - 1.0).abs() < 1e-9));
            }
        }
    }

    #[test]
    fn the_full_gyroscope_model_reproduces_the_study_crossover() {
        // With eq. 3.77 in full the study's PID (table 3.14) crosses over at the study's BW 0.464 Hz: within
        // 10 % (the blade-roll damping here, ζ = 0.04, is half the study's 0.08, which shifts the phase but
        // hardly the gain near crossover). The closed loop is marginal, not unstable: the precession angle
        // is a neutral state (pole at 0) that x_b does not see.
        let ss = ModelKind::GyroscopesEq377.build(&LinearParams::default());
        let pid = PidGains { n: 10.0, ..ModelKind::GyroscopesEq377.study_pid() };
        let la = ss.analyse_loop(0, 0, &pid, 1e-3, 50.0, 400).unwrap();
        let fc = la.gain_crossover_hz.unwrap();
        assert!((fc - 0.464).abs() < 0.1 * 0.464, "crossover {fc}");
        assert!(la.marginal && !la.stable, "{:?}", la.closed_loop_poles);
        assert!(la.phase_margin_deg.unwrap() > 30.0 && la.gain_margin_db.unwrap() > 6.0);
    }

    #[test]
    fn the_study_xy_pid_has_margins_and_an_unstable_gain_is_reported_unstable() {
        let p = LinearParams::default();
        let ss = ModelKind::XyTable.build(&p);
        // The implemented controller has N = 10 (the study's ideal derivative has no realisation).
        let pid = PidGains { n: 10.0, ..ModelKind::XyTable.study_pid() };
        let la = ss.analyse_loop(0, 0, &pid, 1e-3, 50.0, 400).unwrap();
        assert!(la.stable, "study gains must give a stable loop: {:?}", la.closed_loop_poles);
        let pm = la.phase_margin_deg.expect("a gain crossover exists");
        assert!(pm > 0.0 && pm < 180.0, "PM {pm}");
        assert!(la.gain_crossover_hz.unwrap() > 0.1);
        // 30× the gain: the cylinder mode (−180° near 1.8 Hz) is above 0 dB ⇒ unstable, GM < 0.
        let hot = PidGains { kp: 30.0, ..pid };
        let la = ss.analyse_loop(0, 0, &hot, 1e-3, 50.0, 400).unwrap();
        assert!(!la.stable, "Kp = 30 must be unstable: {:?}", la.closed_loop_poles);
        assert!(la.gain_margin_db.is_some_and(|g| g < 0.0), "GM {:?}", la.gain_margin_db);
    }
}
