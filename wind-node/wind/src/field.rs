//! The wind field seen by the blade: turbulence box, TurbSim file, steady or step flow, in the global frame G.

use hmc_messages::scenario::{wind::WindModel, Scenario, WindParams};

use crate::flowbox::FlowBox;
use crate::turbulence::{generate, TurbulenceSpec};
use crate::{bts, WindError};

/// Built once from the scenario; [`WindField::velocity`] is then a pure, allocation-free function of (t, p).
#[derive(Debug, Clone)]
pub struct WindField {
    kind: Kind,
    /// Unit vector of the mean wind in G (horizontal).
    e_wind: [f64; 3],
    /// Lateral unit vector in G, e_z × e_wind (TurbSim's +y, to the left looking downwind).
    e_lat: [f64; 3],
    /// Box centre in G [m] (lateral/along-wind origin of the box).
    center: [f64; 3],
    mean_speed: f64,
}

#[derive(Debug, Clone)]
enum Kind {
    Uniform { speed: f64 },
    Step { speed: f64, delta: f64, t0: f64, rise: f64 },
    Box(FlowBox),
}

impl WindField {
    /// The field of the scenario's `[wind]` section. Kaimal boxes are seeded with `run.seed + wind.seed_offset`
    /// and as long as `wind.box_duration` (or the run). A `bts` file that is missing or malformed is an error.
    pub fn from_scenario(s: &Scenario) -> Result<Self, WindError> {
        let w = &s.wind;
        match w.model {
            WindModel::Steady => Ok(Self::steady(w.mean_speed, w.direction)),
            WindModel::Step => Ok(Self::step(w.mean_speed, w.step_delta, w.step_time, w.step_rise_time, w.direction)),
            WindModel::Kaimal => {
                let spec = TurbulenceSpec::from_params(w, s.run.duration, s.run.seed);
                Ok(Self::from_box(generate(&spec)?, w.box_center, w.direction))
            }
            WindModel::Bts => Self::from_bts_file(w),
        }
    }

    fn from_bts_file(w: &WindParams) -> Result<Self, WindError> {
        let b = bts::read(&w.bts_file)?;
        let flow = b.to_flow_box(w.mean_speed);
        Ok(Self::from_box(flow, w.box_center, w.direction))
    }

    /// Steady uniform flow of `speed` [m/s] blowing towards `direction` [rad from +x towards +y].
    pub fn steady(speed: f64, direction: f64) -> Self {
        Self::with_kind(Kind::Uniform { speed }, speed, [0.0; 3], direction)
    }

    /// Uniform flow `speed` until `t0`, then ramping linearly over `rise` seconds to `speed + delta` [m/s].
    pub fn step(speed: f64, delta: f64, t0: f64, rise: f64, direction: f64) -> Self {
        Self::with_kind(Kind::Step { speed, delta, t0, rise: rise.max(0.0) }, speed, [0.0; 3], direction)
    }

    /// Frozen turbulence from a box whose centre line passes through `center` (G, \[m\]); the box's
    /// heights are absolute, its lateral coordinate is measured from `center` along e_z × e_wind.
    pub fn from_box(b: FlowBox, center: [f64; 3], direction: f64) -> Self {
        let u = b.advection_speed;
        Self::with_kind(Kind::Box(b), u, center, direction)
    }

    fn with_kind(kind: Kind, mean_speed: f64, center: [f64; 3], direction: f64) -> Self {
        let (s, c) = direction.sin_cos();
        Self { kind, e_wind: [c, s, 0.0], e_lat: [-s, c, 0.0], center, mean_speed }
    }

    /// Mean wind speed (advection speed of a box) [m/s].
    pub fn mean_speed(&self) -> f64 {
        self.mean_speed
    }

    /// Unit vector of the mean wind direction in G.
    pub fn direction(&self) -> [f64; 3] {
        self.e_wind
    }

    /// The turbulence box, if the field has one.
    pub fn flow_box(&self) -> Option<&FlowBox> {
        match &self.kind {
            Kind::Box(b) => Some(b),
            _ => None,
        }
    }

    /// Undisturbed wind velocity at time `t` \[s\] and point `p_global` (G, \[m\]), in G [m/s].
    ///
    /// Frozen turbulence (Taylor): a point a distance s downstream of the box plane sees at time t what passed
    /// the plane at t − s/U. The box is periodic in time.
    #[inline]
    pub fn velocity(&self, t: f64, p_global: [f64; 3]) -> [f64; 3] {
        let (u, v, w) = match &self.kind {
            Kind::Uniform { speed } => (*speed, 0.0, 0.0),
            Kind::Step { speed, delta, t0, rise } => {
                let frac = if t < *t0 {
                    0.0
                } else if *rise > 0.0 {
                    ((t - t0) / rise).min(1.0)
                } else {
                    1.0
                };
                (speed + delta * frac, 0.0, 0.0)
            }
            Kind::Box(b) => {
                let d = [p_global[0] - self.center[0], p_global[1] - self.center[1]];
                let s = d[0] * self.e_wind[0] + d[1] * self.e_wind[1];
                let l = d[0] * self.e_lat[0] + d[1] * self.e_lat[1];
                let tau = t - s / b.advection_speed;
                let [u, v, w] = b.sample(tau, l, p_global[2]);
                (u, v, w)
            }
        };
        [u * self.e_wind[0] + v * self.e_lat[0], u * self.e_wind[1] + v * self.e_lat[1], w]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn steady_flow_points_along_the_direction_and_steps_at_the_step_time() {
        let f = WindField::steady(12.0, std::f64::consts::FRAC_PI_2);
        let v = f.velocity(3.0, [1.0, 2.0, 150.0]);
        // cos(π/2) is 6e-17, not 0: compare to 1e-12.
        assert!(v[0].abs() < 1e-12 && (v[1] - 12.0).abs() < 1e-12 && v[2] == 0.0);
        let s = WindField::step(10.0, 5.0, 100.0, 10.0, 0.0);
        assert_eq!(s.velocity(99.9, [0.0; 3])[0], 10.0);
        assert!((s.velocity(105.0, [0.0; 3])[0] - 12.5).abs() < 1e-12);
        assert_eq!(s.velocity(200.0, [0.0; 3])[0], 15.0);
    }

    #[test]
    fn frozen_turbulence_arrives_downstream_after_s_over_u() {
        // A box with a single moving feature: u(τ) = 10 + τ on a 2 × 2 grid, period 100 s.
        let (ny, nz, nt) = (2, 2, 1000);
        let mut data = vec![0.0f32; nt * ny * nz * 3];
        for it in 0..nt {
            for p in 0..ny * nz {
                data[(it * ny * nz + p) * 3] = 10.0 + 0.1 * it as f32;
            }
        }
        let b = FlowBox {
            ny,
            nz,
            nt,
            dy: 10.0,
            dz: 10.0,
            dt: 0.1,
            y_first: -5.0,
            z_first: 145.0,
            advection_speed: 10.0,
            data,
        };
        let f = WindField::from_box(b, [0.0, 0.0, 150.0], 0.0);
        // 20 m downstream at t = 30 s sees the plane's τ = 28 s: u = 38 (f32 storage: 1e-4).
        let v = f.velocity(30.0, [20.0, 0.0, 150.0]);
        assert!((v[0] - 38.0).abs() < 1e-4, "{v:?}");
    }
}
