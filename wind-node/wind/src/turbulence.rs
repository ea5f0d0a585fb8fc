//! IEC Kaimal turbulence on a y–z grid by Veers' method (Veers 1988, as TurbSim does it).
//!
//! For every frequency f_k = k/T (k = 1 … NT/2 − 1) the cross-spectral matrix of a component over the N grid
//! points is S_jl(f) = S(f) · Coh(r_jl, f) (one Kaimal spectrum for all points: the IEC length scale is the
//! same at every height above 60 m, and the grid is at hub height). With its Cholesky factor H (H Hᵀ = Coh),
//! the Fourier coefficients are X_j = √(2 S Δf) Σ_l H_jl e^{iφ_l}, φ_l uniform random phases (seeded
//! ChaCha8), and x_j(t) = Re Σ_k X_j(f_k) e^{2πi f_k t} — periodic with period T, zero mean, one-sided PSD S.
//! The mean profile U (z/z_hub)^α is added afterwards.

use hmc_messages::scenario::{wind::ScaleIec, WindParams};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rustfft::num_complex::Complex;
use rustfft::FftPlanner;

use crate::flowbox::FlowBox;
use crate::iec;
use crate::WindError;

/// Everything the generator needs (built from the `[wind]` section with [`TurbulenceSpec::from_params`]).
#[derive(Debug, Clone, PartialEq)]
pub struct TurbulenceSpec {
    /// Mean wind speed at hub height [m/s].
    pub mean_speed: f64,
    /// Standard deviation of u (NTM or explicit TI) [m/s]; σ_v = 0.8 σ_u, σ_w = 0.5 σ_u.
    pub sigma_u: f64,
    /// Hub height, the height of the grid centre \[m\].
    pub z_hub: f64,
    /// Power-law shear exponent of the mean profile [-].
    pub shear_exponent: f64,
    /// Lateral grid width \[m\].
    pub grid_width: f64,
    /// Grid height \[m\].
    pub grid_height: f64,
    /// Grid points across [-].
    pub ny: usize,
    /// Grid points over the height [-].
    pub nz: usize,
    /// Time step \[s\].
    pub dt: f64,
    /// Box length \[s\] (rounded up to an even number of steps).
    pub duration: f64,
    /// Seed of the phase generator [-].
    pub seed: u64,
    /// Apply the IEC coherence to v and w as well [-].
    pub coherent_vw: bool,
    /// Scaling to the target standard deviations.
    pub scale: ScaleIec,
}

impl TurbulenceSpec {
    /// The generator settings of a `[wind]` section for a run of `run_duration` \[s\] with master seed `seed`.
    pub fn from_params(w: &WindParams, run_duration: f64, seed: u64) -> Self {
        Self {
            mean_speed: w.mean_speed,
            sigma_u: w.sigma_u(),
            z_hub: w.box_center[2],
            shear_exponent: w.shear_exponent,
            grid_width: w.grid_width,
            grid_height: w.grid_height,
            ny: w.grid_ny as usize,
            nz: w.grid_nz as usize,
            dt: w.time_step,
            duration: w.box_length(run_duration),
            seed: seed.wrapping_add(w.seed_offset),
            coherent_vw: w.coherent_vw,
            scale: w.scale_iec,
        }
    }

    /// Target standard deviations (σ_u, σ_v, σ_w) [m/s].
    pub fn sigmas(&self) -> [f64; 3] {
        iec::sigmas(self.sigma_u)
    }

    fn check(&self) -> Result<(), WindError> {
        let pos = |key: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(WindError::param(key, format!("must be finite and > 0, got {v}")))
            }
        };
        pos("wind.mean_speed", self.mean_speed)?;
        pos("wind.box_center[2]", self.z_hub)?;
        pos("wind.grid_width", self.grid_width)?;
        pos("wind.grid_height", self.grid_height)?;
        pos("wind.time_step", self.dt)?;
        pos("wind.box_duration", self.duration)?;
        if !(self.sigma_u.is_finite() && self.sigma_u >= 0.0) {
            return Err(WindError::param("wind.ti", format!("σ_u must be finite and ≥ 0, got {}", self.sigma_u)));
        }
        if self.ny < 2 || self.nz < 2 {
            return Err(WindError::param("wind.grid_ny", "the grid needs at least 2 × 2 points"));
        }
        if self.z_hub - self.grid_height / 2.0 <= 0.0 {
            return Err(WindError::param("wind.grid_height", "the grid must stay above z = 0"));
        }
        if self.duration / self.dt < 8.0 || self.duration / self.dt > 2.0e7 {
            return Err(WindError::param("wind.box_duration", "box_duration / time_step must be in [8, 2e7]"));
        }
        Ok(())
    }
}

