//! TUM timestamps: decimal seconds since the Unix epoch, read exactly as nanoseconds.

/// Parses `1305031102.175304` as nanoseconds, exactly; `None` if it is not a plain non-negative
/// decimal with at most 9 fractional digits (no sign, exponent, NaN or overflow).
pub fn parse_time(s: &str) -> Option<i64> {
    let (int, frac) = s.split_once('.').unwrap_or((s, ""));
    if int.is_empty() || int.len() > 10 || frac.len() > 9 {
        return None;
    }
    if !int.bytes().chain(frac.bytes()).all(|b| b.is_ascii_digit()) {
        return None;
    }
    let secs: i64 = int.parse().ok()?;
    let mut nanos: i64 = if frac.is_empty() { 0 } else { frac.parse().ok()? };
    for _ in frac.len()..9 {
        nanos *= 10;
    }
    secs.checked_mul(1_000_000_000)?.checked_add(nanos)
}

/// Formats nanoseconds as TUM writes them: seconds with six decimals (microseconds).
pub fn format_time(ns: i64) -> String {
    let us = ns.div_euclid(1000);
    format!("{}.{:06}", us.div_euclid(1_000_000), us.rem_euclid(1_000_000))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_exact_nanoseconds_and_refuses_what_is_not_a_timestamp() {
        assert_eq!(parse_time("1305031102.175304"), Some(1_305_031_102_175_304_000));
        assert_eq!(parse_time("12"), Some(12_000_000_000));
        assert_eq!(parse_time("0.000000001"), Some(1));
        for bad in ["", ".5", "-1.0", "1e9", "nan", "1.0000000001", "12345678901.0", "1.2.3", "1,5"] {
            assert_eq!(parse_time(bad), None, "{bad:?}");
        }
        assert_eq!(format_time(1_305_031_102_175_304_999), "1305031102.175304");
        assert_eq!(parse_time(&format_time(1_700_000_000_033_333_000)), Some(1_700_000_000_033_333_000));
    }
}
