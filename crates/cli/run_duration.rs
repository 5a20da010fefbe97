//! `--duration`: how long `reachline run` runs, as people type it: `500ms`, `12s`, `2m`, `1h`,
//! or plain seconds (`12`, `1.5`).

use std::fmt;
use std::str::FromStr;
use std::time::Duration;

/// A run's length, from 1 ms to 100 days.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunDuration(pub Duration);

/// Why a `--duration` was refused.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BadDuration(String);

impl fmt::Display for BadDuration {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{:?}: expected seconds (12, 1.5) or a number with a unit: 500ms, 12s, 2m, 1h", self.0)
    }
}

impl std::error::Error for BadDuration {}

impl FromStr for RunDuration {
    type Err = BadDuration;

    fn from_str(text: &str) -> Result<RunDuration, BadDuration> {
        let bad = || BadDuration(text.to_string());
        let t = text.trim();
        let split = t.find(|c: char| c.is_ascii_alphabetic()).unwrap_or(t.len());
        let (number, unit) = t.split_at(split);
        let per_unit_s = match unit.trim() {
            "" | "s" => 1.0,
            "ms" => 1e-3,
            "m" | "min" => 60.0,
            "h" => 3600.0,
            _ => return Err(bad()),
        };
        let n: f64 = number.trim().parse().map_err(|_| bad())?;
        let s = n * per_unit_s;
        if !(s.is_finite() && (1e-3..=8.64e6).contains(&s)) {
            return Err(bad());
        }
        Ok(RunDuration(Duration::from_secs_f64(s)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn secs(text: &str) -> Result<f64, BadDuration> {
        text.parse::<RunDuration>().map(|d| d.0.as_secs_f64())
    }

    #[test]
    fn units_people_type_are_accepted() {
        for (text, s) in [("12", 12.0), ("1.5", 1.5), ("12s", 12.0), ("500ms", 0.5), ("2m", 120.0), ("1h", 3600.0)] {
            assert_eq!(secs(text), Ok(s), "{text}");
        }
        assert_eq!(secs(" 3 s "), Ok(3.0));
    }

    #[test]
    fn anything_else_is_refused_with_the_accepted_forms() {
        for text in ["", "s", "12x", "-1s", "0", "nan", "inf", "12 12s", "1e9h", "0.1ms"] {
            let e = secs(text).unwrap_err().to_string();
            assert!(e.contains("500ms, 12s, 2m"), "{text}: {e}");
        }
    }
}
