//! Point inversion: the parameter of the closest point of a curve or surface to a 3D point.
//!
//! Elementary surfaces (plane, cylinder, cone, sphere, torus) are inverted in closed form.
//! Everything else starts from the hint and the best points of a coarse grid over the domain
//! (several starts, so a B-spline with several local minima still finds the global one) and
//! refines by Newton's method on the gradient of the squared distance, clamped to the domain.
//! On periodic parameters the answer is the representative nearest the hint.

use crate::eval_error::EvalError;
use crate::ids::{CurveId, SurfaceId};
use crate::math::Vec3;
use crate::surface::Surface;
use crate::Geometry;

/// Options of [`Geometry::invert_surface`] and [`Geometry::invert_curve`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InversionOptions {
    /// Convergence: Newton stops when a step moves the surface point less than this, in model
    /// units. Default `1e-12`.
    pub tolerance: f64,
    /// Newton iterations per start. Default 40.
    pub max_iterations: u32,
    /// Grid samples per direction for the coarse search (per knot span for B-splines, at least
    /// this over the whole domain otherwise). Default 8.
    pub grid: u32,
    /// With a hint: when Newton from the hint converges to a point at most this far from the
    /// query (model units), it is taken without the grid search. A point that lies on the
    /// surface cannot be beaten, so a caller inverting points it knows are on the surface (a
    /// mesher mapping boundary points) sets a small fraction of its tolerance; one that knows
    /// about how far its points lie off the surface (a curve of the file beside its surface)
    /// can set about that, at the risk of a local foot that a search would have beaten
    /// ([`SurfaceInversion::searched`] tells which ran). Default 0: always search.
    pub accept: f64,
}

impl Default for InversionOptions {
    fn default() -> Self {
        InversionOptions { tolerance: 1e-12, max_iterations: 40, grid: 8, accept: 0.0 }
    }
}

impl InversionOptions {
    /// Sets [`InversionOptions::accept`].
    pub fn with_accept(mut self, accept: f64) -> Self {
        self.accept = accept;
        self
    }
    /// Sets [`InversionOptions::tolerance`].
    pub fn with_tolerance(mut self, tolerance: f64) -> Self {
        self.tolerance = tolerance;
        self
    }
}

/// The result of a surface inversion.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfaceInversion {
    /// Parameter u of the closest point found.
    pub u: f64,
    /// Parameter v.
    pub v: f64,
    /// The surface point there.
    pub point: Vec3,
    /// Its distance to the query point.
    pub distance: f64,
    /// Newton iterations used by the winning start (0 for closed forms).
    pub iterations: u32,
    /// False when Newton hit the iteration limit without meeting the tolerance.
    pub converged: bool,
    /// True when the global search over the domain's grid ran: not a closed form, and Newton
    /// from the hint was not accepted ([`InversionOptions::accept`]).
    pub searched: bool,
}

/// The result of a curve inversion.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CurveInversion {
    /// Parameter of the closest point found.
    pub t: f64,
    /// The curve point there.
    pub point: Vec3,
    /// Its distance to the query point.
    pub distance: f64,
    /// Newton iterations used.
    pub iterations: u32,
    /// False when Newton hit the iteration limit.
    pub converged: bool,
}

/// Grid points, best first, from which Newton is started on a surface (besides the hint).
const SURFACE_STARTS: usize = 8;

/// Half-width of the parameter window searched on unbounded curves other than lines.
const UNBOUNDED_WINDOW: f64 = 8.0;

/// Moves `x` by whole periods to lie nearest `near`.
fn nearest_period(x: f64, period: f64, near: f64) -> f64 {
    x + ((near - x) / period).round() * period
}

