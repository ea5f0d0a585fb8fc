//! The tower's dynamics: two modal oscillators (first fore-aft and side-side modes, [`crate::structure`]) whose
//! coordinates are the hub's horizontal displacement along G x and G y,
//!
//!   m_j (q̈_j + 2 ζ ω_j q̇_j + ω_j² q_j) = Q_j(t, q̇),
//!
//! with the generalised forces Q_j = ∫ f(z)·e_j φ_j(z) dz + F_RNA·e_j of
//! - the waves on the monopile below MSL (Morison, DNV-RP-C205 eq. 6.1: inertia ρ_w(1 + C_a)(πD²/4)·u̇ and drag
//!   ½ρ_w C_d D |u − ẋ|(u − ẋ), relative to the structure's own velocity, so the drag also damps);
//! - the wind on the tower above MSL, ½ρ_a C_d D(z)|U(z) − ẋ|(U(z) − ẋ) with U(z) = U_hub·(z/z_hub)^α, and on
//!   nacelle, hub and the parked, feathered blades at the hub (the relative velocity gives the aerodynamic
//!   damping of the parked rotor).
//!
//! The nominal hub p_hub,0 is the hub's static position under the *mean* wind: the tower starts there at rest
//! and the published displacement is the motion about it (the crane crew aligns with the mean position).
//! The wave loads ramp in over `ramp_time` (½(1 − cos πt/T_r)), so there is no start-up transient.
//!
//! Integration: classical RK4 over each exchange interval (ω·Δt ≈ 0.013 at 100 Hz: the error of a period is
//! ~10⁻¹⁰), wind held over the interval, waves evaluated at t, t + Δt/2, t + Δt.

use crate::jonswap::{depth_decay, Jonswap, Sea};
use crate::params as p;
use crate::structure::{diameter, Mode};
use crate::HubError;

/// Configuration of the tower model (from the scenario's `[hub]` and `[wind]` sections).
#[derive(Debug, Clone, PartialEq)]
pub struct TowerConfig {
    /// Sea state, `None` for still water.
    pub sea: Option<SeaConfig>,
    /// Wind drag on tower and RNA on/off.
    pub wind_drag: bool,
    /// Mean wind at hub height in G [m/s] (the static deflection the nominal hub already includes).
    pub mean_wind: [f64; 3],
    /// Shear exponent of the wind profile on the tower [-].
    pub shear_exponent: f64,
    /// Blades on the hub [-].
    pub installed_blades: u32,
    /// Structural damping ratio of both modes [-].
    pub structural_damping: f64,
    /// Wave ramp-in time \[s\].
    pub ramp_time: f64,
}

/// The waves.
#[derive(Debug, Clone, PartialEq)]
pub struct SeaConfig {
    /// Significant wave height \[m\].
    pub hs: f64,
    /// Peak period \[s\].
    pub tp: f64,
    /// Peak enhancement [-].
    pub gamma: f64,
    /// Heading the waves travel to, from G x towards G y \[rad\].
    pub direction: f64,
    /// Number of components [-].
    pub components: usize,
    /// Cut-off as a multiple of ω_p [-].
    pub cutoff: f64,
    /// Seed of the phases.
    pub seed: u64,
}

/// Hub kinematics about the nominal position, in G.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct HubKinematics {
    /// Displacement \[m\].
    pub displacement: [f64; 3],
    /// Velocity [m/s].
    pub velocity: [f64; 3],
    /// Acceleration [m/s²].
    pub acceleration: [f64; 3],
}

/// A node of the load quadrature: height, trapezoidal weight [m], outer diameter [m], the modal shapes there,
/// and (below MSL) the depth decay of every wave component.
#[derive(Debug, Clone)]
struct LoadNode {
    z: f64,
    weight: f64,
    diameter: f64,
    shape: [f64; 2],
    decay: Vec<f64>,
}

