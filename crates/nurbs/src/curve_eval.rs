//! Evaluation of every [`Curve`] kind: point, first and second derivative, domain, and a
//! curvature bound for adaptive sampling.
//!
//! Parameters are each entity's own, per ISO 10303-42: a `LINE` is `origin + t·dir` with `dir`
//! scaled by its vector magnitude; circles and ellipses take radians; a `POLYLINE` spans
//! `[0, n-1]`; a `COMPOSITE_CURVE` gives each segment a unit interval (`[i, i+1]` for segment
//! i, in the segment's own direction); a `TRIMMED_CURVE` uses its basis' parameter; a surface
//! curve its 3D curve's.

use crate::curve::Curve;
use crate::eval_error::EvalError;
use crate::ids::CurveId;
use crate::math::Vec3;
use crate::Geometry;

/// Nesting limit for curves defined on other curves.
pub(crate) const MAX_NESTING: u32 = 32;

/// A point of a curve with its derivatives with respect to the curve parameter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CurvePoint {
    /// Position.
    pub point: Vec3,
    /// First derivative.
    pub d1: Vec3,
    /// Second derivative.
    pub d2: Vec3,
}

/// The parameter range of a curve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CurveDomain {
    /// Start parameter (may be `-inf` for unbounded lines and conics' natural range).
    pub start: f64,
    /// End parameter (`>= start`).
    pub end: f64,
    /// The period, for curves that are periodic in their parameter (circles, ellipses, closed
    /// periodic B-splines are reported as closed, not periodic).
    pub period: Option<f64>,
    /// True when the point at `end` equals the point at `start` by construction.
    pub closed: bool,
}

impl Geometry {
    /// Point and derivatives of curve `c` at its parameter `t`.
    pub fn curve_point(&self, c: CurveId, t: f64) -> Result<CurvePoint, EvalError> {
        self.curve_point_at(c, t, 0)
    }

    fn curve_ref(&self, c: CurveId) -> Result<&Curve, EvalError> {
        self.curves.get(c.index()).ok_or(EvalError::NoCurve(c))
    }

    fn curve_point_at(&self, c: CurveId, t: f64, depth: u32) -> Result<CurvePoint, EvalError> {
        if depth > MAX_NESTING {
            return Err(EvalError::TooDeep);
        }
        if !t.is_finite() {
            return Err(EvalError::NotFinite);
        }
        Ok(match self.curve_ref(c)? {
            Curve::Line { origin, dir } => CurvePoint { point: *origin + *dir * t, d1: *dir, d2: Vec3::ZERO },
            Curve::Circle { frame, radius } => conic(frame, *radius, *radius, t),
            Curve::Ellipse { frame, semi_axis_1, semi_axis_2 } => conic(frame, *semi_axis_1, *semi_axis_2, t),
            Curve::Parabola { frame, focal_dist: f } => CurvePoint {
                point: frame.at(f * t * t, 2.0 * f * t, 0.0),
                d1: frame.x * (2.0 * f * t) + frame.y * (2.0 * f),
                d2: frame.x * (2.0 * f),
            },
            Curve::Hyperbola { frame, semi_axis: a, semi_imag_axis: b } => CurvePoint {
                point: frame.at(a * t.cosh(), b * t.sinh(), 0.0),
                d1: frame.x * (a * t.sinh()) + frame.y * (b * t.cosh()),
                d2: frame.x * (a * t.cosh()) + frame.y * (b * t.sinh()),
            },
            Curve::BSpline(b) => {
                let [point, d1, d2] = b.derivs(t);
                CurvePoint { point, d1, d2 }
            }
            Curve::Polyline(pts) => {
                if pts.len() < 2 {
                    return Err(EvalError::Degenerate("polyline with fewer than two points"));
                }
                let last = (pts.len() - 2) as f64;
                let i = t.floor().clamp(0.0, last) as usize;
                let d = pts[i + 1] - pts[i];
                CurvePoint { point: pts[i] + d * (t - i as f64), d1: d, d2: Vec3::ZERO }
            }
            Curve::Trimmed { basis, .. } => self.curve_point_at(*basis, t, depth + 1)?,
            Curve::Surface(sc) => self.curve_point_at(sc.curve_3d, t, depth + 1)?,
            Curve::Composite(segs) => {
                if segs.is_empty() {
                    return Err(EvalError::Degenerate("composite curve without segments"));
                }
                let i = t.floor().clamp(0.0, (segs.len() - 1) as f64) as usize;
                let s = segs[i];
                let dom = self.curve_domain_at(s.curve, depth + 1)?;
                let (a, b) = (dom.start, dom.end);
                if !(a.is_finite() && b.is_finite()) {
                    return Err(EvalError::Degenerate("unbounded composite segment"));
                }
                let f = t - i as f64;
                let (local, scale) = if s.same_sense { (a + (b - a) * f, b - a) } else { (b - (b - a) * f, a - b) };
                let cp = self.curve_point_at(s.curve, local, depth + 1)?;
                CurvePoint { point: cp.point, d1: cp.d1 * scale, d2: cp.d2 * (scale * scale) }
            }
            Curve::Offset { basis, distance, ref_dir } => {
                // p = B + d·n with n = normalize(B' × r); derivatives by central differences of
                // the exact offset point (the base's third derivative is not available).
                let at = |s: f64| -> Result<Vec3, EvalError> {
                    let b = self.curve_point_at(*basis, s, depth + 1)?;
                    let n = b.d1.cross(*ref_dir).try_normalize().ok_or(EvalError::Degenerate("offset normal"))?;
                    Ok(b.point + n * *distance)
                };
                let h = 1e-5 * (1.0 + t.abs());
                let (pm, p0, pp) = (at(t - h)?, at(t)?, at(t + h)?);
                CurvePoint { point: p0, d1: (pp - pm) / (2.0 * h), d2: (pp - p0 * 2.0 + pm) / (h * h) }
            }
        })
    }