impl Geometry {
    /// The closest point of surface `s` to `p`, starting from `hint` if given.
    pub fn invert_surface(
        &self,
        s: SurfaceId,
        p: Vec3,
        hint: Option<(f64, f64)>,
        opts: &InversionOptions,
    ) -> Result<SurfaceInversion, EvalError> {
        if !p.is_finite() {
            return Err(EvalError::NotFinite);
        }
        let dom = self.surface_domain(s)?;
        let base = self.elementary_base(s)?;
        let closed = match base {
            Some(b) => self.closed_form(b, p),
            None => None,
        };
        let (mut u, mut v, iterations, converged, searched) = match closed {
            Some((u, v)) => (u, v, 0, true, false),
            None => self.newton_multistart(s, p, hint, &dom, opts)?,
        };
        // Periodic parameters: the representative nearest the hint, else inside the domain.
        if let Some(per) = dom.u_period {
            let near = hint.map_or(dom.u.0 + 0.5 * per, |h| h.0);
            u = nearest_period(u, per, near);
        }
        if let Some(per) = dom.v_period {
            let near = hint.map_or(dom.v.0 + 0.5 * per, |h| h.1);
            v = nearest_period(v, per, near);
        }
        if closed.is_some() && dom.u_period.is_none() && dom.u.0.is_finite() {
            // Rectangular trims of elementary surfaces: clamp into the trimmed box.
            u = u.clamp(dom.u.0, dom.u.1);
        }
        if closed.is_some() && dom.v_period.is_none() && dom.v.0.is_finite() {
            v = v.clamp(dom.v.0, dom.v.1);
        }
        let sp = self.surface_point(s, u, v)?;
        Ok(SurfaceInversion {
            u,
            v,
            point: sp.point,
            distance: (sp.point - p).length(),
            iterations,
            converged,
            searched,
        })
    }

    /// The foot of `p` on surface `s` that Newton reaches from `hint`: the closed form on
    /// elementary surfaces, else Newton alone, without [`Geometry::invert_surface`]'s global
    /// search. A local foot's distance is at least the distance from `p` to the surface, so it
    /// bounds that from above. `None` when Newton does not converge.
    pub fn surface_foot_near(
        &self,
        s: SurfaceId,
        p: Vec3,
        hint: (f64, f64),
        opts: &InversionOptions,
    ) -> Result<Option<SurfaceInversion>, EvalError> {
        if self.elementary_base(s)?.is_some() {
            return self.invert_surface(s, p, Some(hint), opts).map(Some);
        }
        if !p.is_finite() {
            return Err(EvalError::NotFinite);
        }
        let dom = self.surface_domain(s)?;
        let (u, v, iterations, converged) = self.newton_surface(s, p, hint.0, hint.1, &dom, opts)?;
        if !converged {
            return Ok(None);
        }
        let point = self.surface_position(s, u, v)?;
        Ok(Some(SurfaceInversion {
            u,
            v,
            point,
            distance: (point - p).length(),
            iterations,
            converged,
            searched: false,
        }))
    }

    /// The elementary surface under trims and bounds, if it is one.
    fn elementary_base(&self, s: SurfaceId) -> Result<Option<SurfaceId>, EvalError> {
        let b = self.basis_surface(s);
        Ok(match self.surfaces.get(b.index()).ok_or(EvalError::NoSurface(b))? {
            Surface::Plane { .. }
            | Surface::Cylinder { .. }
            | Surface::Cone { .. }
            | Surface::Sphere { .. }
            | Surface::Torus { .. } => Some(b),
            _ => None,
        })
    }

    /// Closed-form closest point on an elementary surface.
    fn closed_form(&self, s: SurfaceId, p: Vec3) -> Option<(f64, f64)> {
        let local = |f: &crate::math::Frame| {
            let d = p - f.origin;
            (d.dot(f.x), d.dot(f.y), d.dot(f.z))
        };
        match &self.surfaces[s.index()] {
            Surface::Plane { frame } => {
                let (x, y, _) = local(frame);
                Some((x, y))
            }
            Surface::Cylinder { frame, .. } => {
                let (x, y, z) = local(frame);
                Some((y.atan2(x), z))
            }
            Surface::Sphere { frame, .. } => {
                let (x, y, z) = local(frame);
                Some((y.atan2(x), z.atan2((x * x + y * y).sqrt())))
            }
            Surface::Torus { frame, major_radius: big, .. } => {
                // The tube circle in the point's half-plane, and the one in the opposite
                // half-plane (which can be nearer when R < r, or R < 0).
                let (x, y, z) = local(frame);
                let rho = (x * x + y * y).sqrt();
                let u = y.atan2(x);
                let near = (u, z.atan2(rho - big));
                let far = (u + std::f64::consts::PI, z.atan2(-rho - big));
                let dist =
                    |(u, v): (f64, f64)| self.surface_point(s, u, v).map_or(f64::INFINITY, |q| (q.point - p).length());
                Some(if dist(near) <= dist(far) { near } else { far })
            }
            Surface::Cone { frame, radius, semi_angle } => {
                let (x, y, z) = local(frame);
                let rho = (x * x + y * y).sqrt();
                let t = semi_angle.tan();
                let u = y.atan2(x);
                // In the half-plane at angle u the generatrix is (R + v t, v); project onto it,
                // and onto the opposite half-plane's (beyond the apex), keeping the closer.
                let proj = |r: f64| {
                    let v = ((r - radius) * t + z) / (1.0 + t * t);
                    let d = ((radius + v * t - r).powi(2) + (v - z).powi(2)).sqrt();
                    (v, d)
                };
                let (v1, d1) = proj(rho);
                let (v2, d2) = proj(-rho);
                Some(if d1 <= d2 { (u, v1) } else { (u + std::f64::consts::PI, v2) })
            }
            _ => None,
        }
    }

