//! A hub trajectory from an OpenFAST text output file (`.out`), for `[hub] source = "file"`.
//!
//! OpenFAST writes its text output (`OutFileFmt` 1 or 3) as a few free-text header lines, one line of
//! channel names that starts with `Time`, one line of units in parentheses, then one row of numbers per output
//! step, the columns separated by tabs (or blanks):
//!
//! ```text
//! Predictions were generated on 21-Dec-2026 at 10:00:00 using OpenFAST, ...
//! Description from the FAST input file: IEA 15 MW offshore reference model monopile configuration
//!
//! Time	Wind1VelX	TwrTpTDxi	TwrTpTDyi	TwrTpTDzi
//! (s)	(m/s)	(m)	(m)	(m)
//!   0.0000E+00	1.0E+01	1.234E-01	-2.0E-03	-1.0E-04
//! ```
//!
//! The hub's motion is read from ElastoDyn's tower-top displacement in the inertial frame, `TwrTpTDxi`,
//! `TwrTpTDyi`, `TwrTpTDzi` \[m\] (add them to ElastoDyn's `OutList`). OpenFAST's inertial X points downwind
//! along the rotor axis at zero yaw, Z up and Y to complete a right-handed frame; G has the rotor axis along x
//! and z up (docs/scenario.md `[hub]`), so the axes map one to one. The file's time-mean position of each
//! axis is taken as the nominal hub p_hub,0 (the static deflection under the mean loads is part of the
//! target the blade is aligned to, as for the tower model), so the trajectory is the displacement about it.
//! The hub is taken to move with the tower top: the nacelle's small rotation about the tower top (tower-top
//! pitch times the ≈ 12 m from tower top to hub) is not added. Velocities are the slopes between rows.
//! Binary output (`.outb`) is not read: write text output (`OutFileFmt = 1`) or convert it.

// The sample output above is tab-separated, as OpenFAST writes it.
#![allow(clippy::tabs_in_doc_comments)]
use crate::trajectory::{Sample, MAX_DISPLACEMENT};
use crate::HubError;

/// The channels read, in the order x, y, z of G.
pub const CHANNELS: [&str; 3] = ["TwrTpTDxi", "TwrTpTDyi", "TwrTpTDzi"];

fn bad(line: usize, what: impl Into<String>) -> HubError {
    HubError::File { line, message: what.into() }
}

/// The line index (0-based) of the channel-name line: a line whose first field is `Time`, followed by a line
/// whose first field is `(s)`. `None` when `text` is not OpenFAST text output.
pub fn channel_line(text: &str) -> Option<usize> {
    let lines: Vec<&str> = text.lines().collect();
    lines
        .windows(2)
        .position(|w| w[0].split_whitespace().next() == Some("Time") && w[1].split_whitespace().next() == Some("(s)"))
}

/// Parse OpenFAST text output into samples of the hub's displacement about its time-mean position (see the
/// module documentation). Errors name the line (1-based) and what to do.
pub fn parse(text: &str) -> Result<Vec<Sample>, HubError> {
    let names_at = channel_line(text)
        .ok_or_else(|| bad(0, "no OpenFAST channel line (`Time …` followed by a units line `(s) …`)"))?;
    let lines: Vec<&str> = text.lines().collect();
    let names: Vec<&str> = lines[names_at].split_whitespace().collect();
    let units: Vec<&str> = lines[names_at + 1].split_whitespace().collect();
    let mut cols = [0usize; 3];
    for (k, want) in CHANNELS.iter().enumerate() {
        cols[k] = names.iter().position(|n| n == want).ok_or_else(|| {
            bad(
                names_at + 1,
                format!(
                    "OpenFAST output without channel `{want}`: the hub's motion is read from {} (tower-top \
                     displacement in the inertial frame); add them to ElastoDyn's OutList",
                    CHANNELS.join(", ")
                ),
            )
        })?;
        if let Some(u) = units.get(cols[k]) {
            if u.trim_matches(|c| c == '(' || c == ')') != "m" {
                return Err(bad(names_at + 2, format!("channel `{want}` is in {u}, expected (m)")));
            }
        }
    }
    let mut rows: Vec<(f64, [f64; 3])> = Vec::new();
    for (i, line) in lines.iter().enumerate().skip(names_at + 2) {
        let n = i + 1;
        let fields: Vec<&str> = line.split_whitespace().collect();
        if fields.is_empty() {
            continue;
        }
        if fields.len() != names.len() {
            return Err(bad(n, format!("{} values, the channel line has {} channels", fields.len(), names.len())));
        }
        let value = |c: usize| -> Result<f64, HubError> {
            let f = fields[c];
            let v = f.parse::<f64>().map_err(|_| bad(n, format!("channel `{}`: `{f}` is not a number", names[c])))?;
            if v.is_finite() {
                Ok(v)
            } else {
                Err(bad(n, format!("channel `{}`: {f} is not finite", names[c])))
            }
        };
        let t = value(0)?;
        let d = [value(cols[0])?, value(cols[1])?, value(cols[2])?];
        if let Some((last, _)) = rows.last() {
            if t <= *last {
                return Err(bad(n, format!("time {t} s does not increase (previous row: {last} s)")));
            }
        }
        rows.push((t, d));
    }
    if rows.len() < 2 {
        return Err(bad(names_at + 1, "at least two rows of output are needed"));
    }
    let mut mean = [0.0; 3];
    for (_, d) in &rows {
        for k in 0..3 {
            mean[k] += d[k] / rows.len() as f64;
        }
    }
    let mut samples = Vec::with_capacity(rows.len());
    for (i, (t, d)) in rows.iter().enumerate() {
        let disp = [d[0] - mean[0], d[1] - mean[1], d[2] - mean[2]];
        if let Some(k) = (0..3).find(|&k| disp[k].abs() > MAX_DISPLACEMENT) {
            return Err(bad(
                names_at + 3 + i,
                format!("channel `{}`: {} m from its mean is beyond ±{MAX_DISPLACEMENT} m", CHANNELS[k], disp[k]),
            ));
        }
        samples.push(Sample { time: *t, displacement: disp, velocity: None });
    }
    Ok(samples)
}

