//! # hmc-linear — linear systems: the one state-space type of the plant's linearisation and the design toolkit
//!
//! [`StateSpace`] (ẋ = A x + B u, y = C x + D u, with names) with its poles, eigenmodes, Hautus tests and
//! frequency responses, and the loop of a plant with a PID ([`PidGains`]): Bode data, gain and phase margins,
//! bandwidth and closed-loop stability (study §3.5, [`LoopAnalysis`]).
//!
//! Who builds one: `hmc_plant::linearise` (the 6-DOF plant around an operating point; its `LinearModel`
//! carries a [`StateSpace`] and the mechanical mass data for its modes) and `hmc_control::design::models`
//! (the study's 1-DOF models of chapter 3 and appendix C). Nothing here knows either: plain linear algebra,
//! no I/O.

use nalgebra::{Complex, DMatrix, DVector};

type C64 = Complex<f64>;

/// A linear-algebra step that failed (singular matrix, no convergence, an invalid request), with context.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("linear analysis: {0}")]
pub struct LinearError(pub String);

/// The PID's frequency response C(jω) = K_p (1 + 1/(T_i jω) + T_d jω/(1 + T_d jω/N)), ω in rad/s; T_i = 0 or
/// T_d = 0 drop the term, N = ∞ is the ideal derivative (study eq. 3.90).
pub fn pid_response(kp: f64, ti: f64, td: f64, n: f64, omega: f64) -> Complex<f64> {
    let s = Complex::new(0.0, omega);
    let one = Complex::new(1.0, 0.0);
    let mut c = one;
    if ti > 0.0 {
        c += one / (s * ti);
    }
    if td > 0.0 {
        c += if n.is_finite() { s * td / (one + s * (td / n)) } else { s * td };
    }
    c * kp
}

/// The unit eigenvector of `a` for its eigenvalue `lambda`, by inverse iteration with a shift just off λ:
/// (A − μI) v_{k+1} = v_k, four steps from a fixed start (the design toolkit's modes and the plant's).
pub fn eigenvector(a: &DMatrix<C64>, lambda: C64) -> Result<DVector<C64>, LinearError> {
    let n = a.nrows();
    let mu = lambda + C64::new(1e-9 * (1.0 + lambda.norm()), 1e-9 * (1.0 + lambda.norm()));
    let lu = (a - DMatrix::<C64>::identity(n, n) * mu).lu();
    let mut v = DVector::<C64>::from_fn(n, |i, _| C64::new(1.0 + i as f64 * 0.1, 0.3));
    for _ in 0..4 {
        v = lu.solve(&v).ok_or_else(|| LinearError("singular inverse iteration".into()))?;
        let nv = v.norm();
        if !(nv.is_finite() && nv > 0.0) {
            return Err(LinearError("inverse iteration diverged".into()));
        }
        v /= C64::new(nv, 0.0);
    }
    Ok(v)
}

/// ẋ = A x + B u, y = C x + D u, with names for reports.
#[derive(Debug, Clone)]
pub struct StateSpace {
    /// System matrix A (n × n).
    pub a: DMatrix<f64>,
    /// Input matrix B (n × m).
    pub b: DMatrix<f64>,
    /// Output matrix C (p × n).
    pub c: DMatrix<f64>,
    /// Feed-through D (p × m).
    pub d: DMatrix<f64>,
    /// State names (n), e.g. `x_b`, `x_b_dot`.
    pub states: Vec<String>,
    /// Input names (m), e.g. `d_ref [m]`, `F_w [N]`.
    pub inputs: Vec<String>,
    /// Output names (p).
    pub outputs: Vec<String>,
}

/// One pole λ with its damping ratio and frequency.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pole {
    /// λ [1/s].
    pub value: C64,
    /// Damping ratio ζ = −Re λ/|λ| [-] (1 for a real pole, 0 for λ = 0).
    pub damping: f64,
    /// Natural frequency |λ|/(2π) \[Hz\] (the study's tables list this "f").
    pub frequency_hz: f64,
}

