//! Spectral estimates (Welch) used to check generated turbulence against its targets.

use rustfft::num_complex::Complex;
use rustfft::FftPlanner;

/// Welch estimate: Hann window, 50 % overlap, mean removed per segment.
#[derive(Debug, Clone, PartialEq)]
pub struct Welch {
    /// Frequencies \[Hz\], k/(nseg·dt) for k = 0 … nseg/2.
    pub freq: Vec<f64>,
    /// One-sided auto-spectrum of x [unit²/Hz].
    pub pxx: Vec<f64>,
    /// One-sided auto-spectrum of y (zeros when only x was given) [unit²/Hz].
    pub pyy: Vec<f64>,
    /// One-sided cross-spectrum of x and y [unit²/Hz].
    pub pxy: Vec<Complex<f64>>,
    /// Number of averaged segments.
    pub segments: usize,
}

impl Welch {
    /// Co-coherence Re(Pxy)/√(Pxx Pyy) per frequency [-] (the quantity the IEC exponential model describes:
    /// the cross-spectrum of a Veers field is real).
    pub fn co_coherence(&self) -> Vec<f64> {
        self.pxy
            .iter()
            .zip(self.pxx.iter().zip(&self.pyy))
            .map(|(c, (a, b))| c.re / (a * b).sqrt().max(1e-300))
            .collect()
    }

    /// Mean of `values` over frequency bins in [f_lo, f_hi).
    pub fn band_mean(&self, values: &[f64], f_lo: f64, f_hi: f64) -> Option<f64> {
        let (mut s, mut n) = (0.0, 0usize);
        for (f, v) in self.freq.iter().zip(values) {
            if *f >= f_lo && *f < f_hi {
                s += v;
                n += 1;
            }
        }
        (n > 0).then(|| s / n as f64)
    }
}

/// Welch estimate of the auto- and cross-spectra of `x` and `y` (same length; pass `x` twice for one signal)
/// sampled every `dt` seconds, with segments of `nseg` samples. `None` if the series are shorter than a segment.
pub fn welch(x: &[f64], y: &[f64], dt: f64, nseg: usize) -> Option<Welch> {
    if nseg < 4 || x.len() < nseg || y.len() != x.len() {
        return None;
    }
    let window: Vec<f64> =
        (0..nseg).map(|i| 0.5 - 0.5 * (std::f64::consts::TAU * i as f64 / nseg as f64).cos()).collect();
    let wss: f64 = window.iter().map(|w| w * w).sum();
    let fft = FftPlanner::<f64>::new().plan_fft_forward(nseg);
    let nf = nseg / 2 + 1;
    let (mut pxx, mut pyy, mut pxy) = (vec![0.0; nf], vec![0.0; nf], vec![Complex::new(0.0, 0.0); nf]);
    let step = nseg / 2;
    let mut segments = 0;
    let mut start = 0;
    let mut bx = vec![Complex::new(0.0, 0.0); nseg];
    let mut by = vec![Complex::new(0.0, 0.0); nseg];
    while start + nseg <= x.len() {
        let (sx, sy) = (&x[start..start + nseg], &y[start..start + nseg]);
        let (mx, my) = (sx.iter().sum::<f64>() / nseg as f64, sy.iter().sum::<f64>() / nseg as f64);
        for i in 0..nseg {
            bx[i] = Complex::new((sx[i] - mx) * window[i], 0.0);
            by[i] = Complex::new((sy[i] - my) * window[i], 0.0);
        }
        fft.process(&mut bx);
        fft.process(&mut by);
        for k in 0..nf {
            let scale = if k == 0 || 2 * k == nseg { 1.0 } else { 2.0 } * dt / wss;
            pxx[k] += bx[k].norm_sqr() * scale;
            pyy[k] += by[k].norm_sqr() * scale;
            pxy[k] += bx[k] * by[k].conj() * scale;
        }
        segments += 1;
        start += step;
    }
    let n = segments as f64;
    pxx.iter_mut().for_each(|v| *v /= n);
    pyy.iter_mut().for_each(|v| *v /= n);
    pxy.iter_mut().for_each(|v| *v /= n);
    let freq = (0..nf).map(|k| k as f64 / (nseg as f64 * dt)).collect();
    Some(Welch { freq, pxx, pyy, pxy, segments })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn welch_of_a_sine_integrates_to_its_variance() {
        // A sine of amplitude 2 has variance 2; the Hann-windowed one-sided PSD integrates to it within the
        // window's leakage beyond ±3 bins (< 0.1 %), so 1 % is a safe tolerance.
        let dt = 0.05;
        let x: Vec<f64> = (0..20_000).map(|i| 2.0 * (std::f64::consts::TAU * 0.8 * i as f64 * dt).sin()).collect();
        let w = welch(&x, &x, dt, 1024).expect("long enough");
        let df = w.freq[1] - w.freq[0];
        let var: f64 = w.pxx.iter().sum::<f64>() * df;
        assert!((var - 2.0).abs() < 0.02, "{var}");
        assert!(w.co_coherence().iter().skip(1).take(100).all(|c| (c - 1.0).abs() < 1e-9));
    }
}
