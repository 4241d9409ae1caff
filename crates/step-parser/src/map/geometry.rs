//! Points, directions, placements, curves and surfaces.

use super::{deref, principal, real, Attrs, Ctx, MapResult, Memo};

/// The B-spline curve family (simple types, or parts of a complex instance).
pub(crate) const BSPLINE_CURVE_TYPES: &[&str] =
    &["B_SPLINE_CURVE_WITH_KNOTS", "BEZIER_CURVE", "QUASI_UNIFORM_CURVE", "UNIFORM_CURVE", "B_SPLINE_CURVE"];

/// Curve entity types read by [`Ctx::curve`] (besides the B-spline family).
pub(crate) const CURVE_TYPES: &[&str] = &[
    "LINE",
    "CIRCLE",
    "ELLIPSE",
    "PARABOLA",
    "HYPERBOLA",
    "POLYLINE",
    "TRIMMED_CURVE",
    "COMPOSITE_CURVE",
    "BOUNDARY_CURVE",
    "OUTER_BOUNDARY_CURVE",
    "COMPOSITE_CURVE_ON_SURFACE",
    "SURFACE_CURVE",
    "SEAM_CURVE",
    "INTERSECTION_CURVE",
    "BOUNDED_SURFACE_CURVE",
    "PCURVE",
    "OFFSET_CURVE_3D",
];

/// The B-spline surface family (simple types, or parts of a complex instance).
pub(crate) const BSPLINE_SURFACE_TYPES: &[&str] =
    &["B_SPLINE_SURFACE_WITH_KNOTS", "BEZIER_SURFACE", "QUASI_UNIFORM_SURFACE", "UNIFORM_SURFACE", "B_SPLINE_SURFACE"];

/// Surface entity types read by [`Ctx::surface`] (besides the B-spline family).
pub(crate) const SURFACE_TYPES: &[&str] = &[
    "PLANE",
    "CYLINDRICAL_SURFACE",
    "CONICAL_SURFACE",
    "SPHERICAL_SURFACE",
    "TOROIDAL_SURFACE",
    "DEGENERATE_TOROIDAL_SURFACE",
    "SURFACE_OF_REVOLUTION",
    "SURFACE_OF_LINEAR_EXTRUSION",
    "OFFSET_SURFACE",
    "RECTANGULAR_TRIMMED_SURFACE",
    "CURVE_BOUNDED_SURFACE",
];
use crate::arena::{Args, Entity, Param};
use nurbs::{
    BSplineCurve, BSplineSurface, CompositeSegment, Curve, CurveId, Frame, Pcurve, Point3, Surface, SurfaceCurve,
    SurfaceId, Transform, Vec3,
};

/// Coordinates of a point list entry: 2 or 3 numbers.
fn coords(list: Args<'_, '_>) -> MapResult<Vec3> {
    let mut c = [0.0; 3];
    let n = list.len();
    if !(1..=3).contains(&n) {
        return Err(format!("{n} coordinates"));
    }
    for (i, p) in list.iter().enumerate() {
        c[i] = real(Some(p), "coordinate")?;
    }
    Ok(Vec3::new(c[0], c[1], c[2]))
}

impl<'r, 'a> Ctx<'r, 'a> {
    /// A `CARTESIAN_POINT`, scaled to model units.
    pub fn point(&mut self, e: Entity<'r, 'a>) -> MapResult<Point3> {
        if !e.is("CARTESIAN_POINT") {
            return Err(format!("{} is a {}, not a CARTESIAN_POINT", e.id(), e.type_name()));
        }
        let list = e.args().get(1).and_then(|p| p.list()).ok_or("point without coordinates")?;
        Ok(coords(list)? * self.scale)
    }

    pub fn point_param(&mut self, p: Option<Param<'r, 'a>>, what: &str) -> MapResult<Point3> {
        let e = deref(p, what)?;
        self.point(e)
    }