/// The tower model and its state.
#[derive(Debug, Clone)]
pub struct Tower {
    modes: [Mode; 2],
    damping: f64,
    config: TowerConfig,
    sea: Option<(Sea, [f64; 2])>,
    water: Vec<LoadNode>,
    air: Vec<LoadNode>,
    rna_drag_area: f64,
    /// Static deflection under the mean wind [m], per mode.
    static_offset: [f64; 2],
    /// Modal coordinates (hub horizontal displacement along x, y, including the static offset) [m].
    q: [f64; 2],
    /// Modal velocities [m/s].
    qd: [f64; 2],
    time: f64,
}

fn trapezoid_nodes(mode: &Mode, other: &Mode, lo: f64, hi: f64) -> Vec<LoadNode> {
    let idx: Vec<usize> = (0..mode.z.len()).filter(|&i| mode.z[i] >= lo - 1e-9 && mode.z[i] <= hi + 1e-9).collect();
    idx.iter()
        .enumerate()
        .map(|(n, &i)| {
            let left = if n > 0 { mode.z[i] - mode.z[idx[n - 1]] } else { 0.0 };
            let right = if n + 1 < idx.len() { mode.z[idx[n + 1]] - mode.z[i] } else { 0.0 };
            LoadNode {
                z: mode.z[i],
                weight: 0.5 * (left + right),
                diameter: diameter(mode.z[i]),
                shape: [mode.shape[i], other.shape[i]],
                decay: Vec::new(),
            }
        })
        .collect()
}

impl Tower {
    /// The IEA 15 MW tower for `config`; the sea state is checked ([`Jonswap::new`]).
    pub fn new(config: TowerConfig) -> Result<Self, HubError> {
        let (fa, ss) = crate::structure::iea15mw_modes(config.installed_blades)?;
        Self::with_modes([fa, ss], config)
    }

    /// A tower with given modes (the two must share node heights: fore-aft first, then side-side).
    pub fn with_modes(modes: [Mode; 2], config: TowerConfig) -> Result<Self, HubError> {
        if modes[0].z != modes[1].z {
            return Err(HubError::Structure("the two modes must share their nodes".into()));
        }
        let mut water = trapezoid_nodes(&modes[0], &modes[1], -p::WATER_DEPTH, 0.0);
        let air = trapezoid_nodes(&modes[0], &modes[1], 0.0, p::TOWER_TOP_HEIGHT);
        let sea = match &config.sea {
            Some(s) => {
                let spectrum = Jonswap::new(s.hs, s.tp, s.gamma)?;
                let sea = Sea::new(&spectrum, s.components, s.cutoff, p::WATER_DEPTH, p::GRAVITY, s.seed);
                for node in &mut water {
                    node.decay = sea.components.iter().map(|c| depth_decay(c.k, node.z, p::WATER_DEPTH)).collect();
                }
                Some((sea, [s.direction.cos(), s.direction.sin()]))
            }
            None => None,
        };
        let rna_drag_area = p::NACELLE_DRAG_COEFFICIENT * p::NACELLE_FRONTAL_AREA
            + f64::from(config.installed_blades) * p::BLADE_FEATHERED_DRAG_COEFFICIENT * p::BLADE_PLANFORM_AREA;
        let mut tower = Self {
            modes,
            damping: config.structural_damping,
            config,
            sea,
            water,
            air,
            rna_drag_area,
            static_offset: [0.0; 2],
            q: [0.0; 2],
            qd: [0.0; 2],
            time: 0.0,
        };
        // Static deflection under the mean wind (fixed point of q = Q(q̇ = 0)/k: the drag does not depend on q).
        if tower.config.wind_drag {
            let w = tower.config.mean_wind;
            let f = tower.wind_force([0.0; 2], w);
            tower.static_offset = [f[0] / tower.modes[0].modal_stiffness(), f[1] / tower.modes[1].modal_stiffness()];
        }
        tower.q = tower.static_offset;
        Ok(tower)
    }

    /// The modes (fore-aft, side-side).
    pub fn modes(&self) -> &[Mode; 2] {
        &self.modes
    }

    /// Static hub deflection under the mean wind, along x and y \[m\] (included in the nominal hub).
    pub fn static_offset(&self) -> [f64; 2] {
        self.static_offset
    }

