//! Strip-theory aerodynamics of the IEA 15 MW blade and of the wind vanes (MODEL.md §5, study section 4.1.4,
//! eq. 4.52–4.63), cross-flow principle.
//!
//! Blade frame B: origin at the blade+yoke COG, y^b along the blade axis (root at `blade_root_y` < 0, tip
//! towards +y^b), z^b up at rest. The plant's blade orientation is the yoke's (identity at rest); this model
//! applies the static pitch β₀ itself: section i has pitch φ_i = θ_z,i + β₀ about y^b, θ_z the twist in the
//! sign convention `wind.twist_convention` selects (default `hawc2`: θ_z = −BlTwist, −15.59° at the root; see
//! docs/wind.md "Twist sign (issue #13, item 3)"). Geometry at φ = 0: chord along x^b with the leading edge
//! at −x^b (into a wind along +x^b), suction side up (+z^b) — with the root at −y^b that is the real blade's
//! handedness (leading edge, suction side, tip form a right-handed triple as HAWC2's x, y, z do); φ > 0
//! turns the leading edge up (right-handed about +y^b, nose up). With the relative
//! inflow w = wind − section velocity expressed in B, only its (x^b, z^b) part counts (cross flow); its
//! angle γ = atan2(w_z, w_x) gives the angle of attack α = φ + γ (eq. 4.55). Drag acts along the inflow,
//! lift perpendicular to it (towards +z^b for γ = 0, α > 0), the pitching moment (Cm about the quarter chord,
//! positive nose-up = increasing α) about +y^b: L, D = ½ρV²A·Cl, Cd; M = ½ρV²A·c·Cm (eq. 4.52–4.54; the
//! study's eq. 4.54 drops the chord c, which makes M a force — kept dimensionally right here). Loads act at
//! the quarter chord and are summed about the COG (eq. 4.56–4.57).
//!
//! Wind vanes: flat plates on the yoke (Cl = 2 sin α cos α, Cd = 2 sin² α, Cm = −sin α / 4, eq. 4.60–4.62),
//! span along z^b, chord along x^b rotated by ±θ_v about z^b (vane k uses +θ_v for even k, −θ_v for odd k),
//! sections over the height, loads at the rotation axis, summed about the lower-block COG.

use hmc_messages::scenario::wind::TwistConvention;
use hmc_messages::scenario::{Scenario, WindParams};
use hmc_messages::{BodyState, PlantState, VaneLoads, WindLoads, SCHEMA_VERSION};

use crate::field::WindField;
use crate::WindError;

/// The blade table shipped with the crate (IEA 15 MW, see the header of the file for sources and licence).
pub const BLADE_CSV: &str = include_str!("../data/iea15mw_blade.csv");
/// The HAWC2 polars of the IEA 15 MW blade by thickness (see the header of the file).
pub const POLARS_CSV: &str = include_str!("../data/iea15mw_polars.csv");

/// Resolution of the resampled polar tables [deg].
const POLAR_STEP_DEG: f64 = 0.5;
const POLAR_POINTS: usize = 721; // −180° … +180° in 0.5° steps

type Vec3 = [f64; 3];
type Mat3 = [[f64; 3]; 3];

/// Cl, Cd, Cm(α, t/c) of the blade's profiles on a uniform α grid, interpolated linearly in t/c.
#[derive(Debug, Clone)]
pub struct Polars {
    /// Relative thickness of each profile [%], ascending.
    thickness: Vec<f64>,
    /// `[Cl, Cd, Cm]` per profile, POLAR_POINTS each.
    coeffs: Vec<[f64; 3]>,
}

impl Polars {
    /// Parse the compact polar table (`thickness_pct, aoa_deg, cl, cd, cm`; `#` comments; one header line).
    pub fn parse(text: &str) -> Result<Self, WindError> {
        const TABLE: &str = "iea15mw_polars.csv";
        let err = |m: String| WindError::Data { table: TABLE, message: m };
        let mut profiles: Vec<(f64, Vec<[f64; 4]>)> = vec![];
        for (_, v) in table_rows(text, "thickness", TABLE)? {
            match profiles.last_mut() {
                Some((tc, rows)) if *tc == v[0] => rows.push([v[1], v[2], v[3], v[4]]),
                _ => profiles.push((v[0], vec![[v[1], v[2], v[3], v[4]]])),
            }
        }
        if profiles.is_empty() {
            return Err(err("no profiles".into()));
        }
        profiles.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut coeffs = Vec::with_capacity(profiles.len() * POLAR_POINTS);
        for (tc, rows) in &profiles {
            if rows.len() < 2 || rows.windows(2).any(|w| w[1][0] <= w[0][0]) {
                return Err(err(format!("profile t/c = {tc}: AoA must increase, ≥ 2 rows")));
            }
            for i in 0..POLAR_POINTS {
                let a = -180.0 + POLAR_STEP_DEG * i as f64;
                let k = rows.partition_point(|r| r[0] < a).clamp(1, rows.len() - 1);
                let (r0, r1) = (rows[k - 1], rows[k]);
                let w = ((a - r0[0]) / (r1[0] - r0[0])).clamp(0.0, 1.0);
                coeffs.push([0, 1, 2].map(|c| r0[c + 1] + w * (r1[c + 1] - r0[c + 1])));
            }
        }
        Ok(Self { thickness: profiles.iter().map(|p| p.0).collect(), coeffs })
    }

