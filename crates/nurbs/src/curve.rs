//! Curve definitions, as read from STEP (parameterisation per ISO 10303-42).

use crate::ids::CurveId;
use crate::math::{Frame, Point3, Vec3};

/// A curve in model space, or, for a pcurve, in a surface's (u,v) plane stored with z = 0.
#[derive(Clone, Debug, PartialEq)]
pub enum Curve {
    /// `origin + t · dir`; `dir` carries the STEP `VECTOR` magnitude.
    Line {
        /// A point on the line (t = 0).
        origin: Point3,
        /// Direction scaled by the vector's magnitude.
        dir: Vec3,
    },
    /// `frame.origin + r (cos t · x + sin t · y)`, t in radians.
    Circle {
        /// Placement; the circle lies in its x-y plane.
        frame: Frame,
        /// Radius.
        radius: f64,
    },
    /// `origin + a cos t · x + b sin t · y`.
    Ellipse {
        /// Placement.
        frame: Frame,
        /// Semi-axis along x.
        semi_axis_1: f64,
        /// Semi-axis along y.
        semi_axis_2: f64,
    },
    /// `origin + f t² · x + 2 f t · y`.
    Parabola {
        /// Placement.
        frame: Frame,
        /// Focal distance.
        focal_dist: f64,
    },
    /// `origin + a cosh t · x + b sinh t · y`.
    Hyperbola {
        /// Placement.
        frame: Frame,
        /// Real semi-axis.
        semi_axis: f64,
        /// Imaginary semi-axis.
        semi_imag_axis: f64,
    },
    /// A B-spline or NURBS curve.
    BSpline(BSplineCurve),
    /// Straight segments through the points; segment i spans t in \[i, i+1\] (t from 0).
    Polyline(Vec<Point3>),
    /// A piece of `basis` between parameters `t1` and `t2`.
    Trimmed {
        /// The trimmed curve.
        basis: CurveId,
        /// Start trim parameter in `basis`'s parameter (angles already in radians).
        t1: f64,
        /// End trim parameter.
        t2: f64,
        /// True: from `t1` to `t2` in the basis' direction; false: reversed.
        sense: bool,
    },
    /// Segments joined end to end.
    Composite(Vec<CompositeSegment>),
    /// `SURFACE_CURVE` / `SEAM_CURVE` / `INTERSECTION_CURVE`: a 3D curve with its pcurves.
    Surface(SurfaceCurve),
    /// An offset of a curve (`OFFSET_CURVE_3D`): `basis(t) + distance · normalize(basis'(t) × ref_dir)`.
    Offset {
        /// Base curve.
        basis: CurveId,
        /// Offset distance.
        distance: f64,
        /// Reference direction.
        ref_dir: Vec3,
    },
}

impl Curve {
    /// The STEP entity name this curve was read from (for histograms and messages).
    pub fn type_name(&self) -> &'static str {
        match self {
            Curve::Line { .. } => "LINE",
            Curve::Circle { .. } => "CIRCLE",
            Curve::Ellipse { .. } => "ELLIPSE",
            Curve::Parabola { .. } => "PARABOLA",
            Curve::Hyperbola { .. } => "HYPERBOLA",
            Curve::BSpline(b) if b.weights.is_some() => "RATIONAL_B_SPLINE_CURVE",
            Curve::BSpline(_) => "B_SPLINE_CURVE",
            Curve::Polyline(_) => "POLYLINE",
            Curve::Trimmed { .. } => "TRIMMED_CURVE",
            Curve::Composite(_) => "COMPOSITE_CURVE",
            Curve::Surface(s) if s.is_seam => "SEAM_CURVE",
            Curve::Surface(_) => "SURFACE_CURVE",
            Curve::Offset { .. } => "OFFSET_CURVE_3D",
        }
    }
}

/// One segment of a [`Curve::Composite`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CompositeSegment {
    /// The segment's curve (usually bounded).
    pub curve: CurveId,
    /// Whether the segment runs in its curve's direction.
    pub same_sense: bool,
}

/// A 3D curve that lies on one or two surfaces, with its (u,v) images.
#[derive(Clone, Debug, PartialEq)]
pub struct SurfaceCurve {
    /// The 3D curve.
    pub curve_3d: CurveId,
    /// Its images in the surfaces' parameter planes.
    pub pcurves: Vec<Pcurve>,
    /// True for `SEAM_CURVE` (both pcurves lie on the same periodic surface).
    pub is_seam: bool,
}