    /// Set the motion about the nominal hub (for free-decay tests): displacement and velocity along x, y.
    pub fn set_state(&mut self, displacement: [f64; 2], velocity: [f64; 2]) {
        self.q = [self.static_offset[0] + displacement[0], self.static_offset[1] + displacement[1]];
        self.qd = velocity;
    }

    /// Simulation time of the state \[s\].
    pub fn time(&self) -> f64 {
        self.time
    }

    fn ramp(&self, t: f64) -> f64 {
        if self.config.ramp_time <= 0.0 || t >= self.config.ramp_time {
            1.0
        } else {
            0.5 * (1.0 - (std::f64::consts::PI * t / self.config.ramp_time).cos())
        }
    }

    /// Generalised wind forces [N] for modal velocities `qd` and hub wind `wind` (G).
    fn wind_force(&self, qd: [f64; 2], wind: [f64; 3]) -> [f64; 2] {
        if !self.config.wind_drag {
            return [0.0; 2];
        }
        let hub_z = p::TOWER_TOP_HEIGHT + p::HUB_OFFSET[1];
        let mut q = [0.0; 2];
        for n in &self.air {
            if n.z <= 0.0 || n.weight == 0.0 {
                continue;
            }
            let s = (n.z / hub_z).powf(self.config.shear_exponent);
            let rel = [wind[0] * s - n.shape[0] * qd[0], wind[1] * s - n.shape[1] * qd[1]];
            let c = 0.5 * p::AIR_DENSITY * p::TOWER_DRAG_COEFFICIENT * n.diameter * (rel[0].hypot(rel[1])) * n.weight;
            q[0] += c * rel[0] * n.shape[0];
            q[1] += c * rel[1] * n.shape[1];
        }
        // Nacelle, hub and blades at the hub (unit modal displacement there).
        let rel = [wind[0] - qd[0], wind[1] - qd[1]];
        let c = 0.5 * p::AIR_DENSITY * self.rna_drag_area * rel[0].hypot(rel[1]);
        q[0] += c * rel[0];
        q[1] += c * rel[1];
        q
    }

    /// Generalised wave forces [N] at time `t` for modal velocities `qd`.
    fn wave_force(&self, t: f64, qd: [f64; 2]) -> [f64; 2] {
        let Some((sea, heading)) = &self.sea else { return [0.0; 2] };
        let ramp = self.ramp(t);
        let (cs, sn): (Vec<f64>, Vec<f64>) = sea
            .components
            .iter()
            .map(|c| (c.omega * t + c.phase).cos())
            .zip(sea.components.iter().map(|c| (c.omega * t + c.phase).sin()))
            .unzip();
        let pi = std::f64::consts::PI;
        let mut q = [0.0; 2];
        for n in &self.water {
            if n.weight == 0.0 {
                continue;
            }
            let (mut u, mut a) = (0.0, 0.0);
            for (i, c) in sea.components.iter().enumerate() {
                let amp = c.amplitude * c.omega * n.decay[i];
                u += amp * cs[i];
                a -= amp * c.omega * sn[i];
            }
            let (u, a) = (u * ramp, a * ramp);
            let d = n.diameter;
            let inertia = p::WATER_DENSITY * (1.0 + p::MORISON_CA) * pi * d * d / 4.0 * a;
            let rel = [u * heading[0] - n.shape[0] * qd[0], u * heading[1] - n.shape[1] * qd[1]];
            let drag = 0.5 * p::WATER_DENSITY * p::MORISON_CD * d * rel[0].hypot(rel[1]);
            q[0] += n.weight * n.shape[0] * (inertia * heading[0] + drag * rel[0]);
            q[1] += n.weight * n.shape[1] * (inertia * heading[1] + drag * rel[1]);
        }
        q
    }

