//! A face's boundary as simple polygons in its (u,v) parameter plane, ready for a constrained
//! Delaunay triangulation.
//!
//! Each boundary point carries its weld key (its topological identity), its exact 3D position
//! and its (u,v). The cases that do not give a simple polygon directly are made into one here:
//! - a loop through a pole or apex becomes a segment along the collapsed parameter line, all of
//!   whose points share the pole's key (triangles along it collapse and are dropped later);
//! - two loops winding around a periodic direction (a cylinder band without a seam edge) are
//!   joined by a cut placed away from the holes; the cut's points appear on both sides of the
//!   polygon with the same keys, like a seam edge;
//! - one winding loop is closed through the pole on the face's side (a sphere cap, a cone up to
//!   its apex);
//! - a face bounded by its natural boundary gets the domain's rectangle, with periodic sides
//!   identified and collapsed sides reduced to one key.

use crate::edge_sampler::{angle_between, EdgeBounds, EdgePolyline, MAX_DEPTH, MAX_EDGE_POINTS, MIN_TURNING_PIECE};
use crate::natural_boundary::{
    is_closed_surface, outer_rectangle, shift_holes_into_window, signed_area, window_clear_of,
};
use nurbs::{
    EdgeId, FaceId, Geometry, InversionOptions, Loop, Model, Surface, SurfaceDomain, SurfaceId, SurfaceInversion, Vec3,
    VertexId,
};

/// Topological identity of a mesh vertex.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub(crate) enum Key {
    /// A B-rep vertex.
    Vertex(VertexId),
    /// The k-th point of an edge's polyline.
    EdgePoint(EdgeId, u32),
    /// A point inside a face (a refinement point).
    FacePoint(FaceId, u32),
    /// A boundary point made by this module: a cut, a pole, a natural-boundary side.
    Synthetic(FaceId, u32),
    /// A `POLY_LOOP` corner, identified by its exact coordinates (the same `CARTESIAN_POINT`
    /// gives the same bits in every face that uses it).
    PolyCorner([u64; 3]),
}

/// A boundary point of a face.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct BPoint {
    pub key: Key,
    pub p: Vec3,
    pub uv: (f64, f64),
}

/// The polygons bounding a face in (u,v), each traversed with the face on its left when the face
/// normal is S_u × S_v.
pub(crate) struct FaceDomain {
    pub surface: SurfaceId,
    pub plane: Option<nurbs::Frame>,
    pub polygons: Vec<Vec<BPoint>>,
    /// Directions in which a surface that is not periodic closes on itself (a revolved B-spline
    /// from 0 to 2π): (start, length). The polygons treat it as periodic, so (u,v) values past
    /// the domain occur; [`Wrap::apply`] maps them back before evaluating.
    pub wrap: Wrap,
}

pub(crate) fn coord(uv: (f64, f64), axis: usize) -> f64 {
    if axis == 0 {
        uv.0
    } else {
        uv.1
    }
}

pub(crate) fn with_coord(uv: (f64, f64), axis: usize, x: f64) -> (f64, f64) {
    if axis == 0 {
        (x, uv.1)
    } else {
        (uv.0, x)
    }
}

/// The 3D points of a loop with their keys, in the loop's own direction, without the closing
/// repeat. Consecutive repeats of one key (a degenerate edge) are merged.
fn loop_points(model: &Model, lp: &Loop, polylines: &[Option<EdgePolyline>]) -> Result<Vec<(Key, Vec3)>, String> {
    let topo = &model.topology;
    let mut out: Vec<(Key, Vec3)> = Vec::new();
    match lp {
        Loop::Edges(oes) => {
            for oe in oes {
                let e = &topo.edges[oe.edge.index()];
                let pl = polylines.get(oe.edge.index()).and_then(Option::as_ref);
                // A degenerate edge (a closed edge of no length, at a pole or apex) is its vertex.
                if e.start == e.end {
                    let v = topo.vertices[e.start.index()].point;
                    let tiny = 1e-9 * (1.0 + v.length());
                    if pl.is_none_or(|pl| pl.points.iter().all(|p| (*p - v).length() <= tiny)) {
                        out.push((Key::Vertex(e.start), v));
                        continue;
                    }
                }
                let pl = pl.ok_or_else(|| format!("edge {} has no discretisation", e.entity))?;
                let n = pl.points.len();
                let key = |i: usize| {
                    if i == 0 {
                        Key::Vertex(e.start)
                    } else if i == n - 1 {
                        Key::Vertex(e.end)
                    } else {
                        Key::EdgePoint(oe.edge, i as u32)
                    }
                };
                let idx: Vec<usize> = if oe.orientation { (0..n).collect() } else { (0..n).rev().collect() };
                // Each edge contributes all but its last point; the next edge starts there.
                for &i in &idx[..idx.len().saturating_sub(1)] {
                    out.push((key(i), pl.points[i]));
                }
            }
        }
        Loop::Vertex(v) => out.push((Key::Vertex(*v), topo.vertices[v.index()].point)),
        Loop::Poly(pts) => {
            for p in pts {
                out.push((Key::PolyCorner([p.x.to_bits(), p.y.to_bits(), p.z.to_bits()]), *p));
            }
        }
    }
    out.dedup_by(|a, b| a.0 == b.0);
    while out.len() > 1 && out[0].0 == out[out.len() - 1].0 {
        out.pop();
    }
    Ok(out)
}