    /// A `DIRECTION` (not normalised; not scaled).
    pub fn direction(&mut self, p: Option<Param<'r, 'a>>, what: &str) -> MapResult<Vec3> {
        let e = deref(p, what)?;
        if !e.is("DIRECTION") {
            return Err(format!("{what} {} is a {}, not a DIRECTION", e.id(), e.type_name()));
        }
        let list = e.args().get(1).and_then(|p| p.list()).ok_or("direction without ratios")?;
        let d = coords(list)?;
        if d.length() == 0.0 {
            return Err(format!("{what} {} is a zero vector", e.id()));
        }
        Ok(d)
    }

    fn optional_direction(&mut self, p: Option<Param<'r, 'a>>, what: &str) -> MapResult<Option<Vec3>> {
        match p {
            Some(p) if p.is_null() => Ok(None),
            None => Ok(None),
            Some(p) => self.direction(Some(p), what).map(Some),
        }
    }

    /// A `VECTOR`: direction times magnitude (scaled).
    pub fn vector(&mut self, p: Option<Param<'r, 'a>>, what: &str) -> MapResult<Vec3> {
        let e = deref(p, what)?;
        if e.is("DIRECTION") {
            return self.direction(p, what);
        }
        if !e.is("VECTOR") {
            return Err(format!("{what} {} is a {}, not a VECTOR", e.id(), e.type_name()));
        }
        let a = e.args();
        let d = self.direction(a.get(1), "vector orientation")?;
        let m = real(a.get(2), "vector magnitude")?;
        let d = d.try_normalize().ok_or("zero direction")?;
        Ok(d * (m * self.scale))
    }

    /// An `AXIS2_PLACEMENT_3D` or `AXIS2_PLACEMENT_2D`.
    pub fn placement(&mut self, p: Option<Param<'r, 'a>>, what: &str) -> MapResult<Frame> {
        let e = deref(p, what)?;
        let a = e.args();
        let origin = self.point_param(a.get(1), "placement location")?;
        if !nurbs::BBox::is_sane(origin) {
            // A damaged file's: placing a part there took the whole scene out of f32.
            return Err(format!(
                "{what} {} lies at {origin:?}, past {:e} model units",
                e.id(),
                nurbs::BBox::MAX_COORDINATE
            ));
        }
        let frame = if e.is("AXIS2_PLACEMENT_3D") {
            let axis = self.optional_direction(a.get(2), "placement axis")?;
            let rf = self.optional_direction(a.get(3), "placement ref_direction")?;
            Frame::from_axis_ref(origin, axis, rf)
        } else if e.is("AXIS2_PLACEMENT_2D") {
            let rf = self.optional_direction(a.get(2), "placement ref_direction")?;
            Frame::from_axis_ref(origin, None, rf)
        } else if e.is("AXIS1_PLACEMENT") {
            let axis = self.optional_direction(a.get(2), "placement axis")?;
            Frame::from_axis_ref(origin, axis, None)
        } else {
            return Err(format!("{what} {} is a {}, not an axis placement", e.id(), e.type_name()));
        };
        frame.ok_or_else(|| format!("{what} {} has a zero or parallel axis", e.id()))
    }