    fn newton_multistart(
        &self,
        s: SurfaceId,
        p: Vec3,
        hint: Option<(f64, f64)>,
        dom: &crate::surface_eval::SurfaceDomain,
        opts: &InversionOptions,
    ) -> Result<(f64, f64, u32, bool, bool), EvalError> {
        // Finite search box: infinite directions get a box around the hint or the origin.
        let fin = |(a, b): (f64, f64), h: f64| {
            if a.is_finite() && b.is_finite() {
                (a, b)
            } else {
                (h - 1e3, h + 1e3)
            }
        };
        if let (Some((u, v)), true) = (hint, opts.accept > 0.0) {
            let (u, v, it, ok) = self.newton_surface(s, p, u, v, dom, opts)?;
            if ok && (self.surface_point(s, u, v)?.point - p).length() <= opts.accept {
                return Ok((u, v, it, ok, false));
            }
        }
        let (hu, hv) = hint.unwrap_or((0.0, 0.0));
        let (ur, vr) = (fin(dom.u, hu), fin(dom.v, hv));
        let (gu, gv) = self.grid_size(s, opts.grid);
        let mut starts: Vec<(f64, f64, f64)> = Vec::with_capacity((gu * gv) as usize + 1);
        // The grid needs points only: `surface_position` skips a B-spline's derivatives (the
        // grid evaluations were most of the meshing's B-spline work).
        for i in 0..=gu {
            for j in 0..=gv {
                let u = ur.0 + (ur.1 - ur.0) * f64::from(i) / f64::from(gu);
                let v = vr.0 + (vr.1 - vr.0) * f64::from(j) / f64::from(gv);
                let d = (self.surface_position(s, u, v)? - p).length();
                starts.push((d, u, v));
            }
        }
        starts.sort_by(|a, b| a.0.total_cmp(&b.0));
        starts.truncate(SURFACE_STARTS);
        if let Some((u, v)) = hint {
            starts.insert(0, (0.0, u, v));
        }
        let mut best: Option<(f64, f64, f64, u32, bool)> = None;
        for &(_, u, v) in &starts {
            let (u, v, it, ok) = self.newton_surface(s, p, u, v, dom, opts)?;
            let d = (self.surface_point(s, u, v)?.point - p).length();
            if best.is_none_or(|b| d < b.0) {
                best = Some((d, u, v, it, ok));
            }
        }
        let b = best.ok_or(EvalError::Degenerate("no start point"))?;
        // Polish: a fresh Newton run from the winner (a start that was damped near a pole can
        // stop short of the minimum).
        let (u, v, it, ok) = self.newton_surface(s, p, b.1, b.2, dom, opts)?;
        let d = (self.surface_point(s, u, v)?.point - p).length();
        if d < b.0 {
            return Ok((u, v, b.3 + it, ok, true));
        }
        Ok((b.1, b.2, b.3, b.4, true))
    }

    fn grid_size(&self, s: SurfaceId, grid: u32) -> (u32, u32) {
        match &self.surfaces[s.index()] {
            Surface::BSpline(b) => {
                let spans = |k: &[f64], p: u32| {
                    k.windows(2).skip(p as usize).take(k.len() - 2 * p as usize - 1).filter(|w| w[1] > w[0]).count()
                        as u32
                };
                let su = spans(&b.knots_u, b.degree_u).max(1);
                let sv = spans(&b.knots_v, b.degree_v).max(1);
                ((grid * su).min(64), (grid * sv).min(64))
            }
            _ => (grid.max(8), grid.max(8)),
        }
    }

