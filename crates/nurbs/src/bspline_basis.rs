//! B-spline basis functions and their derivatives: the span (The NURBS Book A2.1), the basis
//! (A2.2), and its first and second derivatives by the degree recurrence (what A2.3 computes).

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
/// The largest buffer: one entry per basis function of the highest degree.
pub(crate) const N: usize = MAX_DEGREE + 1;

/// Evaluates `$e` with `$m` a `const usize` just above the degree `$p`: 4, 8, 16 or [`N`]. The
/// basis functions' tables and outputs are sized by it, since zeroing and copying full-size
/// ones (26 × 26 for the derivatives) on every call was most of the evaluation: half of the
/// instructions meshing `occt_trj8_b1`, whose degree-8 and -11 patches took the full size, and
/// before the small size existed, 12 % of a conversion of `kcl_ball-bearing`.
macro_rules! sized_for_degree {
    ($p:expr, $m:ident => $e:expr) => {
        match $p {
            0..=3 => {
                const $m: usize = 4;
                $e
            }
            4..=7 => {
                const $m: usize = 8;
                $e
            }
            8..=15 => {
                const $m: usize = 16;
                $e
            }
            _ => {
                const $m: usize = crate::bspline_basis::N;
                $e
            }
        }
    };
}
pub(crate) use sized_for_degree;

/// The p + 1 non-zero basis functions at `t` in span `k` (The NURBS Book, A2.2), without the
/// derivative table: what a point evaluation needs. `M > p` (see [`sized_for_degree`]).
pub(crate) fn basis_funs<const M: usize>(k: usize, t: f64, p: usize, knots: &[f64]) -> [f64; M] {
    debug_assert!(p < M);
    let mut n = [0.0; M];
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

/// `out[r] = q (f[r-1] / den[r-1] - f[r] / den[r])` for r in 0..=q, with f[-1] = f[q] = 0 and a
/// zero quotient where a knot difference is zero: the derivatives of the degree q functions from
/// the degree q - 1 functions `f` (q of them) and the knot differences `den`.
fn derive(f: &[f64], q: usize, den: &[f64], out: &mut [f64]) {
    let qf = q as f64;
    let mut before = 0.0;
    for r in 0..q {
        let here = if den[r] != 0.0 { f[r] / den[r] } else { 0.0 };
        out[r] = qf * (before - here);
        before = here;
    }
    out[q] = qf * before;
}

/// The table of The NURBS Book's A2.3 at `t` in span `k`: `ndu[r][j]` (r <= j) is
/// N_{k-j+r, j}, the basis of degree j, and `ndu[j][r]` (r < j) is the knot difference
/// u_{k+r+1} - u_{k+r+1-j}. `M > p`.
fn basis_table<const M: usize>(k: usize, t: f64, p: usize, knots: &[f64]) -> [[f64; M]; M] {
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
    ndu
}

/// Basis functions and their derivatives up to order `nd` at `t` in span `k`:
/// `ders[d][j]` is the d-th derivative of `N_{k-p+j, p}`, for `nd <= 2` and `p < M` (see
/// [`sized_for_degree`]).
pub(crate) fn ders_basis<const M: usize>(k: usize, t: f64, p: usize, nd: usize, knots: &[f64]) -> [[f64; M]; 3] {
    debug_assert!(p < M);
    let ndu = basis_table::<M>(k, t, p, knots);
    // A derivative of degree q's functions comes from degree q - 1's (the table's columns):
    // N'_{i,q} = q (N_{i,q-1} / (u_{i+q} - u_i) - N_{i+1,q-1} / (u_{i+q+1} - u_{i+1})), the
    // recurrence The NURBS Book's A2.3 runs in general loops, written out for nd <= 2.
    let mut ders = [[0.0; M]; 3];
    for j in 0..=p {
        ders[0][j] = ndu[j][p];
    }
    let nd = nd.min(p).min(2);
    if nd >= 1 {
        let lower: [f64; M] = std::array::from_fn(|r| if r < p { ndu[r][p - 1] } else { 0.0 });
        derive(&lower, p, &ndu[p], &mut ders[1]);
    }
    if nd >= 2 {
        // The first derivatives of the degree p - 1 functions, then theirs.
        let lowest: [f64; M] = std::array::from_fn(|r| if r + 1 < p { ndu[r][p - 2] } else { 0.0 });
        let mut d1 = [0.0; M];
        derive(&lowest, p - 1, &ndu[p - 1], &mut d1);
        derive(&d1, p, &ndu[p], &mut ders[2]);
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
            let d = ders_basis::<8>(k, t, p, 2, &knots);
            let s0: f64 = d[0][..=p].iter().sum();
            let s1: f64 = d[1][..=p].iter().sum();
            let s2: f64 = d[2][..=p].iter().sum();
            assert!((s0 - 1.0).abs() < 1e-14 && s1.abs() < 1e-11 && s2.abs() < 1e-9, "{t}: {s0} {s1} {s2}");
        }
    }

    /// The NURBS Book's A2.3 derivative loops, as they stood before the derivatives were
    /// written out for nd <= 2, on the same table: the oracle for [`ders_basis`].
    fn a23<const M: usize>(k: usize, t: f64, p: usize, nd: usize, knots: &[f64]) -> [[f64; N]; 3] {
        let ndu = basis_table::<M>(k, t, p, knots);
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

    #[test]
    fn derivatives_match_the_books_algorithm() {
        // Clamped with a repeated interior knot, clamped at degree 5 with a triple knot, an
        // unclamped one, and a long one for degrees past the small buffers.
        let long: Vec<f64> = (0..52).map(|i| f64::from(i) * 0.5 + if i % 3 == 0 { 0.1 } else { 0.0 }).collect();
        let knot_sets: [&[f64]; 4] = [
            &[0.0, 0.0, 0.0, 0.0, 0.3, 0.5, 0.5, 1.0, 1.0, 1.0, 1.0],
            &[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.2, 0.2, 0.2, 0.7, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0],
            &[-2.0, -1.0, 0.0, 1.5, 2.0, 3.0, 4.0, 5.5, 6.0, 7.0, 8.0, 9.0, 10.0, 12.0],
            &long,
        ];
        for knots in knot_sets {
            for p in 1..=MAX_DEGREE {
                if knots.len() < 2 * p + 2 {
                    continue;
                }
                let n = knots.len() - p - 1;
                let (a, b) = (knots[p], knots[n]);
                for i in 0..=40 {
                    let t = a + (b - a) * f64::from(i) / 40.0;
                    let k = find_span(n, p, t, knots);
                    for nd in 0..=2 {
                        let ours = sized_for_degree!(p, M => ders_basis::<M>(k, t, p, nd, knots).map(|d| {
                            let mut wide = [0.0; N];
                            wide[..M].copy_from_slice(&d);
                            wide
                        }));
                        let book = a23::<N>(k, t, p, nd, knots);
                        for d in 0..=nd.min(p) {
                            for j in 0..=p {
                                let scale = 1.0 + book[d][j].abs();
                                assert!(
                                    (ours[d][j] - book[d][j]).abs() <= 1e-12 * scale,
                                    "p {p} t {t} d {d} j {j}: {} vs {}",
                                    ours[d][j],
                                    book[d][j]
                                );
                            }
                        }
                    }
                }
            }
        }
    }
}