    /// A placement or transformation operator as a transform (for `MAPPED_ITEM` and
    /// `ITEM_DEFINED_TRANSFORMATION`).
    pub fn transform_of(&mut self, p: Option<Param<'r, 'a>>, what: &str) -> MapResult<Transform> {
        let e = deref(p, what)?;
        if e.is("CARTESIAN_TRANSFORMATION_OPERATOR_3D") || e.is("CARTESIAN_TRANSFORMATION_OPERATOR") {
            let a = e
                .part("CARTESIAN_TRANSFORMATION_OPERATOR_3D")
                .or_else(|| e.part("CARTESIAN_TRANSFORMATION_OPERATOR"))
                .unwrap_or_else(|| e.args());
            // (name, description, axis1, axis2, local_origin, scale[, axis3]); some writers
            // omit the description.
            let off =
                if a.len() >= 7 || (a.len() == 6 && !e.is("CARTESIAN_TRANSFORMATION_OPERATOR_3D")) { 2 } else { 1 };
            let axis1 = self.optional_direction(a.get(off), "axis1")?;
            let _axis2 = self.optional_direction(a.get(off + 1), "axis2")?;
            let origin = self.point_param(a.get(off + 2), "local_origin")?;
            let scale = a.get(off + 3).and_then(|p| p.real()).unwrap_or(1.0);
            if !nurbs::BBox::is_sane(origin) || !scale.is_finite() || scale.abs() > nurbs::BBox::MAX_COORDINATE {
                return Err(format!(
                    "{what} {} moves by {origin:?} and scales by {scale}: past {:e} model units",
                    e.id(),
                    nurbs::BBox::MAX_COORDINATE
                ));
            }
            let axis3 = self.optional_direction(a.get(off + 4), "axis3")?;
            let f = Frame::from_axis_ref(origin, axis3, axis1).ok_or("degenerate transformation axes")?;
            let mut t = f.to_transform();
            for row in &mut t.m {
                for v in row.iter_mut().take(3) {
                    *v *= scale;
                }
            }
            return Ok(t);
        }
        Ok(self.placement(p, what)?.to_transform())
    }

    /// A curve, memoized.
    pub fn curve(&mut self, p: Option<Param<'r, 'a>>, what: &str) -> MapResult<CurveId> {
        let e = deref(p, what)?;
        self.curve_entity(e)
    }

    pub fn curve_entity(&mut self, e: Entity<'r, 'a>) -> MapResult<CurveId> {
        match self.memoized(e, |cx, e| {
            let c = cx.read_curve(e)?;
            cx.model.geometry.curves.push(c);
            cx.model.geometry.curve_entities.push(e.id());
            Ok(Memo::Curve(cx.model.geometry.curves.len() as u32 - 1))
        })? {
            Memo::Curve(i) => Ok(CurveId(i)),
            m => Err(format!("{} is not a curve ({m:?})", e.id())),
        }
    }