/// A collapsed parameter line of the surface: all of `S(·, at)` (axis 1) or `S(at, ·)` (axis 0)
/// is the one point `point`.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Pole {
    /// The parameter that is constant along the line: 0 = u, 1 = v.
    pub axis: usize,
    /// Its value.
    pub at: f64,
    /// The point the line collapses to.
    pub point: Vec3,
}

fn poles(geo: &Geometry, s: SurfaceId, dom: &SurfaceDomain) -> Result<Vec<Pole>, String> {
    let mut out = Vec::new();
    let mid = |r: (f64, f64)| if r.0.is_finite() && r.1.is_finite() { 0.5 * (r.0 + r.1) } else { 0.0 };
    for &at in &dom.collapsed_v {
        let point = geo.surface_point(s, mid(dom.u), at).map_err(|e| e.to_string())?.point;
        out.push(Pole { axis: 1, at, point });
    }
    for &at in &dom.collapsed_u {
        let point = geo.surface_point(s, at, mid(dom.v)).map_err(|e| e.to_string())?.point;
        out.push(Pole { axis: 0, at, point });
    }
    Ok(out)
}

/// Closed, non-periodic directions of a surface: (start, length) per axis.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct Wrap(pub [Option<(f64, f64)>; 2]);

impl Wrap {
    /// (u,v) mapped into the surface's own domain.
    pub fn apply(&self, uv: (f64, f64)) -> (f64, f64) {
        let w = |x: f64, a: Option<(f64, f64)>| match a {
            Some((start, len)) if len > 0.0 => start + (x - start).rem_euclid(len),
            _ => x,
        };
        (w(uv.0, self.0[0]), w(uv.1, self.0[1]))
    }
}

/// The length of `axis` when the surface closes on itself across it (`S(start, t) = S(end, t)` for
/// sampled t, within `tol`) without being periodic.
fn closed_length(geo: &Geometry, s: SurfaceId, dom: &SurfaceDomain, axis: usize, tol: f64) -> Option<(f64, f64)> {
    let (r, other) = if axis == 0 { (dom.u, dom.v) } else { (dom.v, dom.u) };
    if !(r.0.is_finite() && r.1.is_finite() && r.1 > r.0) {
        return None;
    }
    let (o0, o1) = if other.0.is_finite() && other.1.is_finite() { other } else { (-1.0, 1.0) };
    for k in 0..=6 {
        let t = o0 + (o1 - o0) * k as f64 / 6.0;
        let (a, b) = if axis == 0 { ((r.0, t), (r.1, t)) } else { ((t, r.0), (t, r.1)) };
        let pa = geo.surface_point(s, a.0, a.1).ok()?.point;
        let pb = geo.surface_point(s, b.0, b.1).ok()?.point;
        if (pa - pb).length() > tol {
            return None;
        }
    }
    Some((r.0, r.1 - r.0))
}

/// Builds boundary pieces that this module invents (cuts, poles, natural sides).
pub(crate) struct Synth<'a> {
    geo: &'a Geometry,
    s: SurfaceId,
    wrap: Wrap,
    face: FaceId,
    bounds: &'a EdgeBounds,
    next: u32,
}

