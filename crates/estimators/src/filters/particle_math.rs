//! The particle filter's arithmetic: resampling, roughening, small Cholesky
//! factors, weighted moments and the mode.

use super::*;

/// The lower Cholesky factor of a 2 x 2 covariance, `None` unless positive definite.
pub(super) fn cholesky(c: [[f64; 2]; 2]) -> Option<[[f64; 2]; 2]> {
    let l00 = c[0][0].sqrt();
    if l00.is_nan() || l00 <= 0.0 {
        return None;
    }
    let l10 = c[1][0] / l00;
    let l11 = (c[1][1] - l10 * l10).sqrt();
    if l11.is_nan() || l11 <= 0.0 {
        return None;
    }
    Some([[l00, 0.0], [l10, l11]])
}

/// Systematic resampling: `n` indices drawn with one uniform offset.
pub(super) fn systematic_resample(w: &[f64], rng: &mut ChaCha8Rng) -> Vec<usize> {
    let n = w.len();
    let u0: f64 = rng.random::<f64>() / n as f64;
    let mut out = Vec::with_capacity(n);
    let (mut k, mut cumulative) = (0, w[0]);
    for i in 0..n {
        let u = u0 + i as f64 / n as f64;
        while u > cumulative && k + 1 < n {
            k += 1;
            cumulative += w[k];
        }
        out.push(k);
    }
    out
}

/// Gordon's roughening: each particle moves by `N(0, (K E_j N^(-1/2))^2)`.
pub(super) fn roughen(points: &mut [[f64; 2]], k: f64, rng: &mut ChaCha8Rng) {
    let n = points.len() as f64;
    let mut sd = [0.0; 2];
    for (axis, s) in sd.iter_mut().enumerate() {
        let (lo, hi) =
            points.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| (lo.min(p[axis]), hi.max(p[axis])));
        *s = k * (hi - lo) / n.sqrt();
    }
    for p in points.iter_mut() {
        p[0] += sd[0] * standard_normal(rng);
        p[1] += sd[1] * standard_normal(rng);
    }
}

/// The weighted mean of the densest histogram bin and the weight outside
/// the bins connected (8-neighbour) to it through bins of at least 1e-3 of
/// its weight; bins of two Silverman bandwidths.
pub(super) fn mode_and_multimodality(points: &[[f64; 2]], w: &[f64], m: &Moments) -> ([f64; 2], f64) {
    let n_eff = effective_size(w).max(1.0);
    let factor = n_eff.powf(-1.0 / 6.0);
    let bin = [0, 1].map(|a| (2.0 * factor * m.cov[a][a].sqrt()).max(1e-9));
    let lo = [0, 1].map(|a| points.iter().fold(f64::INFINITY, |l, p| l.min(p[a])));
    let dims = [0, 1].map(|a| {
        let hi = points.iter().fold(f64::NEG_INFINITY, |h, p| h.max(p[a]));
        (((hi - lo[a]) / bin[a]).floor() as usize + 1).min(4096)
    });
    let index = |p: &[f64; 2]| {
        let i = (((p[0] - lo[0]) / bin[0]) as usize).min(dims[0] - 1);
        let j = (((p[1] - lo[1]) / bin[1]) as usize).min(dims[1] - 1);
        j * dims[0] + i
    };
    let mut mass = vec![0.0; dims[0] * dims[1]];
    for (p, &w) in points.iter().zip(w) {
        mass[index(p)] += w;
    }
    let top = mass.iter().enumerate().fold(0, |b, (k, v)| if *v > mass[b] { k } else { b });
    let mut seen = vec![false; mass.len()];
    let mut stack = vec![top];
    seen[top] = true;
    let mut inside = 0.0;
    while let Some(k) = stack.pop() {
        inside += mass[k];
        let (i, j) = ((k % dims[0]) as i64, (k / dims[0]) as i64);
        for dj in -1..=1 {
            for di in -1..=1 {
                let (a, b) = (i + di, j + dj);
                if a < 0 || b < 0 || a >= dims[0] as i64 || b >= dims[1] as i64 {
                    continue;
                }
                let q = b as usize * dims[0] + a as usize;
                if !seen[q] && mass[q] >= 1e-3 * mass[top] {
                    seen[q] = true;
                    stack.push(q);
                }
            }
        }
    }
    let (mut mode, mut wsum) = ([0.0; 2], 0.0);
    for (p, &w) in points.iter().zip(w) {
        if index(p) == top {
            mode[0] += w * p[0];
            mode[1] += w * p[1];
            wsum += w;
        }
    }
    ([mode[0] / wsum, mode[1] / wsum], (1.0 - inside).max(0.0))
}

/// Weighted mean and covariance of `(x, y, heading)`.
pub(super) fn moments3(points: &[[f64; 2]], headings: &[f64], w: &[f64]) -> ([f64; 3], [[f64; 3]; 3]) {
    let v = |k: usize| [points[k][0], points[k][1], headings[k]];
    let mut m = [0.0; 3];
    for (k, w) in w.iter().enumerate() {
        let x = v(k);
        (0..3).for_each(|i| m[i] += w * x[i]);
    }
    let mut c = [[0.0; 3]; 3];
    for (k, w) in w.iter().enumerate() {
        let x = v(k);
        for i in 0..3 {
            for j in 0..3 {
                c[i][j] += w * (x[i] - m[i]) * (x[j] - m[j]);
            }
        }
    }
    (m, c)
}

/// The lower Cholesky factor of a 3 x 3 covariance, `None` unless positive definite.
pub(super) fn cholesky3(c: [[f64; 3]; 3]) -> Option<[[f64; 3]; 3]> {
    let mut l = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..=i {
            let s: f64 = c[i][j] - (0..j).map(|k| l[i][k] * l[j][k]).sum::<f64>();
            if i == j {
                if s.is_nan() || s <= 0.0 {
                    return None;
                }
                l[i][i] = s.sqrt();
            } else {
                l[i][j] = s / l[j][j];
            }
        }
    }
    Some(l)
}

/// `ln N(v; mean, L L^T)` up to a constant.
pub(super) fn log_gauss3(v: [f64; 3], mean: [f64; 3], l: &[[f64; 3]; 3]) -> f64 {
    let d = [v[0] - mean[0], v[1] - mean[1], v[2] - mean[2]];
    let mut z = [0.0; 3];
    for i in 0..3 {
        z[i] = (d[i] - (0..i).map(|k| l[i][k] * z[k]).sum::<f64>()) / l[i][i];
    }
    -0.5 * (z[0] * z[0] + z[1] * z[1] + z[2] * z[2])
}

/// Weighted mean and variance of `v`.
pub(super) fn mean_var(v: &[f64], w: &[f64]) -> (f64, f64) {
    let m: f64 = v.iter().zip(w).map(|(x, w)| w * x).sum();
    (m, v.iter().zip(w).map(|(x, w)| w * (x - m).powi(2)).sum())
}