    fn read_curve(&mut self, e: Entity<'r, 'a>) -> MapResult<Curve> {
        if BSPLINE_CURVE_TYPES.iter().any(|t| e.is(t)) {
            return self.bspline_curve(e).map(Curve::BSpline);
        }
        let (t, a) = principal(&e, CURVE_TYPES).ok_or("complex curve of no supported type")?;
        Ok(match t {
            "LINE" => {
                let origin = self.point_param(a.get(1), "line point")?;
                let dir = self.vector(a.get(2), "line direction")?;
                Curve::Line { origin, dir }
            }
            "CIRCLE" => {
                let frame = self.placement(a.get(1), "circle position")?;
                let radius = real(a.get(2), "radius")? * self.scale;
                Curve::Circle { frame, radius }
            }
            "ELLIPSE" => {
                let frame = self.placement(a.get(1), "ellipse position")?;
                let semi_axis_1 = real(a.get(2), "semi_axis_1")? * self.scale;
                let semi_axis_2 = real(a.get(3), "semi_axis_2")? * self.scale;
                Curve::Ellipse { frame, semi_axis_1, semi_axis_2 }
            }
            "PARABOLA" => {
                let frame = self.placement(a.get(1), "parabola position")?;
                Curve::Parabola { frame, focal_dist: real(a.get(2), "focal_dist")? * self.scale }
            }
            "HYPERBOLA" => {
                let frame = self.placement(a.get(1), "hyperbola position")?;
                Curve::Hyperbola {
                    frame,
                    semi_axis: real(a.get(2), "semi_axis")? * self.scale,
                    semi_imag_axis: real(a.get(3), "semi_imag_axis")? * self.scale,
                }
            }
            "POLYLINE" => {
                let list = a.get(1).and_then(|p| p.list()).ok_or("polyline without points")?;
                let mut pts = Vec::with_capacity(list.len());
                for p in list.iter() {
                    pts.push(self.point_param(Some(p), "polyline point")?);
                }
                if pts.len() < 2 {
                    return Err("polyline with fewer than 2 points".into());
                }
                Curve::Polyline(pts)
            }
            "TRIMMED_CURVE" => self.trimmed_curve(a)?,
            "COMPOSITE_CURVE" | "BOUNDARY_CURVE" | "OUTER_BOUNDARY_CURVE" | "COMPOSITE_CURVE_ON_SURFACE" => {
                let list = a.get(1).and_then(|p| p.list()).ok_or("composite curve without segments")?;
                let mut segs = Vec::with_capacity(list.len());
                for p in list.iter() {
                    let s = deref(Some(p), "composite segment")?;
                    let sa = s.args();
                    // COMPOSITE_CURVE_SEGMENT(transition, same_sense, parent_curve)
                    let same_sense = sa.get(1).and_then(|p| p.logical()).unwrap_or(true);
                    let curve = self.curve(sa.get(2), "segment curve")?;
                    segs.push(CompositeSegment { curve, same_sense });
                }
                Curve::Composite(segs)
            }
            "SURFACE_CURVE" | "SEAM_CURVE" | "INTERSECTION_CURVE" | "BOUNDED_SURFACE_CURVE" => {
                let curve_3d = self.curve(a.get(1), "curve_3d")?;
                let mut pcurves = Vec::new();
                if let Some(list) = a.get(2).and_then(|p| p.list()) {
                    for p in list.iter() {
                        match self.pcurve(Some(p)) {
                            Ok(Some(pc)) => pcurves.push(pc),
                            Ok(None) => {}
                            Err(m) => self.warn(e, format!("pcurve skipped: {m}")),
                        }
                    }
                }
                Curve::Surface(SurfaceCurve { curve_3d, pcurves, is_seam: t == "SEAM_CURVE" })
            }
            "PCURVE" => {
                // A pcurve used directly as an edge geometry: use its 2D curve mapped through
                // the surface is beyond the reader; keep the parameter-space curve reference.
                return Err("a PCURVE used as a 3D curve is not supported".into());
            }
            "OFFSET_CURVE_3D" => {
                let basis = self.curve(a.get(1), "offset basis")?;
                let distance = real(a.get(2), "offset distance")? * self.scale;
                let ref_dir = self.direction(a.get(4), "offset ref_direction")?;
                Curve::Offset { basis, distance, ref_dir }
            }
            _ => return Err(format!("unsupported curve type {t}")),
        })
    }

    /// A `PCURVE` in a surface-curve's associated geometry; `Ok(None)` for a plain surface.
    fn pcurve(&mut self, p: Option<Param<'r, 'a>>) -> MapResult<Option<Pcurve>> {
        let e = deref(p, "associated geometry")?;
        if !e.is("PCURVE") {
            return Ok(None);
        }
        let a = e.args();
        let surface = self.surface(a.get(1), "pcurve surface")?;
        let dr = deref(a.get(2), "pcurve definitional representation")?;
        let items = dr.args().get(1).and_then(|p| p.list()).ok_or("definitional representation without items")?;
        let first = items.get(0).ok_or("definitional representation without items")?;
        // 2D parameter-space geometry is never length-scaled.
        let saved = self.scale;
        self.scale = 1.0;
        let c = self.curve(Some(first), "pcurve 2D curve");
        self.scale = saved;
        Ok(Some(Pcurve { surface, curve: c? }))
    }