    fn acceleration(&self, q: [f64; 2], qd: [f64; 2], wave: [f64; 2], wind: [f64; 3]) -> [f64; 2] {
        let fw = self.wind_force(qd, wind);
        let mut acc = [0.0; 2];
        for j in 0..2 {
            let m = &self.modes[j];
            let w = m.omega;
            acc[j] = (wave[j] + fw[j]) / m.modal_mass - 2.0 * self.damping * w * qd[j] - w * w * q[j];
        }
        acc
    }

    /// Advance by `dt` \[s\] with the hub wind `wind` (G, [m/s]) held over the interval; returns the hub's
    /// kinematics about the nominal position at the new time.
    pub fn step(&mut self, dt: f64, wind: [f64; 3]) -> HubKinematics {
        let t0 = self.time;
        let add = |a: [f64; 2], b: [f64; 2], h: f64| [a[0] + h * b[0], a[1] + h * b[1]];
        let (q, qd) = (self.q, self.qd);
        let wave = |t: f64, v: [f64; 2]| self.wave_force(t, v);
        let a1 = self.acceleration(q, qd, wave(t0, qd), wind);
        let (q2, v2) = (add(q, qd, 0.5 * dt), add(qd, a1, 0.5 * dt));
        let a2 = self.acceleration(q2, v2, wave(t0 + 0.5 * dt, v2), wind);
        let (q3, v3) = (add(q, v2, 0.5 * dt), add(qd, a2, 0.5 * dt));
        let a3 = self.acceleration(q3, v3, wave(t0 + 0.5 * dt, v3), wind);
        let (q4, v4) = (add(q, v3, dt), add(qd, a3, dt));
        let a4 = self.acceleration(q4, v4, wave(t0 + dt, v4), wind);
        for j in 0..2 {
            self.q[j] = q[j] + dt / 6.0 * (qd[j] + 2.0 * v2[j] + 2.0 * v3[j] + v4[j]);
            self.qd[j] = qd[j] + dt / 6.0 * (a1[j] + 2.0 * a2[j] + 2.0 * a3[j] + a4[j]);
        }
        self.time = t0 + dt;
        let acc = self.acceleration(self.q, self.qd, self.wave_force(self.time, self.qd), wind);
        self.kinematics(acc)
    }

    fn kinematics(&self, acc: [f64; 2]) -> HubKinematics {
        let d = [self.q[0] - self.static_offset[0], self.q[1] - self.static_offset[1]];
        let vert = self.modes[0].hub_vertical;
        HubKinematics {
            displacement: [d[0], d[1], vert * d[0]],
            velocity: [self.qd[0], self.qd[1], vert * self.qd[0]],
            acceleration: [acc[0], acc[1], vert * acc[0]],
        }
    }