/// Generate a turbulence box (total velocities, mean profile included) on the grid of `spec`.
pub fn generate(spec: &TurbulenceSpec) -> Result<FlowBox, WindError> {
    spec.check()?;
    let (ny, nz) = (spec.ny, spec.nz);
    let n = ny * nz;
    let mut nt = (spec.duration / spec.dt).ceil() as usize;
    nt += nt % 2;
    let dy = spec.grid_width / (ny - 1) as f64;
    let dz = spec.grid_height / (nz - 1) as f64;
    let y_first = -spec.grid_width / 2.0;
    let z_first = spec.z_hub - spec.grid_height / 2.0;
    let u = spec.mean_speed;
    let df = 1.0 / (nt as f64 * spec.dt);
    let sigmas = spec.sigmas();
    let lengths = iec::kaimal_lengths(spec.z_hub);

    // Point positions (j = iz·ny + iy). The Cholesky works on them in `order`, hub point first: its row of the
    // factor is (1, 0, …), so the hub series has exactly the target amplitude at every frequency (random phase
    // only, as TurbSim), and the other points follow through the coherence.
    let pos: Vec<(f64, f64)> =
        (0..n).map(|j| (y_first + (j % ny) as f64 * dy, z_first + (j / ny) as f64 * dz)).collect();
    let hub = {
        let iy = ((0.0 - y_first) / dy).round() as usize;
        let iz = ((spec.z_hub - z_first) / dz).round() as usize;
        iz.min(nz - 1) * ny + iy.min(ny - 1)
    };
    let order: Vec<usize> = std::iter::once(hub).chain((0..n).filter(|j| *j != hub)).collect();
    // Pair distances, stored once per distinct value: on a regular grid the n²/2 pairs share a few hundred
    // distances, so each frequency evaluates exp(−κ r) once per distinct r (bit for bit the same values).
    let mut distances = Distances::default();
    let mut r_min = f64::INFINITY;
    for a in 0..n {
        for b in 0..a {
            let (pa, pb) = (pos[order[a]], pos[order[b]]);
            let r = ((pa.0 - pb.0).powi(2) + (pa.1 - pb.1).powi(2)).sqrt();
            distances.push(r);
            r_min = r_min.min(r);
        }
    }
    let mut coherence = vec![0.0f64; distances.values.len()];

    // Fourier coefficients: one buffer of nt per (component, point).
    let mut spectra = vec![Complex::<f32>::new(0.0, 0.0); 3 * n * nt];
    let mut rng = ChaCha8Rng::seed_from_u64(spec.seed);
    let mut chol = vec![0.0f64; n * n];
    let mut phasors = vec![Complex::<f64>::new(0.0, 0.0); n];
    let kappa_of = |k: usize| iec::coherence_decay(k as f64 * df, u, spec.z_hub);
    // Above this decay every off-diagonal coherence is < 1e-12: the factor is the identity.
    let is_identity = |kappa: f64| kappa * r_min > 27.6;
    let mut batch = FactorBatch::new(n, distances.values.len());
    for k in 1..nt / 2 {
        let f = k as f64 * df;
        let kappa = kappa_of(k);
        let identity = is_identity(kappa);
        if !identity {
            if !batch.holds(k) {
                // The next LANES frequencies' factors at once (each bit for bit what cholesky_of_coherence gives).
                let ks: Vec<usize> = (k..(k + LANES).min(nt / 2)).filter(|k| !is_identity(kappa_of(*k))).collect();
                batch.factorise(&ks, &ks.iter().map(|k| kappa_of(*k)).collect::<Vec<_>>(), &distances);
            }
            batch.factor(k, &distances, &mut coherence, kappa, &mut chol)?;
        }
        for c in 0..3 {
            let amp = (2.0 * iec::kaimal_psd(f, sigmas[c], lengths[c], u) * df).sqrt();
            for p in phasors.iter_mut() {
                let phi = rng.gen::<f64>() * std::f64::consts::TAU;
                *p = Complex::new(phi.cos(), phi.sin());
            }
            let coherent = c == 0 || spec.coherent_vw;
            for (a, j) in order.iter().enumerate() {
                let x = if identity || !coherent {
                    phasors[a]
                } else {
                    let row = &chol[a * n..a * n + a + 1];
                    let mut acc = Complex::new(0.0, 0.0);
                    for (h, p) in row.iter().zip(&phasors[..=a]) {
                        acc += p * *h;
                    }
                    acc
                };
                let v = x * amp;
                spectra[(c * n + *j) * nt + k] = Complex::new(v.re as f32, v.im as f32);
            }
        }
    }

    // Back to time: x(t_m) = Re Σ_k X_k e^{2πi k m / nt} (rustfft's inverse is unnormalised).
    let mut planner = FftPlanner::<f32>::new();
    let ifft = planner.plan_fft_inverse(nt);
    let mut scratch = vec![Complex::<f32>::new(0.0, 0.0); ifft.get_inplace_scratch_len()];
    for chunk in spectra.chunks_mut(nt) {
        ifft.process_with_scratch(chunk, &mut scratch);
    }
    let series = |c: usize, j: usize| &spectra[(c * n + j) * nt..(c * n + j + 1) * nt];

    // Scaling to the NTM standard deviations (TurbSim ScaleIEC).
    let std_of = |c: usize, j: usize| {
        let s = series(c, j);
        let mean = s.iter().map(|x| x.re as f64).sum::<f64>() / nt as f64;
        (s.iter().map(|x| (x.re as f64 - mean).powi(2)).sum::<f64>() / nt as f64).sqrt()
    };
    let mut scale = vec![1.0f64; 3 * n];
    for c in 0..3 {
        match spec.scale {
            ScaleIec::None => {}
            ScaleIec::Hub => {
                let s = std_of(c, hub);
                let factor = if s > 0.0 { sigmas[c] / s } else { 1.0 };
                scale[c * n..(c + 1) * n].iter_mut().for_each(|x| *x = factor);
            }
            ScaleIec::All => {
                for j in 0..n {
                    let s = std_of(c, j);
                    scale[c * n + j] = if s > 0.0 { sigmas[c] / s } else { 1.0 };
                }
            }
        }
    }

    let mut data = vec![0.0f32; nt * n * 3];
    for j in 0..n {
        let z = pos[j].1;
        let mean_u = u * (z / spec.z_hub).powf(spec.shear_exponent);
        for c in 0..3 {
            let s = series(c, j);
            let f = scale[c * n + j];
            let offset = if c == 0 { mean_u } else { 0.0 };
            for (it, x) in s.iter().enumerate() {
                data[(it * n + j) * 3 + c] = (x.re as f64 * f + offset) as f32;
            }
        }
    }
    Ok(FlowBox { ny, nz, nt, dy, dz, dt: spec.dt, y_first, z_first, advection_speed: u, data })
}