impl Synth<'_> {
    pub(crate) fn key(&mut self) -> Key {
        self.next += 1;
        Key::Synthetic(self.face, self.next)
    }

    pub(crate) fn point(&self, uv: (f64, f64)) -> Result<nurbs::SurfacePoint, String> {
        let (u, v) = self.wrap.apply(uv);
        self.geo.surface_point(self.s, u, v).map_err(|e| e.to_string())
    }

    /// Parameters in (0,1) that split the straight (u,v) segment a→b until every piece is within
    /// the chord, the angle and the longest edge on the surface.
    pub(crate) fn split(&self, a: (f64, f64), b: (f64, f64)) -> Result<Vec<f64>, String> {
        let at = |t: f64| (a.0 + (b.0 - a.0) * t, a.1 + (b.1 - a.1) * t);
        let mut out = Vec::new();
        let mut stack = vec![(0.0f64, 1.0f64, 0u32)];
        while let Some((t0, t1, depth)) = stack.pop() {
            let (p0, p1) = (self.point(at(t0))?, self.point(at(t1))?);
            let pm = self.point(at(0.5 * (t0 + t1)))?;
            let sag = (pm.point - (p0.point + p1.point) * 0.5).length();
            let long = self.bounds.max_edge.is_some_and(|m| (p1.point - p0.point).length() > m);
            // Coarse pieces are split regardless, so a sag test cannot be fooled by symmetry. The
            // normal's turn is not asked of a very short piece (as for edges: across a crease of
            // the surface it jumps).
            let turns = angle_between(p0.normal, p1.normal) > self.bounds.angle
                && (p1.point - p0.point).length() >= MIN_TURNING_PIECE * self.bounds.chord;
            let bad = depth < 2 || sag > 0.9 * self.bounds.chord || turns || long;
            if bad && depth < MAX_DEPTH {
                stack.push((0.5 * (t0 + t1), t1, depth + 1));
                stack.push((t0, 0.5 * (t0 + t1), depth + 1));
            } else if t1 < 1.0 {
                out.push(t1);
                // As for an edge (`MAX_EDGE_POINTS`): a sphere of radius 10³⁰⁰ in a damaged
                // file sagged off every piece, and its seam was being cut into 2^24.
                if out.len() > MAX_EDGE_POINTS {
                    return Err(format!(
                        "more than {MAX_EDGE_POINTS} points would be needed to hold a seam or pole line to the \
                         chord {} and the angle (between {:?} and {:?}: is the surface's size sane?)",
                        self.bounds.chord, p0.point, p1.point
                    ));
                }
            }
        }
        out.sort_by(f64::total_cmp);
        Ok(out)
    }

    /// The interior points of the segment a→b with fresh keys.
    fn cut(&mut self, a: (f64, f64), b: (f64, f64)) -> Result<Vec<BPoint>, String> {
        let ts = self.split(a, b)?;
        let mut out = Vec::with_capacity(ts.len());
        for t in ts {
            let uv = (a.0 + (b.0 - a.0) * t, a.1 + (b.1 - a.1) * t);
            let p = self.point(uv)?.point;
            out.push(BPoint { key: self.key(), p, uv });
        }
        Ok(out)
    }

    /// Points along a pole line from `a` to `b` (exclusive of both), all with `key` and `point`.
    /// The surface normal along a pole may change (a cone's apex, a B-spline row collapsed to a
    /// point): the line is split until neighbouring normals are within the angle, and into at
    /// least a turn's share of `2π / angle` pieces on periodic surfaces, so that no triangle
    /// fanning to the pole turns by more than the angle.
    fn pole_line(&self, a: (f64, f64), b: (f64, f64), key: Key, point: Vec3, period: Option<f64>) -> Vec<BPoint> {
        let span = ((b.0 - a.0).abs()).max((b.1 - a.1).abs());
        let full = period.unwrap_or(std::f64::consts::TAU);
        let angle = self.bounds.angle.max(0.01);
        let n0 = ((span / full) * std::f64::consts::TAU / angle).ceil().clamp(1.0, 256.0) as usize;
        let at = |t: f64| (a.0 + (b.0 - a.0) * t, a.1 + (b.1 - a.1) * t);
        let normal = |t: f64| self.point(at(t)).map(|p| p.normal).unwrap_or(Vec3::ZERO);
        let mut ts: Vec<f64> = (0..=n0).map(|i| i as f64 / n0 as f64).collect();
        for _ in 0..8 {
            let mut next = vec![ts[0]];
            for w in ts.windows(2) {
                if angle_between(normal(w[0]), normal(w[1])) > angle && next.len() < 4096 {
                    next.push(0.5 * (w[0] + w[1]));
                }
                next.push(w[1]);
            }
            if next.len() == ts.len() {
                break;
            }
            ts = next;
        }
        ts[1..ts.len() - 1].iter().map(|&t| BPoint { key, p: point, uv: at(t) }).collect()
    }
}

/// A loop in (u,v) with how far it advances around each periodic direction.
struct UvLoop {
    pts: Vec<BPoint>,
    /// Net advance in whole periods per axis (0 for a loop that closes in (u,v)).
    winds: [i64; 2],
}

/// What a face's domain needs that does not depend on the tolerances: its surface, plane frame,
/// parameter domain, periods (true and closed-by-shape), poles and wrap. Built once per face and
/// reused by every re-tessellation.
#[derive(Clone, Debug)]
pub(crate) struct SurfacePrep {
    surface: SurfaceId,
    plane: Option<nurbs::Frame>,
    dom: SurfaceDomain,
    periods: [Option<f64>; 2],
    poles: Vec<Pole>,
    wrap: Wrap,
    /// Per bound of the face, the point its polygon starts at when that is a vertex (a bound
    /// used forwards), and that point's foot on the surface as the global search finds it
    /// (`None` where it failed): the search a loop's first point needs, done once.
    loop_starts: Vec<Option<(Vec3, Option<SurfaceInversion>)>>,
}

/// The tolerance below which two points of a surface are the same point when looking for poles
/// and closed directions, as a fraction of the part's size.
const SAME_POINT_REL: f64 = 5e-7;

/// Where a file's curves lie off their surfaces (by more than the thousandth of the chord within
/// which a boundary point counts as on its surface), Newton from the previous point's (u,v) is
/// taken when it lands within this factor, either way, of the distance at which the loop's last
/// global search found its point: the gap varies smoothly along a curve. Outside the band, the
/// global search runs again. Without it, every such point ran the global search: 2250 points of
/// occt_trj8_b1 at 0.5 mm, half its meshing time. The band is narrow for a reason: on a
/// B-spline of pythonocc_cylinder_block (#11827) Newton tracked a foot at 2.1e-3 mm, after a
/// search had found 1.3e-3, while the curve met the surface 0.73 away in (u,v); with a band of 2
/// that wrong foot was taken. Below the band (the gap closing), the curve may meet the surface
/// elsewhere too, so a search runs there as well.
const GAP_BAND: f64 = 1.5;

