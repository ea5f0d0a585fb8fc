//! Following a moving hub (issue #20, `[controller.hub_tracking]`): which root error the HMC loops act on and
//! the optional feed-forward of the measured hub motion onto the XY table.
//!
//! - tracking on (default): e₁ = `measurement.hub_error`, the measured root-to-hub error (noise and delay of
//!   the sensor model on the relative measurement); without a moving hub the field is absent and
//!   e₁ = p_hub − p̂_root as always.
//! - tracking off: e₁ = p_hub,0 − p̂_root against the nominal hub (`blade_root.target` minus
//!   `blade_root.target_displacement`), a controller that only knows where the hub should be.
//! - feed-forward: u_ff = K·(d̂_hub + T·v̂_hub) in G (x, y), d̂_hub = ê₁ + p̂_root − p_hub,0 the measured hub
//!   displacement, v̂_hub the measured hub velocity; added to the XY-table stroke references after rotating
//!   into H like the error.
//! - per axis (`axes`): an axis of G that does not track acts on its error against the nominal hub and gets
//!   no feed-forward.

use hmc_messages::scenario::hub::HubTrackingParams;
use hmc_messages::PlantState;

/// The hub-tracking part of a controller.
#[derive(Debug, Clone, PartialEq)]
pub struct HubTracking {
    /// Per axis of G: follow the hub (`enabled` and `axes`).
    track: [bool; 3],
    gain: f64,
    lead: f64,
}

impl HubTracking {
    /// From `[controller.hub_tracking]`.
    pub fn new(p: &HubTrackingParams) -> Self {
        Self { track: p.axes.map(|a| a && p.enabled), gain: p.feedforward_gain, lead: p.feedforward_lead }
    }

    /// The root error e₁ in G \[m\] the loops act on.
    pub fn error(&self, state: &PlantState) -> [f64; 3] {
        let m = &state.measurement;
        let Some(d) = state.blade_root.target_displacement else {
            // The fixed hub: e₁ = p_hub − p̂_root as always.
            let t = state.blade_root.target;
            return [t[0] - m.root_position[0], t[1] - m.root_position[1], t[2] - m.root_position[2]];
        };
        let t = state.blade_root.target;
        std::array::from_fn(|i| match (self.track[i], m.hub_error) {
            (true, Some(e)) => e[i],
            // Against the nominal hub p_hub,0 = target − displacement (or the true hub while the measurement
            // has no relative error yet).
            (true, None) => t[i] - m.root_position[i],
            (false, _) => t[i] - d[i] - m.root_position[i],
        })
    }

    /// The XY feed-forward in G `[x, y]` \[m\] (0 when off or without a moving hub).
    pub fn feedforward(&self, state: &PlantState) -> [f64; 2] {
        let m = &state.measurement;
        let (true, Some(e), Some(v), Some(d)) =
            (self.gain != 0.0, m.hub_error, m.hub_velocity, state.blade_root.target_displacement)
        else {
            return [0.0; 2];
        };
        let t = state.blade_root.target;
        let mut out = [0.0; 2];
        for i in (0..2).filter(|&i| self.track[i]) {
            let nominal = t[i] - d[i];
            let hub = e[i] + m.root_position[i] - nominal;
            out[i] = self.gain * (hub + self.lead * v[i]);
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn moving(hub_d: [f64; 3], root: [f64; 3], noise: f64) -> PlantState {
        let nominal = [41.87, -28.62, 150.0];
        let mut s = PlantState::default();
        s.blade_root.target = [nominal[0] + hub_d[0], nominal[1] + hub_d[1], nominal[2] + hub_d[2]];
        s.blade_root.target_displacement = Some(hub_d);
        s.blade_root.target_velocity = Some([0.1, 0.0, 0.0]);
        s.measurement.root_position = root;
        let e = [
            s.blade_root.target[0] - root[0] + noise,
            s.blade_root.target[1] - root[1],
            s.blade_root.target[2] - root[2],
        ];
        s.measurement.hub_error = Some(e);
        s.measurement.hub_velocity = Some([0.1, 0.0, 0.0]);
        s
    }

    #[test]
    fn tracking_uses_the_relative_measurement_and_off_the_nominal_hub() {
        let root = [41.80, -28.62, 150.02];
        let s = moving([0.2, 0.05, 0.0], root, 0.003);
        let on = HubTracking::new(&HubTrackingParams::default());
        assert_eq!(on.error(&s), s.measurement.hub_error.unwrap());
        let off = HubTracking::new(&HubTrackingParams { enabled: false, ..Default::default() });
        let e = off.error(&s);
        assert!((e[0] - (41.87 - 41.80)).abs() < 1e-12 && (e[2] + 0.02).abs() < 1e-12, "{e:?}");
        // The fixed hub: both are the old p_hub − p̂_root.
        let mut fixed = PlantState::default();
        fixed.blade_root.target = [41.87, -28.62, 150.0];
        fixed.measurement.root_position = root;
        assert_eq!(on.error(&fixed), off.error(&fixed));
    }

    #[test]
    fn the_feedforward_is_the_measured_hub_motion() {
        let s = moving([0.2, 0.05, 0.0], [41.80, -28.62, 150.02], 0.0);
        let p = HubTrackingParams { feedforward_gain: 0.5, feedforward_lead: 2.0, ..Default::default() };
        let u = HubTracking::new(&p).feedforward(&s);
        assert!((u[0] - 0.5 * (0.2 + 2.0 * 0.1)).abs() < 1e-12 && (u[1] - 0.5 * 0.05).abs() < 1e-12, "{u:?}");
        assert_eq!(HubTracking::new(&HubTrackingParams::default()).feedforward(&s), [0.0; 2]);
        // An axis that does not track gets no feed-forward.
        let y_only = HubTracking::new(&HubTrackingParams { axes: [false, true, true], ..p });
        let u = y_only.feedforward(&s);
        assert!(u[0] == 0.0 && (u[1] - 0.5 * 0.05).abs() < 1e-12, "{u:?}");
    }

    #[test]
    fn an_axis_that_does_not_track_aims_at_the_nominal_hub() {
        let root = [41.80, -28.62, 150.02];
        let s = moving([0.2, 0.05, 0.01], root, 0.003);
        let all = HubTracking::new(&HubTrackingParams::default()).error(&s);
        let none = HubTracking::new(&HubTrackingParams { enabled: false, ..Default::default() }).error(&s);
        let y_z = HubTracking::new(&HubTrackingParams { axes: [false, true, true], ..Default::default() }).error(&s);
        assert_eq!(y_z, [none[0], all[1], all[2]], "x against the nominal hub, y and z the measured error");
        assert!((y_z[0] - (41.87 - 41.80)).abs() < 1e-12, "{y_z:?}");
        // `enabled = false` overrides the axes.
        let off = HubTracking::new(&HubTrackingParams { enabled: false, axes: [true; 3], ..Default::default() });
        assert_eq!(off.error(&s), none);
    }
}
