//! Evaluation of every [`Surface`] kind: point, first and second partial derivatives and the
//! unit normal, the natural domain with periodicity and collapsed boundaries, and the metric
//! scale over a patch.
//!
//! The normal is `normalize(S_u × S_v)` (ISO 10303-42), independent of any face's `same_sense`.
//! Where that cross product vanishes (the poles of a sphere, a cone's apex, a revolved profile
//! touching its axis, a collapsed B-spline row) the normal is still defined: analytic surfaces
//! use their closed form, the others the limit taken a small step inside the domain.

use crate::curve_eval::MAX_NESTING;
use crate::eval_error::EvalError;
use crate::ids::SurfaceId;
use crate::math::{Frame, Vec3};
use crate::surface::Surface;
use crate::Geometry;

/// A point of a surface with its partial derivatives and unit normal.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfacePoint {
    /// Position.
    pub point: Vec3,
    /// ∂S/∂u.
    pub du: Vec3,
    /// ∂S/∂v.
    pub dv: Vec3,
    /// ∂²S/∂u².
    pub duu: Vec3,
    /// ∂²S/∂u∂v.
    pub duv: Vec3,
    /// ∂²S/∂v².
    pub dvv: Vec3,
    /// Unit normal, defined everywhere (see the module docs).
    pub normal: Vec3,
}

/// The natural parameter domain of a surface.
#[derive(Clone, Debug, PartialEq)]
pub struct SurfaceDomain {
    /// u range (infinite for planes, cylinders' v, …).
    pub u: (f64, f64),
    /// v range.
    pub v: (f64, f64),
    /// Period in u, for surfaces periodic in u.
    pub u_period: Option<f64>,
    /// Period in v.
    pub v_period: Option<f64>,
    /// u values where the iso-curve `v ↦ S(u, v)` collapses to a point.
    pub collapsed_u: Vec<f64>,
    /// v values where the iso-curve `u ↦ S(u, v)` collapses to a point (sphere poles, cone apex).
    pub collapsed_v: Vec<f64>,
}

/// Bounds of `|S_u|` and `|S_v|` over a patch, from a sampled grid.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MetricScale {
    /// Smallest `|S_u|` seen.
    pub min_su: f64,
    /// Largest `|S_u|` seen.
    pub max_su: f64,
    /// Smallest `|S_v|` seen.
    pub min_sv: f64,
    /// Largest `|S_v|` seen.
    pub max_sv: f64,
}

/// Size relative to max(|S_u|, |S_v|)² below which `|S_u × S_v|` counts as zero (a
/// parameterisation singularity).
const SINGULAR_RATIO: f64 = 1e-12;
/// Fraction of the domain size stepped inward to take the normal's limit at a singular point.
const POLE_STEP: f64 = 1e-7;

fn rotated(frame: &Frame, u: f64) -> (Vec3, Vec3) {
    let (s, c) = u.sin_cos();
    (frame.x * c + frame.y * s, frame.x * (-s) + frame.y * c)
}

impl Geometry {
    fn surface_ref(&self, s: SurfaceId) -> Result<&Surface, EvalError> {
        self.surfaces.get(s.index()).ok_or(EvalError::NoSurface(s))
    }

    /// Point, derivatives and normal of surface `s` at `(u, v)`.
    pub fn surface_point(&self, s: SurfaceId, u: f64, v: f64) -> Result<SurfacePoint, EvalError> {
        self.surface_point_at(s, u, v, 0)
    }