/// A boundary point is searched for when its Newton foot from the previous point lies within
/// this fraction of the step between the two points from the previous point, and further than
/// that from the point itself: Newton did not move. A tenth leaves a point that a step
/// brought most of the way, on a loop whose curves lie off their surfaces, to Newton.
const NEAR_SHARE: f64 = 0.1;

/// Prepares a face's surface; `scale` is the size (bounding-box diagonal) of the part using it.
pub(crate) fn surface_prep(model: &Model, face: FaceId, scale: f64) -> Result<SurfacePrep, String> {
    let f = &model.topology.faces[face.index()];
    let s = f.surface.ok_or("no surface")?;
    let geo = &model.geometry;
    let plane = match geo.surfaces.get(s.index()) {
        Some(Surface::Plane { frame }) => Some(*frame),
        Some(_) => None,
        None => return Err("surface id out of range".into()),
    };
    let dom = geo.surface_domain(s).map_err(|e| e.to_string())?;
    let mut periods = [dom.u_period, dom.v_period];
    let poles = if plane.is_some() { Vec::new() } else { poles(geo, s, &dom)? };
    let mut wrap = Wrap::default();
    if plane.is_none() {
        let tol = SAME_POINT_REL * scale.max(1e-9);
        for axis in 0..2 {
            if periods[axis].is_none() {
                if let Some((start, len)) = closed_length(geo, s, &dom, axis, tol) {
                    periods[axis] = Some(len);
                    wrap.0[axis] = Some((start, len));
                }
            }
        }
    }
    let loop_starts = match plane {
        Some(_) => Vec::new(),
        None => f.bounds.iter().map(|b| loop_start(model, b).map(|p| (p, loop_start_foot(geo, s, p)))).collect(),
    };
    Ok(SurfacePrep { surface: s, plane, dom, periods, poles, wrap, loop_starts })
}

/// The point a bound's polygon starts at ([`loop_points`]) when that is a vertex: the first
/// edge's first vertex in the loop's direction, for a bound used forwards.
fn loop_start(model: &Model, b: &nurbs::Bound) -> Option<Vec3> {
    let topo = &model.topology;
    match &b.lp {
        Loop::Edges(oes) if b.orientation => {
            let oe = oes.first()?;
            let e = topo.edges.get(oe.edge.index())?;
            let v = if oe.orientation || e.start == e.end { e.start } else { e.end };
            topo.vertices.get(v.index()).map(|v| v.point)
        }
        _ => None,
    }
}

/// A loop's first point's foot, as [`face_domain`] searches it (no hint yet).
fn loop_start_foot(geo: &Geometry, s: SurfaceId, p: Vec3) -> Option<SurfaceInversion> {
    geo.invert_surface(s, p, None, &InversionOptions::default()).ok()
}

