//! The gyroscope precession-angle guard (`controller.gyro_angle_guard` θ_g, `controller.gyro_guard_braking_time`
//! T_b): the bounds every HMC controller puts on its precession-rate reference.
//!
//! - T_b = 0, the hard guard: no rate that drives |θ| further beyond θ_g. A pair that reaches the guard at
//!   θ̇ stops within the speed loop's τ = 0.098 s (table B.2), and its moment on the lower block,
//!   n·H_s·θ̇·cos θ (eq. 4.65), falls by as much in that time.
//! - T_b > 0, the braking guard (the default, 2 s): −(θ_g + θ)/T_b ≤ θ̇_ref ≤ (θ_g − θ)/T_b. Heading for a guard,
//!   the pair may move no faster than its distance to it over T_b, so it approaches the guard as e^(−t/T_b) and
//!   its moment decays over T_b instead of stepping (docs/controller-design.md §7.7).

/// The guard's parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AngleGuard {
    /// Guard angle θ_g \[rad\].
    pub angle: f64,
    /// Braking time T_b \[s\]; 0 = the hard guard.
    pub braking_time: f64,
}

impl AngleGuard {
    /// The bounds `(lo, hi)` on the precession-rate reference at precession angle `theta` \[rad\], in rad/s:
    /// lo ≤ 0 ≤ hi, ±∞ where nothing bounds it.
    pub fn bounds(&self, theta: f64) -> (f64, f64) {
        let (g, tb) = (self.angle, self.braking_time);
        if tb > 0.0 {
            (-(g + theta).max(0.0) / tb, (g - theta).max(0.0) / tb)
        } else if theta >= g {
            (f64::NEG_INFINITY, 0.0)
        } else if theta <= -g {
            (0.0, f64::INFINITY)
        } else {
            (f64::NEG_INFINITY, f64::INFINITY)
        }
    }

    /// `rate` \[rad/s\] within [`Self::bounds`] at `theta`.
    pub fn clamp(&self, theta: f64, rate: f64) -> f64 {
        let (lo, hi) = self.bounds(theta);
        rate.clamp(lo, hi)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const GUARD: f64 = 0.25;

    #[test]
    fn the_hard_guard_only_stops_a_rate_that_drives_the_pair_beyond_it() {
        let g = AngleGuard { angle: GUARD, braking_time: 0.0 };
        assert_eq!(g.bounds(0.0), (f64::NEG_INFINITY, f64::INFINITY));
        assert_eq!(g.bounds(GUARD - 1e-9), (f64::NEG_INFINITY, f64::INFINITY));
        assert_eq!(g.clamp(GUARD, 0.3), 0.0);
        assert_eq!(g.clamp(GUARD, -0.3), -0.3, "back from the guard is free");
        assert_eq!(g.clamp(-GUARD, -0.3), 0.0);
        assert_eq!(g.clamp(-GUARD, 0.3), 0.3);
    }

    #[test]
    fn the_braking_guard_bounds_the_rate_by_the_distance_to_the_guard_over_the_braking_time() {
        let g = AngleGuard { angle: GUARD, braking_time: 2.0 };
        // At the centre both guards are θ_g away: ±θ_g/T_b.
        assert_eq!(g.bounds(0.0), (-GUARD / 2.0, GUARD / 2.0));
        // 0.05 rad before the guard: 0.025 rad/s towards it, (θ_g + θ)/T_b = 0.225 rad/s back.
        let (lo, hi) = g.bounds(0.2);
        assert!((hi - 0.025).abs() < 1e-15 && (lo + 0.225).abs() < 1e-15, "{lo} {hi}");
        // At and beyond the guard nothing further; back is allowed.
        assert_eq!(g.bounds(GUARD).1, 0.0);
        assert_eq!(g.bounds(GUARD + 0.1).1, 0.0);
        assert_eq!(g.bounds(-GUARD - 0.1).0, 0.0);
        assert!(g.bounds(-GUARD - 0.1).1 > 0.0);
    }

    /// The analytic approach the bound allows: a pair that follows the largest rate it may, θ̇ = (θ_g − θ)/T_b,
    /// reaches θ_g − (θ_g − θ₀)·e^(−t/T_b) and never passes the guard (forward Euler at 10 ms against the
    /// exponential, within 0.1 % of the initial distance).
    #[test]
    fn a_pair_driven_at_the_bound_approaches_the_guard_exponentially_and_never_passes_it() {
        let g = AngleGuard { angle: GUARD, braking_time: 2.0 };
        let (h, theta0) = (0.01, 0.05);
        let mut theta = theta0;
        for k in 1..=1000 {
            theta += h * g.clamp(theta, 1.0);
            let t = k as f64 * h;
            let want = GUARD - (GUARD - theta0) * (-t / 2.0).exp();
            assert!(theta < GUARD, "passed the guard at t = {t}: {theta}");
            assert!((theta - want).abs() < 1e-3 * (GUARD - theta0), "t = {t}: {theta} vs {want}");
        }
    }
}
