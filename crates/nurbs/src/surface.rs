//! Surface definitions, as read from STEP (parameterisation per ISO 10303-42).

use crate::ids::{CurveId, SurfaceId};
use crate::math::{Frame, Point3, Vec3};

/// A surface in model space.
#[derive(Clone, Debug, PartialEq)]
pub enum Surface {
    /// `origin + u·x + v·y`.
    Plane {
        /// Placement; the normal is `frame.z`.
        frame: Frame,
    },
    /// `origin + r(cos u·x + sin u·y) + v·z`, u in radians, periodic 2π.
    Cylinder {
        /// Placement; axis `frame.z`.
        frame: Frame,
        /// Radius.
        radius: f64,
    },
    /// `origin + (r + v tan α)(cos u·x + sin u·y) + v·z`.
    Cone {
        /// Placement; axis `frame.z`.
        frame: Frame,
        /// Radius at v = 0.
        radius: f64,
        /// Semi-angle α in radians.
        semi_angle: f64,
    },
    /// `origin + r cos v (cos u·x + sin u·y) + r sin v·z`, v in \[-π/2, π/2\].
    Sphere {
        /// Placement.
        frame: Frame,
        /// Radius.
        radius: f64,
    },
    /// `origin + (R + r cos v)(cos u·x + sin u·y) + r sin v·z`.
    Torus {
        /// Placement.
        frame: Frame,
        /// Major radius R.
        major_radius: f64,
        /// Minor radius r.
        minor_radius: f64,
        /// `DEGENERATE_TOROIDAL_SURFACE.select_outer` (r > R): which part of the self-intersecting
        /// torus is meant. `None` for an ordinary torus.
        select_outer: Option<bool>,
    },
    /// The profile curve (parameter u... per STEP: v along the curve, u the angle) swept about an axis.
    Revolution {
        /// The swept curve.
        profile: CurveId,
        /// A point on the axis.
        axis_origin: Point3,
        /// Unit axis direction.
        axis_dir: Vec3,
    },
    /// `profile(u) + v · dir`.
    Extrusion {
        /// The swept curve.
        profile: CurveId,
        /// Extrusion vector (direction times magnitude).
        dir: Vec3,
    },
    /// `basis(u,v) + distance · n(u,v)`.
    Offset {
        /// The offset surface.
        basis: SurfaceId,
        /// Signed distance along the basis' normal.
        distance: f64,
    },
    /// A B-spline or NURBS surface (Bezier and quasi-uniform forms are converted to this).
    BSpline(BSplineSurface),
    /// `basis` restricted to \[u1,u2\] × \[v1,v2\].
    RectangularTrimmed {
        /// The trimmed surface.
        basis: SurfaceId,
        /// u range start (radians for angular parameters).
        u1: f64,
        /// u range end.
        u2: f64,
        /// v range start.
        v1: f64,
        /// v range end.
        v2: f64,
        /// u direction agrees with the basis.
        usense: bool,
        /// v direction agrees with the basis.
        vsense: bool,
    },
    /// `basis` bounded by boundary curves.
    CurveBounded {
        /// The bounded surface.
        basis: SurfaceId,
        /// Boundary curves (composite curves on the surface).
        boundaries: Vec<CurveId>,
        /// The surface's natural boundary is part of the outer boundary.
        implicit_outer: bool,
    },
}

impl Surface {
    /// The STEP entity name this surface was read from (for histograms and messages).
    pub fn type_name(&self) -> &'static str {
        match self {
            Surface::Plane { .. } => "PLANE",
            Surface::Cylinder { .. } => "CYLINDRICAL_SURFACE",
            Surface::Cone { .. } => "CONICAL_SURFACE",
            Surface::Sphere { .. } => "SPHERICAL_SURFACE",
            Surface::Torus { select_outer: None, .. } => "TOROIDAL_SURFACE",
            Surface::Torus { .. } => "DEGENERATE_TOROIDAL_SURFACE",
            Surface::Revolution { .. } => "SURFACE_OF_REVOLUTION",
            Surface::Extrusion { .. } => "SURFACE_OF_LINEAR_EXTRUSION",
            Surface::Offset { .. } => "OFFSET_SURFACE",
            Surface::BSpline(s) if s.weights.is_some() => "RATIONAL_B_SPLINE_SURFACE",
            Surface::BSpline(_) => "B_SPLINE_SURFACE",
            Surface::RectangularTrimmed { .. } => "RECTANGULAR_TRIMMED_SURFACE",
            Surface::CurveBounded { .. } => "CURVE_BOUNDED_SURFACE",
        }
    }
}

/// A B-spline surface with expanded knot vectors.
#[derive(Clone, Debug, PartialEq)]
pub struct BSplineSurface {
    /// Degree in u.
    pub degree_u: u32,
    /// Degree in v.
    pub degree_v: u32,
    /// Number of control points in u (rows).
    pub num_u: u32,
    /// Number of control points in v (columns).
    pub num_v: u32,
    /// Control points row-major: index `i * num_v + j` for u-index i, v-index j.
    pub control_points: Vec<Point3>,
    /// Weights in the same layout for a rational surface.
    pub weights: Option<Vec<f64>>,
    /// Expanded u knots (`num_u + degree_u + 1`).
    pub knots_u: Vec<f64>,
    /// Expanded v knots (`num_v + degree_v + 1`).
    pub knots_v: Vec<f64>,
    /// STEP's `u_closed` flag (`None` for `.U.`).
    pub u_closed: Option<bool>,
    /// STEP's `v_closed` flag.
    pub v_closed: Option<bool>,
}

impl BSplineSurface {
    /// Checks counts, knot monotonicity and weights.
    pub fn validate(&self) -> Result<(), String> {
        let (pu, pv) = (self.degree_u as usize, self.degree_v as usize);
        let (nu, nv) = (self.num_u as usize, self.num_v as usize);
        let max = crate::bspline_basis::MAX_DEGREE;
        if pu == 0 || pv == 0 || pu > max || pv > max {
            return Err(format!("degrees {pu}×{pv} outside 1..={max}"));
        }
        if nu < pu + 1 || nv < pv + 1 {
            return Err(format!("{nu}×{nv} control points for degrees {pu}×{pv}"));
        }
        if self.control_points.len() != nu * nv {
            return Err("control net is not rectangular".into());
        }
        for (k, n, p, dir) in [(&self.knots_u, nu, pu, 'u'), (&self.knots_v, nv, pv, 'v')] {
            if k.len() != n + p + 1 {
                return Err(format!("{} {dir} knots for {n} points of degree {p} (need {})", k.len(), n + p + 1));
            }
            if k.iter().any(|x| !x.is_finite()) || k.windows(2).any(|w| w[0] > w[1]) {
                return Err(format!("{dir} knots not non-decreasing"));
            }
            if k[p] >= k[n] {
                return Err(format!("empty {dir} domain"));
            }
        }
        if let Some(w) = &self.weights {
            if w.len() != nu * nv || w.iter().any(|w| !w.is_finite() || *w <= 0.0) {
                return Err("bad weights".into());
            }
        }
        if self.control_points.iter().any(|p| !p.is_finite()) {
            return Err("non-finite control point".into());
        }
        Ok(())
    }
}