impl Pole {
    fn new(value: C64) -> Self {
        let r = value.norm();
        Self {
            value,
            damping: if r > 0.0 { -value.re / r } else { 0.0 },
            frequency_hz: r / (2.0 * std::f64::consts::PI),
        }
    }
}

/// An eigenmode: a pole (upper half plane or real) and the relative amplitudes of the state coordinates.
#[derive(Debug, Clone)]
pub struct Mode {
    /// The pole.
    pub pole: Pole,
    /// Natural period 2π/|Im λ| for an oscillatory mode, 1/|λ| time constant for a real one \[s\].
    pub period: f64,
    /// |v_i| / max |v_j| over the listed coordinates (name, amplitude) — the study's tables 3.3, 3.6, ....
    pub amplitudes: Vec<(String, f64)>,
}

/// Result of the Hautus tests (study theorem 1).
#[derive(Debug, Clone)]
pub struct Hautus {
    /// rank [A − λI, B] = n for every eigenvalue.
    pub controllable: bool,
    /// rank [A − λI, B] = n for every eigenvalue with Re λ ≥ 0.
    pub stabilisable: bool,
    /// Every eigenvalue with the rank it gave.
    pub ranks: Vec<(C64, usize)>,
    /// The state dimension n.
    pub n: usize,
}

/// PID gains for an analysis: C(s) = K_p (1 + 1/(T_i s) + T_d s/(1 + T_d s/N)); T_i = 0 or T_d = 0 drop
/// the term, N = ∞ is the ideal derivative of study eq. 3.90.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PidGains {
    /// K_p [output unit / error unit].
    pub kp: f64,
    /// T_i \[s\].
    pub ti: f64,
    /// T_d \[s\].
    pub td: f64,
    /// Derivative filter ratio N [-].
    pub n: f64,
}

/// A PID's state-space realisation (A_c, B_c, C_c, D_c).
type Realisation = (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>, f64);

impl PidGains {
    /// C(jω), ω in rad/s.
    pub fn response(&self, omega: f64) -> C64 {
        pid_response(self.kp, self.ti, self.td, self.n, omega)
    }

    /// A state-space realisation (A_c, B_c, C_c, D_c) of the PID (proper only with a finite N).
    fn realisation(&self) -> Result<Realisation, LinearError> {
        // u = K_p e + (K_p/T_i) x_i + K_p N (e − x_d), ẋ_i = e, ẋ_d = (e − x_d)/τ, τ = T_d/N.
        let mut ac = Vec::new();
        let mut bc = Vec::new();
        let mut cc = Vec::new();
        let mut dc = self.kp;
        let with_i = self.ti > 0.0;
        let with_d = self.td > 0.0;
        if with_d && !self.n.is_finite() {
            return Err(LinearError("an ideal derivative (N = ∞) has no state-space realisation".into()));
        }
        let nc = with_i as usize + with_d as usize;
        let mut a = DMatrix::zeros(nc, nc);
        let mut i = 0;
        if with_i {
            ac.push(0.0);
            bc.push(1.0);
            cc.push(self.kp / self.ti);
            i += 1;
        }
        if with_d {
            let tau = self.td / self.n;
            a[(i, i)] = -1.0 / tau;
            bc.push(1.0 / tau);
            cc.push(-self.kp * self.n);
            dc += self.kp * self.n;
        }
        let _ = ac;
        Ok((a, DMatrix::from_column_slice(nc, 1, &bc), DMatrix::from_row_slice(1, nc, &cc), dc))
    }
}

/// One frequency of a Bode analysis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodePoint {
    /// Frequency \[Hz\].
    pub frequency_hz: f64,
    /// Plant |G| \[dB\].
    pub plant_db: f64,
    /// Plant ∠G, unwrapped \[deg\].
    pub plant_deg: f64,
    /// Open loop |L| = |C G| \[dB\].
    pub loop_db: f64,
    /// Open loop ∠L, unwrapped \[deg\].
    pub loop_deg: f64,
    /// Closed loop |T| = |L/(1 + L)| \[dB\].
    pub closed_db: f64,
}

