//! Edge discretisation: every `EDGE_CURVE` once, in 3D, adaptively to the chordal and angular
//! bounds. Every face that uses the edge will use exactly these points, which is what makes a
//! closed shell watertight by construction.
//!
//! The parameter range comes from the edge's vertices (inverted onto the curve, in the curve's
//! direction, a full period for a closed edge on a periodic curve). Sampling starts with one
//! segment per B-spline knot span (polyline piece, composite segment). A segment is split at
//! its middle while one of seven probes along it lies farther than the chord from the straight
//! segment, the tangents at its ends turn by more than the angle, the normals of a surface the
//! edge lies on turn by more than the angle between its ends (`edge_twist`), or it is longer
//! than the maximum edge. The end points are the topological vertices' points exactly.

use crate::distance::distance_to_segment;
use crate::edge_prep::{EdgePrep, EdgeRange};
use crate::edge_twist::{Twist, MIN_TURN_SIDE};
use crate::MeshError;
use nurbs::{CurveId, EdgeId, Geometry, InversionOptions, Model, SurfaceId, Vec3};

/// Where a segment is probed against its chord (fractions of its parameter span). Seven probes
/// keep the measured worst case within the chord on the corpus; three let 3 % through.
const PROBES: [f64; 7] = [0.125, 0.25, 0.375, 0.5, 0.625, 0.75, 0.875];

/// Probes must lie within this fraction of the chord, leaving room for the deviation between
/// probes (measured on the corpus with 16 probes per segment: at most 1.003 × chord without it).
/// A face's refinement holds its one-point centroid test to the same margin.
pub(crate) const CHORD_MARGIN: f64 = 0.98;

/// A piece shorter than this fraction of the chord is not asked to turn less than the angle
/// (here for an edge's tangent, in `face_domain` for a cut's or a pole line's surface normal):
/// at a cusp, a C0 knot or a crease the tangent or normal jumps, and splitting would pile points
/// onto one spot down to the depth limit (duplicate points, collapsed triangles). At 10⁻³, the
/// crossing retries, each on a quarter of the chord, sampled µm hooks at 30 nm, and their
/// chords crossed (see ARCHITECTURE.md). The floor follows the chord of each retry, so a fourth
/// retry reaches hooks 16 times shorter than the first try.
pub(crate) const MIN_TURNING_PIECE: f64 = 1e-2;

/// Deepest bisection of one initial segment (2^24 pieces: far beyond any sane tolerance).
pub(crate) const MAX_DEPTH: u32 = 24;
/// An edge that would take more points than this fails instead. A B-spline curve with one
/// control point moved to 10³⁰⁰ (a damaged file) has chords whose distances overflow, and it
/// was bisected towards 2^24 pieces per initial segment (`occt_trj4_k1` so damaged ran past
/// 120 s and was stopped). A million points is a 1 km edge at 1 mm apart; reaching the budget
/// took that file 1.7 s.
pub(crate) const MAX_EDGE_POINTS: usize = 1 << 20;
/// Initial segments for a full turn of a closed edge, so that a chord test cannot be fooled by
/// a segment whose probes all happen to lie on its chord.
const CLOSED_START_SEGMENTS: usize = 4;

/// Bounds for one edge, resolved to model units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EdgeBounds {
    /// Chordal deflection in model units.
    pub chord: f64,
    /// Largest tangent turn per segment, radians.
    pub angle: f64,
    /// Longest segment, model units.
    pub max_edge: Option<f64>,
}

impl EdgeBounds {
    /// The bounds an edge gets when its faces need it finer (boundary chords crossing in (u,v),
    /// a face still folded): a quarter of the chord and half the angle, which at least halves
    /// its segments and quarters their sag.
    pub(crate) fn refined(self) -> EdgeBounds {
        EdgeBounds { chord: 0.25 * self.chord, angle: 0.5 * self.angle, max_edge: self.max_edge }
    }
}

/// The discretisation of one edge.
#[derive(Clone, Debug, PartialEq)]
pub struct EdgePolyline {
    /// The edge.
    pub edge: EdgeId,
    /// Curve parameters, increasing along the curve. On an edge across the start of a closed,
    /// non-periodic curve they run past the domain's end: subtract the domain's length there.
    pub params: Vec<f64>,
    /// Points in the edge's own direction (from its start vertex to its end vertex): the first
    /// and the last are the vertices' points.
    pub points: Vec<Vec3>,
    /// True when `points` run against the curve's parameter (`same_sense` false).
    pub reversed: bool,
}

