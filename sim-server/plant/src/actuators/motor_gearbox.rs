//! Electric motor + gearbox drives (section 3.3.2, tables 3.2, B.2, B.3): the motor's inner loop is a
//! first-order lag with time constant τ (eq. 3.23: a position loop for the vanes and, by default, the swivel
//! — appendix B.2, `plant.power_swivel.inner_loop`; a speed loop for the gyroscopes and the swivel's
//! `speed` reading), the gearbox a torsion spring k_gb with damping c_gb to the driven inertia.

/// Fixed parameters of a drive.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotorGearbox {
    /// Gearbox stiffness k_gb [N m/rad].
    pub stiffness: f64,
    /// Gearbox damping c_gb [N m s/rad].
    pub damping: f64,
    /// Driven inertia [kg m²] (vanes; the swivel drives the yoke through the UQC joint).
    pub inertia: f64,
    /// Inner-loop time constant τ \[s\].
    pub time_constant: f64,
    /// Reference limit (rate [rad/s] or angle \[rad\]).
    pub reference_limit: f64,
    /// The inner loop follows an angle reference (eq. 3.23 on θ_m) rather than a rate reference.
    pub position_loop: bool,
    /// Cached (h, e^(−h/τ)).
    pub cached_step: (f64, f64),
}

/// Power-swivel motor: motor angle θ_m and rate.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct DriveState {
    /// Motor angle after the gearbox θ_m \[rad\] (the joint's rest angle).
    pub motor_angle: f64,
    /// Motor rate θ̇_m [rad/s].
    pub motor_rate: f64,
    /// Reference after clamping: angle \[rad\] (position loop) or rate [rad/s] (speed loop).
    pub reference: f64,
    /// Gearbox torque on the yoke about z^h [N m] (last step).
    pub torque: f64,
}

/// Wind-vane drive (position loop) and vane angle.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct VaneState {
    /// Motor angle θ_m \[rad\].
    pub motor_angle: f64,
    /// Motor rate [rad/s].
    pub motor_rate: f64,
    /// Vane angle about z^h θ_v \[rad\].
    pub angle: f64,
    /// Vane rate [rad/s].
    pub rate: f64,
    /// Angle reference after clamping \[rad\].
    pub reference: f64,
    /// Gearbox torque on the vanes [N m] (reaction −torque on the lower block).
    pub torque: f64,
}

impl MotorGearbox {
    /// Clamp a reference; returns (clamped, was_clamped).
    pub fn clamp_reference(&self, r: f64) -> (f64, bool) {
        let c = r.clamp(-self.reference_limit, self.reference_limit);
        (c, c != r)
    }

    /// Speed loop: θ̇_m → reference with lag τ (exact over `h`), θ_m integrated.
    pub fn advance_speed(&self, s: &mut DriveState, h: f64) {
        let a = super::hydraulic_cylinder::lag_factor(self.cached_step, h, self.time_constant);
        s.motor_rate = s.reference + (s.motor_rate - s.reference) * a;
        s.motor_angle += h * s.motor_rate;
    }

    /// Gearbox torque on a driven inertia at (θ, θ̇) from the motor at (θ_m, θ̇_m) (eq. 4.64 form).
    pub fn torque(&self, motor_angle: f64, motor_rate: f64, angle: f64, rate: f64) -> f64 {
        self.stiffness * (motor_angle - angle) + self.damping * (motor_rate - rate)
    }

    /// The swivel's inner loop: [`Self::advance_position`] or [`Self::advance_speed`] by `position_loop`.
    pub fn advance_drive(&self, s: &mut DriveState, h: f64) {
        if self.position_loop {
            self.advance_position(s, h);
        } else {
            self.advance_speed(s, h);
        }
    }

    /// Position loop (eq. 3.23): θ_m → reference with lag τ (exact over `h`), θ̇_m its change over the step.
    pub fn advance_position(&self, s: &mut DriveState, h: f64) {
        let a = super::hydraulic_cylinder::lag_factor(self.cached_step, h, self.time_constant);
        let old = s.motor_angle;
        s.motor_angle = s.reference + (s.motor_angle - s.reference) * a;
        s.motor_rate = (s.motor_angle - old) / h;
    }

    /// Position loop (vanes): θ_m → reference with lag τ, then the vane inertia driven through the gearbox
    /// (symplectic Euler).
    pub fn advance_vane(&self, s: &mut VaneState, h: f64) {
        let a = super::hydraulic_cylinder::lag_factor(self.cached_step, h, self.time_constant);
        let old = s.motor_angle;
        s.motor_angle = s.reference + (s.motor_angle - s.reference) * a;
        s.motor_rate = (s.motor_angle - old) / h;
        s.torque = self.torque(s.motor_angle, s.motor_rate, s.angle, s.rate);
        s.rate += h * s.torque / self.inertia;
        s.angle += h * s.rate;
    }
}
