//! The scheduled HMC (`[controller.scheduling]`, docs/STUDY.md): the study's four loops (XY-table PIDs,
//! gyroscope PID, COG-shift PI; [`crate::HmcController`], whose loop code steps them here too, the additions
//! passed in as adjustments of its errors, bounds and outputs) with five additions, each off at its zero value.
//!
//! 1. **Gyroscope parking.** The COG-shift PI drives the precession angle to
//!    θ_park = θ_p · sign(s) · ramp((|s| − s_0)/(s_lim − s_0)) instead of 0 (s measured counterweight stroke,
//!    s_lim its stroke limit). Why: the counterweight at s carries −s M_cw2 g about x^h; once it is at its
//!    stroke limit a growing roll moment can only go to the gyroscopes, whose angular impulse is
//!    ∫ n H_s θ̇ cos θ dt = n H_s (sin θ_a − sin θ_b) (eq. 4.65 integrated). Gusts drive θ towards −sign(s)
//!    (a counterweight at +y^h means a positive wind roll moment; the gyroscopes then supply the negative
//!    excess, θ̇ < 0), so a pair parked at +sign(s)·θ_p has n H_s (sin θ_p + sin θ_guard) for the gust instead
//!    of n H_s sin θ_guard. The steady state is unchanged: the gyroscopes carry no steady moment.
//! 2. **Gain scheduling on the gyroscope angle.** The gyroscope PID computes a moment-equivalent rate u and
//!    the reference is θ̇ = u / max(cos θ, c_min), so the roll loop's gain n H_s θ̇ cos θ / e_φ stays the
//!    designed one at large angles (the PID's bounds are scaled by the same factor, so its anti-windup sees
//!    the rate limit and the angle guard).
//! 3. **Yaw compensation of the x^h loop.** The measured yaw γ moves the root by ℓ sin γ along x (root at
//!    −ℓ y^b from the blade COG, ℓ = `root_lever_arm`): the stroke reference gets −k_γ ℓ sin γ − k_γ̇ ℓ γ̇ cos γ
//!    (rotated into H like the error) on top of the x^h PID, capped at `yaw_limit` along x.
//!
//! 4. **Wind-moment feed-forward to the gyroscopes** (`feedforward = true`): the high-pass part of the measured
//!    roll moment m_w = M_x cos γ + M_y sin γ, through the lead that cancels the speed loop, as
//!    [`crate::FeedForwardController`] computes it (gains from `[controller.feedforward]`), added to the
//!    gyroscope PID's moment-equivalent rate: u = PID(e_φ) − k_gy lead(m_w − LP(m_w))/(n H_s).
//!
//! 5. **Soft angle guard** (`soft_guard_angle` θ_s, `soft_guard_gain` k_s): beyond |θ| = θ_s the roll error
//!    becomes e_φ − k_s sign(θ)(|θ| − θ_s). When the counterweight is at its stroke limit and the wind roll
//!    moment stays above what it can carry (100 t · g · 4 m / 1.84 ≈ 2.1 MN m at the blade, docs/STUDY.md),
//!    no actuator can hold the root height; the study's loop then runs the pair into the hard 80° guard,
//!    after which every further gust reaches the root unopposed. With the soft guard the loop settles
//!    short of it, accepting k_s ℓ of root error per radian beyond θ_s, and keeps authority both ways.
//!
//! The recommended setting (docs/STUDY.md, the `controllers` study, case `hmc-sched`): feed-forward on,
//! k_γ = 0.5 capped at 0.2 m, θ_s = 40°, k_s = 0.01; parking and gain scheduling off (both tried, both worse).
//!
//! With every addition at zero the commands are the HMC's, bit for bit (tested).

use hmc_messages::scenario::controller::SchedulingParams;
use hmc_messages::scenario::Scenario;
use hmc_messages::{Command, PlantState, WindLoads};

use crate::filters::Tustin;
use crate::hmc::{clipped_to_the_plant, hmc_command, Adjust, HmcLoops};
use crate::step_guard::{Exchange, StepGuard};
use crate::{ControlError, Controller};

/// The HMC loops with gyroscope parking, gain scheduling on the gyroscope angle, yaw compensation, gyroscope
/// feed-forward and a soft angle guard (module docs).
#[derive(Debug, Clone)]
pub struct ScheduledHmcController {
    loops: HmcLoops,
    /// Rate limit of the gyroscope reference [rad/s²].
    gyro_rate_limit: f64,
    p: SchedulingParams,
    steps: StepGuard,
    seq: u64,
    park: f64,
    ff: Option<GyroFeedForward>,
    loads: Option<WindLoads>,
}