/// The distances of the grid's point pairs (lower triangle, row by row: pair (j, k), k < j, is entry
/// j(j − 1)/2 + k), each stored as an index into the distinct values.
#[derive(Debug, Default)]
struct Distances {
    values: Vec<f64>,
    index: Vec<u32>,
    seen: std::collections::HashMap<u64, u32>,
}

impl Distances {
    fn push(&mut self, r: f64) {
        let next = self.values.len() as u32;
        let i = *self.seen.entry(r.to_bits()).or_insert(next);
        if i == next {
            self.values.push(r);
        }
        self.index.push(i);
    }
}

/// How many frequencies [`FactorBatch`] factorises together.
const LANES: usize = 8;

/// The Cholesky factors of up to [`LANES`] frequencies, computed together: lane l of every element belongs
/// to frequency `ks[l]`. Each lane performs the operations of [`cholesky_try`] in its order (the dot products
/// summed from −0.0 term by term, as `Iterator::sum`), so every factor is bit for bit the scalar one; what
/// changes is that the lanes' independent additions overlap, where the scalar dot product waits for each
/// addition before the next (the factorisation is most of a box's cost, docs/BENCHMARKS.md "Wind").
struct FactorBatch {
    n: usize,
    /// Packed lower triangle, element (j, k ≤ j) at j(j + 1)/2 + k.
    l: Vec<[f64; LANES]>,
    /// Per distinct distance, the coherence of each lane.
    coherence: Vec<[f64; LANES]>,
    /// The frequencies of the lanes and whether each factorised without jitter.
    ks: Vec<usize>,
    ok: [bool; LANES],
}