/// The angle between two vectors (radians; 0 when either is zero).
pub(crate) fn angle_between(a: Vec3, b: Vec3) -> f64 {
    let (la, lb) = (a.length(), b.length());
    if la == 0.0 || lb == 0.0 {
        return 0.0;
    }
    a.cross(b).length().atan2(a.dot(b))
}

/// Parameters inside `(ta, tb)` where the curve's definition changes (B-spline knots, polyline
/// corners, composite segment joints): the sampler starts with one segment per piece, so a
/// wiggle inside a long piece cannot hide between its probes.
fn breakpoints(geo: &Geometry, c: CurveId, ta: f64, tb: f64, wrap: f64) -> Vec<f64> {
    use nurbs::Curve;
    let c = geo.basis_curve(c);
    let inner: Vec<f64> = match &geo.curves[c.index()] {
        Curve::BSpline(b) => {
            let mut k: Vec<f64> = b.knots.clone();
            k.dedup();
            k
        }
        Curve::Polyline(p) => (1..p.len().saturating_sub(1)).map(|i| i as f64).collect(),
        Curve::Composite(s) => (1..s.len()).map(|i| i as f64).collect(),
        _ => Vec::new(),
    };
    // Knots of a closed curve also recur one domain length later (an edge across its seam).
    let shifted = inner.iter().map(|k| k + wrap).filter(|_| wrap > 0.0);
    let mut out: Vec<f64> = inner.iter().copied().chain(shifted).filter(|&k| k > ta && k < tb).collect();
    out.sort_by(f64::total_cmp);
    out
}

/// The parameter interval of an edge on its curve, in the curve's direction. For an edge that
/// crosses the start of a closed, non-periodic curve (a closed B-spline), the end lies past the
/// curve's domain by the domain's length: see [`EdgePolyline::params`].
pub fn edge_range(model: &Model, edge: EdgeId) -> Result<(CurveId, f64, f64), MeshError> {
    edge_range_wrapped(model, edge).map(|r| (r.curve, r.start, r.end))
}

/// [`edge_range`] and the length to subtract from parameters past the domain's end (0 if none).
pub(crate) fn edge_range_wrapped(model: &Model, edge: EdgeId) -> Result<EdgeRange, MeshError> {
    let topo = &model.topology;
    let geo = &model.geometry;
    let e = &topo.edges[edge.index()];
    let err = |reason: String| MeshError::Edge { entity: e.entity, reason };
    let c = e.curve.ok_or_else(|| err("no curve".into()))?;
    let dom = geo.curve_domain(c).map_err(|x| err(x.to_string()))?;
    let (p0, p1) = (topo.vertices[e.start.index()].point, topo.vertices[e.end.index()].point);
    let (from, to) = if e.same_sense { (p0, p1) } else { (p1, p0) };
    let opts = InversionOptions::default();
    let finite = dom.start.is_finite() && dom.end.is_finite();
    let closed_edge = e.start == e.end;
    if closed_edge && finite && dom.period.is_none() {
        return Ok(EdgeRange { curve: c, start: dom.start, end: dom.end, wrap: 0.0 });
    }
    let hint_a = finite.then_some(dom.start);
    let ta = geo.invert_curve(c, from, hint_a, &opts).map_err(|x| err(x.to_string()))?.t;
    let tb = if closed_edge {
        let p = dom.period.ok_or_else(|| err("closed edge on an open, unbounded curve".into()))?;
        ta + p
    } else {
        let hint_b = finite.then_some(dom.end);
        let mut tb = geo.invert_curve(c, to, hint_b, &opts).map_err(|x| err(x.to_string()))?.t;
        if let Some(p) = dom.period.filter(|&p| p > 0.0) {
            // Into (ta, ta + p]. Far off (a diverged inversion), first in one step: adding p
            // would not end once tb is 2^53 periods away.
            if (tb - ta).abs() > 4.0 * p {
                tb = ta + (tb - ta).rem_euclid(p);
            }
            while tb <= ta {
                tb += p;
            }
            while tb - ta > p {
                tb -= p;
            }
        }
        tb
    };
    // A closed B-spline crossed at its start: continue one domain length further.
    let wrap = if tb <= ta && dom.closed && finite && dom.period.is_none() { dom.end - dom.start } else { 0.0 };
    let tb = tb + wrap;
    if !ta.is_finite() || !tb.is_finite() || tb <= ta {
        return Err(err(format!("empty parameter range [{ta:?}, {tb:?}]")));
    }
    Ok(EdgeRange { curve: c, start: ta, end: tb, wrap })
}