/// The gyroscope share of the wind-moment feed-forward: −k_gy lead(m_w − LP(m_w))/(n H_s) [rad/s], with the
/// low-pass LP (time constant T_c) and the lead (τ s + 1)/(τ s/N + 1) discretised by Tustin.
#[derive(Debug, Clone)]
struct GyroFeedForward {
    /// k_gy/(n H_s) [rad/(N m s)].
    gain: f64,
    low_pass: Tustin,
    lead: Tustin,
}

impl ScheduledHmcController {
    /// Build from a whole scenario: the `[controller]` loops (output limits clipped to the plant's actuator
    /// limits, as [`crate::HmcController::from_scenario`]) and `[controller.scheduling]`.
    pub fn new(s: &Scenario) -> Result<Self, ControlError> {
        let c = clipped_to_the_plant(s);
        c.scheduling.validate().map_err(|e| ControlError::Parameter(e.to_string()))?;
        let h = s.run.exchange_interval;
        let loops = HmcLoops::new(&c, h)?;
        if c.scheduling.park_angle > 0.0 && !(c.scheduling.park_start < loops.cog_limit) {
            return Err(ControlError::Parameter(format!(
                "controller.scheduling.park_start = {} m must be below the counterweight stroke limit {} m",
                c.scheduling.park_start, loops.cog_limit
            )));
        }
        let ff = if c.scheduling.feedforward {
            let f = &c.feedforward;
            f.validate().map_err(|e| ControlError::Parameter(e.to_string()))?;
            let nh = s.plant.gyroscope.pair_momentum();
            if !(nh > 0.0) {
                return Err(ControlError::Parameter(format!(
                    "controller.scheduling.feedforward needs gyroscopes (n H_s = {nh} N m s)"
                )));
            }
            let lead = if f.gyro_lead > 0.0 {
                Tustin::new(f.gyro_lead, f.gyro_lead / f.gyro_lead_ratio, h)
            } else {
                Tustin::new(0.0, 0.0, h)
            };
            Some(GyroFeedForward { gain: f.gyro_gain / nh, low_pass: Tustin::new(0.0, f.cog_time_constant, h), lead })
        } else {
            None
        };
        Ok(Self {
            loops,
            gyro_rate_limit: c.gyroscope.rate_limit,
            p: c.scheduling,
            steps: StepGuard::new(h),
            seq: 0,
            park: 0.0,
            ff,
            loads: None,
        })
    }

    /// The parking angle for counterweight stroke `s` \[m\] → θ_park \[rad\].
    pub fn park_angle(&self, s: f64) -> f64 {
        if self.p.park_angle <= 0.0 {
            return 0.0;
        }
        let start = self.p.park_start;
        let ramp = ((s.abs() - start) / (self.loops.cog_limit - start)).clamp(0.0, 1.0);
        self.p.park_angle * s.signum() * ramp
    }

    /// The last parking angle used \[rad\].
    pub fn last_park_angle(&self) -> f64 {
        self.park
    }
}

impl Controller for ScheduledHmcController {
    fn id(&self) -> &str {
        &self.loops.id
    }

    fn reset(&mut self) {
        self.loops.reset();
        self.steps.reset();
        self.park = 0.0;
        self.loads = None;
        if let Some(f) = self.ff.as_mut() {
            f.low_pass.reset();
            f.lead.reset();
        }
    }

    fn uses_wind_loads(&self) -> bool {
        self.ff.is_some()
    }