/// One crossover of the open loop L = C G: a gain margin \[dB\] at a phase crossover (∠L = −180° mod 360°), or a
/// phase margin \[deg\] at a gain crossover (|L| = 1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Crossover {
    /// Gain margin −20 log₁₀|L| \[dB\], or phase margin 180° + ∠L wrapped into (−180°, 180°] \[deg\].
    pub margin: f64,
    /// Frequency \[Hz\].
    pub frequency_hz: f64,
}

/// Margins, bandwidth and closed-loop stability of plant × PID.
///
/// With several crossovers the reported margin is the one MATLAB's `margin` reports (the study's tool, §4:
/// "Matlab/Simulink"): the gain margin nearest 0 dB and the phase margin nearest 0° in absolute value, the
/// phase margin wrapped into (−180°, 180°]. A gain crossover with ∠L ≈ 0° (PM ≈ ±180°) is therefore never
/// the one reported. All crossovers are kept in `gain_margins` / `phase_margins`; stability is decided from
/// the closed-loop poles, not from the margins.
#[derive(Debug, Clone)]
pub struct LoopAnalysis {
    /// Gain margin nearest 0 dB over all phase crossovers \[dB\]; None = no phase crossover (∞).
    pub gain_margin_db: Option<f64>,
    /// Frequency of that phase crossover \[Hz\].
    pub phase_crossover_hz: Option<f64>,
    /// Phase margin nearest 0° over all gain crossovers \[deg\]; None = no gain crossover.
    pub phase_margin_deg: Option<f64>,
    /// Frequency of that gain crossover \[Hz\] (the study's "BW", see docs/controller-design.md).
    pub gain_crossover_hz: Option<f64>,
    /// Every phase crossover on the grid with its gain margin, in frequency order.
    pub gain_margins: Vec<Crossover>,
    /// Every gain crossover on the grid with its phase margin, in frequency order.
    pub phase_margins: Vec<Crossover>,
    /// Closed-loop bandwidth: first frequency where |T| falls below −3 dB \[Hz\] (None if never on the grid).
    pub bandwidth_hz: Option<f64>,
    /// All closed-loop poles strictly in the left half plane (Re λ < −1e-9·max|λ|).
    pub stable: bool,
    /// Not stable, but no pole has Re λ > 1e-9·max|λ|: a pole on the imaginary axis, typically the PID
    /// integrator cancelled by a plant zero at s = 0 (the gyroscope model of eq. C.8).
    pub marginal: bool,
    /// Closed-loop poles (plant + PID states; with N = ∞ the ideal derivative acts on ẏ = C A x).
    pub closed_loop_poles: Vec<Pole>,
    /// The Bode data the margins were read from.
    pub bode: Vec<BodePoint>,
}

impl StateSpace {
    /// State dimension n.
    pub fn order(&self) -> usize {
        self.a.nrows()
    }

    /// Index of the first state whose name starts with `prefix`.
    pub fn state_index(&self, prefix: &str) -> Result<usize, LinearError> {
        first_named(&self.states, prefix, "state")
    }

    /// Index of the first input whose name starts with `prefix`.
    pub fn input_index(&self, prefix: &str) -> Result<usize, LinearError> {
        first_named(&self.inputs, prefix, "input")
    }

    /// Index of the first output whose name starts with `prefix`.
    pub fn output_index(&self, prefix: &str) -> Result<usize, LinearError> {
        first_named(&self.outputs, prefix, "output")
    }

    /// Row of C of the first output whose name starts with `prefix`, as a column (y = rowᵀ x).
    pub fn output_row(&self, prefix: &str) -> Result<DVector<f64>, LinearError> {
        Ok(self.c.row(self.output_index(prefix)?).transpose())
    }

    /// Eigenvalues of A, sorted by |λ| then by Im λ (conjugates together, upper first).
    pub fn poles(&self) -> Vec<Pole> {
        let mut p: Vec<Pole> = self.a.complex_eigenvalues().iter().map(|&l| Pole::new(l)).collect();
        p.sort_by(|x, y| {
            x.value
                .norm()
                .partial_cmp(&y.value.norm())
                .unwrap_or(std::cmp::Ordering::Equal)
                .then(y.value.im.partial_cmp(&x.value.im).unwrap_or(std::cmp::Ordering::Equal))
        });
        p
    }