    fn trimmed_curve(&mut self, a: Attrs<'r, 'a>) -> MapResult<Curve> {
        let basis_e = deref(a.get(1), "trimmed basis")?;
        let basis = self.curve_entity(basis_e)?;
        let sense = a.get(4).and_then(|p| p.logical()).unwrap_or(true);
        let prefer_cartesian =
            a.get(5).and_then(|p| p.enumeration()).is_some_and(|m| m.eq_ignore_ascii_case("CARTESIAN"));
        let conic = matches!(self.model.geometry.curves[basis.index()], Curve::Circle { .. } | Curve::Ellipse { .. });
        let mut trims = [0.0; 2];
        for (k, slot) in trims.iter_mut().enumerate() {
            let list = a.get(2 + k).and_then(|p| p.list()).ok_or("trim select is not a list")?;
            let mut param = None;
            let mut point = None;
            for p in list.iter() {
                if let Some(v) = p.real() {
                    param = Some(if conic { v * self.angle } else { v });
                } else if p.reference().is_some() {
                    point = Some(self.point_param(Some(p), "trim point")?);
                }
            }
            *slot = match (param, point) {
                (Some(t), Some(pt)) if prefer_cartesian => self.parameter_of(basis, pt).unwrap_or(t),
                (Some(t), _) => t,
                (None, Some(pt)) => self.parameter_of(basis, pt).ok_or("trim point cannot be located on its curve")?,
                (None, None) => return Err("trim select has neither parameter nor point".into()),
            };
        }
        Ok(Curve::Trimmed { basis, t1: trims[0], t2: trims[1], sense })
    }

    /// Parameter of a point on an elementary or B-spline curve (for cartesian trims).
    fn parameter_of(&self, c: CurveId, p: Point3) -> Option<f64> {
        match &self.model.geometry.curves[c.index()] {
            Curve::Line { origin, dir } => Some((p - *origin).dot(*dir) / dir.dot(*dir)),
            Curve::Circle { frame, radius } => conic_angle(frame, *radius, *radius, p),
            Curve::Ellipse { frame, semi_axis_1, semi_axis_2 } => conic_angle(frame, *semi_axis_1, *semi_axis_2, p),
            Curve::BSpline(b) => {
                // Coarse sampling then bisection-free refinement by golden search on the span.
                let (t0, t1) = b.domain();
                let n = 64 * b.control_points.len().max(2);
                let mut best = (f64::INFINITY, t0);
                for i in 0..=n {
                    let t = t0 + (t1 - t0) * i as f64 / n as f64;
                    let d = (b.point(t) - p).length();
                    if d < best.0 {
                        best = (d, t);
                    }
                }
                let h = (t1 - t0) / n as f64;
                let (mut lo, mut hi) = ((best.1 - h).max(t0), (best.1 + h).min(t1));
                for _ in 0..60 {
                    let m1 = lo + (hi - lo) / 3.0;
                    let m2 = hi - (hi - lo) / 3.0;
                    if (b.point(m1) - p).length() < (b.point(m2) - p).length() {
                        hi = m2;
                    } else {
                        lo = m1;
                    }
                }
                Some(0.5 * (lo + hi))
            }
            Curve::Polyline(pts) => {
                let mut best = (f64::INFINITY, 0.0);
                for (i, w) in pts.windows(2).enumerate() {
                    let d = w[1] - w[0];
                    let s = ((p - w[0]).dot(d) / d.dot(d).max(f64::MIN_POSITIVE)).clamp(0.0, 1.0);
                    let dist = (w[0] + d * s - p).length();
                    if dist < best.0 {
                        best = (dist, i as f64 + s);
                    }
                }
                Some(best.1)
            }
            _ => None,
        }
    }

