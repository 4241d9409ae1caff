//! Evaluation of B-spline and NURBS curves and surfaces with derivatives up to order 2
//! (The NURBS Book A3.2, A3.6, with the rational quotient rule of A4.2 and A4.4).

use crate::bspline_basis::{basis_funs, ders_basis, find_span, sized_for_degree, MAX_DEGREE};
use crate::curve::BSplineCurve;
use crate::math::Vec3;
use crate::surface::BSplineSurface;

/// A homogeneous point: weighted coordinates and the weight.
#[derive(Clone, Copy, Default)]
struct H {
    p: Vec3,
    w: f64,
}

impl BSplineCurve {
    /// Point and first and second derivatives at `t` (clamped to the domain). NaN when the
    /// degree or the counts of knots, points and weights are inconsistent (see
    /// [`BSplineCurve::validate`], which the reader applies to every curve it reads).
    pub fn derivs(&self, t: f64) -> [Vec3; 3] {
        let p = self.degree as usize;
        let n1 = self.control_points.len();
        let shape_ok = self.knots.len() == n1 + p + 1 && n1 > p && self.weights.as_ref().is_none_or(|w| w.len() == n1);
        if p == 0 || p > MAX_DEGREE || !shape_ok {
            return [Vec3::new(f64::NAN, f64::NAN, f64::NAN); 3];
        }
        let n1 = self.control_points.len();
        let (a, b) = self.domain();
        let t = t.clamp(a, b);
        let k = find_span(n1, p, t, &self.knots);
        sized_for_degree!(p, M => self.derivs_in::<M>(k, t))
    }

    /// [`BSplineCurve::derivs`] in span `k`, with basis tables of `M > degree` entries.
    fn derivs_in<const M: usize>(&self, k: usize, t: f64) -> [Vec3; 3] {
        let p = self.degree as usize;
        let nd = ders_basis::<M>(k, t, p, 2, &self.knots);
        let mut h = [H::default(); 3];
        for (d, hd) in h.iter_mut().enumerate() {
            for j in 0..=p {
                let i = k - p + j;
                let w = self.weights.as_ref().map_or(1.0, |w| w[i]);
                let c = nd[d][j];
                hd.p += self.control_points[i] * (c * w);
                hd.w += c * w;
            }
        }
        rational_curve(&h)
    }
}

/// `C, C', C''` from homogeneous derivatives `A(k), w(k)`.
fn rational_curve(h: &[H; 3]) -> [Vec3; 3] {
    let w0 = h[0].w;
    let c0 = h[0].p / w0;
    let c1 = (h[1].p - c0 * h[1].w) / w0;
    let c2 = (h[2].p - c1 * (2.0 * h[1].w) - c0 * h[2].w) / w0;
    [c0, c1, c2]
}

/// Surface derivatives `S_{k,l}` for k + l ≤ 2: `[S, S_u, S_v, S_uu, S_uv, S_vv]`.
pub(crate) type SurfaceDerivs6 = [Vec3; 6];

impl BSplineSurface {
    /// `[S, S_u, S_v, S_uu, S_uv, S_vv]` at `(u, v)` (clamped to the domain). NaN when the
    /// degrees or counts are inconsistent (see [`BSplineSurface::validate`]).
    pub fn derivs(&self, u: f64, v: f64) -> SurfaceDerivs6 {
        let (pu, pv) = (self.degree_u as usize, self.degree_v as usize);
        if !self.evaluable() {
            return [Vec3::new(f64::NAN, f64::NAN, f64::NAN); 6];
        }
        let (nu, nv) = (self.num_u as usize, self.num_v as usize);
        let (u0, u1, v0, v1) = self.domain();
        let (u, v) = (u.clamp(u0, u1), v.clamp(v0, v1));
        let ku = find_span(nu, pu, u, &self.knots_u);
        let kv = find_span(nv, pv, v, &self.knots_v);
        sized_for_degree!(pu.max(pv), M => self.derivs_in::<M>(ku, kv, u, v))
    }

