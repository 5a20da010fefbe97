//! The check shared by every 3x3 position covariance on the wire.

use crate::WireError;
use crate::error::finite;

/// Checks a row-major 3x3 covariance (m^2): finite, symmetric to 1e-9 relative, diagonal >= 0.
pub(crate) fn validate_covariance(field: &'static str, c: &[f64; 9]) -> Result<(), WireError> {
    for &value in c {
        finite(field, value)?;
    }
    for i in 0..3 {
        if c[4 * i] < 0.0 {
            return Err(WireError::OutOfRange { field, value: c[4 * i], allowed: "diagonal >= 0" });
        }
    }
    let scale = c.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    for (i, j) in [(0, 1), (0, 2), (1, 2)] {
        let asym = (c[3 * i + j] - c[3 * j + i]).abs();
        if asym > 1e-9 * scale {
            return Err(WireError::OutOfRange {
                field,
                value: asym,
                allowed: "symmetric (|c_ij - c_ji| <= 1e-9 max|c|)",
            });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn accepts_symmetric_and_rejects_the_rest() {
        validate_covariance("c", &[1.0, 0.1, 0.0, 0.1, 2.0, 0.0, 0.0, 0.0, 0.0]).unwrap();
        let asym = [1.0, 0.1, 0.0, 0.2, 2.0, 0.0, 0.0, 0.0, 1.0];
        assert!(matches!(validate_covariance("c", &asym), Err(WireError::OutOfRange { .. })));
        let negative = [-1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];
        assert!(matches!(validate_covariance("c", &negative), Err(WireError::OutOfRange { .. })));
        let nan = [f64::NAN, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];
        assert!(matches!(validate_covariance("c", &nan), Err(WireError::NonFinite { .. })));
    }
}
