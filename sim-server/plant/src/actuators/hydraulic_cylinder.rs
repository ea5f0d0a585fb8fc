//! Hydraulic servo cylinder: servo valve + inner position loop as a first-order lag
//! d/d_ref = 1/(τs + 1), τ = 1/(2π f_bw), f_bw = 5 Hz (section 3.3.1, eq. 3.17). The reference is clamped to
//! the stroke limit; the lag is integrated exactly over a step (d ← r + (d − r)·e^(−h/τ)), so a step
//! reference gives exactly the analytic response at the sample times. When the load on the piston exceeds
//! the force limit, the relief valve lets the piston yield (the integrator moves it back to where the
//! cylinder force equals the limit).

/// Fixed parameters of one cylinder set.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cylinder {
    /// Time constant τ = 1/(2π f_bw) \[s\].
    pub time_constant: f64,
    /// Stroke limit ±d_max \[m\].
    pub stroke_limit: f64,
    /// Force limit ±F_max \[N\].
    pub force_limit: f64,
    /// Oil-column stiffness k_h [N/m].
    pub stiffness: f64,
    /// Damping c_h [N s/m].
    pub damping: f64,
    /// The plant step h the lag factor is cached for \[s\], and e^(−h/τ).
    pub cached_step: (f64, f64),
    /// The damper sees the piston rate: c_h(δ̇ − ḋ) instead of eq. 4.45's c_h δ̇ (`piston_rate_damping`).
    pub piston_rate_damping: bool,
}

/// e^(−h/τ), from the cache when h is the cached step.
pub fn lag_factor(cache: (f64, f64), h: f64, tau: f64) -> f64 {
    if cache.0 == h {
        cache.1
    } else {
        (-h / tau).exp()
    }
}

/// State of one piston.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct CylinderServo {
    /// Piston position d (stroke from neutral) \[m\].
    pub stroke: f64,
    /// Piston velocity over the last step [m/s].
    pub velocity: f64,
    /// Reference after clamping \[m\].
    pub reference: f64,
    /// Force on the driven body along the cylinder axis \[N\] (last step).
    pub force: f64,
    /// XY table: force of the counterweight-side cylinder on the same axis \[N\] (last step; eq. 4.48).
    pub counterweight_force: f64,
    /// The stroke or force limit was active during the last exchange.
    pub limited: bool,
    /// Piston stuck (fault): holds its stroke.
    pub stuck: bool,
}

impl Cylinder {
    /// With bandwidth `f_bw` \[Hz\].
    pub fn new(f_bw: f64, stroke_limit: f64, force_limit: f64, stiffness: f64, damping: f64) -> Self {
        Self {
            time_constant: 1.0 / (2.0 * std::f64::consts::PI * f_bw),
            stroke_limit,
            force_limit,
            stiffness,
            damping,
            cached_step: (f64::NAN, 0.0),
            piston_rate_damping: false,
        }
    }

    /// With the damper on the piston rate (`piston_rate_damping`).
    pub fn with_piston_rate_damping(mut self, on: bool) -> Self {
        self.piston_rate_damping = on;
        self
    }

    /// Cache the lag factor for plant step `h`.
    pub fn with_step(mut self, h: f64) -> Self {
        self.cached_step = (h, (-h / self.time_constant).exp());
        self
    }

    /// Clamp a reference to the stroke limit; returns (clamped, was_clamped).
    pub fn clamp_reference(&self, r: f64) -> (f64, bool) {
        let c = r.clamp(-self.stroke_limit, self.stroke_limit);
        (c, c != r)
    }

    /// Advance the servo lag by `h` towards its (clamped) reference.
    pub fn advance(&self, s: &mut CylinderServo, h: f64) {
        let old = s.stroke;
        if !s.stuck {
            let a = lag_factor(self.cached_step, h, self.time_constant);
            s.stroke = s.reference + (s.stroke - s.reference) * a;
            s.stroke = s.stroke.clamp(-self.stroke_limit, self.stroke_limit);
        }
        s.velocity = (s.stroke - old) / h;
    }

    /// The piston rate the damper sees [m/s]: `velocity` with `piston_rate_damping`, else 0 (eq. 4.45 as
    /// printed, c_h on the relative rate only).
    pub fn damper_piston_rate(&self, velocity: f64) -> f64 {
        if self.piston_rate_damping {
            velocity
        } else {
            0.0
        }
    }

    /// Piston position at which the cylinder load equals ±F_max (relief valve), given the joint deflection
    /// `x` along the axis (without the piston), its rate `xd` as the damper sees it (less the piston rate with
    /// `piston_rate_damping`) and the sign of the excess load.
    pub fn yield_stroke(&self, x: f64, xd: f64, sign: f64) -> f64 {
        // load = k(d − x) − c·xd = sign·F_max  ⇒  d = x + (sign·F_max + c·xd)/k
        (x + (sign * self.force_limit + self.damping * xd) / self.stiffness)
            .clamp(-self.stroke_limit, self.stroke_limit)
    }
}