    /// [`BSplineSurface::derivs`] in spans `(ku, kv)`, with basis tables of `M > degrees`
    /// entries.
    fn derivs_in<const M: usize>(&self, ku: usize, kv: usize, u: f64, v: f64) -> SurfaceDerivs6 {
        let (pu, pv) = (self.degree_u as usize, self.degree_v as usize);
        let nv = self.num_v as usize;
        let bu = ders_basis::<M>(ku, u, pu, 2, &self.knots_u);
        let bv = ders_basis::<M>(kv, v, pv, 2, &self.knots_v);
        // h[k][l] for k + l <= 2, contracted a row at a time: each row of control points in v
        // first (its point and two v-derivatives), then the rows in u: 3 products per control
        // point and 6 per row, instead of 6 per control point.
        let mut h = [[H::default(); 3]; 3];
        for (i, ((&b0, &b1), &b2)) in bu[0].iter().zip(&bu[1]).zip(&bu[2]).take(pu + 1).enumerate() {
            let first = (ku - pu + i) * nv + kv - pv;
            let mut row = [H::default(); 3];
            for j in 0..=pv {
                let idx = first + j;
                let w = self.weights.as_ref().map_or(1.0, |w| w[idx]);
                let pw = self.control_points[idx] * w;
                for (l, rl) in row.iter_mut().enumerate() {
                    let c = bv[l][j];
                    rl.p += pw * c;
                    rl.w += w * c;
                }
            }
            for (k, bk) in [b0, b1, b2].into_iter().enumerate() {
                for (l, rl) in row.iter().enumerate().take(3 - k) {
                    h[k][l].p += rl.p * bk;
                    h[k][l].w += rl.w * bk;
                }
            }
        }
        // Rational quotient rule (A4.4) for k + l <= 2.
        let w00 = h[0][0].w;
        let s00 = h[0][0].p / w00;
        let s10 = (h[1][0].p - s00 * h[1][0].w) / w00;
        let s01 = (h[0][1].p - s00 * h[0][1].w) / w00;
        let s20 = (h[2][0].p - s10 * (2.0 * h[1][0].w) - s00 * h[2][0].w) / w00;
        let s02 = (h[0][2].p - s01 * (2.0 * h[0][1].w) - s00 * h[0][2].w) / w00;
        let s11 = (h[1][1].p - s10 * h[0][1].w - s01 * h[1][0].w - s00 * h[1][1].w) / w00;
        [s00, s10, s01, s20, s11, s02]
    }

    /// The point at `(u, v)` alone: a third of the work of [`BSplineSurface::derivs`].
    pub fn point(&self, u: f64, v: f64) -> Vec3 {
        let (pu, pv) = (self.degree_u as usize, self.degree_v as usize);
        let (nu, nv) = (self.num_u as usize, self.num_v as usize);
        if !self.evaluable() {
            return Vec3::new(f64::NAN, f64::NAN, f64::NAN);
        }
        let (u0, u1, v0, v1) = self.domain();
        let (u, v) = (u.clamp(u0, u1), v.clamp(v0, v1));
        let ku = find_span(nu, pu, u, &self.knots_u);
        let kv = find_span(nv, pv, v, &self.knots_v);
        sized_for_degree!(pu.max(pv), M => self.point_in::<M>(ku, kv, u, v))
    }

    /// [`BSplineSurface::point`] in spans `(ku, kv)`, with basis tables of `M > degrees`
    /// entries.
    fn point_in<const M: usize>(&self, ku: usize, kv: usize, u: f64, v: f64) -> Vec3 {
        let (pu, pv) = (self.degree_u as usize, self.degree_v as usize);
        let nv = self.num_v as usize;
        let bu = basis_funs::<M>(ku, u, pu, &self.knots_u);
        let bv = basis_funs::<M>(kv, v, pv, &self.knots_v);
        let (mut p, mut wsum) = (Vec3::ZERO, 0.0);
        for i in 0..=pu {
            let row = (ku - pu + i) * nv;
            for j in 0..=pv {
                let idx = row + kv - pv + j;
                let w = self.weights.as_ref().map_or(1.0, |w| w[idx]);
                let c = bu[i] * bv[j] * w;
                p += self.control_points[idx] * c;
                wsum += c;
            }
        }
        p / wsum
    }

    /// Degrees within 1..=[`MAX_DEGREE`] and counts of control points, weights and knots that
    /// agree: what evaluation needs to index safely (an O(1) check).
    fn evaluable(&self) -> bool {
        let (pu, pv) = (self.degree_u as usize, self.degree_v as usize);
        let (nu, nv) = (self.num_u as usize, self.num_v as usize);
        (1..=MAX_DEGREE).contains(&pu)
            && (1..=MAX_DEGREE).contains(&pv)
            && self.control_points.len() == nu * nv
            && self.knots_u.len() == nu + pu + 1
            && self.knots_v.len() == nv + pv + 1
            && nu > pu
            && nv > pv
            && self.weights.as_ref().is_none_or(|w| w.len() == nu * nv)
    }