    pub(crate) fn surface_point_at(&self, s: SurfaceId, u: f64, v: f64, depth: u32) -> Result<SurfacePoint, EvalError> {
        if depth > MAX_NESTING {
            return Err(EvalError::TooDeep);
        }
        if !(u.is_finite() && v.is_finite()) {
            return Err(EvalError::NotFinite);
        }
        let z = Vec3::ZERO;
        let sp = |point, du, dv, duu, duv, dvv, normal| SurfacePoint { point, du, dv, duu, duv, dvv, normal };
        Ok(match self.surface_ref(s)? {
            Surface::Plane { frame } => sp(frame.at(u, v, 0.0), frame.x, frame.y, z, z, z, frame.z),
            Surface::Cylinder { frame, radius: r } => {
                let (e, f) = rotated(frame, u);
                sp(frame.origin + e * *r + frame.z * v, f * *r, frame.z, e * -*r, z, z, e)
            }
            Surface::Cone { frame, radius, semi_angle } => {
                let (e, f) = rotated(frame, u);
                let t = semi_angle.tan();
                let rho = radius + v * t;
                let (sa, ca) = semi_angle.sin_cos();
                let sign = if rho < 0.0 { -1.0 } else { 1.0 };
                let normal = (e * ca - frame.z * sa) * sign;
                sp(frame.origin + e * rho + frame.z * v, f * rho, e * t + frame.z, e * -rho, f * t, z, normal)
            }
            Surface::Sphere { frame, radius: r } => {
                let (e, f) = rotated(frame, u);
                let (sv, cv) = v.sin_cos();
                let n = e * cv + frame.z * sv;
                let dv_dir = e * -sv + frame.z * cv;
                sp(frame.origin + n * *r, f * (r * cv), dv_dir * *r, e * (-r * cv), f * (-r * sv), n * -*r, n)
            }
            Surface::Torus { frame, major_radius: big, minor_radius: r, .. } => {
                let (e, f) = rotated(frame, u);
                let (sv, cv) = v.sin_cos();
                let rho = big + r * cv;
                let n = e * cv + frame.z * sv;
                let sign = if rho < 0.0 { -1.0 } else { 1.0 };
                sp(
                    frame.origin + e * rho + frame.z * (r * sv),
                    f * rho,
                    (e * -sv + frame.z * cv) * *r,
                    e * -rho,
                    f * (-r * sv),
                    n * -*r,
                    n * sign,
                )
            }
            Surface::Revolution { profile, axis_origin, axis_dir } => {
                let a = axis_dir.try_normalize().ok_or(EvalError::Degenerate("zero revolution axis"))?;
                let c = self.curve_point(*profile, v)?;
                let rot = |q: Vec3| {
                    let (su, cu) = u.sin_cos();
                    q * cu + a.cross(q) * su + a * (a.dot(q) * (1.0 - cu))
                };
                let q = rot(c.point - *axis_origin);
                let (d1, d2) = (rot(c.d1), rot(c.d2));
                let du = a.cross(q);
                let p = sp(*axis_origin + q, du, d1, a.cross(du), a.cross(d1), d2, z);
                return self.with_normal(s, p, u, v, depth);
            }
            Surface::Extrusion { profile, dir } => {
                let c = self.curve_point(*profile, u)?;
                let p = sp(c.point + *dir * v, c.d1, *dir, c.d2, z, z, z);
                return self.with_normal(s, p, u, v, depth);
            }
            Surface::Offset { basis, distance } => {
                let at = |uu: f64, vv: f64| -> Result<(Vec3, Vec3, Vec3, Vec3), EvalError> {
                    let b = self.surface_point_at(*basis, uu, vv, depth + 1)?;
                    let nn = b.du.cross(b.dv);
                    let len = nn.length();
                    let (nu, nv) = if len > 0.0 {
                        let n = nn / len;
                        let nu = b.duu.cross(b.dv) + b.du.cross(b.duv);
                        let nv = b.duv.cross(b.dv) + b.du.cross(b.dvv);
                        ((nu - n * n.dot(nu)) / len, (nv - n * n.dot(nv)) / len)
                    } else {
                        (Vec3::ZERO, Vec3::ZERO)
                    };
                    Ok((b.point + b.normal * *distance, b.du + nu * *distance, b.dv + nv * *distance, b.normal))
                };
                let (p, du, dv, n) = at(u, v)?;
                let h = 1e-6;
                let (_, du_p, dv_p, _) = at(u + h, v)?;
                let (_, du_m, dv_m, _) = at(u - h, v)?;
                let (_, _, dv_vp, _) = at(u, v + h)?;
                let (_, _, dv_vm, _) = at(u, v - h)?;
                sp(p, du, dv, (du_p - du_m) / (2.0 * h), (dv_p - dv_m) / (2.0 * h), (dv_vp - dv_vm) / (2.0 * h), n)
            }
            Surface::BSpline(b) => {
                let [p, du, dv, duu, duv, dvv] = b.derivs(u, v);
                return self.with_normal(s, sp(p, du, dv, duu, duv, dvv, z), u, v, depth);
            }
            Surface::RectangularTrimmed { basis, .. } | Surface::CurveBounded { basis, .. } => {
                self.surface_point_at(*basis, u, v, depth + 1)?
            }
        })
    }