    fn bspline_curve(&mut self, e: Entity<'r, 'a>) -> MapResult<BSplineCurve> {
        // The B_SPLINE_CURVE attributes: (name,) degree, control_points, form, closed, self_intersect.
        let (base, off) = match e.part("B_SPLINE_CURVE") {
            Some(a) if e.is_complex() => (a, 0),
            _ => (e.args(), 1),
        };
        let degree = base.get(off).and_then(|p| p.int()).filter(|d| (1..=64).contains(d)).ok_or("bad degree")? as u32;
        let list = base.get(off + 1).and_then(|p| p.list()).ok_or("no control points")?;
        let mut control_points = Vec::with_capacity(list.len());
        for p in list.iter() {
            control_points.push(self.point_param(Some(p), "control point")?);
        }
        let closed = base.get(off + 3).and_then(|p| p.logical());
        let n = control_points.len();
        let p = degree as usize;
        let knots = if let Some(k) = e.part("B_SPLINE_CURVE_WITH_KNOTS") {
            // Simple: (name, degree, pts, form, closed, self, mults, knots, spec); complex part: (mults, knots, spec).
            let ko = if e.is_complex() { 0 } else { 6 };
            expand_knots(k.get(ko), k.get(ko + 1))?
        } else if e.is("BEZIER_CURVE") {
            bezier_knots(n, p)
        } else if e.is("QUASI_UNIFORM_CURVE") {
            quasi_uniform_knots(n, p)
        } else if e.is("UNIFORM_CURVE") {
            (0..n + p + 1).map(|i| i as f64 - p as f64).collect()
        } else {
            return Err("B-spline curve without a knot definition".into());
        };
        let weights = match e.part("RATIONAL_B_SPLINE_CURVE") {
            Some(r) => {
                let wl = r.get(0).and_then(|p| p.list()).ok_or("no weights")?;
                Some(wl.iter().map(|p| real(Some(p), "weight")).collect::<MapResult<Vec<_>>>()?)
            }
            None => None,
        };
        let c = BSplineCurve { degree, control_points, weights, knots, closed };
        c.validate()?;
        Ok(c)
    }

    /// A surface, memoized.
    pub fn surface(&mut self, p: Option<Param<'r, 'a>>, what: &str) -> MapResult<SurfaceId> {
        let e = deref(p, what)?;
        self.surface_entity(e)
    }

    pub fn surface_entity(&mut self, e: Entity<'r, 'a>) -> MapResult<SurfaceId> {
        match self.memoized(e, |cx, e| {
            let s = cx.read_surface(e)?;
            cx.model.geometry.surfaces.push(s);
            cx.model.geometry.surface_entities.push(e.id());
            Ok(Memo::Surface(cx.model.geometry.surfaces.len() as u32 - 1))
        })? {
            Memo::Surface(i) => Ok(SurfaceId(i)),
            m => Err(format!("{} is not a surface ({m:?})", e.id())),
        }
    }