    fn update(&mut self, state: &PlantState, loads: Option<&WindLoads>) -> Option<Command> {
        // Taken before the step guard: a restart (a step from the past) forgets them with the rest.
        if let Some(l) = loads {
            self.loads = Some(l.clone());
        }
        // A re-delivered state: the same command; a step from the past (a plant reset): start again bumpless.
        let Exchange::Step { dt, first, restart } = self.steps.begin(state.step) else { return self.steps.repeat() };
        if restart {
            self.reset();
        }
        let m = &state.measurement;
        let guard = self.loops.guard;
        // 5. Soft guard: beyond θ_s the roll error accepts k_s (|θ| − θ_s) of root error per radian.
        let roll_error = if self.p.soft_guard_angle > 0.0 {
            let beyond = (m.gyro_angle.abs() - self.p.soft_guard_angle).max(0.0);
            -(self.p.soft_guard_gain * m.gyro_angle.signum() * beyond)
        } else {
            0.0
        };
        // 1. Parking: the COG-shift PI drives θ to θ_park.
        self.park = self.park_angle(m.cog_shift_stroke);
        // 2. Gain scheduling: the gyroscope PID works in moment-equivalent rate u = θ̇ cos θ.
        let cos = if self.p.gyro_min_cos > 0.0 { m.gyro_angle.cos().max(self.p.gyro_min_cos) } else { 1.0 };
        // 3. Yaw compensation: the root's displacement and velocity by the yaw, −ℓ (sin γ, ·) in G, into H.
        let (sg, cg) = m.blade_yaw.sin_cos();
        let lever = self.loops.lever_arm;
        let mut yaw_g = -lever * (self.p.yaw_gain * sg + self.p.yaw_rate_gain * m.blade_yaw_rate * cg);
        if self.p.yaw_limit > 0.0 {
            yaw_g = yaw_g.clamp(-self.p.yaw_limit, self.p.yaw_limit);
        }
        let yaw_ff = self.loops.to_hook([yaw_g, 0.0], m.blade_yaw);
        // 4. Feed-forward (moment-equivalent rate) from the loads of this or the previous step (as
        // FeedForwardController: older loads are stale and ignored).
        let loads = self.loads.as_ref().filter(|l| l.step <= state.step && l.step + 1 >= state.step);
        let u_ff = match (self.ff.as_mut(), loads) {
            (Some(f), Some(l)) => {
                let m_w = cg * l.moment[0] + sg * l.moment[1];
                let slow = f.low_pass.update(m_w);
                -f.gain * f.lead.update(m_w - slow)
            }
            _ => 0.0,
        };
        let adjust = Adjust { roll_error, park: self.park, gyro_cos: cos, xy_offset: yaw_ff, gyro_offset: u_ff };
        let out = self.loops.step(state, dt, first, &adjust);
        let mut rate = out.gyro_rate;
        if u_ff != 0.0 {
            // The sum keeps the gyroscope loop's rate limit (the PID limits only its own part).
            if let Some(prev) = self.steps.last_command() {
                let dr = self.gyro_rate_limit * dt;
                rate = rate.clamp(prev.gyro_rate - dr, prev.gyro_rate + dr);
            }
            rate = guard.clamp(m.gyro_angle, rate);
        }
        let l = self.loops.xy_limits;
        let xy = [out.xy_table[0].clamp(-l[0], l[0]), out.xy_table[1].clamp(-l[1], l[1])];
        let cmd = hmc_command(&self.loops.id, self.seq, state.step, xy, rate, out.cog_shift);
        self.seq += 1;
        self.steps.answered(state.step, &cmd);
        Some(cmd)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::HmcController;

    const HUB: [f64; 3] = [41.87, -28.62, 150.0];

    fn scenario(f: impl FnOnce(&mut SchedulingParams)) -> Scenario {
        let mut s = Scenario::default();
        s.controller.scheduling.enabled = true;
        f(&mut s.controller.scheduling);
        s
    }

    /// A varied state sequence: root errors in x, y, z, yaw, gyroscope angle and counterweight stroke moving.
    fn state(k: u64) -> PlantState {
        let t = k as f64 * 0.01;
        let mut s = PlantState { step: k, sim_time: t, ..Default::default() };
        s.blade_root.target = HUB;
        s.measurement.root_position =
            [HUB[0] - 0.05 * (0.3 * t).sin(), HUB[1] + 0.02 * t.cos(), HUB[2] - 0.03 * (0.2 * t).sin()];
        s.measurement.blade_yaw = 0.01 * (0.1 * t).sin();
        s.measurement.blade_yaw_rate = 0.001 * (0.1 * t).cos();
        s.measurement.gyro_angle = 0.8 * (0.05 * t).sin();
        s.measurement.cog_shift_stroke = 3.5 * (0.02 * t).sin();
        s
    }

    #[test]
    fn with_every_addition_off_it_is_the_hmc_command_for_command() {
        let s = scenario(|_| {});
        let mut sched = ScheduledHmcController::new(&s).unwrap();
        let mut hmc = HmcController::from_scenario(&s).unwrap();
        for k in 0..3000 {
            assert_eq!(sched.update(&state(k), None), hmc.update(&state(k), None), "step {k}");
        }
        assert!(matches!(crate::from_scenario(&s).unwrap().id(), "hmc-pid"));
    }

    #[test]
    fn the_parking_angle_ramps_with_the_stroke_and_follows_its_sign() {
        // θ_park = θ_p sign(s) clamp((|s| − s_0)/(s_lim − s_0), 0, 1): exact arithmetic, 1e-12.
        let s = scenario(|p| {
            p.park_angle = 0.5;
            p.park_start = 2.0;
        });
        let c = ScheduledHmcController::new(&s).unwrap();
        assert_eq!(c.park_angle(1.5), 0.0);
        assert!((c.park_angle(3.0) - 0.25).abs() < 1e-12);
        assert!((c.park_angle(-3.0) + 0.25).abs() < 1e-12);
        assert!((c.park_angle(4.0) - 0.5).abs() < 1e-12);
        assert!((c.park_angle(9.0) - 0.5).abs() < 1e-12, "clamped beyond the stroke limit");
        // A park start at or beyond the stroke limit is refused, naming the key.
        let bad = scenario(|p| {
            p.park_angle = 0.5;
            p.park_start = 4.0;
        });
        let e = ScheduledHmcController::new(&bad).unwrap_err().to_string();
        assert!(e.contains("park_start"), "{e}");
    }

    #[test]
    fn a_parked_gyroscope_moves_the_counterweight_towards_the_parking_angle() {
        // Counterweight at +3.5 m, θ = 0, parking 0.5 rad from 2 m: θ_park = 0.5·(1.5/2) = 0.375 rad > θ, so
        // the COG PI must push the counterweight further out (it lets the gyroscope precess towards +θ_park),
        // while the HMC (θ_park = 0, e₂ = 0) leaves it where it is.
        let mut st = state(0);
        st.measurement.root_position = HUB;
        st.measurement.gyro_angle = 0.0;
        st.measurement.cog_shift_stroke = 3.5;
        let s = scenario(|p| {
            p.park_angle = 0.5;
            p.park_start = 2.0;
        });
        let mut parked = ScheduledHmcController::new(&s).unwrap();
        let mut plain = ScheduledHmcController::new(&scenario(|_| {})).unwrap();
        let (mut a, mut b) = (None, None);
        for k in 0..200 {
            st.step = k;
            a = parked.update(&st, None);
            b = plain.update(&st, None);
        }
        assert!((parked.last_park_angle() - 0.375).abs() < 1e-12);
        assert!(a.unwrap().cog_shift > 3.5 + 1e-3);
        assert!((b.unwrap().cog_shift - 3.5).abs() < 1e-9);
    }

    #[test]
    fn gain_scheduling_divides_the_rate_by_cos_theta() {
        // Same root-height error, gyroscope at 60°: the scheduled rate is the HMC's / cos 60° = 2× (both well
        // inside the 1 rad/s limit for a 1 mm error over one step; the PID state is identical since u is the
        // same error history), to 1e-12.
        let mut st = state(0);
        st.measurement.root_position = [HUB[0], HUB[1], HUB[2] - 0.001];
        st.measurement.gyro_angle = 60f64.to_radians();
        let mut sched = ScheduledHmcController::new(&scenario(|p| p.gyro_min_cos = 0.3)).unwrap();
        let mut plain = ScheduledHmcController::new(&scenario(|_| {})).unwrap();
        for k in 0..20 {
            st.step = k;
            let a = sched.update(&st, None).unwrap().gyro_rate;
            let b = plain.update(&st, None).unwrap().gyro_rate;
            assert!((a - 2.0 * b).abs() < 1e-12 * b.abs().max(1.0), "step {k}: {a} vs 2 × {b}");
        }
        // Towards the guard the scheduled rate is still cut to zero.
        st.measurement.gyro_angle = 81f64.to_radians();
        st.measurement.root_position = [HUB[0], HUB[1], HUB[2] + 0.2];
        for k in 20..40 {
            st.step = k;
            assert!(sched.update(&st, None).unwrap().gyro_rate <= 0.0);
        }
    }

    #[test]
    fn the_yaw_compensation_cancels_the_kinematic_root_displacement() {
        // No root error, yaw 0.5° (root displaced ℓ sin γ = 0.25 m along x): with k_γ = 1 the x^h stroke
        // reference is −ℓ sin γ rotated into H, i.e. −ℓ sin γ cos γ, to 1e-12 (the PID sees no error and
        // starts bumpless at 0).
        let gamma = 0.5f64.to_radians();
        let mut st = state(0);
        st.measurement = Default::default();
        st.measurement.root_position = HUB;
        st.measurement.blade_yaw = gamma;
        let mut c = ScheduledHmcController::new(&scenario(|p| p.yaw_gain = 1.0)).unwrap();
        let cmd = c.update(&st, None).unwrap();
        let l = Scenario::default().controller.root_lever_arm;
        assert!((cmd.xy_table[0] + l * gamma.sin() * gamma.cos()).abs() < 1e-12, "{cmd:?}");
        assert!((cmd.xy_table[1] - l * gamma.sin() * gamma.sin()).abs() < 1e-12, "{cmd:?}");
        // With a 0.1 m cap the compensation is −0.1 m along x (G), i.e. −0.1 cos γ along x^h, to 1e-12.
        let mut capped = ScheduledHmcController::new(&scenario(|p| {
            p.yaw_gain = 1.0;
            p.yaw_limit = 0.1;
        }))
        .unwrap();
        let cmd_capped = capped.update(&st, None).unwrap();
        assert!((cmd_capped.xy_table[0] + 0.1 * gamma.cos()).abs() < 1e-12, "{cmd_capped:?}");
        // A yaw beyond the stroke's reach is clamped to the 0.5 m limit.
        st.step = 1;
        st.measurement.blade_yaw = 3f64.to_radians();
        let cmd = c.update(&st, None).unwrap();
        assert!(cmd.xy_table[0] >= -0.5 - 1e-12 && cmd.xy_table[0] < -0.49, "{cmd:?}");
    }

    #[test]
    fn the_gyroscope_feed_forward_is_the_feed_forward_controllers() {
        // A 0.2 Hz, 200 kN m roll moment on a 1 MN m mean, gyroscope at θ = 0, root on target: with only the
        // feed-forward switched on the scheduled HMC commands what FeedForwardController (counterweight share
        // off, its default) commands — same filters, same gains, same limits — to 1e-12 rad/s.
        let s = scenario(|p| p.feedforward = true);
        let mut sched = ScheduledHmcController::new(&s).unwrap();
        let mut ff_scenario = Scenario::default();
        ff_scenario.controller.feedforward.enabled = true;
        let mut ff = crate::FeedForwardController::new(&ff_scenario).unwrap();
        let mut moved = 0.0f64;
        for k in 0..2000u64 {
            let mut st = PlantState { step: k, sim_time: k as f64 * 0.01, ..Default::default() };
            st.blade_root.target = HUB;
            st.measurement.root_position = HUB;
            let loads = WindLoads {
                step: k,
                moment: [1e6 + 2e5 * (2.0 * std::f64::consts::PI * 0.2 * k as f64 * 0.01).sin(), 0.0, 0.0],
                ..Default::default()
            };
            let (a, b) = (sched.update(&st, Some(&loads)).unwrap(), ff.update(&st, Some(&loads)).unwrap());
            assert!((a.gyro_rate - b.gyro_rate).abs() < 1e-12, "step {k}: {} vs {}", a.gyro_rate, b.gyro_rate);
            assert_eq!(a.cog_shift, b.cog_shift);
            moved = moved.max(a.gyro_rate.abs());
        }
        assert!(moved > 1e-3, "the feed-forward commanded nothing ({moved} rad/s)");
    }

    #[test]
    fn the_soft_guard_turns_gyroscope_angle_into_accepted_root_error() {
        // θ = 60°, soft guard from 40° with k_s = 0.01: e_φ' = e_φ − 0.01 (20° in rad), so a root on target
        // gets the command the plain loop gives a root low by Δz = 0.01 · 20° · ℓ (e_φ = −e₁z/ℓ), to 1e-12.
        let theta = 60f64.to_radians();
        let mut soft = ScheduledHmcController::new(&scenario(|p| {
            p.soft_guard_angle = 40f64.to_radians();
            p.soft_guard_gain = 0.01;
        }))
        .unwrap();
        let mut plain = ScheduledHmcController::new(&scenario(|_| {})).unwrap();
        let l = Scenario::default().controller.root_lever_arm;
        let dz = 0.01 * 20f64.to_radians() * l;
        for k in 0..100u64 {
            let mut a = state(k);
            a.measurement.root_position = HUB;
            a.measurement.gyro_angle = theta;
            a.measurement.cog_shift_stroke = 0.0;
            let mut b = a.clone();
            b.measurement.root_position[2] = HUB[2] - dz;
            let (ca, cb) = (soft.update(&a, None).unwrap(), plain.update(&b, None).unwrap());
            assert!((ca.gyro_rate - cb.gyro_rate).abs() < 1e-12, "step {k}: {ca:?} vs {cb:?}");
        }
        // Below the soft angle nothing changes.
        let mut soft = ScheduledHmcController::new(&scenario(|p| {
            p.soft_guard_angle = 40f64.to_radians();
            p.soft_guard_gain = 0.01;
        }))
        .unwrap();
        let mut plain = ScheduledHmcController::new(&scenario(|_| {})).unwrap();
        for k in 0..100u64 {
            let mut a = state(k);
            a.measurement.gyro_angle = 30f64.to_radians();
            assert_eq!(soft.update(&a, None), plain.update(&a, None));
        }
    }
}
