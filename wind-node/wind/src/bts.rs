//! TurbSim full-field binary files (`.bts`), read and written exactly as OpenFAST's TurbSim writes them
//! (TurbSim user's guide, "Binary full-field files (.bts)"; InflowWind `Read_TurbSim_FF`). Little-endian:
//!
//! | field | type |
//! |---|---|
//! | id (7 = periodic, 8 = not periodic) | int16 |
//! | NZ, NY, NTwr, NT | 4 × int32 |
//! | dz, dy, dt [m, m, s], U_hub [m/s], z_hub, z_bottom \[m\] | 6 × float32 |
//! | Vslope_u, Voffset_u, Vslope_v, Voffset_v, Vslope_w, Voffset_w | 6 × float32 |
//! | nchar, then nchar bytes of description (ASCII) | int32 + bytes |
//! | for each time step: grid (z outer, then y, then component u, v, w fastest), then the NTwr tower points (3 components each) | int16 |
//!
//! A velocity is `(int16 − Voffset) / Vslope` [m/s]. Grid row iz is at z_bottom + iz·dz, column iy at the
//! lateral coordinate −(NY−1)·dy/2 + iy·dy (y to the left looking downwind).

use std::path::Path;

use crate::flowbox::FlowBox;
use crate::WindError;

/// Contents of a .bts file, velocities dequantised to float.
#[derive(Debug, Clone, PartialEq)]
pub struct BtsBox {
    /// File id: 7 periodic, 8 not periodic.
    pub id: i16,
    /// Grid points over the height [-].
    pub nz: usize,
    /// Grid points across [-].
    pub ny: usize,
    /// Tower points below the grid [-].
    pub ntwr: usize,
    /// Time steps [-].
    pub nt: usize,
    /// Vertical spacing \[m\].
    pub dz: f32,
    /// Lateral spacing \[m\].
    pub dy: f32,
    /// Time step \[s\].
    pub dt: f32,
    /// Mean hub-height wind speed [m/s].
    pub u_hub: f32,
    /// Hub height \[m\].
    pub z_hub: f32,
    /// Height of the lowest grid row \[m\].
    pub z_bottom: f32,
    /// Free-text description.
    pub description: String,
    /// Grid velocities [m/s], index `((it · nz + iz) · ny + iy) · 3 + c`.
    pub grid: Vec<f32>,
    /// Tower velocities [m/s], index `(it · ntwr + i) · 3 + c`.
    pub tower: Vec<f32>,
    /// Quantisation `[(slope, offset); 3]` read from a file; `None` lets [`write()`] choose it from the data
    /// range as TurbSim does. Kept so that a file read and written back is byte-identical.
    pub scaling: Option<[(f32, f32); 3]>,
}

/// Header bytes before the description: 2 + 4·4 + 6·4 + 6·4 + 4.
const FIXED_HEADER: usize = 2 + 16 + 24 + 24 + 4;
const INT_MIN: f64 = -32768.0;
const INT_MAX: f64 = 32767.0;

impl BtsBox {
    /// The box as a [`FlowBox`] (lateral coordinates centred on 0, advected at `u_hub`, or at
    /// `fallback_speed` when the file's U_hub is not positive).
    pub fn to_flow_box(&self, fallback_speed: f64) -> FlowBox {
        let u = if self.u_hub > 0.0 { self.u_hub as f64 } else { fallback_speed };
        FlowBox {
            ny: self.ny,
            nz: self.nz,
            nt: self.nt,
            dy: self.dy as f64,
            dz: self.dz as f64,
            dt: self.dt as f64,
            y_first: -(self.ny as f64 - 1.0) * self.dy as f64 / 2.0,
            z_first: self.z_bottom as f64,
            advection_speed: u,
            data: self.grid.clone(),
        }
    }

    /// A box from a [`FlowBox`] (no tower points), for writing generated turbulence as a TurbSim file.
    pub fn from_flow_box(b: &FlowBox, z_hub: f64, description: &str) -> Self {
        Self {
            id: 7,
            nz: b.nz,
            ny: b.ny,
            ntwr: 0,
            nt: b.nt,
            dz: b.dz as f32,
            dy: b.dy as f32,
            dt: b.dt as f32,
            u_hub: b.advection_speed as f32,
            z_hub: z_hub as f32,
            z_bottom: b.z_first as f32,
            description: description.to_string(),
            grid: b.data.clone(),
            tower: vec![],
            scaling: None,
        }
    }