/// Builds the (u,v) polygons of a face from its prepared surface and its edges' polylines.
pub(crate) fn face_domain(
    model: &Model,
    face: FaceId,
    prep: &SurfacePrep,
    polylines: &[Option<EdgePolyline>],
    bounds: &EdgeBounds,
    scale: f64,
) -> Result<FaceDomain, String> {
    let f = &model.topology.faces[face.index()];
    let geo = &model.geometry;
    let (s, plane, dom, periods, poles, wrap) =
        (prep.surface, prep.plane, &prep.dom, prep.periods, &prep.poles, prep.wrap);
    let pole_tol = (1e-7 * scale.max(1e-9)).max(1e-3 * bounds.chord);
    let pole_at = |p: Vec3| poles.iter().position(|q| (q.point - p).length() <= pole_tol);
    // Boundary points lie on the surface: Newton from the previous point is enough when it lands
    // within a thousandth of the chord. Where the file's curves lie off their surfaces by more
    // than that, see GAP_BAND.
    let on_surface = 1e-3 * bounds.chord;
    let mut synth = Synth { geo, s, wrap, face, bounds, next: 0 };

    let mut loops: Vec<UvLoop> = Vec::new();
    let mut vertex_loops: Vec<(Key, Vec3)> = Vec::new();
    for (bi, b) in f.bounds.iter().enumerate() {
        let start = prep.loop_starts.get(bi).copied().flatten();
        let mut pts = loop_points(model, &b.lp, polylines)?;
        if !b.orientation {
            pts.reverse();
        }
        if pts.len() < 3 {
            vertex_loops.extend(pts);
            continue; // a vertex loop or a degenerate loop bounds no area
        }
        // (u,v) by projection on planes, else by inversion from the previous point, which keeps
        // a loop continuous across periodic seams. Pole points get their u (or v) afterwards.
        let mut uv: Vec<Option<(f64, f64)>> = Vec::with_capacity(pts.len());
        let mut hint: Option<(f64, f64)> = None;
        // The point the hint is of.
        let mut hint_at: Option<Vec3> = None;
        let mut searched_gap = 0.0f64;
        for (_, p) in &pts {
            if pole_at(*p).is_some() {
                // Past a pole, the hint is from its other side: search as for a point on the
                // surface until a search has measured the gap again.
                uv.push(None);
                searched_gap = 0.0;
                continue;
            }
            let q = match plane {
                Some(fr) => {
                    let d = *p - fr.origin;
                    (d.dot(fr.x), d.dot(fr.y))
                }
                None => {
                    let opts = InversionOptions::default().with_accept(on_surface.max(GAP_BAND * searched_gap));
                    // Without a hint, `accept` plays no part: the search done beforehand is this one.
                    let known = start.filter(|(q, _)| hint.is_none() && q == p).and_then(|(_, inv)| inv);
                    let mut inv = match known {
                        Some(inv) => inv,
                        None => geo.invert_surface(s, *p, hint, &opts).map_err(|e| e.to_string())?,
                    };
                    // Newton that did not move (held at a seam) lands on the previous point:
                    // taken, a loop around a 1 µm circle at a seam, 0.4 µm between its points,
                    // had its second point at its first's (u,v) at 0.5 mm, where a thousandth
                    // of the chord is 0.5 µm (sparkfun_push_smd's four domes).
                    let held = !inv.searched
                        && hint_at.is_some_and(|q| {
                            let step = NEAR_SHARE * (*p - q).length();
                            inv.distance > step
                                && geo.surface_position(s, inv.u, inv.v).is_ok_and(|foot| (foot - q).length() <= step)
                        });
                    if held || !inv.searched && inv.distance > on_surface && inv.distance * GAP_BAND < searched_gap {
                        inv =
                            geo.invert_surface(s, *p, hint, &InversionOptions::default()).map_err(|e| e.to_string())?;
                    }
                    if inv.searched {
                        searched_gap = inv.distance;
                    }
                    if inv.distance > 10.0 * bounds.chord {
                        return Err(format!("a boundary point lies {:.3e} off the surface", inv.distance));
                    }
                    (inv.u, inv.v)
                }
            };
            hint = Some(q);
            hint_at = Some(*p);
            uv.push(Some(q));
        }
        let n = pts.len();
        if uv.iter().all(Option::is_none) {
            return Err("every point of a loop lies on a pole".into());
        }
        let mut out: Vec<BPoint> = Vec::with_capacity(n + 8);
        for i in 0..n {
            let (key, p) = pts[i];
            match uv[i] {
                Some(q) => out.push(BPoint { key, p, uv: q }),
                None => {
                    // A pole: the segment of the collapsed line between the neighbours' (u,v).
                    let pole = poles[pole_at(p).unwrap_or(0)];
                    let find = |step: isize| {
                        (1..n as isize).find_map(|k| uv[((i as isize + step * k).rem_euclid(n as isize)) as usize])
                    };
                    let (Some(prev), Some(next)) = (find(-1), find(1)) else {
                        return Err("a loop lies on a pole".into());
                    };
                    let a = with_coord(prev, pole.axis, pole.at);
                    let mut b = with_coord(next, pole.axis, pole.at);
                    // Along the pole toward the face's side: the face lies left of the loop when
                    // its normal is S_u × S_v. Left of +v is −u, left of +u is +v.
                    let other = 1 - pole.axis;
                    if let Some(per) = periods[other] {
                        let approach = (pole.at - coord(prev, pole.axis)).signum();
                        let left = if pole.axis == 1 { -approach } else { approach };
                        let sign = if f.same_sense { left } else { -left };
                        let mut d = (sign * (coord(b, other) - coord(a, other))).rem_euclid(per);
                        // Up a seam to the pole and down its other side: a whole period.
                        if d < 1e-9 * per {
                            d = per;
                        }
                        b = with_coord(b, other, coord(a, other) + sign * d);
                    }
                    out.push(BPoint { key, p: pole.point, uv: a });
                    out.extend(synth.pole_line(a, b, key, pole.point, periods[other]));
                    if (coord(b, other) - coord(a, other)).abs() > 0.0 {
                        out.push(BPoint { key, p: pole.point, uv: b });
                    }
                }
            }
        }
        // Re-unwrap after the pole expansion: a point after a pole took the hint from before it.
        for i in 1..out.len() {
            for axis in 0..2 {
                if let Some(per) = periods[axis] {
                    let prev = coord(out[i - 1].uv, axis);
                    let c = coord(out[i].uv, axis);
                    let c2 = c - ((c - prev) / per).round() * per;
                    out[i].uv = with_coord(out[i].uv, axis, c2);
                }
            }
        }
        let mut winds = [0i64; 2];
        for axis in 0..2 {
            if let Some(per) = periods[axis] {
                let adv = coord(out[out.len() - 1].uv, axis) - coord(out[0].uv, axis);
                winds[axis] = (adv / per).round() as i64;
            }
        }
        loops.push(UvLoop { pts: out, winds });
    }

    let winding: Vec<usize> = (0..loops.len()).filter(|&i| loops[i].winds != [0, 0]).collect();
    let mut polygons: Vec<Vec<BPoint>> = Vec::new();
    if loops.is_empty() {
        polygons.push(outer_rectangle(&mut synth, dom, periods, poles, f.same_sense)?);
    } else if winding.is_empty() {
        let holes: Vec<Vec<BPoint>> = loops.into_iter().map(|l| l.pts).collect();
        let largest = holes.iter().map(|l| signed_area(l)).max_by(|a, b| a.abs().total_cmp(&b.abs())).unwrap_or(0.0);
        // Traversed with the face on its right, the largest loop is a hole: on a closed surface
        // (a torus or a sphere minus a disk) the face is the rest of the surface.
        let face_outside = if f.same_sense { largest < 0.0 } else { largest > 0.0 };
        if face_outside && is_closed_surface(dom, periods, poles) {
            let window = window_clear_of(dom, periods, &holes);
            polygons.push(outer_rectangle(&mut synth, &window, periods, poles, f.same_sense)?);
        }
        polygons.extend(holes);
    } else {
        let axis = if loops[winding[0]].winds[0] != 0 { 0 } else { 1 };
        if winding.iter().any(|&i| loops[i].winds[1 - axis] != 0 || loops[i].winds[axis].abs() != 1) {
            return Err("a loop winds around both periodic directions (a torus band): not meshed yet".into());
        }
        let per = periods[axis].ok_or("winding without a period")?;
        let holes: Vec<Vec<BPoint>> =
            (0..loops.len()).filter(|i| !winding.contains(i)).map(|i| std::mem::take(&mut loops[i].pts)).collect();
        let outer = match winding.len() {
            2 => {
                let (a, b) = (&loops[winding[0]], &loops[winding[1]]);
                if a.winds[axis] == b.winds[axis] {
                    return Err("two loops wind the same way around a periodic direction".into());
                }
                // On a doubly periodic surface (a torus) b goes on the face's side of a: left of
                // a when the normal is S_u × S_v, else right.
                let mut b_pts = b.pts.clone();
                if let Some(per2) = periods[1 - axis] {
                    let mean = |l: &[BPoint]| l.iter().map(|p| coord(p.uv, 1 - axis)).sum::<f64>() / l.len() as f64;
                    let dir = a.winds[axis] as f64;
                    let left_is_greater = if axis == 0 { dir > 0.0 } else { dir < 0.0 };
                    let greater = left_is_greater == f.same_sense;
                    let d = mean(&b_pts) - mean(&a.pts);
                    let want = if greater { d.rem_euclid(per2) } else { d.rem_euclid(per2) - per2 };
                    let shift = want - d;
                    for p in &mut b_pts {
                        p.uv = with_coord(p.uv, 1 - axis, coord(p.uv, 1 - axis) + shift);
                    }
                }
                band(&mut synth, &a.pts, &b_pts, axis, per, a.winds[axis], &holes)?
            }
            1 => {
                let a = &loops[winding[0]];
                let dir = a.winds[axis] as f64;
                // The face lies left of the loop when its normal is S_u × S_v (same_sense).
                // Left of +u is +v; left of +v is −u.
                let mean = a.pts.iter().map(|p| coord(p.uv, 1 - axis)).sum::<f64>() / a.pts.len() as f64;
                let left_is_greater = if axis == 0 { dir > 0.0 } else { dir < 0.0 };
                let greater = left_is_greater == f.same_sense;
                let pole = poles
                    .iter()
                    .filter(|q| q.axis == 1 - axis && ((q.at > mean) == greater))
                    .min_by(|x, y| (x.at - mean).abs().total_cmp(&(y.at - mean).abs()))
                    .copied()
                    .ok_or("a single loop winds around a periodic direction with no pole to close it")?;
                let key = vertex_loops
                    .iter()
                    .find(|(_, p)| (*p - pole.point).length() <= pole_tol)
                    .map(|(k, _)| *k)
                    .unwrap_or_else(|| synth.key());
                cap(&mut synth, &a.pts, axis, per, a.winds[axis], pole, key, &holes)?
            }
            _ => return Err(format!("{} loops wind around a periodic direction", winding.len())),
        };
        polygons.push(outer);
        polygons.extend(holes);
    }
    shift_holes_into_window(&mut polygons, periods)?;
    for p in &mut polygons {
        snap_runs(p);
    }
    Ok(FaceDomain { surface: s, plane, polygons, wrap })
}