#[cfg(test)]
mod tests {
    use super::*;

    const HEAD: &str = "\nPredictions were generated on 21-Dec-2026 at 10:00:00 using OpenFAST\n\nDescription from \
                        the FAST input file: test\n\n";

    fn file(rows: &str) -> String {
        format!("{HEAD}Time\tWind1VelX\tTwrTpTDxi\tTwrTpTDyi\tTwrTpTDzi\n(s)\t(m/s)\t(m)\t(m)\t(m)\n{rows}")
    }

    #[test]
    fn channels_are_found_by_name_and_taken_about_their_mean() {
        let text = file("0.0\t10\t0.30\t-0.01\t0.0\n1.0\t10\t0.50\t0.01\t0.0\n2.0\t10\t0.40\t0.00\t0.0\n");
        assert_eq!(channel_line(&text), Some(5));
        let s = parse(&text).unwrap();
        assert_eq!(s.len(), 3);
        // Mean x 0.4 m, y 0: the displacements about it.
        assert!((s[0].displacement[0] + 0.1).abs() < 1e-12 && (s[1].displacement[0] - 0.1).abs() < 1e-12);
        assert!((s[0].displacement[1] + 0.01).abs() < 1e-12 && s[2].displacement[1].abs() < 1e-12);
        assert_eq!(s[1].time, 1.0);
    }

    #[test]
    fn bad_output_files_are_named_by_line() {
        let no_channel = format!("{HEAD}Time\tTTDspFA\n(s)\t(m)\n0\t0\n1\t0\n");
        let e = parse(&no_channel).unwrap_err().to_string();
        assert!(e.contains("TwrTpTDxi") && e.contains("OutList"), "{e}");
        let wrong_unit = format!("{HEAD}Time\tTwrTpTDxi\tTwrTpTDyi\tTwrTpTDzi\n(s)\t(mm)\t(m)\t(m)\n0\t0\t0\t0\n");
        assert!(parse(&wrong_unit).unwrap_err().to_string().contains("(mm)"));
        let cases = [
            (file("0\t10\t0\t0\t0\n1\t10\tabc\t0\t0\n"), "line 9"),
            (file("0\t10\t0\t0\t0\n0\t10\t0\t0\t0\n"), "does not increase"),
            (file("0\t10\t0\t0\t0\n1\t10\t0\t0\n"), "4 values"),
            (file("0\t10\t0\t0\t0\n"), "two rows"),
            (file("0\t10\t0\t0\t0\n1\t10\tNaN\t0\t0\n"), "not finite"),
            (file("0\t10\t0\t0\t0\n1\t10\t200\t0\t0\n"), "beyond"),
        ];
        for (text, want) in cases {
            let e = parse(&text).unwrap_err().to_string();
            assert!(e.contains(want), "{want}: {e}");
        }
    }
}
