//! 2 x 2 matrix helpers shared by the searches and the uncertainty checks.

/// Whether a fitted 2 x 2 Hessian `[[a, b], [b, c]]` is positive definite,
/// with a relative margin against round-off.
pub(crate) fn positive_definite(h: [[f64; 2]; 2]) -> bool {
    let (a, b, c) = (h[0][0], h[0][1], h[1][1]);
    let det = a * c - b * b;
    a > 0.0 && c > 0.0 && det > 1e-12 * (a * a + c * c) && det.is_finite()
}

/// The inverse of a 2 x 2 matrix, `None` if singular.
pub(crate) fn inverse2(m: [[f64; 2]; 2]) -> Option<[[f64; 2]; 2]> {
    let det = m[0][0] * m[1][1] - m[0][1] * m[1][0];
    let scale = m.iter().flatten().fold(0.0f64, |s, v| s.max(v.abs()));
    if !det.is_finite() || det.abs() <= 1e-14 * scale * scale || scale == 0.0 {
        return None;
    }
    Some([[m[1][1] / det, -m[0][1] / det], [-m[1][0] / det, m[0][0] / det]])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inverse_and_definiteness_of_2x2() {
        let m = [[2.0, 1.0], [1.0, 3.0]];
        let i = inverse2(m).unwrap();
        assert!((i[0][0] - 0.6).abs() < 1e-12 && (i[0][1] + 0.2).abs() < 1e-12 && (i[1][1] - 0.4).abs() < 1e-12);
        assert!(positive_definite(m));
        assert!(!positive_definite([[1.0, 2.0], [2.0, 1.0]]));
        assert!(inverse2([[1.0, 2.0], [2.0, 4.0]]).is_none());
        assert!(inverse2([[0.0, 0.0], [0.0, 0.0]]).is_none());
    }
}