/// Consecutive boundary points whose u (or v) differ by round-off (SNAP_RUN of the loop's
/// extent) are given the same one: an edge along an iso-line of the surface (a loft's end,
/// u = 24.098900672493 and, one ulp off, 24.098900672492995) must be straight in (u,v), or the
/// triangulation makes ears of three of its points, triangles of no area in (u,v) that stand
/// across the surface in 3D where the edge curves (the judge counted them flipped).
fn snap_runs(pts: &mut [BPoint]) {
    for axis in 0..2 {
        let (lo, hi) = pts.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
            (lo.min(coord(p.uv, axis)), hi.max(coord(p.uv, axis)))
        });
        let tol = SNAP_RUN * (hi - lo);
        for i in 1..pts.len() {
            let prev = coord(pts[i - 1].uv, axis);
            if (coord(pts[i].uv, axis) - prev).abs() <= tol {
                pts[i].uv = with_coord(pts[i].uv, axis, prev);
            }
        }
    }
}

/// See [`snap_runs`].
const SNAP_RUN: f64 = 1e-12;

/// Rotates a winding loop to start at the point whose periodic coordinate is furthest from every
/// hole, so that the cut starting there misses them.
fn cut_start(pts: &[BPoint], axis: usize, per: f64, holes: &[Vec<BPoint>]) -> usize {
    by_clearance(pts, axis, per, holes).first().copied().unwrap_or(0)
}

