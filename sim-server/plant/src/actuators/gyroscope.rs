//! Gyroscope pair (AM4, HMC; section 2.4.4, eq. 4.64–4.65): n counter-rotating wheels with spin along
//! y^h, precessing about z^h (mirror-symmetric pair, one common precession angle θ_gy).
//!
//! - Motor speed loop: θ̇_m → θ̇_ref with lag τ = 0.098 s (table B.2), θ_m integrated.
//! - Precession (eq. 4.64): (I_gy + J_gb)·θ̈ = k_gb(θ_m − θ) + c_gb(θ̇_m − θ̇) − H_s·ω_x·cos θ.
//!   The last term is the gyroscopic reaction of the lower block's roll rate ω_x on the gimbal; the study
//!   leaves it out, it is kept here because without it the pair would create energy (the moment on the
//!   block does work n·H_s·θ̇·cos θ·ω_x that the motors must supply). Switch: `gimbal_reaction` (off is eq.
//!   4.64 as printed).
//! - Moment on the carrying body about its x axis (eq. 4.65): n·H_s·θ̇·cos θ — it vanishes at θ = 90° (the
//!   real saturation, never switched off). The body is the lower-block frame in the HMC and the yoke in AM4
//!   (section 2.4.4).
//! - Moment of the pair's net angular momentum when the body rotates (issue #13 item 6; neither the study nor
//!   eq. 4.65 has it): the pair holds h = (−n·H_s·sin θ, 0, 0) in body axes (eq. 4.65 is −ḣ_x), and Euler's
//!   equation of body + wheels, I·ω̇ + ω × I·ω = −ḣ − ω × h, adds −ω × h = (0, n·H_s·sin θ·ω_z,
//!   −n·H_s·sin θ·ω_y). It does no work (its power (−ω × h)·ω is 0); switch: `body_rotation_moment`.

/// Fixed parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gyroscope {
    /// Number of wheels n [-].
    pub count: f64,
    /// Spin angular momentum per wheel H_s = I_s·ω_s [N m s].
    pub spin_momentum: f64,
    /// I_gy + J_gb [kg m²].
    pub precession_inertia: f64,
    /// Gearbox stiffness [N m/rad].
    pub stiffness: f64,
    /// Gearbox damping [N m s/rad].
    pub damping: f64,
    /// Speed-loop time constant \[s\].
    pub time_constant: f64,
    /// Rate reference limit [rad/s].
    pub rate_limit: f64,
    /// Flag angle \[rad\].
    pub saturation_angle: f64,
    /// Include −ω × h (see the module doc).
    pub body_rotation_moment: bool,
    /// The moment follows the precession angle (eq. 4.65, 4.71); `false` is the study's idealised run of
    /// section 4.4.4, "the exerted moment is independent of the precession angle" (eq. 4.72).
    pub saturation: bool,
    /// The gimbal feels −H_s·ω_x·cos θ (see the module doc); `false` is eq. 4.64 as printed.
    pub gimbal_reaction: bool,
    /// Cached (h, e^(−h/τ)).
    pub cached_step: (f64, f64),
}

/// State of the pair.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct GyroscopeState {
    /// Precession angle θ_gy \[rad\].
    pub angle: f64,
    /// Precession rate θ̇_gy [rad/s].
    pub rate: f64,
    /// Motor angle θ_m \[rad\].
    pub motor_angle: f64,
    /// Motor rate θ̇_m [rad/s].
    pub motor_rate: f64,
    /// Rate reference after clamping [rad/s].
    pub reference: f64,
    /// Gearbox torque per wheel [N m] (last step).
    pub torque: f64,
    /// Current spin momentum per wheel [N m s] (decays after a spin-motor failure).
    pub spin_momentum: f64,
}

impl Gyroscope {
    /// Moment on the lower block about x^h, n·H_s·θ̇·cos θ [N m] (eq. 4.65).
    pub fn moment(&self, s: &GyroscopeState) -> f64 {
        self.count * s.spin_momentum * s.rate * self.projection(s.angle)
    }

    /// cos θ (eq. 4.65), or 1 without saturation (eq. 4.72).
    fn projection(&self, angle: f64) -> f64 {
        if self.saturation {
            angle.cos()
        } else {
            1.0
        }
    }

    /// Moment of the pair on the carrying body, body axes [N m], for the body's angular velocity `omega`
    /// (body axes) [rad/s]: eq. 4.65 about x plus, when enabled, −ω × h.
    pub fn body_moment(&self, s: &GyroscopeState, omega: &nalgebra::Vector3<f64>) -> nalgebra::Vector3<f64> {
        let mut m = nalgebra::Vector3::new(self.moment(s), 0.0, 0.0);
        if self.body_rotation_moment {
            let h = self.count * s.spin_momentum * s.angle.sin(); // |h_x|, h_x = −h
            m.y += h * omega.z;
            m.z -= h * omega.y;
        }
        m
    }

    /// Clamp a rate reference; returns (clamped, was_clamped).
    pub fn clamp_reference(&self, r: f64) -> (f64, bool) {
        let c = r.clamp(-self.rate_limit, self.rate_limit);
        (c, c != r)
    }

    /// Advance by `h` with the carrying body's roll rate `omega_x` (body axes) [rad/s].
    pub fn advance(&self, s: &mut GyroscopeState, omega_x: f64, h: f64) {
        let a = super::hydraulic_cylinder::lag_factor(self.cached_step, h, self.time_constant);
        s.motor_rate = s.reference + (s.motor_rate - s.reference) * a;
        s.motor_angle += h * s.motor_rate;
        s.torque = self.stiffness * (s.motor_angle - s.angle) + self.damping * (s.motor_rate - s.rate);
        let reaction = if self.gimbal_reaction { -s.spin_momentum * omega_x * self.projection(s.angle) } else { 0.0 };
        s.rate += h * (s.torque + reaction) / self.precession_inertia;
        s.angle += h * s.rate;
    }

    /// Motor power of the pair n·T·θ̇_m \[W\].
    pub fn power(&self, s: &GyroscopeState) -> f64 {
        self.count * s.torque * s.motor_rate
    }
}