/// Discretises one edge to the bounds, holding the normals of `surfaces` (the curved surfaces of
/// the faces using it; none for the curve alone) to the angle between neighbouring samples too.
pub fn discretize_edge(
    model: &Model,
    edge: EdgeId,
    bounds: &EdgeBounds,
    surfaces: &[SurfaceId],
) -> Result<EdgePolyline, MeshError> {
    discretize_prepared(model, edge, bounds, &EdgePrep::new(model, edge, surfaces.to_vec()), true)
}

/// [`discretize_edge`] from the edge's preparation, on its surfaces when `on_surfaces` (else on
/// its curve alone).
pub(crate) fn discretize_prepared(
    model: &Model,
    edge: EdgeId,
    bounds: &EdgeBounds,
    prep: &EdgePrep,
    on_surfaces: bool,
) -> Result<EdgePolyline, MeshError> {
    let geo: &Geometry = &model.geometry;
    let e = &model.topology.edges[edge.index()];
    let err = |reason: String| MeshError::Edge { entity: e.entity, reason };
    let EdgeRange { curve: c, start: ta, end: tb, wrap } = prep.range(model, edge)?;
    let mut twist = if on_surfaces {
        Twist::new(geo, &prep.surfaces, bounds.chord).starting_at(ta, &prep.start_feet)
    } else {
        Twist::new(geo, &[], bounds.chord)
    };
    let dom_end = geo.curve_domain(c).map_or(f64::INFINITY, |d| d.end);
    let eval = |t: f64| {
        let t = if wrap > 0.0 && t > dom_end { t - wrap } else { t };
        geo.curve_point(c, t).map_err(|x| err(x.to_string()))
    };
    let n0 = if e.start == e.end { CLOSED_START_SEGMENTS } else { 1 };
    let mut starts: Vec<f64> = (0..=n0).map(|k| ta + (tb - ta) * k as f64 / n0 as f64).collect();
    starts.extend(breakpoints(geo, c, ta, tb, wrap));
    starts.sort_by(f64::total_cmp);
    starts.dedup();
    let mut params = vec![ta];
    // Depth-first bisection with an explicit stack: (t0, t1, depth).
    for w in starts.windows(2) {
        let (a, b) = (w[0], w[1]);
        let mut stack = vec![(a, b, 0u32)];
        while let Some((t0, t1, depth)) = stack.pop() {
            let (c0, c1) = (eval(t0)?, eval(t1)?);
            let mut split = false;
            if depth < MAX_DEPTH {
                for s in PROBES {
                    let q = eval(t0 + (t1 - t0) * s)?;
                    if distance_to_segment(q.point, c0.point, c1.point) > CHORD_MARGIN * bounds.chord {
                        split = true;
                        break;
                    }
                }
                // The tangent's turn is not asked of a very short segment (MIN_TURNING_PIECE).
                split = split
                    || (angle_between(c0.d1, c1.d1) > bounds.angle
                        && (c1.point - c0.point).length() >= MIN_TURNING_PIECE * bounds.chord);
                split = split || bounds.max_edge.is_some_and(|m| (c1.point - c0.point).length() > m);
                // Nor is the surfaces' (MIN_TURN_SIDE).
                split = split
                    || (!twist.is_empty()
                        && (c1.point - c0.point).length() >= MIN_TURN_SIDE * bounds.chord
                        && twist.turn((t0, c0.point), (t1, c1.point)) > bounds.angle);
            }
            if split {
                let tm = 0.5 * (t0 + t1);
                // Right half first on the stack so the left one is finished first.
                stack.push((tm, t1, depth + 1));
                stack.push((t0, tm, depth + 1));
            } else {
                params.push(t1);
                if params.len() > MAX_EDGE_POINTS {
                    return Err(err(format!(
                        "more than {MAX_EDGE_POINTS} points would be needed to hold the curve to the chord \
                         {} and the angle (between {:?} and {:?}: are its coordinates sane?)",
                        bounds.chord, c0.point, c1.point
                    )));
                }
            }
        }
    }
    let mut points = params.iter().map(|&t| eval(t).map(|p| p.point)).collect::<Result<Vec<_>, _>>()?;
    // No two consecutive samples at one place (a degenerate stretch of the curve): the later one
    // goes, but never the last point.
    let n = points.len();
    let mut keep = vec![true; n];
    let mut last = 0usize;
    for i in 1..n {
        let tiny = 1e-9 * (1.0 + points[i].length());
        if (points[i] - points[last]).length() <= tiny && i + 1 < n {
            keep[i] = false;
        } else {
            last = i;
        }
    }
    if keep.iter().any(|k| !k) && n > 2 {
        let mut it = keep.iter();
        params.retain(|_| *it.next().unwrap_or(&true));
        let mut it = keep.iter();
        points.retain(|_| *it.next().unwrap_or(&true));
    }
    let topo = &model.topology;
    let (p0, p1) = (topo.vertices[e.start.index()].point, topo.vertices[e.end.index()].point);
    if !e.same_sense {
        points.reverse();
    }
    // The ends are the vertices themselves, shared with every other edge that meets there.
    if let Some(f) = points.first_mut() {
        *f = p0;
    }
    if let Some(l) = points.last_mut() {
        *l = p1;
    }
    Ok(EdgePolyline { edge, params, points, reversed: !e.same_sense })
}