/// The indices of a winding loop's points, furthest from every hole (in the periodic
/// coordinate) first; ties go to the later index. Without holes, in loop order.
fn by_clearance(pts: &[BPoint], axis: usize, per: f64, holes: &[Vec<BPoint>]) -> Vec<usize> {
    let wrap = |x: f64| x.rem_euclid(per);
    let ranges: Vec<(f64, f64)> = holes
        .iter()
        .map(|h| {
            let c0 = coord(h[0].uv, axis);
            h.iter().fold((c0, c0), |(lo, hi), p| (lo.min(coord(p.uv, axis)), hi.max(coord(p.uv, axis))))
        })
        .collect();
    let mut order: Vec<usize> = (0..pts.len()).collect();
    if ranges.is_empty() {
        return order;
    }
    let clearance = |x: f64| {
        ranges
            .iter()
            .map(|&(lo, hi)| {
                let mid = 0.5 * (lo + hi);
                let d = (wrap(x - mid + 0.5 * per) - 0.5 * per).abs();
                d - 0.5 * (hi - lo)
            })
            .fold(f64::INFINITY, f64::min)
    };
    let c: Vec<f64> = pts.iter().map(|p| clearance(coord(p.uv, axis))).collect();
    order.sort_by(|&i, &j| c[j].total_cmp(&c[i]).then(j.cmp(&i)));
    order
}

/// The loop from index `start`, unwrapped continuously, ending with the start point again one
/// advance later.
fn rotated(pts: &[BPoint], start: usize, axis: usize, advance: f64) -> Vec<BPoint> {
    let n = pts.len();
    let mut out = Vec::with_capacity(n + 1);
    for k in 0..=n {
        let i = (start + k) % n;
        let mut p = pts[i];
        let shift = if start + k >= n { advance } else { 0.0 };
        p.uv = with_coord(p.uv, axis, coord(p.uv, axis) + shift);
        out.push(p);
    }
    out
}

fn shifted(p: BPoint, axis: usize, by: f64) -> BPoint {
    BPoint { uv: with_coord(p.uv, axis, coord(p.uv, axis) + by), ..p }
}

/// Whether two segments cross at a point inside both (touching does not count), decided with
/// exact orientation predicates.
pub(crate) fn segments_cross(p1: (f64, f64), p2: (f64, f64), q1: (f64, f64), q2: (f64, f64)) -> bool {
    let c = |p: (f64, f64)| robust::Coord { x: p.0, y: p.1 };
    let side = |a, b, p| robust::orient2d(c(a), c(b), c(p));
    side(q1, q2, p1) * side(q1, q2, p2) < 0.0 && side(p1, p2, q1) * side(p1, p2, q2) < 0.0
}

/// A loop that a cut must not cross: its points, its advance in the periodic coordinate (the
/// closing segment spans it; 0 for a hole) and the point the cut ends at, whose two segments
/// it touches.
struct Crossed<'a> {
    pts: &'a [BPoint],
    advance: f64,
    end: Option<usize>,
}

/// Whether the straight cut `pa`→`pb` misses every segment of the loops but the ones at its
/// ends. Each segment is tried at the whole periods that bring it next to the cut.
fn cut_is_clear(pa: (f64, f64), pb: (f64, f64), loops: &[Crossed], axis: usize, per: f64) -> bool {
    let mid = 0.5 * (coord(pa, axis) + coord(pb, axis));
    loops.iter().all(|l| {
        let n = l.pts.len();
        (0..n).all(|m| {
            if l.end.is_some_and(|e| m == e || (m + 1) % n == e) {
                return true;
            }
            let p = l.pts[m].uv;
            let q = if m + 1 == n {
                with_coord(l.pts[0].uv, axis, coord(l.pts[0].uv, axis) + l.advance)
            } else {
                l.pts[m + 1].uv
            };
            let k = ((mid - 0.5 * (coord(p, axis) + coord(q, axis))) / per).round();
            (-1..=1).all(|d| {
                let by = (k + f64::from(d)) * per;
                let (p, q) = (with_coord(p, axis, coord(p, axis) + by), with_coord(q, axis, coord(q, axis) + by));
                !segments_cross(pa, pb, p, q)
            })
        })
    })
}

