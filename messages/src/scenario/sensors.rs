//! `[sensors]`: the sensor model between the plant truth and `PlantState.measurement` (what a controller sees).
//!
//! Off by default: the measurement equals the truth. When on, each channel gets zero-mean Gaussian white
//! noise with the given standard deviation and the whole measurement is delayed by a whole number of
//! exchanges; the noise is drawn from a ChaCha8 stream seeded by `run.seed` (and `seed_offset`), so a run is
//! reproducible. Not from the study (it assumed perfect measurement); typical values: RTK-GNSS/total-station
//! root position 5–10 mm, encoders 0.1 mm, gyro encoder 1 mrad.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use super::{check_range, ScenarioError};

/// `[sensors]` section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct SensorParams {
    /// Sensor model on (false ⇒ measurement = truth, no delay).
    pub enabled: bool,
    /// Measurement delay \[s\], rounded to whole exchange intervals (0 = none).
    pub delay: f64,
    /// Noise standard deviation of the blade-root position, each G axis \[m\].
    pub root_position_noise: f64,
    /// Noise standard deviation of the blade-root velocity, each G axis [m/s].
    pub root_velocity_noise: f64,
    /// Noise standard deviation of every cylinder stroke \[m\].
    pub stroke_noise: f64,
    /// Noise standard deviation of the gyroscope precession angle \[rad\].
    pub gyro_angle_noise: f64,
    /// Noise standard deviation of the gyroscope precession rate [rad/s].
    pub gyro_rate_noise: f64,
    /// Noise standard deviation of the blade yaw \[rad\].
    pub yaw_noise: f64,
    /// Noise standard deviation of the blade yaw rate [rad/s].
    pub yaw_rate_noise: f64,
    /// Added to `run.seed` for the sensor-noise stream (so noise and turbulence are independent) [-].
    pub seed_offset: u64,
    /// Sensor dropout (fault): start time \[s\] of an interval during which no new measurement arrives and the
    /// controller keeps seeing the last one (`flags.sensor_dropout` set). Works with `enabled = false` too.
    pub dropout_start: f64,
    /// Length of the dropout interval \[s\] (0 = no dropout).
    pub dropout_duration: f64,
}

impl Default for SensorParams {
    fn default() -> Self {
        Self {
            enabled: false,
            delay: 0.0,
            root_position_noise: 0.005,
            root_velocity_noise: 0.005,
            stroke_noise: 1e-4,
            gyro_angle_noise: 1e-3,
            gyro_rate_noise: 1e-3,
            yaw_noise: 1e-4,
            yaw_rate_noise: 1e-4,
            seed_offset: 7919,
            dropout_start: 0.0,
            dropout_duration: 0.0,
        }
    }
}

impl SensorParams {
    /// Check ranges; errors name the key (`sensors.<field>`).
    pub fn validate(&self) -> Result<(), ScenarioError> {
        check_range("sensors.delay", self.delay, 0.0, 10.0)?;
        check_range("sensors.root_position_noise", self.root_position_noise, 0.0, 10.0)?;
        check_range("sensors.root_velocity_noise", self.root_velocity_noise, 0.0, 10.0)?;
        check_range("sensors.stroke_noise", self.stroke_noise, 0.0, 10.0)?;
        check_range("sensors.gyro_angle_noise", self.gyro_angle_noise, 0.0, 10.0)?;
        check_range("sensors.gyro_rate_noise", self.gyro_rate_noise, 0.0, 10.0)?;
        check_range("sensors.yaw_noise", self.yaw_noise, 0.0, 10.0)?;
        check_range("sensors.yaw_rate_noise", self.yaw_rate_noise, 0.0, 10.0)?;
        check_range("sensors.dropout_start", self.dropout_start, 0.0, 86_400.0)?;
        check_range("sensors.dropout_duration", self.dropout_duration, 0.0, 86_400.0)?;
        Ok(())
    }
}