    fn newton_surface(
        &self,
        s: SurfaceId,
        p: Vec3,
        mut u: f64,
        mut v: f64,
        dom: &crate::surface_eval::SurfaceDomain,
        opts: &InversionOptions,
    ) -> Result<(f64, f64, u32, bool), EvalError> {
        // Periodic parameters wrap into their first period (far from it, f64 loses the digits
        // that matter); the others clamp to the domain.
        let wrap = |x: f64, (a, b): (f64, f64), period: Option<f64>| match period {
            Some(p) => a + (x - a).rem_euclid(p),
            None => x.clamp(a, b),
        };
        let clamp = |x: f64, range: (f64, f64), periodic: bool| {
            if periodic {
                wrap(x, range, Some(range.1 - range.0))
            } else {
                x.clamp(range.0, range.1)
            }
        };
        // A step never spans more than a quarter of a period or of a finite domain: at a pole
        // (|S_u| → 0) Newton's u step is unbounded.
        let limit = |step: f64, (a, b): (f64, f64), period: Option<f64>| {
            let w = period.unwrap_or(b - a);
            if w.is_finite() && w > 0.0 {
                step.clamp(-0.25 * w, 0.25 * w)
            } else {
                step
            }
        };
        // The point a step was accepted at, with its derivatives, is the next iteration's start:
        // evaluated again, it cost a second evaluation per iteration (callgrind on converting
        // `kcl_ball-bearing`, whose B-spline faces take the mesher's feet by Newton: this
        // function 4.52 → 3.10 G instructions, the conversion 25.88 → 24.46 G).
        let mut at: Option<crate::SurfacePoint> = None;
        for it in 1..=opts.max_iterations {
            let sp = match at.take() {
                Some(sp) => sp,
                None => self.surface_point(s, u, v)?,
            };
            let r = sp.point - p;
            let f = (sp.du.dot(r), sp.dv.dot(r));
            let a11 = sp.du.dot(sp.du) + sp.duu.dot(r);
            let a12 = sp.du.dot(sp.dv) + sp.duv.dot(r);
            let a22 = sp.dv.dot(sp.dv) + sp.dvv.dot(r);
            let det = a11 * a22 - a12 * a12;
            let (mut du, mut dv) = if det.abs() > 0.0 && det.is_finite() && a11 > 0.0 && a22 > 0.0 && det > 0.0 {
                ((-f.0 * a22 + f.1 * a12) / det, (f.0 * a12 - f.1 * a11) / det)
            } else {
                // Not a minimum locally: a gradient step of the size Newton's diagonal suggests.
                let gu = sp.du.dot(sp.du).max(f64::MIN_POSITIVE);
                let gv = sp.dv.dot(sp.dv).max(f64::MIN_POSITIVE);
                (-f.0 / gu, -f.1 / gv)
            };
            // On a bound with the step pointing out: hold that parameter and slide along the
            // boundary (1D Newton in the other one).
            let at_bound = |x: f64, (a, b): (f64, f64), step: f64, periodic: bool| {
                !periodic && ((x <= a && step < 0.0) || (x >= b && step > 0.0))
            };
            if at_bound(u, dom.u, du, dom.u_period.is_some()) {
                du = 0.0;
                dv = if a22 > 0.0 { -f.1 / a22 } else { -f.1 / sp.dv.dot(sp.dv).max(f64::MIN_POSITIVE) };
            }
            du = limit(du, dom.u, dom.u_period);
            dv = limit(dv, dom.v, dom.v_period);
            if at_bound(v, dom.v, dv, dom.v_period.is_some()) {
                dv = 0.0;
                du = if at_bound(u, dom.u, -f.0, dom.u_period.is_some()) {
                    0.0
                } else if a11 > 0.0 {
                    -f.0 / a11
                } else {
                    -f.0 / sp.du.dot(sp.du).max(f64::MIN_POSITIVE)
                };
            }
            // Damp steps that make things worse; a step counts towards convergence only when
            // it was taken whole (a heavily damped step is small for the wrong reason).
            let d0 = r.length();
            let mut accepted = false;
            for halvings in 0..20 {
                let nu = clamp(u + du, dom.u, dom.u_period.is_some());
                let nv = clamp(v + dv, dom.v, dom.v_period.is_some());
                let q = self.surface_point(s, nu, nv)?;
                if (q.point - p).length() <= d0 * (1.0 + 1e-15) + opts.tolerance {
                    let moved = (q.point - sp.point).length();
                    u = nu;
                    v = nv;
                    accepted = true;
                    if moved <= opts.tolerance && halvings == 0 {
                        return Ok((u, v, it, true));
                    }
                    at = Some(q);
                    break;
                }
                du *= 0.5;
                dv *= 0.5;
            }
            if !accepted {
                return Ok((u, v, it, true)); // no descent possible: a (constrained) minimum
            }
        }
        Ok((u, v, opts.max_iterations, false))
    }