#[cfg(test)]
mod tests {
    use super::*;
    use nurbs::{Curve, Edge, EntityId, Frame, Vertex, VertexId};

    /// An edge on curve 0 between two vertices, with its entity id.
    fn edge_on_curve_0(entity: u64, start: u32, end: u32, same_sense: bool) -> Edge {
        Edge {
            entity: EntityId(entity),
            start: VertexId(start),
            end: VertexId(end),
            curve: Some(CurveId(0)),
            same_sense,
        }
    }

    fn circle_model(radius: f64) -> Model {
        let mut m = Model::default();
        m.geometry.curves.push(Curve::Circle { frame: Frame::default(), radius });
        m.geometry.curve_entities.push(EntityId(1));
        m.topology.vertices.push(Vertex { entity: EntityId(2), point: Vec3::new(radius, 0.0, 0.0) });
        m.topology.vertices.push(Vertex { entity: EntityId(3), point: Vec3::new(-radius, 0.0, 0.0) });
        // A full circle and a half circle run backwards.
        m.topology.edges.push(edge_on_curve_0(4, 0, 0, true));
        m.topology.edges.push(edge_on_curve_0(5, 1, 0, false));
        m
    }

    #[test]
    fn circle_segments_meet_chord_and_angle() -> Result<(), MeshError> {
        let m = circle_model(10.0);
        let b = EdgeBounds { chord: 0.01, angle: 0.5, max_edge: None };
        let full = discretize_edge(&m, EdgeId(0), &b, &[])?;
        // A chord of 0.01 on radius 10 needs a segment angle of 2·acos(1 - 0.001) ≈ 0.0894 rad.
        let n = full.points.len() - 1;
        let expected = (std::f64::consts::TAU / (2.0 * (1.0f64 - 0.001).acos())).ceil() as usize;
        assert!(n >= expected && n <= 2 * expected, "{n} segments, expected about {expected}");
        assert_eq!(full.points.first(), full.points.last());
        for w in full.points.windows(2) {
            let mid = (w[0] + w[1]) * 0.5;
            assert!(10.0 - mid.length() <= 0.01 + 1e-12);
        }
        let half = discretize_edge(&m, EdgeId(1), &b, &[])?;
        assert!(half.reversed);
        assert_eq!(half.points[0], Vec3::new(-10.0, 0.0, 0.0), "starts at the edge's start vertex");
        assert_eq!(*half.points.last().expect("points"), Vec3::new(10.0, 0.0, 0.0));
        assert!(
            (half.params[0] - 0.0).abs() < 1e-12
                && (half.params.last().copied().unwrap_or(0.0) - std::f64::consts::PI).abs() < 1e-12
        );
        Ok(())
    }

    #[test]
    fn angle_and_max_edge_bound_segments() -> Result<(), MeshError> {
        let m = circle_model(1.0);
        let coarse = discretize_edge(&m, EdgeId(0), &EdgeBounds { chord: 10.0, angle: 0.3, max_edge: None }, &[])?;
        for (a, b) in coarse.params.windows(2).map(|w| (w[0], w[1])) {
            assert!(b - a <= 0.3 + 1e-12, "tangent turn {} > 0.3", b - a);
        }
        let short = discretize_edge(&m, EdgeId(0), &EdgeBounds { chord: 10.0, angle: 3.0, max_edge: Some(0.1) }, &[])?;
        assert!(short.points.windows(2).all(|w| (w[1] - w[0]).length() <= 0.1 + 1e-12));
        Ok(())
    }