/// A curve in the (u,v) plane of a surface (`PCURVE` + `DEFINITIONAL_REPRESENTATION`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pcurve {
    /// The surface whose parameter plane holds the curve.
    pub surface: crate::ids::SurfaceId,
    /// The 2D curve, stored with z = 0.
    pub curve: CurveId,
}

/// A B-spline curve with the knot vector expanded (each knot repeated by its multiplicity).
#[derive(Clone, Debug, PartialEq)]
pub struct BSplineCurve {
    /// Polynomial degree p ≥ 1.
    pub degree: u32,
    /// Control points, n + 1 of them.
    pub control_points: Vec<Point3>,
    /// Weights for a rational curve (same length as the control points), `None` when polynomial.
    pub weights: Option<Vec<f64>>,
    /// Expanded knots: n + p + 2 of them, non-decreasing.
    pub knots: Vec<f64>,
    /// STEP's `closed_curve` flag (`None` for `.U.`).
    pub closed: Option<bool>,
}

impl BSplineCurve {
    /// The parameter range `[knots[p], knots[n+1]]`.
    pub fn domain(&self) -> (f64, f64) {
        let p = self.degree as usize;
        let n1 = self.control_points.len();
        (self.knots[p], self.knots[n1])
    }

    /// Checks the knot/point/weight counts and monotonicity; returns a description on failure.
    pub fn validate(&self) -> Result<(), String> {
        let p = self.degree as usize;
        let n1 = self.control_points.len();
        if p == 0 || p > crate::bspline_basis::MAX_DEGREE {
            return Err(format!("degree {p} outside 1..={}", crate::bspline_basis::MAX_DEGREE));
        }
        if n1 < p + 1 {
            return Err(format!("{n1} control points for degree {p}"));
        }
        if self.knots.len() != n1 + p + 1 {
            return Err(format!(
                "{} knots for {n1} control points of degree {p} (need {})",
                self.knots.len(),
                n1 + p + 1
            ));
        }
        if self.knots.iter().any(|k| !k.is_finite()) || self.knots.windows(2).any(|w| w[0] > w[1]) {
            return Err("knots not non-decreasing".into());
        }
        if self.knots[p] >= self.knots[n1] {
            return Err("empty parameter domain".into());
        }
        if let Some(w) = &self.weights {
            if w.len() != n1 {
                return Err(format!("{} weights for {n1} control points", w.len()));
            }
            if w.iter().any(|w| !w.is_finite() || *w <= 0.0) {
                return Err("non-positive weight".into());
            }
        }
        if self.control_points.iter().any(|p| !p.is_finite()) {
            return Err("non-finite control point".into());
        }
        Ok(())
    }

    /// The point at parameter `t` (clamped to the domain), by de Boor's algorithm in
    /// homogeneous coordinates.
    pub fn point(&self, t: f64) -> Point3 {
        let p = self.degree as usize;
        let n1 = self.control_points.len();
        let (a, b) = self.domain();
        let t = t.clamp(a, b);
        // Knot span k with knots[k] <= t < knots[k+1], k in [p, n1-1].
        let mut k = p;
        while k + 1 < n1 && self.knots[k + 1] <= t {
            k += 1;
        }
        let mut d: Vec<[f64; 4]> = (0..=p)
            .map(|j| {
                let i = k - p + j;
                let w = self.weights.as_ref().map_or(1.0, |w| w[i]);
                let c = self.control_points[i];
                [c.x * w, c.y * w, c.z * w, w]
            })
            .collect();
        for r in 1..=p {
            for j in (r..=p).rev() {
                let i = k - p + j;
                let den = self.knots[i + p + 1 - r] - self.knots[i];
                let alpha = if den > 0.0 { (t - self.knots[i]) / den } else { 0.0 };
                let prev = d[j - 1];
                for (c, p) in d[j].iter_mut().zip(prev) {
                    *c = (1.0 - alpha) * p + alpha * *c;
                }
            }
        }
        let h = d[p];
        Vec3::new(h[0] / h[3], h[1] / h[3], h[2] / h[3])
    }
}