    /// The parameter domain `(u0, u1, v0, v1)`.
    pub fn domain(&self) -> (f64, f64, f64, f64) {
        let (pu, pv) = (self.degree_u as usize, self.degree_v as usize);
        let (nu, nv) = (self.num_u as usize, self.num_v as usize);
        (self.knots_u[pu], self.knots_u[nu], self.knots_v[pv], self.knots_v[nv])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn quarter_circle() -> BSplineCurve {
        let s = std::f64::consts::FRAC_1_SQRT_2;
        BSplineCurve {
            degree: 2,
            control_points: vec![Vec3::new(1.0, 0.0, 0.0), Vec3::new(1.0, 1.0, 0.0), Vec3::new(0.0, 1.0, 0.0)],
            weights: Some(vec![1.0, s, 1.0]),
            knots: vec![0.0, 0.0, 0.0, 1.0, 1.0, 1.0],
            closed: Some(false),
        }
    }

    #[test]
    fn rational_quarter_circle_is_exact_and_derivatives_match_differences() {
        let c = quarter_circle();
        for i in 0..=20 {
            let t = i as f64 / 20.0;
            let [p, d1, d2] = c.derivs(t);
            assert!((p.length() - 1.0).abs() < 1e-14, "{t}: {}", p.length());
            assert!(p.dot(d1).abs() < 1e-12, "tangent is perpendicular to the radius");
            if i == 0 || i == 20 {
                continue; // central differences need both sides
            }
            let h = 1e-5;
            let (ta, tb) = (t - h, t + h);
            let fd = (c.derivs(tb)[0] - c.derivs(ta)[0]) / (tb - ta);
            assert!((fd - d1).length() < 1e-6 * d1.length().max(1.0), "{t}: {fd:?} vs {d1:?}");
            let fd2 = (c.derivs(tb)[1] - c.derivs(ta)[1]) / (tb - ta);
            assert!((fd2 - d2).length() < 1e-5 * d2.length().max(1.0), "{t}: {fd2:?} vs {d2:?}");
            assert!((c.point(t) - p).length() < 1e-14);
        }
    }

    #[test]
    fn surface_derivatives_match_differences() {
        // A bicubic patch with uneven weights.
        let mut cps = Vec::new();
        let mut ws = Vec::new();
        for i in 0..4 {
            for j in 0..5 {
                cps.push(Vec3::new(i as f64, j as f64, ((i * 7 + j * 3) % 5) as f64 * 0.3));
                ws.push(1.0 + 0.1 * ((i + 2 * j) % 3) as f64);
            }
        }
        let s = BSplineSurface {
            degree_u: 3,
            degree_v: 2,
            num_u: 4,
            num_v: 5,
            control_points: cps,
            weights: Some(ws),
            knots_u: vec![0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 1.0, 1.0],
            knots_v: vec![0.0, 0.0, 0.0, 0.4, 0.7, 1.0, 1.0, 1.0],
            u_closed: None,
            v_closed: None,
        };
        let h = 1e-5;
        for (u, v) in [(0.3, 0.2), (0.5, 0.55), (0.9, 0.8), (0.1, 0.99)] {
            let d = s.derivs(u, v);
            let du = (s.derivs(u + h, v)[0] - s.derivs(u - h, v)[0]) / (2.0 * h);
            let dv = (s.derivs(u, v + h)[0] - s.derivs(u, v - h)[0]) / (2.0 * h);
            let duu = (s.derivs(u + h, v)[1] - s.derivs(u - h, v)[1]) / (2.0 * h);
            let duv = (s.derivs(u, v + h)[1] - s.derivs(u, v - h)[1]) / (2.0 * h);
            let dvv = (s.derivs(u, v + h)[2] - s.derivs(u, v - h)[2]) / (2.0 * h);
            for (a, b) in [(d[1], du), (d[2], dv), (d[3], duu), (d[4], duv), (d[5], dvv)] {
                assert!((a - b).length() < 1e-5 * a.length().max(1.0), "({u},{v}): {a:?} vs {b:?}");
            }
            // The point-only path agrees with the derivative path.
            assert!((s.point(u, v) - d[0]).length() < 1e-13, "({u},{v})");
        }
    }
}