    /// An edge that would take more than `MAX_EDGE_POINTS` points fails, naming why, rather than
    /// running on: a circle 2π · 200 km round, its quarters halved until the pieces are within
    /// 1 m, takes 4 · 2¹⁹ of them, and within 4 m, 4 · 2¹⁷.
    #[test]
    fn an_edge_past_the_point_budget_fails_with_its_reason() {
        let m = circle_model(2e5);
        let b = EdgeBounds { chord: 1e9, angle: 3.0, max_edge: Some(1.0) };
        match discretize_edge(&m, EdgeId(0), &b, &[]) {
            Err(MeshError::Edge { entity, reason }) => {
                assert_eq!(entity, EntityId(4));
                assert!(reason.contains("points would be needed"), "{reason}");
            }
            other => panic!("expected an edge failure, got {:?}", other.map(|p| p.points.len())),
        }
        let coarser = EdgeBounds { max_edge: Some(4.0), ..b };
        assert_eq!(discretize_edge(&m, EdgeId(0), &coarser, &[]).map(|p| p.points.len()).ok(), Some(4 << 17 | 1));
    }

    /// A straight edge along a twisted bilinear patch (corners (0,0,0), (1,0,0), (0,1,0),
    /// (1,1,1)): its tangent never turns, while the patch's normal turns 45° along it, from
    /// (0,0,1) to (0,-1,1)/√2.
    #[test]
    fn a_straight_edge_on_a_twisted_surface_is_held_to_the_angle() -> Result<(), MeshError> {
        let m = twisted_patch_model();
        let angle = 20f64.to_radians();
        let b = EdgeBounds { chord: 0.01, angle, max_edge: None };
        assert_eq!(discretize_edge(&m, EdgeId(0), &b, &[])?.points.len(), 2, "the line alone is one segment");
        let p = discretize_edge(&m, EdgeId(0), &b, &[SurfaceId(0)])?;
        assert!(p.points.len() >= 4, "45° in steps of at most 20°: {} points", p.points.len());
        // The normal at (x, 0, 0) is (0, -x, 1) normalised.
        let tilt = |q: Vec3| q.x.atan();
        for w in p.points.windows(2) {
            assert!(tilt(w[1]) - tilt(w[0]) <= angle + 1e-9, "{:?} to {:?}", w[0], w[1]);
        }
        Ok(())
    }

    /// The prepared start feet are the global search's, and an edge sampled from its
    /// preparation comes out as one prepared with its surfaces only (its range and feet found
    /// while sampling).
    #[test]
    fn a_prepared_edge_samples_as_one_not_prepared() -> Result<(), MeshError> {
        let m = twisted_patch_model();
        let prep = EdgePrep::new(&m, EdgeId(0), vec![SurfaceId(0)]);
        let p = m.geometry.curve_point(CurveId(0), prep.range(&m, EdgeId(0))?.start).map(|c| c.point);
        let search =
            m.geometry.invert_surface(SurfaceId(0), p.expect("on the line"), None, &InversionOptions::default());
        assert_eq!(prep.start_feet, vec![search.ok()]);
        for chord in [0.1, 0.01, 0.001] {
            let b = EdgeBounds { chord, angle: 10f64.to_radians(), max_edge: None };
            let bare = EdgePrep::surfaces_only(vec![SurfaceId(0)]);
            assert_eq!(
                discretize_prepared(&m, EdgeId(0), &b, &prep, true)?,
                discretize_prepared(&m, EdgeId(0), &b, &bare, true)?
            );
        }
        Ok(())
    }

    /// The edge from (0,0,0) to (1,0,0) on the bilinear patch z = u·v over the unit square.
    fn twisted_patch_model() -> Model {
        use nurbs::{BSplineSurface, Surface};
        let mut m = Model::default();
        m.geometry.curves.push(Curve::Line { origin: Vec3::ZERO, dir: Vec3::new(1.0, 0.0, 0.0) });
        m.geometry.curve_entities.push(EntityId(1));
        let corner = |u: f64, v: f64| Vec3::new(u, v, u * v);
        m.geometry.surfaces.push(Surface::BSpline(BSplineSurface {
            degree_u: 1,
            degree_v: 1,
            num_u: 2,
            num_v: 2,
            control_points: vec![corner(0.0, 0.0), corner(0.0, 1.0), corner(1.0, 0.0), corner(1.0, 1.0)],
            weights: None,
            knots_u: vec![0.0, 0.0, 1.0, 1.0],
            knots_v: vec![0.0, 0.0, 1.0, 1.0],
            u_closed: None,
            v_closed: None,
        }));
        m.geometry.surface_entities.push(EntityId(2));
        m.topology.vertices.push(Vertex { entity: EntityId(3), point: Vec3::ZERO });
        m.topology.vertices.push(Vertex { entity: EntityId(4), point: Vec3::new(1.0, 0.0, 0.0) });
        m.topology.edges.push(edge_on_curve_0(5, 0, 1, true));
        m
    }
}
