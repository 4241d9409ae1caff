//! Bounding boxes of B-rep items from their boundaries: vertices, sampled edge curves
//! (circles and ellipses exactly as arcs, B-splines by their control hull) and closed analytic
//! faces without edges (a sphere bounded by a `VERTEX_LOOP`). Surface bulges between edges are not
//! added, so the box can be slightly small for domed B-spline faces.

use crate::curve::Curve;
use crate::ids::{CurveId, EdgeId, FaceId};
use crate::math::{BBox, Frame, Point3};
use crate::surface::Surface;
use crate::topology::Loop;
use crate::{Geometry, Topology};

/// Samples per full turn used for arcs.
const ARC_SAMPLES_PER_TURN: f64 = 64.0;

/// Box of one edge.
pub fn edge_bbox(geo: &Geometry, topo: &Topology, edge: EdgeId) -> BBox {
    let e = &topo.edges[edge.index()];
    let mut b = BBox::EMPTY;
    let a = topo.vertices[e.start.index()].point;
    let z = topo.vertices[e.end.index()].point;
    b.add(a);
    b.add(z);
    if let Some(c) = e.curve {
        let (from, to) = if e.same_sense { (a, z) } else { (z, a) };
        add_curve(geo, c, from, to, e.start == e.end, &mut b, 0);
    }
    b
}

fn add_curve(geo: &Geometry, c: CurveId, from: Point3, to: Point3, closed: bool, b: &mut BBox, depth: u32) {
    if depth > 8 {
        return;
    }
    let Some(curve) = geo.curves.get(c.index()) else { return };
    match curve {
        Curve::Surface(sc) => add_curve(geo, sc.curve_3d, from, to, closed, b, depth + 1),
        Curve::Trimmed { basis, .. } => add_curve(geo, *basis, from, to, closed, b, depth + 1),
        Curve::Circle { frame, radius } => add_arc(frame, *radius, *radius, from, to, closed, b),
        Curve::Ellipse { frame, semi_axis_1, semi_axis_2 } => {
            add_arc(frame, *semi_axis_1, *semi_axis_2, from, to, closed, b)
        }
        Curve::BSpline(s) => s.control_points.iter().for_each(|&p| b.add(p)),
        Curve::Polyline(pts) => pts.iter().for_each(|&p| b.add(p)),
        Curve::Composite(segs) => {
            for s in segs {
                add_curve_all(geo, s.curve, b, depth + 1);
            }
        }
        _ => {}
    }
}

/// Adds a bound of a whole curve where one is cheap (used for composite segments).
fn add_curve_all(geo: &Geometry, c: CurveId, b: &mut BBox, depth: u32) {
    if depth > 8 {
        return;
    }
    match geo.curves.get(c.index()) {
        Some(Curve::BSpline(s)) => s.control_points.iter().for_each(|&p| b.add(p)),
        Some(Curve::Polyline(pts)) => pts.iter().for_each(|&p| b.add(p)),
        Some(Curve::Trimmed { basis, .. }) => add_curve_all(geo, *basis, b, depth + 1),
        Some(Curve::Surface(sc)) => add_curve_all(geo, sc.curve_3d, b, depth + 1),
        _ => {}
    }
}

fn add_arc(frame: &Frame, a: f64, bb: f64, from: Point3, to: Point3, closed: bool, b: &mut BBox) {
    let angle = |p: Point3| {
        let d = p - frame.origin;
        (d.dot(frame.y) / bb).atan2(d.dot(frame.x) / a)
    };
    let t0 = angle(from);
    let mut t1 = angle(to);
    if closed {
        t1 = t0 + std::f64::consts::TAU;
    } else {
        while t1 <= t0 {
            t1 += std::f64::consts::TAU;
        }
    }
    let n = (((t1 - t0) / std::f64::consts::TAU) * ARC_SAMPLES_PER_TURN).ceil().max(1.0) as usize;
    for i in 0..=n {
        let t = t0 + (t1 - t0) * i as f64 / n as f64;
        b.add(frame.at(a * t.cos(), bb * t.sin(), 0.0));
    }
}

/// Box of one face from its boundary (see the module docs).
pub fn face_bbox(geo: &Geometry, topo: &Topology, face: FaceId) -> BBox {
    let f = &topo.faces[face.index()];
    let mut b = BBox::EMPTY;
    let mut has_edges = false;
    for bound in &f.bounds {
        match &bound.lp {
            Loop::Edges(es) => {
                for oe in es {
                    has_edges = true;
                    b.union(&edge_bbox(geo, topo, oe.edge));
                }
            }
            Loop::Vertex(v) => b.add(topo.vertices[v.index()].point),
            Loop::Poly(pts) => {
                has_edges = true;
                pts.iter().for_each(|&p| b.add(p));
            }
        }
    }
    if !has_edges {
        if let Some(s) = f.surface {
            b.union(&closed_surface_bbox(geo, s));
        }
    }
    b
}

fn closed_surface_bbox(geo: &Geometry, s: crate::ids::SurfaceId) -> BBox {
    let mut b = BBox::EMPTY;
    let (frame, r_in_plane, r_axis) = match geo.surfaces.get(s.index()) {
        Some(Surface::Sphere { frame, radius }) => (frame, *radius, *radius),
        Some(Surface::Torus { frame, major_radius, minor_radius, .. }) => {
            (frame, major_radius + minor_radius, *minor_radius)
        }
        _ => return b,
    };
    for (x, y, z) in [(1.0, 0.0, 0.0), (-1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, -1.0, 0.0)] {
        for zz in [-1.0, 1.0] {
            b.add(frame.at(x * r_in_plane, y * r_in_plane, (z + zz) * r_axis));
        }
    }
    b
}