    fn read_surface(&mut self, e: Entity<'r, 'a>) -> MapResult<Surface> {
        if BSPLINE_SURFACE_TYPES.iter().any(|t| e.is(t)) {
            return self.bspline_surface(e).map(Surface::BSpline);
        }
        let (t, a) = principal(&e, SURFACE_TYPES).ok_or("complex surface of no supported type")?;
        let s = self.scale;
        Ok(match t {
            "PLANE" => Surface::Plane { frame: self.placement(a.get(1), "plane position")? },
            "CYLINDRICAL_SURFACE" => Surface::Cylinder {
                frame: self.placement(a.get(1), "cylinder position")?,
                radius: positive(real(a.get(2), "radius")? * s, "radius")?,
            },
            "CONICAL_SURFACE" => Surface::Cone {
                frame: self.placement(a.get(1), "cone position")?,
                radius: real(a.get(2), "radius")? * s,
                semi_angle: real(a.get(3), "semi_angle")? * self.angle,
            },
            "SPHERICAL_SURFACE" => Surface::Sphere {
                frame: self.placement(a.get(1), "sphere position")?,
                radius: positive(real(a.get(2), "radius")? * s, "radius")?,
            },
            "TOROIDAL_SURFACE" => Surface::Torus {
                frame: self.placement(a.get(1), "torus position")?,
                major_radius: real(a.get(2), "major_radius")? * s,
                minor_radius: positive(real(a.get(3), "minor_radius")? * s, "minor_radius")?,
                select_outer: None,
            },
            "DEGENERATE_TOROIDAL_SURFACE" => Surface::Torus {
                frame: self.placement(a.get(1), "torus position")?,
                major_radius: real(a.get(2), "major_radius")? * s,
                minor_radius: positive(real(a.get(3), "minor_radius")? * s, "minor_radius")?,
                select_outer: Some(a.get(4).and_then(|p| p.logical()).unwrap_or(true)),
            },
            "SURFACE_OF_REVOLUTION" => {
                let profile = self.curve(a.get(1), "swept curve")?;
                let axis = self.placement(a.get(2), "revolution axis")?;
                Surface::Revolution { profile, axis_origin: axis.origin, axis_dir: axis.z }
            }
            "SURFACE_OF_LINEAR_EXTRUSION" => {
                let profile = self.curve(a.get(1), "swept curve")?;
                let dir = self.vector(a.get(2), "extrusion axis")?;
                Surface::Extrusion { profile, dir }
            }
            "OFFSET_SURFACE" => Surface::Offset {
                basis: self.surface(a.get(1), "offset basis")?,
                distance: real(a.get(2), "offset distance")? * s,
            },
            "RECTANGULAR_TRIMMED_SURFACE" => {
                let basis = self.surface(a.get(1), "trimmed basis")?;
                // Angle-valued parameters are in the file's angle unit, lengths in its length unit.
                let (ua, va) = match &self.model.geometry.surfaces[basis.index()] {
                    Surface::Plane { .. } => (s, s),
                    Surface::Cylinder { .. } | Surface::Cone { .. } => (self.angle, s),
                    Surface::Sphere { .. } | Surface::Torus { .. } => (self.angle, self.angle),
                    Surface::Revolution { .. } => (self.angle, 1.0),
                    Surface::Extrusion { .. } => (1.0, s),
                    _ => (1.0, 1.0),
                };
                Surface::RectangularTrimmed {
                    basis,
                    u1: real(a.get(2), "u1")? * ua,
                    u2: real(a.get(3), "u2")? * ua,
                    v1: real(a.get(4), "v1")? * va,
                    v2: real(a.get(5), "v2")? * va,
                    usense: a.get(6).and_then(|p| p.logical()).unwrap_or(true),
                    vsense: a.get(7).and_then(|p| p.logical()).unwrap_or(true),
                }
            }
            "CURVE_BOUNDED_SURFACE" => {
                let basis = self.surface(a.get(1), "bounded basis")?;
                let list = a.get(2).and_then(|p| p.list()).ok_or("no boundaries")?;
                let mut boundaries = Vec::new();
                for p in list.iter() {
                    boundaries.push(self.curve(Some(p), "boundary")?);
                }
                let implicit_outer = a.get(3).and_then(|p| p.logical()).unwrap_or(false);
                Surface::CurveBounded { basis, boundaries, implicit_outer }
            }
            _ => return Err(format!("unsupported surface type {t}")),
        })
    }

    fn bspline_surface(&mut self, e: Entity<'r, 'a>) -> MapResult<BSplineSurface> {
        // B_SPLINE_SURFACE: (name,) u_degree, v_degree, control_points, form, u_closed, v_closed, self_intersect.
        let (base, off) = match e.part("B_SPLINE_SURFACE") {
            Some(a) if e.is_complex() => (a, 0),
            _ => (e.args(), 1),
        };
        let deg = |k: usize| base.get(off + k).and_then(|p| p.int()).filter(|d| (1..=64).contains(d));
        let degree_u = deg(0).ok_or("bad u degree")? as u32;
        let degree_v = deg(1).ok_or("bad v degree")? as u32;
        let rows = base.get(off + 2).and_then(|p| p.list()).ok_or("no control points")?;
        let num_u = rows.len();
        let mut num_v = 0;
        let mut control_points = Vec::new();
        for row in rows.iter() {
            let row = row.list().ok_or("control point row is not a list")?;
            if num_v == 0 {
                num_v = row.len();
                control_points.reserve(num_u * num_v);
            } else if row.len() != num_v {
                return Err("control net rows differ in length".into());
            }
            for p in row.iter() {
                control_points.push(self.point_param(Some(p), "control point")?);
            }
        }
        let u_closed = base.get(off + 4).and_then(|p| p.logical());
        let v_closed = base.get(off + 5).and_then(|p| p.logical());
        let (pu, pv) = (degree_u as usize, degree_v as usize);
        let (knots_u, knots_v) = if let Some(k) = e.part("B_SPLINE_SURFACE_WITH_KNOTS") {
            // Simple: (name, du, dv, pts, form, uc, vc, self, umult, vmult, uknots, vknots, spec).
            let ko = if e.is_complex() { 0 } else { 8 };
            (expand_knots(k.get(ko), k.get(ko + 2))?, expand_knots(k.get(ko + 1), k.get(ko + 3))?)
        } else if e.is("BEZIER_SURFACE") {
            (bezier_knots(num_u, pu), bezier_knots(num_v, pv))
        } else if e.is("QUASI_UNIFORM_SURFACE") {
            (quasi_uniform_knots(num_u, pu), quasi_uniform_knots(num_v, pv))
        } else if e.is("UNIFORM_SURFACE") {
            let uni = |n: usize, p: usize| (0..n + p + 1).map(|i| i as f64 - p as f64).collect::<Vec<_>>();
            (uni(num_u, pu), uni(num_v, pv))
        } else {
            return Err("B-spline surface without a knot definition".into());
        };
        let weights = match e.part("RATIONAL_B_SPLINE_SURFACE") {
            Some(r) => {
                let wr = r.get(0).and_then(|p| p.list()).ok_or("no weights")?;
                let mut w = Vec::with_capacity(num_u * num_v);
                for row in wr.iter() {
                    for p in row.list().ok_or("weight row is not a list")?.iter() {
                        w.push(real(Some(p), "weight")?);
                    }
                }
                Some(w)
            }
            None => None,
        };
        let s = BSplineSurface {
            degree_u,
            degree_v,
            num_u: num_u as u32,
            num_v: num_v as u32,
            control_points,
            weights,
            knots_u,
            knots_v,
            u_closed,
            v_closed,
        };
        s.validate()?;
        Ok(s)
    }
}