    /// Eigenmodes: one per real pole and per conjugate pair, with the relative amplitude of each state named
    /// in `coordinates` (typically the positions), from the eigenvector found by inverse iteration.
    pub fn eigenmodes(&self, coordinates: &[&str]) -> Result<Vec<Mode>, LinearError> {
        let idx: Vec<usize> = coordinates
            .iter()
            .map(|c| self.states.iter().position(|s| s == c).ok_or_else(|| LinearError(format!("no state named {c}"))))
            .collect::<Result<_, _>>()?;
        let ac: DMatrix<C64> = self.a.map(|v| C64::new(v, 0.0));
        let mut modes = Vec::new();
        for pole in self.poles() {
            if pole.value.im < 0.0 {
                continue;
            }
            let lambda = pole.value;
            let v = eigenvector(&ac, lambda)?;
            let amps: Vec<f64> = idx.iter().map(|&i| v[i].norm()).collect();
            let max = amps.iter().cloned().fold(0.0, f64::max).max(f64::MIN_POSITIVE);
            let period = if lambda.im.abs() > 1e-12 {
                2.0 * std::f64::consts::PI / lambda.im.abs()
            } else if lambda.norm() > 0.0 {
                1.0 / lambda.norm()
            } else {
                f64::INFINITY
            };
            modes.push(Mode {
                pole,
                period,
                amplitudes: coordinates.iter().zip(amps).map(|(c, a)| (c.to_string(), a / max)).collect(),
            });
        }
        Ok(modes)
    }

    /// Hautus tests for the inputs `inputs` (column indices of B).
    pub fn hautus(&self, inputs: &[usize]) -> Hautus {
        let n = self.order();
        let b = DMatrix::from_fn(n, inputs.len(), |i, j| self.b[(i, inputs[j])]);
        let scale = self.a.norm().max(b.norm()).max(1.0);
        let mut ranks = Vec::new();
        let (mut controllable, mut stabilisable) = (true, true);
        for pole in self.poles() {
            let l = pole.value;
            let m = DMatrix::<C64>::from_fn(n, n + inputs.len(), |i, j| {
                if j < n {
                    C64::new(self.a[(i, j)], 0.0) - if i == j { l } else { C64::new(0.0, 0.0) }
                } else {
                    C64::new(b[(i, j - n)], 0.0)
                }
            });
            let rank = m.svd(false, false).rank(1e-10 * scale);
            if rank < n {
                controllable = false;
                if l.re >= 0.0 {
                    stabilisable = false;
                }
            }
            ranks.push((l, rank));
        }
        Hautus { controllable, stabilisable, ranks, n }
    }

    /// G(jω) from input `input` to output `output`, ω in rad/s.
    pub fn response(&self, input: usize, output: usize, omega: f64) -> Result<C64, LinearError> {
        let n = self.order();
        let m = DMatrix::<C64>::from_fn(n, n, |i, j| {
            (if i == j { C64::new(0.0, omega) } else { C64::new(0.0, 0.0) }) - C64::new(self.a[(i, j)], 0.0)
        });
        let b = DVector::<C64>::from_fn(n, |i, _| C64::new(self.b[(i, input)], 0.0));
        let x = m
            .lu()
            .solve(&b)
            .ok_or_else(|| LinearError(format!("jωI − A singular at ω = {omega} rad/s (a pole on the axis)")))?;
        let mut g = C64::new(self.d[(output, input)], 0.0);
        for i in 0..n {
            g += x[i] * self.c[(output, i)];
        }
        Ok(g)
    }

