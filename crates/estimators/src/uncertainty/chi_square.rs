//! The chi-square distribution: its CDF (the regularised lower incomplete
//! gamma function) and quantiles, for the consistency tests and the NEES
//! band.

/// `ln Gamma(x)` for `x > 0` (Lanczos, g = 7, 9 terms; relative error
/// below 1e-14 over the range used here).
fn ln_gamma(x: f64) -> f64 {
    const G: f64 = 7.0;
    const C: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        // Reflection.
        let pi = std::f64::consts::PI;
        return (pi / (pi * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let mut a = C[0];
    let t = x + G + 0.5;
    for (i, c) in C.iter().enumerate().skip(1) {
        a += c / (x + i as f64);
    }
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + a.ln()
}

/// The regularised lower incomplete gamma function `P(a, x)`.
fn gamma_p(a: f64, x: f64) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    if !x.is_finite() {
        return 1.0;
    }
    let log_prefix = a * x.ln() - x - ln_gamma(a);
    if x < a + 1.0 {
        // Series.
        let (mut sum, mut term, mut n) = (1.0 / a, 1.0 / a, a);
        for _ in 0..100_000 {
            n += 1.0;
            term *= x / n;
            sum += term;
            if term.abs() < sum.abs() * 1e-16 {
                break;
            }
        }
        (sum.ln() + log_prefix).exp().min(1.0)
    } else {
        // Continued fraction for Q (modified Lentz).
        let tiny = 1e-300;
        let mut b = x + 1.0 - a;
        let mut c = 1.0 / tiny;
        let mut d = 1.0 / b;
        let mut h = d;
        for i in 1..100_000 {
            let an = -(i as f64) * (i as f64 - a);
            b += 2.0;
            d = an * d + b;
            if d.abs() < tiny {
                d = tiny;
            }
            c = b + an / c;
            if c.abs() < tiny {
                c = tiny;
            }
            d = 1.0 / d;
            let delta = d * c;
            h *= delta;
            if (delta - 1.0).abs() < 1e-16 {
                break;
            }
        }
        (1.0 - (h.ln() + log_prefix).exp()).max(0.0)
    }
}

/// The chi-square CDF with `dof` degrees of freedom at `x`.
///
/// ```
/// use estimators::uncertainty::chi_square_cdf;
/// // Two degrees of freedom: 1 - exp(-x / 2).
/// assert!((chi_square_cdf(3.0, 2.0) - (1.0 - (-1.5f64).exp())).abs() < 1e-12);
/// ```
pub fn chi_square_cdf(x: f64, dof: f64) -> f64 {
    gamma_p(0.5 * dof, 0.5 * x)
}

/// The `p` quantile of the chi-square distribution with `dof > 0` degrees
/// of freedom (bisection on [`chi_square_cdf`] to 1e-12 relative).
///
/// ```
/// use estimators::uncertainty::chi_square_quantile;
/// assert!((chi_square_quantile(0.95, 1.0) - 3.841458820694124).abs() < 1e-8);
/// assert!((chi_square_quantile(0.975, 20.0) - 34.16960690283833).abs() < 1e-7);
/// ```
pub fn chi_square_quantile(p: f64, dof: f64) -> f64 {
    assert!(dof > 0.0 && (0.0..1.0).contains(&p), "chi_square_quantile: p in [0, 1), dof > 0");
    if p == 0.0 {
        return 0.0;
    }
    let (mut lo, mut hi) = (0.0, dof.max(1.0));
    while chi_square_cdf(hi, dof) < p {
        lo = hi;
        hi *= 2.0;
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if chi_square_cdf(mid, dof) < p {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo <= 1e-12 * hi {
            break;
        }
    }
    0.5 * (lo + hi)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ln_gamma_matches_factorials() {
        let mut f = 1.0f64;
        for n in 1..20 {
            f *= n as f64;
            assert!((ln_gamma(n as f64 + 1.0) - f.ln()).abs() < 1e-12 * f.ln().max(1.0), "{n}");
        }
        assert!((ln_gamma(0.5) - std::f64::consts::PI.sqrt().ln()).abs() < 1e-13);
    }

    #[test]
    fn quantiles_match_tables_and_invert_the_cdf() {
        // Abramowitz & Stegun, table 26.8.
        for (p, dof, q) in
            [(0.999, 10.0, 29.5883), (0.05, 4.0, 0.710723), (0.5, 100.0, 99.3341), (0.999, 100.0, 149.449)]
        {
            let x = chi_square_quantile(p, dof);
            assert!((x - q).abs() < 1e-4 * q.max(1.0), "{p} {dof}: {x} vs {q}");
            assert!((chi_square_cdf(x, dof) - p).abs() < 1e-9);
        }
    }
}