    /// The two profiles bracketing thickness `tc` [%] and the weight of the second.
    pub fn bracket(&self, tc: f64) -> (usize, usize, f64) {
        let t = &self.thickness;
        if t.len() == 1 || tc <= t[0] {
            return (0, 0, 0.0);
        }
        if tc >= t[t.len() - 1] {
            return (t.len() - 1, t.len() - 1, 0.0);
        }
        let k = t.partition_point(|x| *x < tc).clamp(1, t.len() - 1);
        (k - 1, k, (tc - t[k - 1]) / (t[k] - t[k - 1]))
    }

    /// `[Cl, Cd, Cm]` at angle of attack `alpha` \[rad\] for the bracket `(p0, p1, w)` of [`Polars::bracket`].
    #[inline]
    pub fn lookup(&self, alpha: f64, (p0, p1, w): (usize, usize, f64)) -> [f64; 3] {
        let x = ((wrap_pi(alpha).to_degrees() + 180.0) / POLAR_STEP_DEG).clamp(0.0, (POLAR_POINTS - 1) as f64);
        let i = (x as usize).min(POLAR_POINTS - 2);
        let f = x - i as f64;
        let at = |p: usize| {
            let a = &self.coeffs[p * POLAR_POINTS + i];
            let b = &self.coeffs[p * POLAR_POINTS + i + 1];
            [a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1]), a[2] + f * (b[2] - a[2])]
        };
        let (c0, c1) = (at(p0), at(p1));
        [c0[0] + w * (c1[0] - c0[0]), c0[1] + w * (c1[1] - c0[1]), c0[2] + w * (c1[2] - c0[2])]
    }
}

/// One row of the blade table.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BladeStation {
    /// Position along the blade as a fraction of its length, 0 at the root [-].
    pub span_fraction: f64,
    /// Chord \[m\].
    pub chord: f64,
    /// Aerodynamic twist \[rad\], AeroDyn's `BlTwist` as the table stores it (+15.59° at the root, positive
    /// towards feather); θ_z of eq. 4.55 is `TwistConvention::sign() · twist`.
    pub twist: f64,
    /// Relative thickness t/c [%].
    pub thickness: f64,
    /// Pitch-axis position, fraction of chord from the leading edge [-].
    pub pitch_axis: f64,
}

/// The rows of a compact data table: five comma-separated finite numbers per line, each with its 1-based line
/// number; blank lines, `#` comments and the header line (starting with `header`) are skipped.
fn table_rows(text: &str, header: &str, table: &'static str) -> Result<Vec<(usize, [f64; 5])>, WindError> {
    let err = |lineno: usize, m: String| WindError::Data { table, message: format!("line {lineno}: {m}") };
    let mut rows = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') || line.starts_with(header) {
            continue;
        }
        let v: Vec<f64> = line
            .split(',')
            .map(|x| x.trim().parse::<f64>())
            .collect::<Result<_, _>>()
            .map_err(|e| err(i + 1, e.to_string()))?;
        match <[f64; 5]>::try_from(v) {
            Ok(row) if row.iter().all(|x| x.is_finite()) => rows.push((i + 1, row)),
            _ => return Err(err(i + 1, "expected 5 finite numbers".into())),
        }
    }
    Ok(rows)
}