    fn check(&self, path: &str) -> Result<(), WindError> {
        let bad = |m: String| Err(WindError::Bts { path: path.into(), message: m });
        if self.grid.len() != self.nt * self.nz * self.ny * 3 {
            return bad(format!(
                "grid has {} values, expected nt·nz·ny·3 = {}",
                self.grid.len(),
                self.nt * self.nz * self.ny * 3
            ));
        }
        if self.tower.len() != self.nt * self.ntwr * 3 {
            return bad(format!(
                "tower has {} values, expected nt·ntwr·3 = {}",
                self.tower.len(),
                self.nt * self.ntwr * 3
            ));
        }
        if self.grid.iter().chain(&self.tower).any(|v| !v.is_finite()) {
            return bad("a velocity is not finite".into());
        }
        if self.description.len() > i32::MAX as usize {
            return bad("description too long".into());
        }
        Ok(())
    }
}

/// Read a .bts file. Any inconsistency (wrong id, non-positive sizes or spacings, a size that does not match
/// the header, truncation, trailing bytes) is an error naming what is wrong.
pub fn read(path: impl AsRef<Path>) -> Result<BtsBox, WindError> {
    let path = path.as_ref();
    let name = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|source| WindError::Io { path: name.clone(), source })?;
    parse(&bytes, &name)
}

/// Parse the bytes of a .bts file (`name` is used in error messages).
pub fn parse(bytes: &[u8], name: &str) -> Result<BtsBox, WindError> {
    let bad = |m: String| WindError::Bts { path: name.to_string(), message: m };
    if bytes.len() < FIXED_HEADER {
        return Err(bad(format!("file has {} bytes, shorter than the {FIXED_HEADER}-byte header", bytes.len())));
    }
    let mut r = Reader { bytes, pos: 0 };
    let id = r.i16();
    if id != 7 && id != 8 {
        return Err(bad(format!("file id {id}, expected 7 (periodic) or 8 (not periodic)")));
    }
    let (nz, ny, ntwr, nt) = (r.i32(), r.i32(), r.i32(), r.i32());
    for (label, v, min) in [("NZ", nz, 1), ("NY", ny, 1), ("NTwr", ntwr, 0), ("NT", nt, 1)] {
        if v < min {
            return Err(bad(format!("{label} = {v}, must be ≥ {min}")));
        }
    }
    let (dz, dy, dt, u_hub, z_hub, z_bottom) = (r.f32(), r.f32(), r.f32(), r.f32(), r.f32(), r.f32());
    for (label, v) in [("dz", dz), ("dy", dy), ("dt", dt)] {
        if !(v.is_finite() && v > 0.0) {
            return Err(bad(format!("{label} = {v}, must be finite and > 0")));
        }
    }
    for (label, v) in [("U_hub", u_hub), ("z_hub", z_hub), ("z_bottom", z_bottom)] {
        if !v.is_finite() {
            return Err(bad(format!("{label} = {v} is not finite")));
        }
    }
    let mut scaling = [(0.0f32, 0.0f32); 3];
    for (c, s) in scaling.iter_mut().enumerate() {
        *s = (r.f32(), r.f32());
        if !(s.0.is_finite() && s.0 != 0.0 && s.1.is_finite()) {
            return Err(bad(format!(
                "slope/offset of component {c} = ({}, {}) unusable (slope must be finite and non-zero)",
                s.0, s.1
            )));
        }
    }
    let nchar = r.i32();
    if nchar < 0 {
        return Err(bad(format!("description length {nchar} < 0")));
    }
    let (nz, ny, ntwr, nt, nchar) = (nz as usize, ny as usize, ntwr as usize, nt as usize, nchar as usize);
    let per_step = (nz.checked_mul(ny).and_then(|g| g.checked_add(ntwr)).and_then(|p| p.checked_mul(3)))
        .ok_or_else(|| bad("grid size overflows".into()))?;
    let expected = per_step
        .checked_mul(nt)
        .and_then(|v| v.checked_mul(2))
        .and_then(|v| v.checked_add(FIXED_HEADER + nchar))
        .ok_or_else(|| bad("file size overflows".into()))?;
    if bytes.len() != expected {
        let what = if bytes.len() < expected { "truncated" } else { "has trailing bytes" };
        return Err(bad(format!(
            "{what}: {} bytes, header (NZ={nz}, NY={ny}, NTwr={ntwr}, NT={nt}, {nchar}-char description) implies {expected}",
            bytes.len()
        )));
    }
    let description = String::from_utf8_lossy(&bytes[r.pos..r.pos + nchar]).into_owned();
    r.pos += nchar;
    let mut grid = Vec::with_capacity(nt * nz * ny * 3);
    let mut tower = Vec::with_capacity(nt * ntwr * 3);
    let deq = |raw: i16, c: usize| ((raw as f64 - scaling[c].1 as f64) / scaling[c].0 as f64) as f32;
    for _ in 0..nt {
        for _ in 0..nz * ny {
            for c in 0..3 {
                grid.push(deq(r.i16(), c));
            }
        }
        for _ in 0..ntwr {
            for c in 0..3 {
                tower.push(deq(r.i16(), c));
            }
        }
    }
    Ok(BtsBox {
        id,
        nz,
        ny,
        ntwr,
        nt,
        dz,
        dy,
        dt,
        u_hub,
        z_hub,
        z_bottom,
        description,
        grid,
        tower,
        scaling: Some(scaling),
    })
}