    /// Closed loop of this plant (input `input` → output `output`) with the PID on e = r − y: poles.
    ///
    /// With an ideal derivative (N = ∞, study eq. 3.90) the derivative of the error is −ẏ = −C A x, which
    /// needs C B = 0 (relative degree ≥ 2 from the input, true for every model here: the input enters
    /// through an actuator lag); otherwise the loop is algebraic and an error is returned.
    pub fn closed_loop_poles(&self, input: usize, output: usize, pid: &PidGains) -> Result<Vec<Pole>, LinearError> {
        if pid.td > 0.0 && !pid.n.is_finite() {
            return self.closed_loop_poles_ideal_derivative(input, output, pid);
        }
        let (ac, bc, cc, dc) = pid.realisation()?;
        let n = self.order();
        let nc = ac.nrows();
        let bu = self.b.column(input).into_owned();
        let cy = self.c.row(output).into_owned();
        // ẋ = A x + B (C_c x_c + D_c (−C y x)), ẋ_c = A_c x_c + B_c (−C y x).
        let mut a = DMatrix::zeros(n + nc, n + nc);
        a.view_mut((0, 0), (n, n)).copy_from(&(&self.a - &bu * &cy * dc));
        a.view_mut((0, n), (n, nc)).copy_from(&(&bu * &cc));
        a.view_mut((n, 0), (nc, n)).copy_from(&(-&bc * &cy));
        a.view_mut((n, n), (nc, nc)).copy_from(&ac);
        let mut p: Vec<Pole> = a.complex_eigenvalues().iter().map(|&l| Pole::new(l)).collect();
        p.sort_by(|x, y| x.value.norm().partial_cmp(&y.value.norm()).unwrap_or(std::cmp::Ordering::Equal));
        Ok(p)
    }

    fn closed_loop_poles_ideal_derivative(
        &self,
        input: usize,
        output: usize,
        pid: &PidGains,
    ) -> Result<Vec<Pole>, LinearError> {
        let n = self.order();
        let bu = self.b.column(input).into_owned();
        let cy = self.c.row(output).into_owned();
        let cb = (&cy * &bu)[(0, 0)];
        let scale = (cy.norm() * bu.norm()).max(f64::MIN_POSITIVE);
        if cb.abs() > 1e-12 * scale || self.d[(output, input)] != 0.0 {
            return Err(LinearError(
                "an ideal derivative needs C B = 0 and D = 0 (otherwise the loop is algebraic)".into(),
            ));
        }
        // u = K_p (−C x) + (K_p/T_i) x_i + K_p T_d (−C A x), ẋ_i = −C x (reference 0).
        let with_i = pid.ti > 0.0;
        let nc = with_i as usize;
        let k_row = -(&cy * pid.kp) - (&cy * &self.a) * (pid.kp * pid.td);
        let mut a = DMatrix::zeros(n + nc, n + nc);
        a.view_mut((0, 0), (n, n)).copy_from(&(&self.a + &bu * &k_row));
        if with_i {
            for i in 0..n {
                a[(i, n)] = bu[i] * pid.kp / pid.ti;
                a[(n, i)] = -cy[i];
            }
        }
        let mut p: Vec<Pole> = a.complex_eigenvalues().iter().map(|&l| Pole::new(l)).collect();
        p.sort_by(|x, y| x.value.norm().partial_cmp(&y.value.norm()).unwrap_or(std::cmp::Ordering::Equal));
        Ok(p)
    }

