//! `replay`: a command series played back, open loop, as every controller's command is applied.
//!
//! Each row of the series holds the four coil currents from its time on until the next row's
//! (a zero-order hold). The currents go through the same projection as every controller's
//! demand (clipped to each damper's current range, fail-safe current for a faulted corner), the
//! coil lag and the damper law, so a series found by `honker bound` gives, replayed on the same
//! scenario and model, the figure the bound reported.
//!
//! File format (CSV, a header line, then one row per hold, times strictly increasing from 0):
//!
//! ```text
//! t_s,current_fl_a,current_fr_a,current_rl_a,current_rr_a
//! 0,0.17,0.17,0.17,0.17
//! 0.005,0.2,0.15,0.9,0.0
//! ```

use super::{Controller, Dampers, Demand, Demands, Sensors, CORNERS};

/// The header line of a command file.
pub const COMMANDS_HEADER: &str = "t_s,current_fl_a,current_fr_a,current_rl_a,current_rr_a";

/// A command series: hold times and the four currents held from each.
#[derive(Clone, Debug, PartialEq)]
pub struct CommandSeries {
    /// Start of each hold, s, strictly increasing, the first 0.
    pub t_s: Vec<f64>,
    /// Coil currents held from each start, A, FL FR RL RR.
    pub current_a: Vec<[f64; CORNERS]>,
}

impl CommandSeries {
    /// Holds of `block_s` (s) each from 0, the currents `current_a` (A) in order.
    pub fn uniform(block_s: f64, current_a: Vec<[f64; CORNERS]>) -> Self {
        let t_s = (0..current_a.len()).map(|j| j as f64 * block_s).collect();
        Self { t_s, current_a }
    }

    /// The series as a command file's text ([`COMMANDS_HEADER`], numbers in their shortest
    /// exact decimal so that the file reads back to the same bits).
    pub fn to_csv(&self) -> String {
        let mut out = String::with_capacity(64 * (self.t_s.len() + 1));
        out.push_str(COMMANDS_HEADER);
        out.push('\n');
        for (t, c) in self.t_s.iter().zip(&self.current_a) {
            out.push_str(&format!("{t},{},{},{},{}\n", c[0], c[1], c[2], c[3]));
        }
        out
    }

    /// Read a command file's text; `name` is the file's name in the one-line errors (which
    /// name the line and the column).
    pub fn parse(name: &str, text: &str) -> Result<Self, crate::Error> {
        Self::parse_text(name, text).map_err(crate::Error::CommandFile)
    }

    fn parse_text(name: &str, text: &str) -> Result<Self, String> {
        let mut lines = text.lines().enumerate().filter(|(_, l)| !l.trim().is_empty());
        match lines.next() {
            Some((_, h)) if h.trim() == COMMANDS_HEADER => {}
            Some((i, h)) => {
                return Err(format!(
                    "{name}: line {}: the header must be `{COMMANDS_HEADER}`, found `{}`",
                    i + 1,
                    h.trim()
                ))
            }
            None => return Err(format!("{name}: empty: no header `{COMMANDS_HEADER}`")),
        }
        let cols = COMMANDS_HEADER.split(',').collect::<Vec<_>>();
        let (mut t_s, mut current_a) = (Vec::new(), Vec::new());
        for (i, line) in lines {
            let fields: Vec<&str> = line.split(',').map(str::trim).collect();
            if fields.len() != cols.len() {
                return Err(format!(
                    "{name}: line {}: {} fields, want {} ({COMMANDS_HEADER})",
                    i + 1,
                    fields.len(),
                    cols.len()
                ));
            }
            let mut v = [0.0; 5];
            for (k, f) in fields.iter().enumerate() {
                v[k] = match f.parse::<f64>() {
                    Ok(x) if x.is_finite() => x,
                    _ => {
                        return Err(format!(
                            "{name}: line {}: `{}` is `{f}`, not a finite number",
                            i + 1,
                            cols[k]
                        ))
                    }
                };
            }
            let t = v[0];
            match t_s.last() {
                None if t != 0.0 => {
                    return Err(format!(
                        "{name}: line {}: `t_s` of the first row must be 0, found {t}",
                        i + 1
                    ))
                }
                Some(&last) if t <= last => {
                    return Err(format!(
                        "{name}: line {}: `t_s` {t} does not follow {last} (times must increase)",
                        i + 1
                    ))
                }
                _ => {}
            }
            t_s.push(t);
            current_a.push([v[1], v[2], v[3], v[4]]);
        }
        if t_s.is_empty() {
            return Err(format!("{name}: no commands after the header"));
        }
        Ok(Self { t_s, current_a })
    }

