//! Actuators: hydraulic servo cylinders, motor-gearbox drives, the gyroscope pair.
//! Their states are integrated after the mechanical velocities of each plant step (Gauss–Seidel order),
//! so the gyroscope's precession reaction uses the new lower-block rate (keeps the skew gyroscopic
//! coupling stable with an explicit update).

pub mod gyroscope;
pub mod hydraulic_cylinder;
pub mod motor_gearbox;

pub use gyroscope::{Gyroscope, GyroscopeState};
pub use hydraulic_cylinder::{Cylinder, CylinderServo};
pub use motor_gearbox::{DriveState, MotorGearbox, VaneState};

/// Every actuator state of the plant (unused ones stay 0).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ActuatorState {
    /// XY-table pistons `[x^h, y^h]`.
    pub xy: [CylinderServo; 2],
    /// COG-shift piston.
    pub cog: CylinderServo,
    /// Gyroscope pair.
    pub gyro: GyroscopeState,
    /// Power-swivel motor.
    pub swivel: DriveState,
    /// Wind vanes.
    pub vane: VaneState,
    /// Accumulated UQC slip about z^h \[rad\].
    pub slip_angle: f64,
    /// Each actuator's mean power over the last exchange.
    pub power: ExchangePower,
}

/// Each actuator's mechanical power P = F v or T ω (eq. 2.13) averaged over the last exchange interval
/// \[W\]: the energy it delivered during the exchange divided by the interval (positive: the actuator does
/// work on the plant). Averaged rather than sampled because the references step once per exchange: a piston
/// moves fastest just after its reference steps and slowest at the exchange's end, so the power of the last
/// plant step reads low (by ≈ 12 % for a 5 Hz servo, 10 ms exchanges and 2 ms plant steps; test
/// `the_counterweight_cylinders_force_is_newton_s_second_law_on_the_counterweight`).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ExchangePower {
    /// XY table, blade-side cylinders `[x^h, y^h]`.
    pub xy: [f64; 2],
    /// XY table, counterweight-side (CWH) cylinders `[x^h, y^h]` (eq. 4.48).
    pub xy_counterweight: [f64; 2],
    /// COG-shift cylinder.
    pub cog: f64,
    /// Gyroscope pair's precession motors, n·T·θ̇_m.
    pub gyro: f64,
    /// Power-swivel motor.
    pub swivel: f64,
    /// Wind-vane drive.
    pub vanes: f64,
}