    /// Bode data, margins, bandwidth and closed-loop stability of this plant × `pid` from `input` to
    /// `output`, on `points_per_decade` log-spaced frequencies between `f_min` and `f_max` \[Hz\].
    pub fn analyse_loop(
        &self,
        input: usize,
        output: usize,
        pid: &PidGains,
        f_min: f64,
        f_max: f64,
        points_per_decade: usize,
    ) -> Result<LoopAnalysis, LinearError> {
        if !(f_min > 0.0 && f_max > f_min && points_per_decade >= 10) {
            return Err(LinearError(format!(
                "frequency grid {f_min}..{f_max} Hz with {points_per_decade}/decade is invalid"
            )));
        }
        let decades = (f_max / f_min).log10();
        let npts = (decades * points_per_decade as f64).ceil() as usize + 1;
        let mut bode = Vec::with_capacity(npts);
        let (mut gp_prev, mut lp_prev): (Option<f64>, Option<f64>) = (None, None);
        for k in 0..npts {
            let f = f_min * 10f64.powf(k as f64 / points_per_decade as f64);
            let w = 2.0 * std::f64::consts::PI * f;
            let g = self.response(input, output, w)?;
            let l = pid.response(w) * g;
            let t = l / (C64::new(1.0, 0.0) + l);
            let gp = unwrap(gp_prev, g.arg().to_degrees());
            let lp = unwrap(lp_prev, l.arg().to_degrees());
            gp_prev = Some(gp);
            lp_prev = Some(lp);
            bode.push(BodePoint {
                frequency_hz: f,
                plant_db: db(g.norm()),
                plant_deg: gp,
                loop_db: db(l.norm()),
                loop_deg: lp,
                closed_db: db(t.norm()),
            });
        }
        let (mut gms, mut pms, mut bw) = (Vec::new(), Vec::new(), None);
        for w in bode.windows(2) {
            let (a, b) = (w[0], w[1]);
            let frac = |ya: f64, yb: f64, y: f64| if yb != ya { (y - ya) / (yb - ya) } else { 0.0 };
            let lerp_f =
                |t: f64| 10f64.powf(a.frequency_hz.log10() + t * (b.frequency_hz.log10() - a.frequency_hz.log10()));
            // Phase crossovers: ∠L crosses −180° + k·360°.
            let ka = ((a.loop_deg + 180.0) / 360.0).floor();
            let kb = ((b.loop_deg + 180.0) / 360.0).floor();
            if ka != kb {
                let level = -180.0 + 360.0 * ka.max(kb);
                let t = frac(a.loop_deg, b.loop_deg, level);
                let margin = -(a.loop_db + t * (b.loop_db - a.loop_db));
                gms.push(Crossover { margin, frequency_hz: lerp_f(t) });
            }
            // Gain crossovers: |L| crosses 0 dB.
            if (a.loop_db >= 0.0) != (b.loop_db >= 0.0) {
                let t = frac(a.loop_db, b.loop_db, 0.0);
                let phase = a.loop_deg + t * (b.loop_deg - a.loop_deg);
                let margin = (phase + 180.0).rem_euclid(360.0);
                let margin = if margin > 180.0 { margin - 360.0 } else { margin };
                pms.push(Crossover { margin, frequency_hz: lerp_f(t) });
            }
            let minus3 = -3.0103;
            if bw.is_none() && a.closed_db >= minus3 && b.closed_db < minus3 {
                bw = Some(lerp_f(frac(a.closed_db, b.closed_db, minus3)));
            }
        }
        // MATLAB `margin`: the margins nearest 0 (dB, deg) in absolute value.
        let nearest = |v: &[Crossover]| {
            v.iter()
                .copied()
                .min_by(|x, y| x.margin.abs().partial_cmp(&y.margin.abs()).unwrap_or(std::cmp::Ordering::Equal))
        };
        let gm = nearest(&gms);
        let pm = nearest(&pms);
        let closed = self.closed_loop_poles(input, output, pid)?;
        let scale = closed.iter().map(|p| p.value.norm()).fold(1.0, f64::max);
        let tol = 1e-9 * scale;
        let stable = closed.iter().all(|p| p.value.re < -tol);
        let marginal = !stable && closed.iter().all(|p| p.value.re <= tol);
        Ok(LoopAnalysis {
            gain_margin_db: gm.map(|c| c.margin),
            phase_crossover_hz: gm.map(|c| c.frequency_hz),
            phase_margin_deg: pm.map(|c| c.margin),
            gain_crossover_hz: pm.map(|c| c.frequency_hz),
            gain_margins: gms,
            phase_margins: pms,
            bandwidth_hz: bw,
            stable,
            marginal,
            closed_loop_poles: closed,
            bode,
        })
    }

