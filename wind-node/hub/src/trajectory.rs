//! Recorded hub trajectories: the CSV of `[hub] source = "file"` (docs/scenario.md), or OpenFAST text output
//! ([`crate::openfast`]).
//!
//! ```text
//! # comment lines start with '#'; blank lines are skipped
//! time,x,y,z            <- header, required; optional extra columns vx,vy,vz
//! 0.0,0.0,0.0,0.0       <- time [s], hub displacement from p_hub,0 in G [m] (velocity in G [m/s])
//! 0.1,0.0012,0.0,0.0
//! ```
//!
//! Times strictly increase and the first is ≤ 0 + the run's start; every value is finite and |displacement|
//! ≤ 50 m. Between samples the displacement is interpolated linearly; the velocity is the file's (linearly
//! interpolated) when it has `vx,vy,vz`, else the slope of the segment. Before the first sample the hub
//! holds the first; after the last it holds the last at rest ([`Trajectory::ended`] tells the node to warn).

use crate::HubError;

/// Largest displacement component a trajectory may hold \[m\] (the contract's bound).
pub const MAX_DISPLACEMENT: f64 = hmc_messages::bounds::MAX_HUB_DISPLACEMENT;

/// One sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Time \[s\].
    pub time: f64,
    /// Displacement in G \[m\].
    pub displacement: [f64; 3],
    /// Velocity in G [m/s], if the file gives it.
    pub velocity: Option<[f64; 3]>,
}

/// A trajectory read from CSV text.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    samples: Vec<Sample>,
}

fn bad(line: usize, what: impl Into<String>) -> HubError {
    HubError::File { line, message: what.into() }
}

impl Trajectory {
    /// Parse CSV `text` (see the module documentation), or OpenFAST text output ([`crate::openfast`]: a
    /// channel line `Time …` followed by a units line `(s) …`). Errors name the line and what to fix.
    pub fn parse(text: &str) -> Result<Self, HubError> {
        if crate::openfast::channel_line(text).is_some() {
            return Ok(Self { samples: crate::openfast::parse(text)? });
        }
        let mut lines = text
            .lines()
            .enumerate()
            .map(|(i, l)| (i + 1, l.trim()))
            .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'));
        let (hline, header) = lines
            .next()
            .ok_or_else(|| bad(0, "the file is empty: it needs a header `time,x,y,z` and at least two rows"))?;
        let cols: Vec<&str> = header.split(',').map(str::trim).collect();
        let with_velocity = match cols.as_slice() {
            ["time", "x", "y", "z"] => false,
            ["time", "x", "y", "z", "vx", "vy", "vz"] => true,
            _ => {
                return Err(bad(
                    hline,
                    format!(
                        "header `{header}`: expected `time,x,y,z` or `time,x,y,z,vx,vy,vz` (or OpenFAST text output \
                         with the channels TwrTpTDxi, TwrTpTDyi, TwrTpTDzi)"
                    ),
                ))
            }
        };
        let mut samples: Vec<Sample> = Vec::new();
        for (n, line) in lines {
            let fields: Vec<&str> = line.split(',').map(str::trim).collect();
            if fields.len() != cols.len() {
                return Err(bad(n, format!("{} values, the header has {} columns", fields.len(), cols.len())));
            }
            let mut v = [0.0; 7];
            for (k, f) in fields.iter().enumerate() {
                v[k] = f.parse::<f64>().map_err(|_| bad(n, format!("column `{}`: `{f}` is not a number", cols[k])))?;
                if !v[k].is_finite() {
                    return Err(bad(n, format!("column `{}`: {f} is not finite", cols[k])));
                }
            }
            if let Some(last) = samples.last() {
                if v[0] <= last.time {
                    return Err(bad(n, format!("time {} s does not increase (previous row: {} s)", v[0], last.time)));
                }
            }
            if let Some(k) = (1..4).find(|&k| v[k].abs() > MAX_DISPLACEMENT) {
                return Err(bad(n, format!("column `{}` = {} m: a hub displacement beyond ±{MAX_DISPLACEMENT} m (are the values in mm, or absolute positions? give the displacement from the nominal hub in metres)", cols[k], v[k])));
            }
            samples.push(Sample {
                time: v[0],
                displacement: [v[1], v[2], v[3]],
                velocity: with_velocity.then_some([v[4], v[5], v[6]]),
            });
        }
        if samples.len() < 2 {
            return Err(bad(hline, "at least two rows of samples are needed"));
        }
        Ok(Self { samples })
    }