/// Parse the compact blade table (`span_fraction, chord_m, twist_deg, thickness_pct, pitch_axis`).
pub fn parse_blade(text: &str) -> Result<Vec<BladeStation>, WindError> {
    const TABLE: &str = "iea15mw_blade.csv";
    let err = |m: String| WindError::Data { table: TABLE, message: m };
    let mut out: Vec<BladeStation> = vec![];
    for (lineno, v) in table_rows(text, "span", TABLE)? {
        if v[1] <= 0.0 {
            return Err(err(format!("line {lineno}: chord must be > 0")));
        }
        if out.last().is_some_and(|p| p.span_fraction >= v[0]) {
            return Err(err(format!("line {lineno}: span fraction must increase")));
        }
        out.push(BladeStation {
            span_fraction: v[0],
            chord: v[1],
            twist: v[2].to_radians(),
            thickness: v[3],
            pitch_axis: v[4],
        });
    }
    if out.len() < 2 {
        return Err(err("fewer than 2 stations".into()));
    }
    Ok(out)
}

/// One strip of the blade.
#[derive(Debug, Clone, Copy)]
struct Section {
    /// Quarter-chord point in B [m].
    pos: Vec3,
    /// Planform area chord · Δs [m²].
    area: f64,
    /// Chord [m].
    chord: f64,
    /// Section pitch φ = θ_z + β₀ [rad] (θ_z = sign · BlTwist, [`TwistConvention::sign`]).
    phi: f64,
    /// Polar bracket by thickness.
    bracket: (usize, usize, f64),
}

/// Wind-vane geometry.
#[derive(Debug, Clone)]
struct Vanes {
    count: u32,
    width: f64,
    /// Section centres in H [m].
    points: Vec<Vec3>,
    /// Area per section [m²].
    area: f64,
}

/// The aerodynamic model: blade sections, polars and (optionally) vanes. Built once; [`Aero::loads`] does
/// not allocate.
#[derive(Debug, Clone)]
pub struct Aero {
    rho: f64,
    static_pitch: f64,
    twist_convention: TwistConvention,
    sections: Vec<Section>,
    polars: Polars,
    vanes: Option<Vanes>,
}

/// Aerodynamic force and moment on one body, both in G.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct BodyLoads {
    /// Force in G \[N\].
    pub force: Vec3,
    /// Moment about the body's reference point (blade: its COG), G axes [N m].
    pub moment: Vec3,
}

impl Aero {
    /// The model of the scenario's `[wind]` section.
    /// `wind.blade_root_y` and `wind.blade_length` must agree with `plant.geometry.blade_root` / `blade_tip`
    /// (1 mm), so that the aero strips and the plant's blade are the same blade.
    pub fn from_scenario(s: &Scenario) -> Result<Self, WindError> {
        let g = &s.plant.geometry;
        if (g.blade_root[1] - s.wind.blade_root_y).abs() > 1e-3 {
            return Err(WindError::param(
                "wind.blade_root_y",
                format!("{} differs from plant.geometry.blade_root y = {}", s.wind.blade_root_y, g.blade_root[1]),
            ));
        }
        if (g.blade_tip[1] - g.blade_root[1] - s.wind.blade_length).abs() > 1e-3 {
            return Err(WindError::param(
                "wind.blade_length",
                format!(
                    "{} differs from plant.geometry blade_tip y − blade_root y = {}",
                    s.wind.blade_length,
                    g.blade_tip[1] - g.blade_root[1]
                ),
            ));
        }
        Self::new(&s.wind)
    }

    /// The model for a `[wind]` section.
    pub fn new(w: &WindParams) -> Result<Self, WindError> {
        if w.aero_sections < 1 {
            return Err(WindError::param("wind.aero_sections", "must be ≥ 1"));
        }
        let table = parse_blade(BLADE_CSV)?;
        let polars = Polars::parse(POLARS_CSV)?;
        let n = w.aero_sections as usize;
        let ds = w.blade_length / n as f64;
        let twist_sign = w.twist_convention.sign();
        let sections = (0..n)
            .map(|i| {
                let s = (i as f64 + 0.5) / n as f64;
                let st = interp_station(&table, s);
                let phi = twist_sign * st.twist + w.static_pitch;
                // Chord direction (leading → trailing edge) in the x^b–z^b plane: (cos φ, 0, −sin φ); the quarter
                // chord lies (pitch_axis − 0.25)·c from the pitch axis towards the leading edge.
                let lead = (st.pitch_axis - 0.25) * st.chord;
                let pos = [-lead * phi.cos(), w.blade_root_y + s * w.blade_length, lead * phi.sin()];
                Section { pos, area: st.chord * ds, chord: st.chord, phi, bracket: polars.bracket(st.thickness) }
            })
            .collect();
        let vanes = (w.vane_count > 0).then(|| {
            let m = w.vane_sections.max(1) as usize;
            let dh = w.vane_height / m as f64;
            Vanes {
                count: w.vane_count,
                width: w.vane_width,
                points: (0..m)
                    .map(|i| {
                        [
                            w.vane_center[0],
                            w.vane_center[1],
                            w.vane_center[2] - w.vane_height / 2.0 + (i as f64 + 0.5) * dh,
                        ]
                    })
                    .collect(),
                area: w.vane_width * dh,
            }
        });
        Ok(Self {
            rho: w.air_density,
            static_pitch: w.static_pitch,
            twist_convention: w.twist_convention,
            sections,
            polars,
            vanes,
        })
    }