    /// Read a command file.
    pub fn load(path: &std::path::Path) -> Result<Self, crate::Error> {
        let name = path.display().to_string();
        let text = std::fs::read_to_string(path)
            .map_err(|e| crate::Error::CommandFile(format!("{name}: {e}")))?;
        Self::parse(&name, &text)
    }

    /// When the last hold starts, s.
    pub fn last_start_s(&self) -> f64 {
        self.t_s.last().copied().unwrap_or(0.0)
    }
}

/// The `replay` controller: a [`CommandSeries`] played from the run's start, one physics step
/// after another (the time is counted in steps, `k dt`, from the last [`Controller::reset`]).
#[derive(Clone, Debug)]
pub struct Replay {
    series: CommandSeries,
    steps: u64,
    row: usize,
}

impl Replay {
    /// Play `series` from t = 0.
    pub fn new(series: CommandSeries) -> Self {
        Self { series, steps: 0, row: 0 }
    }
}

impl Controller for Replay {
    fn name(&self) -> &str {
        "replay"
    }

    fn demand(&mut self, s: &Sensors, _d: &Dampers, _h: &[bool; CORNERS], out: &mut Demands) {
        let t = self.steps as f64 * s.dt_s;
        // a hold starts at the step nearest its time (half a step either way)
        let t_s = &self.series.t_s;
        while self.row + 1 < t_s.len() && t_s[self.row + 1] <= t + 0.5 * s.dt_s {
            self.row += 1;
        }
        let c = self.series.current_a[self.row];
        *out = c.map(Demand::Current);
        self.steps += 1;
    }

    fn reset(&mut self) {
        self.steps = 0;
        self.row = 0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A series written and read back is the same to the bit; bad files are refused in one line
    /// that names the file and the line.
    #[test]
    fn a_command_file_reads_back_and_bad_ones_are_named() {
        let s = CommandSeries::uniform(
            0.005,
            vec![[0.1, 1.0 / 3.0, 2.0, 0.0], [1e-17, 0.5, 0.25, 1.75]],
        );
        let back = CommandSeries::parse("c.csv", &s.to_csv()).unwrap();
        assert_eq!(back, s);
        for (text, want) in [
            ("", "empty"),
            ("t,a\n", "line 1: the header"),
            (
                &format!("{COMMANDS_HEADER}\n0.1,0,0,0,0\n")[..],
                "line 2: `t_s` of the first row must be 0",
            ),
            (
                &format!("{COMMANDS_HEADER}\n0,0,0,0,0\n0,1,1,1,1\n")[..],
                "line 3: `t_s` 0 does not follow",
            ),
            (&format!("{COMMANDS_HEADER}\n0,0,NaN,0,0\n")[..], "line 2: `current_fr_a` is `NaN`"),
            (&format!("{COMMANDS_HEADER}\n0,0,0,0\n")[..], "line 2: 4 fields"),
            (COMMANDS_HEADER, "no commands"),
        ] {
            let e = CommandSeries::parse("c.csv", text).unwrap_err();
            assert!(matches!(e, crate::Error::CommandFile(_)), "{e:?}");
            let e = e.to_string();
            assert!(e.starts_with("c.csv: ") && e.contains(want) && !e.contains('\n'), "{e}");
        }
    }

    /// Replay holds each row's currents from the step nearest its time to the next row's.
    #[test]
    fn replay_holds_each_row_until_the_next() {
        let series = CommandSeries {
            t_s: vec![0.0, 0.0015, 0.003],
            current_a: vec![[0.0; 4], [1.0; 4], [2.0; 4]],
        };
        let mut r = Replay::new(series);
        let s = Sensors { dt_s: 0.0005, ..Sensors::default() };
        let law = crate::damper::DamperFile::named_or_file("paper-sim").unwrap().law;
        let dampers = [0; 4].map(|_| law.clone());
        let mut got = Vec::new();
        for _ in 0..8 {
            let mut d = [Demand::Min; 4];
            r.demand(&s, &dampers, &[true; 4], &mut d);
            got.push(match d[0] {
                Demand::Current(c) => c,
                other => panic!("{other:?}"),
            });
        }
        assert_eq!(got, [0.0, 0.0, 0.0, 1.0, 1.0, 1.0, 2.0, 2.0]);
    }
}