    /// This system with a first-order lag 1/(τ s + 1) in series with input `input` (the actuators' inner
    /// loops, study eq. 3.17 / 3.23): a new last state `name` follows the new input `input_name`.
    pub fn with_input_lag(&self, input: usize, tau: f64, name: &str, input_name: &str) -> StateSpace {
        let n = self.order();
        let m = self.b.ncols();
        let mut a = DMatrix::zeros(n + 1, n + 1);
        a.view_mut((0, 0), (n, n)).copy_from(&self.a);
        for i in 0..n {
            a[(i, n)] = self.b[(i, input)];
        }
        a[(n, n)] = -1.0 / tau;
        let mut b = DMatrix::zeros(n + 1, m);
        b.view_mut((0, 0), (n, m)).copy_from(&self.b);
        for i in 0..n {
            b[(i, input)] = 0.0;
        }
        b[(n, input)] = 1.0 / tau;
        let mut c = DMatrix::zeros(self.c.nrows(), n + 1);
        c.view_mut((0, 0), (self.c.nrows(), n)).copy_from(&self.c);
        let mut states = self.states.clone();
        states.push(name.to_string());
        let mut inputs = self.inputs.clone();
        inputs[input] = input_name.to_string();
        StateSpace { a, b, c, d: self.d.clone(), states, inputs, outputs: self.outputs.clone() }
    }
}

fn db(x: f64) -> f64 {
    20.0 * x.max(1e-300).log10()
}

fn unwrap(prev: Option<f64>, principal: f64) -> f64 {
    match prev {
        None => principal,
        Some(p) => {
            let mut v = principal;
            while v - p > 180.0 {
                v -= 360.0;
            }
            while v - p < -180.0 {
                v += 360.0;
            }
            v
        }
    }
}