    /// Static pitch β₀ applied by this model \[rad\].
    pub fn static_pitch(&self) -> f64 {
        self.static_pitch
    }

    /// Twist sign convention in use (`wind.twist_convention`).
    pub fn twist_convention(&self) -> TwistConvention {
        self.twist_convention
    }

    /// Pitch φ_i = θ_z,i + β₀ of each section about +y^b, root first \[rad\]: the angle of attack in a wind
    /// along +x^b (eq. 4.55 with γ = 0). φ > 0 is nose up (leading edge towards +z^b).
    pub fn section_pitches(&self) -> impl Iterator<Item = f64> + '_ {
        self.sections.iter().map(|s| s.phi)
    }

    /// Number of blade sections.
    pub fn sections(&self) -> usize {
        self.sections.len()
    }

    /// Total planform area of the blade Σ c·Δs \[m²\].
    pub fn blade_area(&self) -> f64 {
        self.sections.iter().map(|s| s.area).sum()
    }

    /// The polars in use.
    pub fn polars(&self) -> &Polars {
        &self.polars
    }

    /// Loads for plant state `state`: blade loads from `bodies.blade`; vane loads (on the yoke, i.e. moving
    /// with `bodies.blade`, at `actuators.wind_vanes.angle`, moment about `bodies.lower_block`'s COG) when the
    /// configuration name contains `vane` (`wind_vanes`) and the scenario has vanes. `step`, `seq` and `sim_time` are copied from the state.
    pub fn loads(&self, field: &WindField, state: &PlantState) -> WindLoads {
        let t = state.sim_time;
        let blade = self.blade_loads(field, t, &state.bodies.blade);
        let vanes = if state.configuration.contains("vane") {
            self.vane_loads(
                field,
                t,
                &state.bodies.blade,
                state.bodies.lower_block.position,
                state.actuators.wind_vanes.angle,
            )
        } else {
            None
        };
        WindLoads {
            schema_version: SCHEMA_VERSION,
            seq: state.seq,
            step: state.step,
            sim_time: t,
            force: blade.force,
            moment: blade.moment,
            vanes,
            hub_wind: field.velocity(t, state.bodies.blade.position),
        }
    }

    /// Aerodynamic loads on the blade in pose/velocity `body` (G) at time `t` \[s\].
    pub fn blade_loads(&self, field: &WindField, t: f64, body: &BodyState) -> BodyLoads {
        let r = rotation(&body.quaternion);
        let half_rho = 0.5 * self.rho;
        let mut f_b = [0.0; 3];
        let mut m_b = [0.0; 3];
        for s in &self.sections {
            let arm = mat_vec(&r, &s.pos);
            let p = add(body.position, arm);
            let v_sec = add(body.velocity, cross(body.angular_velocity, arm));
            let rel = sub(field.velocity(t, p), v_sec);
            let rel_b = mat_t_vec(&r, &rel);
            let (a, b) = (rel_b[0], rel_b[2]);
            let v2 = a * a + b * b;
            if v2 < 1e-12 {
                continue;
            }
            let v = v2.sqrt();
            let (ux, uz) = (a / v, b / v);
            let alpha = s.phi + b.atan2(a);
            let [cl, cd, cm] = self.polars.lookup(alpha, s.bracket);
            let q = half_rho * v2 * s.area;
            let (lift, drag) = (q * cl, q * cd);
            let f = [drag * ux - lift * uz, 0.0, drag * uz + lift * ux];
            let m = cross(s.pos, f);
            f_b = add(f_b, f);
            m_b = add(m_b, [m[0], m[1] + q * s.chord * cm, m[2]]);
        }
        BodyLoads { force: mat_vec(&r, &f_b), moment: mat_vec(&r, &m_b) }
    }

    /// Aerodynamic loads on the vanes, mounted on the yoke (study section 4.1.4: they move with the blade
    /// body `blade`, G) at vane angle `vane_angle` \[rad\] about z^b (= z^h, UQC locked); the moment is about
    /// the lower-block COG `lb_position` (G) as `VaneLoads` requires. `None` when the scenario has no vanes.
    pub fn vane_loads(
        &self,
        field: &WindField,
        t: f64,
        blade: &BodyState,
        lb_position: Vec3,
        vane_angle: f64,
    ) -> Option<VaneLoads> {
        let vanes = self.vanes.as_ref()?;
        let r = rotation(&blade.quaternion);
        let half_rho = 0.5 * self.rho;
        let mut f_b = [0.0; 3];
        let mut m_b = [0.0; 3];
        for pt in &vanes.points {
            let arm = mat_vec(&r, pt);
            let p = add(blade.position, arm);
            let v_sec = add(blade.velocity, cross(blade.angular_velocity, arm));
            let rel_b = mat_t_vec(&r, &sub(field.velocity(t, p), v_sec));
            let (a, b) = (rel_b[0], rel_b[1]);
            let v2 = a * a + b * b;
            if v2 < 1e-12 {
                continue;
            }
            let v = v2.sqrt();
            let (ux, uy) = (a / v, b / v);
            let gamma = b.atan2(a);
            for k in 0..vanes.count {
                let theta = if k % 2 == 0 { vane_angle } else { -vane_angle };
                // Angle from the chord (at θ about z^b) to the inflow, about +z^b; lift = z^b × inflow.
                let alpha = wrap_pi(gamma - theta);
                let (sa, ca) = alpha.sin_cos();
                let (cl, cd, cm) = (2.0 * sa * ca, 2.0 * sa * sa, -sa / 4.0);
                let q = half_rho * v2 * vanes.area;
                let (lift, drag) = (q * cl, q * cd);
                let f = [drag * ux - lift * uy, drag * uy + lift * ux, 0.0];
                let m = cross(*pt, f);
                f_b = add(f_b, f);
                // Nose-up (increasing α) is a rotation of the chord about −z^b.
                m_b = add(m_b, [m[0], m[1], m[2] - q * vanes.width * cm]);
            }
        }
        let force = mat_vec(&r, &f_b);
        let moment = add(mat_vec(&r, &m_b), cross(sub(blade.position, lb_position), force));
        Some(VaneLoads { force, moment })
    }
}