    /// Fills the normal from `S_u × S_v`, taking the limit a small step inside the domain where
    /// the cross product vanishes.
    fn with_normal(
        &self,
        s: SurfaceId,
        mut p: SurfacePoint,
        u: f64,
        v: f64,
        depth: u32,
    ) -> Result<SurfacePoint, EvalError> {
        let n = p.du.cross(p.dv);
        // Against the larger derivative squared, not the product: a derivative that vanishes
        // up to round-off (|S_v| ≈ 1e-18 along a collapsed B-spline row) leaves a cross product
        // of arbitrary direction but normal-looking relative to the product.
        let scale = p.du.length().max(p.dv.length()).powi(2);
        if n.length() > SINGULAR_RATIO * scale && scale > 0.0 {
            p.normal = n / n.length();
            return Ok(p);
        }
        if depth > MAX_NESTING {
            return Err(EvalError::TooDeep);
        }
        let dom = self.surface_domain(s)?;
        let step = |x: f64, (a, b): (f64, f64)| {
            let (a, b) = (if a.is_finite() { a } else { x - 1.0 }, if b.is_finite() { b } else { x + 1.0 });
            let h = POLE_STEP * (b - a).max(f64::MIN_POSITIVE);
            if x - a < b - x {
                x + h
            } else {
                x - h
            }
        };
        let q = self.surface_point_at(s, step(u, dom.u), step(v, dom.v), depth + 1)?;
        let nq = q.du.cross(q.dv);
        p.normal = nq.try_normalize().or_else(|| q.normal.try_normalize()).ok_or(EvalError::Degenerate("no normal"))?;
        Ok(p)
    }

    /// The point of surface `s` at `(u, v)` without derivatives: the cheap path for B-spline
    /// surfaces (directly or under a trim), the same as [`Geometry::surface_point`]'s point
    /// otherwise.
    pub fn surface_position(&self, s: SurfaceId, u: f64, v: f64) -> Result<Vec3, EvalError> {
        if !(u.is_finite() && v.is_finite()) {
            return Err(EvalError::NotFinite);
        }
        if let Some(Surface::BSpline(b)) = self.surfaces.get(self.basis_surface(s).index()) {
            let p = b.point(u, v);
            return if p.is_finite() { Ok(p) } else { Err(EvalError::NotFinite) };
        }
        self.surface_point(s, u, v).map(|p| p.point)
    }

    /// The surface that carries `s`'s parameterisation: through rectangular-trimmed and
    /// curve-bounded surfaces, which evaluate their basis at the same (u, v).
    pub fn basis_surface(&self, mut s: SurfaceId) -> SurfaceId {
        for _ in 0..MAX_NESTING {
            match self.surfaces.get(s.index()) {
                Some(Surface::RectangularTrimmed { basis, .. }) | Some(Surface::CurveBounded { basis, .. }) => {
                    s = *basis
                }
                _ => break,
            }
        }
        s
    }

    /// The natural parameter domain of surface `s`.
    pub fn surface_domain(&self, s: SurfaceId) -> Result<SurfaceDomain, EvalError> {
        self.surface_domain_at(s, 0)
    }