/// Two loops winding opposite ways around `axis` (a band) joined by a cut into one polygon.
fn band(
    synth: &mut Synth,
    a: &[BPoint],
    b: &[BPoint],
    axis: usize,
    per: f64,
    winds_a: i64,
    holes: &[Vec<BPoint>],
) -> Result<Vec<BPoint>, String> {
    let adv = winds_a as f64 * per;
    // The point of b nearest a's point `i` in the periodic coordinate, and the whole periods
    // that bring it next to that point at the end of a's turn (one advance on), where the cut
    // leaves.
    let partner = |i: usize| {
        let target = coord(a[i].uv, axis) + adv;
        let near = |p: &BPoint| {
            let c = coord(p.uv, axis);
            let k = ((target - c) / per).round();
            (c + k * per - target).abs()
        };
        let j = (0..b.len()).min_by(|&x, &y| near(&b[x]).total_cmp(&near(&b[y]))).unwrap_or(0);
        (j, ((target - coord(b[j].uv, axis)) / per).round() * per)
    };
    // The cut starts where it is furthest from the holes, unless a straight cut from there
    // crosses a loop (one that turns back in the periodic coordinate): then from the next point
    // in order of clearance whose cut is clear.
    let order = by_clearance(a, axis, per, holes);
    let first = order.first().copied().unwrap_or(0);
    let start = order
        .into_iter()
        .find(|&i| {
            let (j, k) = partner(i);
            let pa = with_coord(a[i].uv, axis, coord(a[i].uv, axis) + adv);
            let pb = with_coord(b[j].uv, axis, coord(b[j].uv, axis) + k);
            let mut loops =
                vec![Crossed { pts: a, advance: adv, end: Some(i) }, Crossed { pts: b, advance: -adv, end: Some(j) }];
            loops.extend(holes.iter().map(|h| Crossed { pts: h, advance: 0.0, end: None }));
            cut_is_clear(pa, pb, &loops, axis, per)
        })
        .unwrap_or(first);
    let ra = rotated(a, start, axis, adv);
    let end_a = ra[ra.len() - 1];
    let (j, k) = partner(start);
    let rb: Vec<BPoint> = rotated(b, j, axis, -adv).into_iter().map(|p| shifted(p, axis, k)).collect();
    let cut = synth.cut(end_a.uv, rb[0].uv)?;
    let mut out: Vec<BPoint> = ra;
    out.extend(cut.iter().copied());
    // b ends one period back, where the same cut returns, its keys in reverse.
    out.extend(rb);
    out.extend(cut.iter().rev().map(|p| shifted(*p, axis, -adv)));
    Ok(out)
}

/// One loop winding around `axis` closed through the pole on the face's side (a cap).
#[allow(clippy::too_many_arguments)]
fn cap(
    synth: &mut Synth,
    a: &[BPoint],
    axis: usize,
    per: f64,
    winds_a: i64,
    pole: Pole,
    key: Key,
    holes: &[Vec<BPoint>],
) -> Result<Vec<BPoint>, String> {
    let adv = winds_a as f64 * per;
    let ra = rotated(a, cut_start(a, axis, per, holes), axis, adv);
    let end_a = ra[ra.len() - 1];
    let top_end = with_coord(end_a.uv, pole.axis, pole.at);
    let top_start = shifted(BPoint { key, p: pole.point, uv: top_end }, axis, -adv);
    let cut = synth.cut(end_a.uv, top_end)?;
    let mut out = ra;
    out.extend(cut.iter().copied());
    out.push(BPoint { key, p: pole.point, uv: top_end });
    out.extend(synth.pole_line(top_end, top_start.uv, key, pole.point, Some(per)));
    out.push(top_start);
    out.extend(cut.iter().rev().map(|p| shifted(*p, axis, -adv)));
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::TAU;

    fn pts(uv: &[(f64, f64)]) -> Vec<BPoint> {
        let face = FaceId::from_index(0);
        uv.iter()
            .enumerate()
            .map(|(i, &uv)| BPoint { key: Key::Synthetic(face, i as u32), p: Vec3::ZERO, uv })
            .collect()
    }

    #[test]
    fn crossing_is_proper_and_exact() {
        assert!(segments_cross((0.0, -1.0), (0.0, 1.0), (-1.0, 0.0), (1.0, 0.0)));
        // Touching at an end point, or collinear, is no crossing.
        assert!(!segments_cross((0.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (1.0, 0.0)));
        assert!(!segments_cross((0.0, 0.0), (2.0, 0.0), (1.0, 0.0), (3.0, 0.0)));
    }

    /// A loop winding once around u that turns back (u 4 → 2 at v = 1): the straight cut up from
    /// its point at u = 3 crosses it one period on, the cut from its first point does not.
    #[test]
    fn a_cut_through_a_loop_that_turns_back_is_not_clear() {
        let a = pts(&[(0.0, 0.0), (3.0, 0.0), (4.0, 0.0), (4.0, 1.0), (2.0, 1.0), (2.0, 2.0), (TAU, 2.0)]);
        let b = pts(&[(TAU, 5.0), (0.0, 5.0)]);
        let loops = |end: usize| {
            [Crossed { pts: &a, advance: TAU, end: Some(end) }, Crossed { pts: &b, advance: -TAU, end: None }]
        };
        assert!(!cut_is_clear((3.0 + TAU, 0.0), (3.0 + TAU, 5.0), &loops(1), 0, TAU));
        assert!(cut_is_clear((TAU, 0.0), (TAU, 5.0), &loops(0), 0, TAU));
    }

    /// A loft's end edge along u = 24.098900672493, one point an ulp off: made straight. A point
    /// genuinely off the line (a millionth of the extent) is left where it is.
    #[test]
    fn round_off_runs_are_made_straight() {
        let p = |u: f64, v: f64| BPoint { key: Key::Synthetic(FaceId::from_index(0), 0), p: Vec3::ZERO, uv: (u, v) };
        let mut pts = vec![p(0.0, 0.0), p(24.098900672493, 0.0), p(24.098900672492995, 0.5), p(24.098900672493, 1.0)];
        snap_runs(&mut pts);
        assert_eq!(pts[2].uv.0, 24.098900672493);
        let mut off = vec![p(0.0, 0.0), p(24.0, 0.0), p(24.0 - 2.4e-5, 0.5), p(24.0, 1.0)];
        snap_runs(&mut off);
        assert_eq!(off[2].uv.0, 24.0 - 2.4e-5);
    }
}