    /// The closest point of curve `c` to `p`, starting from `hint` if given.
    pub fn invert_curve(
        &self,
        c: CurveId,
        p: Vec3,
        hint: Option<f64>,
        opts: &InversionOptions,
    ) -> Result<CurveInversion, EvalError> {
        if !p.is_finite() {
            return Err(EvalError::NotFinite);
        }
        if let Some(crate::curve::Curve::Line { origin, dir }) = self.curves.get(c.index()) {
            let t = (p - *origin).dot(*dir) / dir.dot(*dir).max(f64::MIN_POSITIVE);
            let point = *origin + *dir * t;
            return Ok(CurveInversion { t, point, distance: (point - p).length(), iterations: 0, converged: true });
        }
        let dom = self.curve_domain(c)?;
        let (a, b) = if dom.start.is_finite() && dom.end.is_finite() {
            (dom.start, dom.end)
        } else {
            // Open conics: a window around the foot of the perpendicular from the tangent at the
            // hint (parameters grow exponentially or quadratically, so the window stays modest).
            let t0 = hint.unwrap_or(0.0);
            let cp = self.curve_point(c, t0)?;
            let t = t0 + (p - cp.point).dot(cp.d1) / cp.d1.dot(cp.d1).max(f64::MIN_POSITIVE);
            let t = if t.is_finite() { t } else { t0 };
            (t - UNBOUNDED_WINDOW, t + UNBOUNDED_WINDOW)
        };
        let n = (opts.grid * 8).max(16);
        let mut starts: Vec<(f64, f64)> = Vec::new();
        for i in 0..=n {
            let t = a + (b - a) * f64::from(i) / f64::from(n);
            if let Ok(cp) = self.curve_point(c, t) {
                if cp.point.is_finite() {
                    starts.push(((cp.point - p).length(), t));
                }
            }
        }
        starts.sort_by(|x, y| x.0.total_cmp(&y.0));
        starts.truncate(3);
        if let Some(h) = hint {
            starts.insert(0, (0.0, h));
        }
        let mut best: Option<CurveInversion> = None;
        for &(_, t0) in &starts {
            let mut t = t0;
            let mut iterations = opts.max_iterations;
            let mut converged = false;
            for it in 1..=opts.max_iterations {
                let cp = self.curve_point(c, t)?;
                let r = cp.point - p;
                let f = cp.d1.dot(r);
                let fp = cp.d1.dot(cp.d1) + cp.d2.dot(r);
                let step = if fp > 0.0 { -f / fp } else { -f / cp.d1.dot(cp.d1).max(f64::MIN_POSITIVE) };
                let nt = if dom.period.is_some() { t + step } else { (t + step).clamp(a, b) };
                let moved = (nt - t).abs() * cp.d1.length();
                t = nt;
                if moved <= opts.tolerance {
                    iterations = it;
                    converged = true;
                    break;
                }
            }
            let cp = self.curve_point(c, t)?;
            let d = (cp.point - p).length();
            if best.is_none_or(|bst| d < bst.distance) {
                best = Some(CurveInversion { t, point: cp.point, distance: d, iterations, converged });
            }
        }
        let mut r = best.ok_or(EvalError::Degenerate("no start point"))?;
        if let Some(per) = dom.period {
            r.t = nearest_period(r.t, per, hint.unwrap_or(dom.start + 0.5 * per));
        }
        Ok(r)
    }
}
