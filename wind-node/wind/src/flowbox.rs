//! A full-field wind box on a regular lateral–vertical grid, periodic in time (the form TurbSim writes and the
//! Veers generator produces), and its interpolation.

/// Velocities on a y–z grid over time, in the box frame: u along the mean wind, v lateral (to the left looking
/// downwind, v = z × u), w up. Total velocities (mean profile included), like a TurbSim file.
#[derive(Debug, Clone, PartialEq)]
pub struct FlowBox {
    /// Grid points across (lateral) [-].
    pub ny: usize,
    /// Grid points over the height [-].
    pub nz: usize,
    /// Time steps [-]. The box is periodic with period `nt · dt`.
    pub nt: usize,
    /// Lateral spacing \[m\].
    pub dy: f64,
    /// Vertical spacing \[m\].
    pub dz: f64,
    /// Time step \[s\].
    pub dt: f64,
    /// Lateral coordinate of column 0, relative to the box centre line \[m\].
    pub y_first: f64,
    /// Height above sea level of row 0 \[m\].
    pub z_first: f64,
    /// Mean (hub) wind speed that advects the frozen field [m/s].
    pub advection_speed: f64,
    /// Velocities `[u, v, w]` [m/s], index `((it · nz + iz) · ny + iy) · 3 + c`.
    pub data: Vec<f32>,
}

impl FlowBox {
    /// Index of component `c` at time `it`, row `iz`, column `iy` in `data`.
    #[inline]
    pub fn index(&self, it: usize, iz: usize, iy: usize, c: usize) -> usize {
        ((it * self.nz + iz) * self.ny + iy) * 3 + c
    }

    /// Period of the box \[s\].
    pub fn period(&self) -> f64 {
        self.nt as f64 * self.dt
    }

    /// Velocity `[u, v, w]` in the box frame [m/s] at box time `tau` \[s\] (wrapped into the period), lateral
    /// coordinate `y` and height `z` \[m\]. Trilinear interpolation; points outside the grid take the value at
    /// the nearest edge (clamped).
    #[inline]
    pub fn sample(&self, tau: f64, y: f64, z: f64) -> [f64; 3] {
        let (t0, t1, wt) = self.time_weights(tau);
        let (y0, y1, wy) = axis_weights((y - self.y_first) / self.dy, self.ny);
        let (z0, z1, wz) = axis_weights((z - self.z_first) / self.dz, self.nz);
        let mut out = [0.0; 3];
        let corners = [
            (t0, z0, y0, (1.0 - wt) * (1.0 - wz) * (1.0 - wy)),
            (t0, z0, y1, (1.0 - wt) * (1.0 - wz) * wy),
            (t0, z1, y0, (1.0 - wt) * wz * (1.0 - wy)),
            (t0, z1, y1, (1.0 - wt) * wz * wy),
            (t1, z0, y0, wt * (1.0 - wz) * (1.0 - wy)),
            (t1, z0, y1, wt * (1.0 - wz) * wy),
            (t1, z1, y0, wt * wz * (1.0 - wy)),
            (t1, z1, y1, wt * wz * wy),
        ];
        for (it, iz, iy, w) in corners {
            let i = self.index(it, iz, iy, 0);
            out[0] += w * self.data[i] as f64;
            out[1] += w * self.data[i + 1] as f64;
            out[2] += w * self.data[i + 2] as f64;
        }
        out
    }

    #[inline]
    fn time_weights(&self, tau: f64) -> (usize, usize, f64) {
        let x = (tau / self.dt).rem_euclid(self.nt as f64);
        let i0 = (x.floor() as usize).min(self.nt - 1);
        let w = (x - i0 as f64).clamp(0.0, 1.0);
        (i0, (i0 + 1) % self.nt, w)
    }

    /// The time series of component `c` at grid point (`iz`, `iy`) [m/s].
    pub fn series(&self, iz: usize, iy: usize, c: usize) -> Vec<f64> {
        (0..self.nt).map(|it| self.data[self.index(it, iz, iy, c)] as f64).collect()
    }

    /// Grid point nearest the box centre (lateral 0) at height `z` \[m\]: `(iz, iy)`.
    pub fn nearest_point(&self, y: f64, z: f64) -> (usize, usize) {
        let iy = ((y - self.y_first) / self.dy).round().clamp(0.0, (self.ny - 1) as f64) as usize;
        let iz = ((z - self.z_first) / self.dz).round().clamp(0.0, (self.nz - 1) as f64) as usize;
        (iz, iy)
    }
}

#[inline]
fn axis_weights(x: f64, n: usize) -> (usize, usize, f64) {
    let max = (n - 1) as f64;
    let x = if x.is_finite() { x.clamp(0.0, max) } else { 0.0 };
    let i0 = (x.floor() as usize).min(n.saturating_sub(2));
    let i1 = (i0 + 1).min(n - 1);
    (i0, i1, (x - i0 as f64).clamp(0.0, 1.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn linear_box() -> FlowBox {
        // u = 1 + 0.1 t + 0.01 y + 0.001 z on a 4 × 3 grid, 10 steps: trilinear interpolation is exact for it.
        let (ny, nz, nt, dy, dz, dt) = (4, 3, 10, 2.0, 5.0, 0.5);
        let mut data = vec![0.0f32; nt * nz * ny * 3];
        let b = FlowBox { ny, nz, nt, dy, dz, dt, y_first: -3.0, z_first: 100.0, advection_speed: 10.0, data: vec![] };
        for it in 0..nt {
            for iz in 0..nz {
                for iy in 0..ny {
                    let (t, y, z) = (it as f64 * dt, -3.0 + iy as f64 * dy, 100.0 + iz as f64 * dz);
                    data[b.index(it, iz, iy, 0)] = (1.0 + 0.1 * t + 0.01 * y + 0.001 * z) as f32;
                    data[b.index(it, iz, iy, 1)] = -(y as f32);
                    data[b.index(it, iz, iy, 2)] = z as f32;
                }
            }
        }
        FlowBox { data, ..b }
    }

    #[test]
    fn trilinear_interpolation_is_exact_for_a_linear_field_and_clamps_outside() {
        let b = linear_box();
        let v = b.sample(1.3, 0.7, 107.0);
        // Exact up to f32 storage (1e-6 relative of values ~1…100).
        assert!((v[0] - (1.0 + 0.13 + 0.007 + 0.107)).abs() < 1e-5, "{v:?}");
        assert!((v[1] + 0.7).abs() < 1e-5 && (v[2] - 107.0).abs() < 1e-4);
        // Outside the grid: the edge value.
        let e = b.sample(1.3, 50.0, 500.0);
        assert!((e[1] + 3.0).abs() < 1e-5 && (e[2] - 110.0).abs() < 1e-4);
        // Periodic in time: τ and τ + period give the same velocity.
        let p = b.sample(1.3 + b.period(), 0.7, 107.0);
        assert!((p[0] - v[0]).abs() < 1e-9);
    }
}