impl FactorBatch {
    fn new(n: usize, distances: usize) -> Self {
        Self {
            n,
            l: vec![[0.0; LANES]; n * (n + 1) / 2],
            coherence: vec![[0.0; LANES]; distances],
            ks: Vec::new(),
            ok: [false; LANES],
        }
    }

    fn holds(&self, k: usize) -> bool {
        self.ks.contains(&k)
    }

    /// Factorise the coherence matrices of frequencies `ks` (decays `kappas`, at most [`LANES`]).
    fn factorise(&mut self, ks: &[usize], kappas: &[f64], distances: &Distances) {
        self.ks = ks.to_vec();
        for (c, r) in self.coherence.iter_mut().zip(&distances.values) {
            for (lane, kappa) in kappas.iter().enumerate() {
                c[lane] = (-kappa * r).exp();
            }
        }
        let mut ok = [true; LANES];
        let at = |j: usize, k: usize| j * (j + 1) / 2 + k;
        for j in 0..self.n {
            let row = j * j.saturating_sub(1) / 2;
            for k in 0..=j {
                let a = if j == k { [1.0; LANES] } else { self.coherence[distances.index[row + k] as usize] };
                let mut sum = [-0.0f64; LANES];
                let (rj, rk) = (&self.l[at(j, 0)..at(j, k)], &self.l[at(k, 0)..at(k, k)]);
                for (x, y) in rj.iter().zip(rk) {
                    for lane in 0..LANES {
                        sum[lane] += x[lane] * y[lane];
                    }
                }
                let mut v = [0.0f64; LANES];
                for lane in 0..LANES {
                    let s = a[lane] - sum[lane];
                    v[lane] = if j == k {
                        ok[lane] &= s > 0.0 && s.is_finite();
                        s.sqrt()
                    } else {
                        s / self.l[at(k, k)][lane]
                    };
                }
                self.l[at(j, k)] = v;
            }
        }
        self.ok = ok;
    }

    /// The factor of frequency `k` (decay `kappa`) into `out` (row-major, n × n): from the batch when its
    /// lane factorised without jitter, else by [`cholesky_of_coherence`], which adds the jitter.
    fn factor(
        &self,
        k: usize,
        distances: &Distances,
        coherence: &mut [f64],
        kappa: f64,
        out: &mut [f64],
    ) -> Result<(), WindError> {
        let n = self.n;
        match self.ks.iter().position(|x| *x == k) {
            Some(lane) if self.ok[lane] => {
                for j in 0..n {
                    for m in 0..n {
                        out[j * n + m] = if m <= j { self.l[j * (j + 1) / 2 + m][lane] } else { 0.0 };
                    }
                }
                Ok(())
            }
            _ => {
                for (c, r) in coherence.iter_mut().zip(&distances.values) {
                    *c = (-kappa * r).exp();
                }
                cholesky_of_coherence(&distances.index, coherence, n, out)
            }
        }
    }
}

/// Lower Cholesky factor of Coh_jl = exp(−κ r_jl) into `out` (row-major, n × n), from the pairs' distance
/// indices (`Distances::index`) and the coherence of each distinct distance. A tiny diagonal jitter is added
/// if round-off makes the (positive definite) matrix look indefinite, as TurbSim does.
fn cholesky_of_coherence(index: &[u32], coherence: &[f64], n: usize, out: &mut [f64]) -> Result<(), WindError> {
    for jitter in [0.0, 1e-12, 1e-9, 1e-6] {
        if cholesky_try(index, coherence, n, jitter, out) {
            return Ok(());
        }
    }
    Err(WindError::param("wind.grid_ny", "coherence matrix is not positive definite (grid too dense?)"))
}