    /// Kinematics of the current state (at rest at t = 0) without advancing.
    pub fn current(&self) -> HubKinematics {
        let w = self.config.mean_wind;
        let acc = self.acceleration(self.q, self.qd, self.wave_force(self.time, self.qd), w);
        self.kinematics(acc)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn still(wind_drag: bool) -> TowerConfig {
        TowerConfig {
            sea: None,
            wind_drag,
            mean_wind: [15.0, 0.0, 0.0],
            shear_exponent: 0.2,
            installed_blades: 2,
            structural_damping: 0.01,
            ramp_time: 30.0,
        }
    }

    /// Zero crossings (upward) and peaks of a sampled signal.
    fn crossings_and_peaks(x: &[f64], dt: f64) -> (Vec<f64>, Vec<f64>) {
        let mut up = Vec::new();
        let mut peaks = Vec::new();
        for i in 1..x.len() - 1 {
            if x[i - 1] < 0.0 && x[i] >= 0.0 {
                up.push((i as f64 - x[i] / (x[i] - x[i - 1])) * dt);
            }
            if x[i] > x[i - 1] && x[i] >= x[i + 1] && x[i] > 0.0 {
                // Parabolic interpolation of the peak value.
                let (a, b, c) = (x[i - 1], x[i], x[i + 1]);
                let den = a - 2.0 * b + c;
                peaks.push(if den != 0.0 { b - 0.125 * (a - c) * (a - c) / den } else { b });
            }
        }
        (up, peaks)
    }

    #[test]
    fn free_decay_gives_the_modal_frequency_and_damping() {
        let mut tower = Tower::new(still(false)).unwrap();
        let modes = tower.modes().clone();
        tower.set_state([0.5, 0.3], [0.0, 0.0]);
        let dt = 0.01;
        let n = 12_000; // 120 s ≈ 25 periods
        let (mut xs, mut ys) = (Vec::with_capacity(n), Vec::with_capacity(n));
        for _ in 0..n {
            let k = tower.step(dt, [0.0; 3]);
            xs.push(k.displacement[0]);
            ys.push(k.displacement[1]);
        }
        for (j, series) in [xs, ys].iter().enumerate() {
            let (up, peaks) = crossings_and_peaks(series, dt);
            let periods = (up.len() - 1) as f64;
            let td = (up[up.len() - 1] - up[0]) / periods;
            let w = modes[j].omega;
            let zeta = 0.01;
            let wd = w * (1.0f64 - zeta * zeta).sqrt();
            assert!(
                (2.0 * std::f64::consts::PI / td / wd - 1.0).abs() < 1e-4,
                "mode {j}: T_d {td} vs {}",
                2.0 * std::f64::consts::PI / wd
            );
            // Logarithmic decrement over all peaks: δ = ln(x₀/x_N)/N, ζ = δ/√(4π² + δ²).
            let np = (peaks.len() - 1) as f64;
            let delta = (peaks[0] / peaks[peaks.len() - 1]).ln() / np;
            let z = delta / (4.0 * std::f64::consts::PI.powi(2) + delta * delta).sqrt();
            assert!((z / zeta - 1.0).abs() < 1e-3, "mode {j}: ζ {z}");
        }
    }

    #[test]
    fn the_mean_wind_deflection_is_the_nominal_hub_and_drag_damps() {
        // Under a steady wind equal to the mean, the tower stays put (displacement about nominal = 0).
        let mut tower = Tower::new(still(true)).unwrap();
        assert!(tower.static_offset()[0] > 0.01 && tower.static_offset()[0] < 0.5, "{:?}", tower.static_offset());
        assert_eq!(tower.static_offset()[1], 0.0);
        for _ in 0..1000 {
            let k = tower.step(0.01, [15.0, 0.0, 0.0]);
            assert!(k.displacement[0].abs() < 1e-9, "{:?}", k);
        }
        // Free decay with the wind on: aerodynamic damping adds to the structural 1 %.
        let mut tower = Tower::new(still(true)).unwrap();
        tower.set_state([0.5, 0.0], [0.0, 0.0]);
        let mut xs = Vec::new();
        for _ in 0..6000 {
            xs.push(tower.step(0.01, [15.0, 0.0, 0.0]).displacement[0]);
        }
        let (_, peaks) = crossings_and_peaks(&xs, 0.01);
        let delta = (peaks[0] / peaks[peaks.len() - 1]).ln() / (peaks.len() - 1) as f64;
        assert!(
            delta / (2.0 * std::f64::consts::PI) > 0.0105,
            "total damping ratio {}",
            delta / (2.0 * std::f64::consts::PI)
        );
    }

    #[test]
    fn waves_move_the_hub_and_start_from_rest() {
        let mut c = still(false);
        c.sea = Some(SeaConfig { hs: 1.5, tp: 5.0, gamma: 3.3, direction: 0.0, components: 256, cutoff: 4.0, seed: 3 });
        let mut tower = Tower::new(c).unwrap();
        let first = tower.step(0.01, [0.0; 3]);
        assert!(first.displacement[0].abs() < 1e-9);
        let mut max = 0.0f64;
        let mut max_y = 0.0f64;
        for _ in 0..30_000 {
            let k = tower.step(0.01, [0.0; 3]);
            max = max.max(k.displacement[0].abs());
            max_y = max_y.max(k.displacement[1].abs());
        }
        assert!(max > 1e-3, "waves along x must sway the hub fore-aft: {max}");
        assert_eq!(max_y, 0.0, "long-crested waves along x give no side-side motion");
    }
}