    /// The curve that carries `c`'s parameterisation: through surface curves (to the 3D curve)
    /// and trimmed curves (to the basis), which evaluate their target at the same parameter.
    pub fn basis_curve(&self, mut c: CurveId) -> CurveId {
        for _ in 0..MAX_NESTING {
            match self.curves.get(c.index()) {
                Some(Curve::Surface(sc)) => c = sc.curve_3d,
                Some(Curve::Trimmed { basis, .. }) => c = *basis,
                _ => break,
            }
        }
        c
    }

    /// The parameter range of curve `c`.
    pub fn curve_domain(&self, c: CurveId) -> Result<CurveDomain, EvalError> {
        self.curve_domain_at(c, 0)
    }

    fn curve_domain_at(&self, c: CurveId, depth: u32) -> Result<CurveDomain, EvalError> {
        if depth > MAX_NESTING {
            return Err(EvalError::TooDeep);
        }
        let tau = std::f64::consts::TAU;
        let unbounded = CurveDomain { start: f64::NEG_INFINITY, end: f64::INFINITY, period: None, closed: false };
        Ok(match self.curve_ref(c)? {
            Curve::Line { .. } | Curve::Parabola { .. } | Curve::Hyperbola { .. } => unbounded,
            Curve::Circle { .. } | Curve::Ellipse { .. } => {
                CurveDomain { start: 0.0, end: tau, period: Some(tau), closed: true }
            }
            Curve::BSpline(b) => {
                let (s, e) = b.domain();
                let closed = (b.point(s) - b.point(e)).length()
                    <= 1e-12 * b.control_points.iter().fold(0.0f64, |m, p| m.max(p.length())).max(1.0);
                CurveDomain { start: s, end: e, period: None, closed }
            }
            Curve::Polyline(pts) => CurveDomain {
                start: 0.0,
                end: pts.len().saturating_sub(1) as f64,
                period: None,
                closed: pts.first() == pts.last(),
            },
            Curve::Trimmed { basis, t1, t2, sense } => {
                let b = self.curve_domain_at(*basis, depth + 1)?;
                let (mut a, mut z) = (*t1, *t2);
                if let Some(p) = b.period {
                    // Trims on a periodic basis run the short way round in the sense given.
                    if *sense && z <= a {
                        z += p * ((a - z) / p).floor().max(0.0) + p;
                    } else if !*sense && z >= a {
                        z -= p * ((z - a) / p).floor().max(0.0) + p;
                    }
                }
                if a > z {
                    std::mem::swap(&mut a, &mut z);
                }
                CurveDomain { start: a, end: z, period: None, closed: false }
            }
            Curve::Surface(sc) => self.curve_domain_at(sc.curve_3d, depth + 1)?,
            Curve::Composite(segs) => CurveDomain { start: 0.0, end: segs.len() as f64, period: None, closed: false },
            Curve::Offset { basis, .. } => self.curve_domain_at(*basis, depth + 1)?,
        })
    }

    /// An estimate of the largest curvature of `c` over `[t0, t1]`, from `samples` evaluations
    /// (exact for lines and circles; for other curves the maximum over the samples, each span
    /// sampled at least `samples` times, so a sharper peak between samples can be missed).
    pub fn curvature_bound(&self, c: CurveId, t0: f64, t1: f64, samples: u32) -> Result<f64, EvalError> {
        match self.curve_ref(c)? {
            Curve::Line { .. } | Curve::Polyline(_) => return Ok(0.0),
            Curve::Circle { radius, .. } => return Ok(1.0 / radius.abs()),
            Curve::Ellipse { semi_axis_1: a, semi_axis_2: b, .. } => {
                let (a, b) = (a.abs(), b.abs());
                return Ok(a.max(b) / a.min(b).powi(2));
            }
            _ => {}
        }
        let n = samples.max(2);
        let mut k: f64 = 0.0;
        for i in 0..=n {
            let t = t0 + (t1 - t0) * f64::from(i) / f64::from(n);
            let p = self.curve_point(c, t)?;
            let s = p.d1.length();
            if s > 0.0 {
                k = k.max(p.d1.cross(p.d2).length() / (s * s * s));
            }
        }
        Ok(k)
    }
}

fn conic(frame: &crate::math::Frame, a: f64, b: f64, t: f64) -> CurvePoint {
    let (s, c) = t.sin_cos();
    CurvePoint {
        point: frame.at(a * c, b * s, 0.0),
        d1: frame.x * (-a * s) + frame.y * (b * c),
        d2: frame.x * (-a * c) + frame.y * (-b * s),
    }
}