    fn surface_domain_at(&self, s: SurfaceId, depth: u32) -> Result<SurfaceDomain, EvalError> {
        if depth > MAX_NESTING {
            return Err(EvalError::TooDeep);
        }
        let tau = std::f64::consts::TAU;
        let half = std::f64::consts::FRAC_PI_2;
        let inf = (f64::NEG_INFINITY, f64::INFINITY);
        let dom = |u, v, up, vp, cu: Vec<f64>, cv: Vec<f64>| SurfaceDomain {
            u,
            v,
            u_period: up,
            v_period: vp,
            collapsed_u: cu,
            collapsed_v: cv,
        };
        Ok(match self.surface_ref(s)? {
            Surface::Plane { .. } => dom(inf, inf, None, None, vec![], vec![]),
            Surface::Cylinder { .. } => dom((0.0, tau), inf, Some(tau), None, vec![], vec![]),
            Surface::Cone { radius, semi_angle, .. } => {
                let t = semi_angle.tan();
                let apex = if t != 0.0 { vec![-radius / t] } else { vec![] };
                dom((0.0, tau), inf, Some(tau), None, vec![], apex)
            }
            Surface::Sphere { .. } => dom((0.0, tau), (-half, half), Some(tau), None, vec![], vec![-half, half]),
            Surface::Torus { major_radius: big, minor_radius: r, .. } => {
                let collapsed = if big.abs() <= *r {
                    let v0 = (-big / r).acos();
                    vec![-v0, v0]
                } else {
                    vec![]
                };
                dom((0.0, tau), (-std::f64::consts::PI, std::f64::consts::PI), Some(tau), Some(tau), vec![], collapsed)
            }
            Surface::Revolution { profile, axis_origin, axis_dir } => {
                let c = self.curve_domain(*profile)?;
                let a = axis_dir.try_normalize().unwrap_or(Vec3::Z);
                let mut collapsed = Vec::new();
                for t in [c.start, c.end] {
                    if t.is_finite() {
                        let p = self.curve_point(*profile, t)?.point - *axis_origin;
                        let off_axis = (p - a * p.dot(a)).length();
                        if off_axis <= 1e-9 * (1.0 + p.length()) {
                            collapsed.push(t);
                        }
                    }
                }
                let period = c.period.filter(|_| c.closed);
                dom((0.0, tau), (c.start, c.end), Some(tau), period, vec![], collapsed)
            }
            Surface::Extrusion { profile, .. } => {
                let c = self.curve_domain(*profile)?;
                dom((c.start, c.end), inf, c.period, None, vec![], vec![])
            }
            Surface::Offset { basis, .. } | Surface::CurveBounded { basis, .. } => {
                self.surface_domain_at(*basis, depth + 1)?
            }
            Surface::RectangularTrimmed { basis, u1, u2, v1, v2, .. } => {
                let b = self.surface_domain_at(*basis, depth + 1)?;
                let (mut ua, mut ub) = (u1.min(*u2), u1.max(*u2));
                if let Some(p) = b.u_period {
                    if ub - ua > p {
                        ub = ua + p;
                    }
                    if ua == ub {
                        ua = 0.0;
                        ub = p;
                    }
                }
                let (va, vb) = (v1.min(*v2), v1.max(*v2));
                let keep = |xs: &[f64], a: f64, b: f64| xs.iter().copied().filter(|x| *x >= a && *x <= b).collect();
                SurfaceDomain {
                    u: (ua, ub),
                    v: (va, vb),
                    u_period: None,
                    v_period: None,
                    collapsed_u: keep(&b.collapsed_u, ua, ub),
                    collapsed_v: keep(&b.collapsed_v, va, vb),
                }
            }
            Surface::BSpline(b) => {
                let (u0, u1, v0, v1) = b.domain();
                let (nu, nv) = (b.num_u as usize, b.num_v as usize);
                let size = b.control_points.iter().fold(0.0f64, |m, p| m.max(p.length())).max(1.0);
                let cp = &b.control_points;
                // A boundary row of coincident control points collapses that iso-curve.
                let same = |idx: &[usize]| idx.iter().all(|&i| (cp[i] - cp[idx[0]]).length() <= 1e-12 * size);
                let row = |i: usize| (0..nv).map(|j| i * nv + j).collect::<Vec<_>>();
                let col = |j: usize| (0..nu).map(|i| i * nv + j).collect::<Vec<_>>();
                let mut cu = Vec::new();
                if same(&row(0)) {
                    cu.push(u0);
                }
                if same(&row(nu - 1)) {
                    cu.push(u1);
                }
                let mut cv = Vec::new();
                if same(&col(0)) {
                    cv.push(v0);
                }
                if same(&col(nv - 1)) {
                    cv.push(v1);
                }
                dom((u0, u1), (v0, v1), None, None, cu, cv)
            }
        })
    }

    /// `|S_u|` and `|S_v|` bounds over `[u0,u1] × [v0,v1]` from an `n × n` grid (n ≥ 2).
    pub fn metric_scale(
        &self,
        s: SurfaceId,
        (u0, u1): (f64, f64),
        (v0, v1): (f64, f64),
        n: u32,
    ) -> Result<MetricScale, EvalError> {
        let n = n.max(2);
        let mut m = MetricScale { min_su: f64::INFINITY, max_su: 0.0, min_sv: f64::INFINITY, max_sv: 0.0 };
        for i in 0..n {
            for j in 0..n {
                let u = u0 + (u1 - u0) * f64::from(i) / f64::from(n - 1);
                let v = v0 + (v1 - v0) * f64::from(j) / f64::from(n - 1);
                let p = self.surface_point(s, u, v)?;
                let (a, b) = (p.du.length(), p.dv.length());
                m.min_su = m.min_su.min(a);
                m.max_su = m.max_su.max(a);
                m.min_sv = m.min_sv.min(b);
                m.max_sv = m.max_sv.max(b);
            }
        }
        Ok(m)
    }
}