fn cholesky_try(index: &[u32], coherence: &[f64], n: usize, jitter: f64, l: &mut [f64]) -> bool {
    for j in 0..n {
        let row = j * j.saturating_sub(1) / 2;
        for k in 0..=j {
            let a = if j == k { 1.0 + jitter } else { coherence[index[row + k] as usize] };
            let (rj, rk) = (&l[j * n..j * n + k], &l[k * n..k * n + k]);
            let s = a - rj.iter().zip(rk).map(|(x, y)| x * y).sum::<f64>();
            if j == k {
                if s <= 0.0 || !s.is_finite() {
                    return false;
                }
                l[j * n + j] = s.sqrt();
            } else {
                l[j * n + k] = s / l[k * n + k];
            }
        }
        for k in j + 1..n {
            l[j * n + k] = 0.0;
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_batched_factors_are_the_scalar_ones_bit_for_bit() {
        // The reference grid's points (33 × 5, 5 m) and the decays of 11 frequencies of a 600 s box at 15 m/s:
        // a full batch and a partial one.
        let (ny, nz, d) = (33, 5, 5.0);
        let n = ny * nz;
        let mut distances = Distances::default();
        for a in 0..n {
            for b in 0..a {
                let (ya, za) = ((a % ny) as f64 * d, (a / ny) as f64 * d);
                let (yb, zb) = ((b % ny) as f64 * d, (b / ny) as f64 * d);
                distances.push(((ya - yb).powi(2) + (za - zb).powi(2)).sqrt());
            }
        }
        let kappas: Vec<f64> = (1..=11).map(|k| iec::coherence_decay(k as f64 / 600.0, 15.0, 150.0)).collect();
        let mut batch = FactorBatch::new(n, distances.values.len());
        let mut coherence = vec![0.0; distances.values.len()];
        for (ks, kappas) in [((1..=8).collect::<Vec<_>>(), &kappas[..8]), ((9..=11).collect(), &kappas[8..])] {
            batch.factorise(&ks, kappas, &distances);
            for (k, kappa) in ks.iter().zip(kappas) {
                let (mut batched, mut scalar) = (vec![1.0; n * n], vec![2.0; n * n]);
                batch.factor(*k, &distances, &mut coherence, *kappa, &mut batched).expect("factor");
                for (c, r) in coherence.iter_mut().zip(&distances.values) {
                    *c = (-kappa * r).exp();
                }
                cholesky_of_coherence(&distances.index, &coherence, n, &mut scalar).expect("factor");
                let same = batched.iter().zip(&scalar).all(|(a, b)| a.to_bits() == b.to_bits());
                assert!(same, "frequency {k}: the batched factor differs from the scalar one");
            }
        }
    }

    #[test]
    fn cholesky_reproduces_the_coherence_matrix() {
        // Three points on a line 0, 10, 40 m: H Hᵀ must equal exp(−κ r) to round-off (1e-12).
        let n = 3;
        let x = [0.0f64, 10.0, 40.0];
        let mut d = Distances::default();
        for j in 0..n {
            for k in 0..j {
                d.push((x[j] - x[k]).abs());
            }
        }
        assert_eq!(d.values, [10.0, 40.0, 30.0]);
        let coherence: Vec<f64> = d.values.iter().map(|r| (-0.01 * r).exp()).collect();
        let mut l = vec![0.0; 9];
        cholesky_of_coherence(&d.index, &coherence, n, &mut l).expect("positive definite");
        for j in 0..n {
            for k in 0..=j {
                let hh: f64 = (0..n).map(|m| l[j * n + m] * l[k * n + m]).sum();
                let want = if j == k { 1.0 } else { (-0.01 * (x[j] - x[k]).abs()).exp() };
                assert!((hh - want).abs() < 1e-12, "{j} {k}: {hh} vs {want}");
            }
        }
    }
}
