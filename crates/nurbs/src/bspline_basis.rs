//! B-spline basis functions and their derivatives (The NURBS Book, algorithms A2.1 and A2.3).

/// The knot span index `k` with `knots[k] <= t < knots[k+1]`, clamped to `[p, n]` where
/// `n + 1` is the number of control points (so `t` at the domain end uses the last span).
pub(crate) fn find_span(num_ctrl: usize, p: usize, t: f64, knots: &[f64]) -> usize {
    let n = num_ctrl - 1;
    if t >= knots[n + 1] {
        // Last non-empty span.
        let mut k = n;
        while k > p && knots[k] >= knots[n + 1] {
            k -= 1;
        }
        return k;
    }
    if t <= knots[p] {
        let mut k = p;
        while k < n && knots[k + 1] <= knots[p] {
            k += 1;
        }
        return k;
    }
    let (mut lo, mut hi) = (p, n + 1);
    let mut mid = (lo + hi) / 2;
    while t < knots[mid] || t >= knots[mid + 1] {
        if t < knots[mid] {
            hi = mid;
        } else {
            lo = mid;
        }
        mid = (lo + hi) / 2;
    }
    mid
}

/// Highest degree evaluated (OpenCascade's limit too); [`crate::BSplineCurve::validate`] and
/// [`crate::BSplineSurface::validate`] reject higher ones. Fixed-size buffers keep evaluation
/// free of allocations.
pub const MAX_DEGREE: usize = 25;
const N: usize = MAX_DEGREE + 1;

/// Degrees below this are evaluated with buffers of this size: zeroing the full-size tables
/// (26 × 26 for the derivatives) on every call took 12 % of a conversion of
/// `kcl_ball-bearing` (feet found by Newton on its B-spline faces).
const SMALL: usize = 8;

/// The p + 1 non-zero basis functions at `t` in span `k` (The NURBS Book, A2.2), without the
/// derivative table: what a point evaluation needs.
pub(crate) fn basis_funs(k: usize, t: f64, p: usize, knots: &[f64]) -> [f64; N] {
    debug_assert!(p <= MAX_DEGREE);
    if p < SMALL {
        basis_funs_in::<SMALL>(k, t, p, knots)
    } else {
        basis_funs_in::<N>(k, t, p, knots)
    }
}

/// [`basis_funs`] with work buffers of `M > p` entries.
fn basis_funs_in<const M: usize>(k: usize, t: f64, p: usize, knots: &[f64]) -> [f64; N] {
    let mut n = [0.0; N];
    let mut left = [0.0; M];
    let mut right = [0.0; M];
    n[0] = 1.0;
    for j in 1..=p {
        left[j] = t - knots[k + 1 - j];
        right[j] = knots[k + j] - t;
        let mut saved = 0.0;
        for r in 0..j {
            let d = right[r + 1] + left[j - r];
            let temp = if d != 0.0 { n[r] / d } else { 0.0 };
            n[r] = saved + right[r + 1] * temp;
            saved = left[j - r] * temp;
        }
        n[j] = saved;
    }
    n
}

/// Basis functions and their derivatives up to order `nd` at `t` in span `k`:
/// `ders[d][j]` is the d-th derivative of `N_{k-p+j, p}`, for `nd <= 2` and `p <= MAX_DEGREE`.
pub(crate) fn ders_basis(k: usize, t: f64, p: usize, nd: usize, knots: &[f64]) -> [[f64; N]; 3] {
    debug_assert!(p <= MAX_DEGREE);
    if p < SMALL {
        ders_basis_in::<SMALL>(k, t, p, nd, knots)
    } else {
        ders_basis_in::<N>(k, t, p, nd, knots)
    }
}

/// [`ders_basis`] with work tables of `M > p` entries a side.
fn ders_basis_in<const M: usize>(k: usize, t: f64, p: usize, nd: usize, knots: &[f64]) -> [[f64; N]; 3] {
    let mut ndu = [[0.0; M]; M];
    let mut left = [0.0; M];
    let mut right = [0.0; M];
    ndu[0][0] = 1.0;
    for j in 1..=p {
        left[j] = t - knots[k + 1 - j];
        right[j] = knots[k + j] - t;
        let mut saved = 0.0;
        for r in 0..j {
            ndu[j][r] = right[r + 1] + left[j - r];
            let temp = if ndu[j][r] != 0.0 { ndu[r][j - 1] / ndu[j][r] } else { 0.0 };
            ndu[r][j] = saved + right[r + 1] * temp;
            saved = left[j - r] * temp;
        }
        ndu[j][j] = saved;
    }
    let mut ders = [[0.0; N]; 3];
    for j in 0..=p {
        ders[0][j] = ndu[j][p];
    }
    let nd = nd.min(p).min(2);
    let mut a = [[0.0; M]; 2];
    for r in 0..=p {
        let (mut s1, mut s2) = (0usize, 1usize);
        a[0][0] = 1.0;
        for kk in 1..=nd {
            let mut d = 0.0;
            let rk = r as isize - kk as isize;
            let pk = p - kk;
            if r >= kk {
                let den = ndu[pk + 1][rk as usize];
                a[s2][0] = if den != 0.0 { a[s1][0] / den } else { 0.0 };
                d = a[s2][0] * ndu[rk as usize][pk];
            }
            let j1 = if rk >= -1 { 1 } else { (-rk) as usize };
            let j2 = if (r as isize) - 1 <= pk as isize { kk - 1 } else { p - r };
            for j in j1..=j2 {
                let idx = (rk + j as isize) as usize;
                let den = ndu[pk + 1][idx];
                a[s2][j] = if den != 0.0 { (a[s1][j] - a[s1][j - 1]) / den } else { 0.0 };
                d += a[s2][j] * ndu[idx][pk];
            }
            if r <= pk {
                let den = ndu[pk + 1][r];
                a[s2][kk] = if den != 0.0 { -a[s1][kk - 1] / den } else { 0.0 };
                d += a[s2][kk] * ndu[r][pk];
            }
            ders[kk][r] = d;
            std::mem::swap(&mut s1, &mut s2);
        }
    }
    let mut f = p as f64;
    for (kk, row) in ders.iter_mut().enumerate().take(nd + 1).skip(1) {
        for v in row.iter_mut().take(p + 1) {
            *v *= f;
        }
        f *= (p - kk) as f64;
    }
    ders
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn partition_of_unity_and_derivative_sums() {
        let knots = [0.0, 0.0, 0.0, 0.0, 0.3, 0.5, 0.5, 1.0, 1.0, 1.0, 1.0];
        let (n, p) = (7, 3);
        for i in 0..=50 {
            let t = i as f64 / 50.0;
            let k = find_span(n, p, t, &knots);
            assert!(knots[k] <= t && (t < knots[k + 1] || t == 1.0));
            let d = ders_basis(k, t, p, 2, &knots);
            let s0: f64 = d[0][..=p].iter().sum();
            let s1: f64 = d[1][..=p].iter().sum();
            let s2: f64 = d[2][..=p].iter().sum();
            assert!((s0 - 1.0).abs() < 1e-14 && s1.abs() < 1e-11 && s2.abs() < 1e-9, "{t}: {s0} {s1} {s2}");
        }
    }
}