fn positive(v: f64, what: &str) -> MapResult<f64> {
    if v > 0.0 {
        Ok(v)
    } else {
        Err(format!("{what} {v} is not positive"))
    }
}

fn conic_angle(frame: &Frame, a: f64, b: f64, p: Point3) -> Option<f64> {
    let d = p - frame.origin;
    let t = (d.dot(frame.y) / b).atan2(d.dot(frame.x) / a);
    t.is_finite().then_some(if t < 0.0 { t + std::f64::consts::TAU } else { t })
}

/// Expands `(multiplicities, knots)` into a full knot vector.
fn expand_knots(mults: Option<Param<'_, '_>>, knots: Option<Param<'_, '_>>) -> MapResult<Vec<f64>> {
    let m = mults.and_then(|p| p.list()).ok_or("knot multiplicities missing")?;
    let k = knots.and_then(|p| p.list()).ok_or("knots missing")?;
    if m.len() != k.len() {
        return Err(format!("{} multiplicities for {} knots", m.len(), k.len()));
    }
    let mut out = Vec::new();
    for (mp, kp) in m.iter().zip(k.iter()) {
        let mult = mp.int().filter(|&v| (1..=1024).contains(&v)).ok_or("bad knot multiplicity")?;
        let knot = real(Some(kp), "knot")?;
        out.extend(std::iter::repeat_n(knot, mult as usize));
        if out.len() > 1 << 22 {
            return Err("knot vector too long".into());
        }
    }
    Ok(out)
}

fn bezier_knots(n: usize, p: usize) -> Vec<f64> {
    // n = p + 1 for a single segment; extra points make a piecewise Bezier with p-fold knots.
    let segs = (n.saturating_sub(1) / p.max(1)).max(1);
    let mut k = vec![0.0; p + 1];
    for s in 1..segs {
        k.extend(std::iter::repeat_n(s as f64, p));
    }
    k.extend(std::iter::repeat_n(segs as f64, p + 1));
    k.resize(n + p + 1, segs as f64);
    k
}

fn quasi_uniform_knots(n: usize, p: usize) -> Vec<f64> {
    let spans = n.saturating_sub(p).max(1);
    let mut k = vec![0.0; p + 1];
    for i in 1..spans {
        k.push(i as f64);
    }
    k.extend(std::iter::repeat_n(spans as f64, p + 1));
    k
}
