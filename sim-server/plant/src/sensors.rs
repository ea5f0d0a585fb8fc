//! Sensor model: what the controller sees in `PlantState.measurement`. Off by default (measurement =
//! truth). When `[sensors].enabled`: Gaussian white noise per channel (ChaCha8 stream seeded with
//! `run.seed + sensors.seed_offset`, so runs are reproducible) and a delay of a whole number of exchanges.
//! The RNG state and the delay buffer are part of [`crate::PlantState`].

use std::collections::VecDeque;

use hmc_messages::scenario::Scenario;
use hmc_messages::Measurement;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

use crate::integrator::PlantState;
use crate::PlantModel;

/// RNG and delay line.
#[derive(Debug, Clone, PartialEq)]
pub struct SensorState {
    /// Noise stream.
    pub rng: ChaCha8Rng,
    /// Measurements waiting for their delay (oldest first).
    pub buffer: VecDeque<Measurement>,
    /// Delay in exchanges.
    pub delay: usize,
    /// True while a sensor dropout holds the last measurement.
    pub dropout: bool,
}

impl SensorState {
    /// Fresh state for `scenario`.
    pub fn new(scenario: &Scenario) -> Self {
        let delay = (scenario.sensors.delay / scenario.run.exchange_interval).round() as usize;
        Self {
            rng: ChaCha8Rng::seed_from_u64(scenario.run.seed.wrapping_add(scenario.sensors.seed_offset)),
            buffer: VecDeque::with_capacity(delay + 2),
            delay,
            dropout: false,
        }
    }
}

fn noise(rng: &mut ChaCha8Rng, sigma: f64) -> f64 {
    if sigma <= 0.0 {
        return 0.0;
    }
    match Normal::new(0.0, sigma) {
        Ok(n) => n.sample(rng),
        Err(_) => 0.0,
    }
}

/// True when `time` \[s\] falls in the scenario's sensor-dropout interval `[dropout_start, dropout_start +
/// dropout_duration)`.
pub fn in_dropout(p: &hmc_messages::scenario::SensorParams, time: f64) -> bool {
    p.dropout_duration > 0.0 && time >= p.dropout_start && time < p.dropout_start + p.dropout_duration
}

/// Compute `s.measurement` for the current state.
pub fn update(model: &PlantModel, s: &mut PlantState) {
    let p = &model.scenario.sensors;
    // Dropout: no new sample arrives; the controller keeps the last measurement (what a held sensor bus
    // value looks like), and the flag tells it so.
    s.sensors.dropout = in_dropout(p, s.time);
    if s.sensors.dropout {
        return;
    }
    let truth = crate::observe::truth_measurement(model, s);
    if !p.enabled {
        s.measurement = truth;
        return;
    }
    let r = &mut s.sensors.rng;
    let mut m = truth;
    for k in 0..3 {
        m.root_position[k] += noise(r, p.root_position_noise);
        m.root_velocity[k] += noise(r, p.root_velocity_noise);
    }
    for k in 0..2 {
        m.xy_strokes[k] += noise(r, p.stroke_noise);
    }
    m.cog_shift_stroke += noise(r, p.stroke_noise);
    m.gyro_angle += noise(r, p.gyro_angle_noise);
    m.gyro_rate += noise(r, p.gyro_rate_noise);
    m.blade_yaw += noise(r, p.yaw_noise);
    m.blade_yaw_rate += noise(r, p.yaw_rate_noise);
    // The relative root-to-hub measurement of a moving hub (issue #20): its own noise, drawn after every
    // other channel so a fixed-hub run draws exactly the stream it always did.
    if let Some(e) = m.hub_error.as_mut() {
        for x in e.iter_mut() {
            *x += noise(r, p.root_position_noise);
        }
    }
    if let Some(v) = m.hub_velocity.as_mut() {
        for x in v.iter_mut() {
            *x += noise(r, p.root_velocity_noise);
        }
    }
    s.sensors.buffer.push_back(m);
    // Until the line is full the first measurement is repeated (the sensor's first sample).
    s.measurement = if s.sensors.buffer.len() > s.sensors.delay {
        s.sensors.buffer.pop_front().unwrap_or_default()
    } else {
        s.sensors.buffer.front().cloned().unwrap_or_default()
    };
}
