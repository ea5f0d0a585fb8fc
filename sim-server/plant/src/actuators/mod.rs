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
}