    /// The samples.
    pub fn samples(&self) -> &[Sample] {
        &self.samples
    }

    /// The samples as CSV text (with velocities when every sample has one), readable by [`Trajectory::parse`].
    pub fn to_csv(samples: &[Sample]) -> String {
        let with_v = samples.iter().all(|s| s.velocity.is_some());
        let mut out = String::from(if with_v { "time,x,y,z,vx,vy,vz\n" } else { "time,x,y,z\n" });
        for s in samples {
            let d = s.displacement;
            out.push_str(&format!("{},{},{},{}", s.time, d[0], d[1], d[2]));
            if let (true, Some(v)) = (with_v, s.velocity) {
                out.push_str(&format!(",{},{},{}", v[0], v[1], v[2]));
            }
            out.push('\n');
        }
        out
    }

    /// True once `t` is past the last sample.
    pub fn ended(&self, t: f64) -> bool {
        self.samples.last().is_some_and(|s| t > s.time)
    }

    /// Displacement and velocity at time `t`.
    pub fn at(&self, t: f64) -> ([f64; 3], [f64; 3]) {
        let s = &self.samples;
        let first = &s[0];
        let last = &s[s.len() - 1];
        if t <= first.time {
            return (first.displacement, [0.0; 3]);
        }
        if t >= last.time {
            return (last.displacement, [0.0; 3]);
        }
        let i = s.partition_point(|x| x.time <= t) - 1;
        let (a, b) = (&s[i], &s[i + 1]);
        let h = b.time - a.time;
        let w = (t - a.time) / h;
        let mut d = [0.0; 3];
        let mut v = [0.0; 3];
        for k in 0..3 {
            d[k] = a.displacement[k] + w * (b.displacement[k] - a.displacement[k]);
            v[k] = match (a.velocity, b.velocity) {
                (Some(va), Some(vb)) => va[k] + w * (vb[k] - va[k]),
                _ => (b.displacement[k] - a.displacement[k]) / h,
            };
        }
        (d, v)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_files_are_named_by_line() {
        let cases = [
            ("", "empty"),
            ("t,x,y\n0,0,0\n", "header"),
            ("time,x,y,z\n0,0,0,0\n", "two rows"),
            ("time,x,y,z\n0,0,0,0\n1,0,abc,0\n", "line 3"),
            ("time,x,y,z\n0,0,0,0\n0,0,0,0\n", "does not increase"),
            ("time,x,y,z\n0,0,0,0\n1,0,0\n", "3 values"),
            ("time,x,y,z\n0,0,0,0\n1,120,0,0\n", "mm"),
            ("time,x,y,z\n0,0,0,0\n1,NaN,0,0\n", "not finite"),
        ];
        for (text, want) in cases {
            let e = Trajectory::parse(text).unwrap_err().to_string();
            assert!(e.contains(want), "{text:?}: {e}");
        }
    }

    #[test]
    fn interpolation_and_hold() {
        let t = Trajectory::parse("# a test\ntime,x,y,z\n0,0,0,0\n\n2,0.2,-0.1,0\n").unwrap();
        let (d, v) = t.at(1.0);
        assert!((d[0] - 0.1).abs() < 1e-15 && (d[1] + 0.05).abs() < 1e-15);
        assert!((v[0] - 0.1).abs() < 1e-15);
        assert_eq!(t.at(5.0), ([0.2, -0.1, 0.0], [0.0; 3]));
        assert!(t.ended(5.0) && !t.ended(1.0));
    }
}