fn interp_station(table: &[BladeStation], s: f64) -> BladeStation {
    let k = table.partition_point(|st| st.span_fraction < s).clamp(1, table.len() - 1);
    let (a, b) = (table[k - 1], table[k]);
    let w = ((s - a.span_fraction) / (b.span_fraction - a.span_fraction)).clamp(0.0, 1.0);
    let l = |x: f64, y: f64| x + w * (y - x);
    BladeStation {
        span_fraction: s,
        chord: l(a.chord, b.chord),
        twist: l(a.twist, b.twist),
        thickness: l(a.thickness, b.thickness),
        pitch_axis: l(a.pitch_axis, b.pitch_axis),
    }
}

/// Wrap an angle to [−π, π) \[rad\].
#[inline]
pub fn wrap_pi(a: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    a - TAU * ((a + PI) / TAU).floor()
}

/// Rotation matrix (body → G) of a unit quaternion `[w, x, y, z]`; normalised here, identity if degenerate.
pub fn rotation(q: &[f64; 4]) -> Mat3 {
    let n = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt();
    if !(n.is_finite() && n > 1e-9) {
        return [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    }
    let (w, x, y, z) = (q[0] / n, q[1] / n, q[2] / n, q[3] / n);
    [
        [1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y - w * z), 2.0 * (x * z + w * y)],
        [2.0 * (x * y + w * z), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z - w * x)],
        [2.0 * (x * z - w * y), 2.0 * (y * z + w * x), 1.0 - 2.0 * (x * x + y * y)],
    ]
}

#[inline]
fn mat_vec(r: &Mat3, v: &Vec3) -> Vec3 {
    [0, 1, 2].map(|i| r[i][0] * v[0] + r[i][1] * v[1] + r[i][2] * v[2])
}
#[inline]
fn mat_t_vec(r: &Mat3, v: &Vec3) -> Vec3 {
    [0, 1, 2].map(|i| r[0][i] * v[0] + r[1][i] * v[1] + r[2][i] * v[2])
}
#[inline]
fn add(a: Vec3, b: Vec3) -> Vec3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
#[inline]
fn sub(a: Vec3, b: Vec3) -> Vec3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
#[inline]
fn cross(a: Vec3, b: Vec3) -> Vec3 {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}