/// Index of the first of `names` starting with `prefix`, or an error listing them.
fn first_named(names: &[String], prefix: &str, what: &str) -> Result<usize, LinearError> {
    names
        .iter()
        .position(|n| n.starts_with(prefix))
        .ok_or_else(|| LinearError(format!("no {what} {prefix:?} in {names:?}")))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A mass-spring-damper m ẍ + c ẋ + k x = u: G(s) = 1/(m s² + c s + k), poles −ζω ± jω√(1−ζ²).
    fn msd(m: f64, c: f64, k: f64) -> StateSpace {
        StateSpace {
            a: DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -k / m, -c / m]),
            b: DMatrix::from_row_slice(2, 1, &[0.0, 1.0 / m]),
            c: DMatrix::from_row_slice(1, 2, &[1.0, 0.0]),
            d: DMatrix::zeros(1, 1),
            states: vec!["x".into(), "x_dot".into()],
            inputs: vec!["u".into()],
            outputs: vec!["x".into()],
        }
    }

    #[test]
    fn inputs_and_outputs_are_found_by_name_prefix() {
        let mut ss = msd(2.0, 0.4, 50.0);
        ss.outputs = vec!["root x [m]".into(), "root y [m]".into()];
        ss.c = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, 3.0]);
        assert_eq!(ss.input_index("u").ok(), Some(0));
        assert_eq!(ss.state_index("x_dot").ok(), Some(1));
        assert_eq!(ss.output_index("root y").ok(), Some(1));
        assert_eq!(ss.output_row("root y").ok(), Some(DVector::from_column_slice(&[0.0, 3.0])));
        let e = ss.output_index("gyro").expect_err("no such output");
        assert!(e.0.contains("gyro") && e.0.contains("root x [m]"), "{}", e.0);
    }

    #[test]
    fn mass_spring_damper_poles_and_response_are_analytic() {
        let (m, c, k) = (2.0, 0.4, 50.0);
        let ss = msd(m, c, k);
        let wn = (k / m).sqrt();
        let zeta = c / (2.0 * (k * m).sqrt());
        let p = ss.poles();
        // Eigenvalues from a 2×2 Schur decomposition: rounding-level agreement, 1e-12 relative.
        assert!(
            (p[0].damping - zeta).abs() < 1e-12 && (p[0].frequency_hz * 2.0 * std::f64::consts::PI - wn).abs() < 1e-12
        );
        for w in [0.1, 3.0, 5.0, 40.0] {
            let g = ss.response(0, 0, w).unwrap();
            let exact = C64::new(1.0, 0.0) / C64::new(k - m * w * w, c * w);
            assert!((g - exact).norm() < 1e-12 * exact.norm());
        }
        let h = ss.hautus(&[0]);
        assert!(h.controllable && h.stabilisable);
    }

    #[test]
    fn an_ideal_pid_on_a_mass_spring_damper_has_the_analytic_closed_loop_poles() {
        // G = 1/(m s² + c s + k), C = K_p (1 + 1/(T_i s) + T_d s): 1 + C G = 0 ⇔
        // m s³ + (c + K_p T_d) s² + (k + K_p) s + K_p/T_i = 0.
        let (m, c, k) = (2.0, 0.4, 50.0);
        let pid = PidGains { kp: 20.0, ti: 0.5, td: 0.1, n: f64::INFINITY };
        let ss = msd(m, c, k);
        let poles = ss.closed_loop_poles(0, 0, &pid).unwrap();
        assert_eq!(poles.len(), 3);
        let cubic = |z: C64| ((z * m + (c + pid.kp * pid.td)) * z + (k + pid.kp)) * z + pid.kp / pid.ti;
        for p in &poles {
            // Roots of a cubic with O(10) coefficients from a 3×3 eigenproblem: 1e-9 of the polynomial's scale.
            assert!(cubic(p.value).norm() < 1e-9 * (k + pid.kp) * p.value.norm().max(1.0), "{}", p.value);
        }
        // A finite N → ∞ realisation converges to the same poles (the filter pole itself goes to −∞).
        let filtered = ss.closed_loop_poles(0, 0, &PidGains { n: 1e6, ..pid }).unwrap();
        for p in &poles {
            assert!(filtered.iter().any(|q| (q.value - p.value).norm() < 1e-4 * p.value.norm()), "{}", p.value);
        }
        // Relative degree 1 (C B ≠ 0): an ideal derivative makes the loop algebraic, an error not a panic.
        let lag = StateSpace {
            a: DMatrix::from_row_slice(1, 1, &[-1.0]),
            b: DMatrix::from_row_slice(1, 1, &[1.0]),
            c: DMatrix::from_row_slice(1, 1, &[1.0]),
            d: DMatrix::zeros(1, 1),
            states: vec!["x".into()],
            inputs: vec!["u".into()],
            outputs: vec!["y".into()],
        };
        assert!(lag.closed_loop_poles(0, 0, &pid).is_err());
    }

    #[test]
    fn margins_of_a_known_loop() {
        // Plant 1/(s+1)³ with P gain K: phase −180° at ω = √3 where |G| = 1/8 ⇒ GM = 8/K; K = 4 ⇒ 6.02 dB.
        // Realised as three first-order lags in series.
        let mut ss = StateSpace {
            a: DMatrix::from_row_slice(1, 1, &[-1.0]),
            b: DMatrix::from_row_slice(1, 1, &[1.0]),
            c: DMatrix::from_row_slice(1, 1, &[1.0]),
            d: DMatrix::zeros(1, 1),
            states: vec!["x1".into()],
            inputs: vec!["u".into()],
            outputs: vec!["y".into()],
        };
        ss = ss.with_input_lag(0, 1.0, "x2", "u").with_input_lag(0, 1.0, "x3", "u");
        let pid = PidGains { kp: 4.0, ti: 0.0, td: 0.0, n: 10.0 };
        let la = ss.analyse_loop(0, 0, &pid, 1e-3, 1e2, 2000).unwrap();
        let gm = la.gain_margin_db.unwrap();
        // Linear interpolation on a 2000/decade grid: ≪ 0.01 dB.
        assert!((gm - 20.0 * 2f64.log10()).abs() < 0.01, "GM {gm}");
        assert!((la.phase_crossover_hz.unwrap() - 3f64.sqrt() / (2.0 * std::f64::consts::PI)).abs() < 1e-3);
        assert!(la.stable);
        // K = 9 > 8: unstable, negative gain margin.
        let la = ss.analyse_loop(0, 0, &PidGains { kp: 9.0, ..pid }, 1e-3, 1e2, 2000).unwrap();
        assert!(!la.stable && la.gain_margin_db.unwrap() < 0.0);
    }
}