/// Write `b` as a .bts file.
pub fn write(path: impl AsRef<Path>, b: &BtsBox) -> Result<(), WindError> {
    let path = path.as_ref();
    let name = path.display().to_string();
    let bytes = to_bytes(b, &name)?;
    std::fs::write(path, bytes).map_err(|source| WindError::Io { path: name, source })
}

/// The bytes of `b` as a .bts file. Quantisation: `b.scaling` when given and every value fits in int16 with
/// it; otherwise TurbSim's choice, slope = 65535/(max − min), offset = −32768 − slope·min per component
/// (slope 1, offset 0 for a constant component).
pub fn to_bytes(b: &BtsBox, name: &str) -> Result<Vec<u8>, WindError> {
    b.check(name)?;
    let mut scaling = [(1.0f32, 0.0f32); 3];
    for (c, s) in scaling.iter_mut().enumerate() {
        let values = b.grid.iter().chain(&b.tower).skip(c).step_by(3).map(|v| *v as f64);
        let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(v), hi.max(v)));
        let fits = |(slope, offset): (f32, f32)| {
            if !lo.is_finite() {
                return true;
            }
            let (a, b) = (lo * slope as f64 + offset as f64, hi * slope as f64 + offset as f64);
            a.min(b).round() >= INT_MIN && a.max(b).round() <= INT_MAX
        };
        let given = b.scaling.map(|sc| sc[c]).filter(|sc| fits(*sc));
        *s = match given {
            Some(g) => g,
            None if lo.is_finite() && hi > lo => {
                let slope = (INT_MAX - INT_MIN) / (hi - lo);
                (slope as f32, (INT_MIN - slope * lo) as f32)
            }
            None => (1.0, 0.0),
        };
    }
    let mut out = Vec::with_capacity(FIXED_HEADER + b.description.len() + 2 * (b.grid.len() + b.tower.len()));
    out.extend_from_slice(&b.id.to_le_bytes());
    for v in [b.nz, b.ny, b.ntwr, b.nt] {
        let v = i32::try_from(v)
            .map_err(|_| WindError::Bts { path: name.into(), message: format!("size {v} exceeds int32") })?;
        out.extend_from_slice(&v.to_le_bytes());
    }
    for v in [b.dz, b.dy, b.dt, b.u_hub, b.z_hub, b.z_bottom] {
        out.extend_from_slice(&v.to_le_bytes());
    }
    for (slope, offset) in scaling {
        out.extend_from_slice(&slope.to_le_bytes());
        out.extend_from_slice(&offset.to_le_bytes());
    }
    out.extend_from_slice(&(b.description.len() as i32).to_le_bytes());
    out.extend_from_slice(b.description.as_bytes());
    let q = |v: f32, c: usize| -> i16 {
        (v as f64 * scaling[c].0 as f64 + scaling[c].1 as f64).round().clamp(INT_MIN, INT_MAX) as i16
    };
    let grid_step = b.nz * b.ny * 3;
    let tower_step = b.ntwr * 3;
    for it in 0..b.nt {
        for (i, v) in b.grid[it * grid_step..(it + 1) * grid_step].iter().enumerate() {
            out.extend_from_slice(&q(*v, i % 3).to_le_bytes());
        }
        for (i, v) in b.tower[it * tower_step..(it + 1) * tower_step].iter().enumerate() {
            out.extend_from_slice(&q(*v, i % 3).to_le_bytes());
        }
    }
    Ok(out)
}

/// Bounds are checked once against the header before reading, so these reads never run past the end.
struct Reader<'a> {
    bytes: &'a [u8],
    pos: usize,
}

impl Reader<'_> {
    fn take<const N: usize>(&mut self) -> [u8; N] {
        let mut a = [0u8; N];
        if let Some(s) = self.bytes.get(self.pos..self.pos + N) {
            a.copy_from_slice(s);
        }
        self.pos += N;
        a
    }
    fn i16(&mut self) -> i16 {
        i16::from_le_bytes(self.take())
    }
    fn i32(&mut self) -> i32 {
        i32::from_le_bytes(self.take())
    }
    fn f32(&mut self) -> f32 {
        f32::from_le_bytes(self.take())
    }
}
