//! Vertices, edges, loops, faces, shells and solids.

use super::{deref, Ctx, MapResult, Memo};
use crate::arena::{Entity, Param};
use nurbs::{
    Bound, Curve, CurveId, Edge, EdgeId, Face, FaceId, Loop, OrientedEdge, Point3, Shell, ShellFace, ShellId, Solid,
    SolidId, SolidKind, Surface, SurfaceId, Vertex, VertexId,
};

/// The largest gap between a boundary curve's ends, as a fraction of its extent, for the curve
/// to count as closed.
const CLOSED_GAP: f64 = 1e-4;

impl<'r, 'a> Ctx<'r, 'a> {
    fn vertex(&mut self, p: Option<Param<'r, 'a>>) -> MapResult<VertexId> {
        let e = deref(p, "vertex")?;
        match self.memoized(e, |cx, e| {
            if !e.is("VERTEX_POINT") {
                return Err(format!("{} is a {}, not a VERTEX_POINT", e.id(), e.type_name()));
            }
            let point = cx.point_param(e.args().get(1), "vertex geometry")?;
            cx.model.topology.vertices.push(Vertex { entity: e.id(), point });
            Ok(Memo::Vertex(cx.model.topology.vertices.len() as u32 - 1))
        })? {
            Memo::Vertex(i) => Ok(VertexId(i)),
            m => Err(format!("{} is not a vertex ({m:?})", e.id())),
        }
    }

    fn edge(&mut self, p: Option<Param<'r, 'a>>) -> MapResult<EdgeId> {
        let e = deref(p, "edge element")?;
        match self.memoized(e, |cx, e| {
            if !e.is("EDGE_CURVE") {
                return Err(format!("{} is a {}, not an EDGE_CURVE", e.id(), e.type_name()));
            }
            let a = e.args();
            let start = cx.vertex(a.get(1))?;
            let end = cx.vertex(a.get(2))?;
            let curve = match cx.curve(a.get(3), "edge geometry") {
                Ok(c) => Some(c),
                Err(m) => {
                    cx.warn(e, format!("edge kept without geometry: {m}"));
                    None
                }
            };
            let same_sense = a.get(4).and_then(|p| p.logical()).unwrap_or(true);
            cx.model.topology.edges.push(Edge { entity: e.id(), start, end, curve, same_sense });
            Ok(Memo::Edge(cx.model.topology.edges.len() as u32 - 1))
        })? {
            Memo::Edge(i) => Ok(EdgeId(i)),
            m => Err(format!("{} is not an edge ({m:?})", e.id())),
        }
    }

    fn face_loop(&mut self, e: Entity<'r, 'a>) -> MapResult<Loop> {
        let a = e.args();
        if e.is("EDGE_LOOP") {
            let list = a.get(1).and_then(|p| p.list()).ok_or("edge loop without edges")?;
            let mut edges = Vec::with_capacity(list.len());
            for p in list.iter() {
                let oe = deref(Some(p), "oriented edge")?;
                if oe.is("ORIENTED_EDGE") {
                    let oa = oe.args();
                    let edge = self.edge(oa.get(3))?;
                    let orientation = oa.get(4).and_then(|p| p.logical()).unwrap_or(true);
                    edges.push(OrientedEdge { edge, orientation });
                } else {
                    edges.push(OrientedEdge { edge: self.edge(Some(p))?, orientation: true });
                }
            }
            Ok(Loop::Edges(edges))
        } else if e.is("VERTEX_LOOP") {
            Ok(Loop::Vertex(self.vertex(a.get(1))?))
        } else if e.is("POLY_LOOP") {
            let list = a.get(1).and_then(|p| p.list()).ok_or("poly loop without points")?;
            let mut pts = Vec::with_capacity(list.len());
            for p in list.iter() {
                pts.push(self.point_param(Some(p), "polygon point")?);
            }
            Ok(Loop::Poly(pts))
        } else {
            Err(format!("unsupported loop type {}", e.type_name()))
        }
    }

    /// The bounds of a lone face on surface `s` read from entity `e`: for a
    /// `CURVE_BOUNDED_SURFACE`, each boundary curve becomes a loop with one edge per composite
    /// segment and a vertex at each joint (a joint may be a corner or a pole, which the mesher
    /// treats as a vertex of the B-rep). Empty for any other surface, whose natural boundary
    /// then bounds the face. With an implicit outer boundary the natural boundary stands and the
    /// boundaries (holes) are left out, with a warning. A boundary that cannot be read fails
    /// the whole face (a hole kept without its outer boundary would be meshed as the face).
    pub fn curve_bounds(&mut self, e: Entity<'r, 'a>, s: SurfaceId) -> MapResult<Vec<Bound>> {
        let Some(Surface::CurveBounded { boundaries, implicit_outer, .. }) =
            self.model.geometry.surfaces.get(s.index())
        else {
            return Ok(Vec::new());
        };
        let (boundaries, implicit_outer) = (boundaries.clone(), *implicit_outer);
        if implicit_outer {
            self.warn(e, "implicit outer boundary: the natural boundary bounds the face and its holes are left out");
            return Ok(Vec::new());
        }
        let mut bounds = Vec::with_capacity(boundaries.len());
        for c in boundaries {
            let lp = self.closed_curve_loop(c).map_err(|m| format!("boundary {m}"))?;
            bounds.push(Bound {
                entity: self.model.geometry.curve_entities[c.index()],
                lp,
                orientation: true,
                is_outer: false,
            });
        }
        Ok(bounds)
    }

    /// A loop along closed curve `c`: one edge per segment of a composite curve (segments of no
    /// length left out), with a vertex at each joint, or one closed edge along any other curve.
    fn closed_curve_loop(&mut self, c: CurveId) -> MapResult<Loop> {
        let geo = &self.model.geometry;
        let entity = geo.curve_entities[c.index()];
        // A curve's start, end and extent (the largest distance from its start over 8 samples).
        let ends = |c: CurveId| -> MapResult<(Point3, Point3, f64)> {
            let e = geo.curve_entities[c.index()];
            let dom = geo.curve_domain(c).map_err(|x| format!("{e}: {x}"))?;
            if !(dom.start.is_finite() && dom.end.is_finite()) {
                return Err(format!("{e} is unbounded"));
            }
            let at = |t: f64| geo.curve_point(c, t).map(|p| p.point).map_err(|x| format!("{e}: {x}"));
            let (p0, p1) = (at(dom.start)?, at(dom.end)?);
            let mut extent = (p1 - p0).length();
            for k in 1..8 {
                extent = extent.max((at(dom.start + (dom.end - dom.start) * k as f64 / 8.0)? - p0).length());
            }
            Ok((p0, p1, extent))
        };
        let (p0, p1, extent) = ends(c)?;
        let tol = CLOSED_GAP * extent;
        let apart = |a: Point3, b: Point3| {
            let gap = (a - b).length();
            (gap.is_nan() || gap > tol).then_some(gap)
        };
        if let Some(gap) = apart(p0, p1) {
            return Err(format!("{entity} is not closed (its ends are {gap:.3e} apart)"));
        }
        // (curve, runs in the curve's direction, where the loop enters it, where it leaves it)
        let mut pieces: Vec<(CurveId, bool, Point3, Point3)> = Vec::new();
        match &geo.curves[c.index()] {
            Curve::Composite(segs) if !segs.is_empty() => {
                for s in segs.clone() {
                    let (a, b, length) = ends(s.curve)?;
                    let (enter, leave) = if s.same_sense { (a, b) } else { (b, a) };
                    if length > tol || segs.len() == 1 {
                        pieces.push((s.curve, s.same_sense, enter, leave));
                    }
                }
            }
            _ => pieces.push((c, true, p0, p1)),
        }
        if pieces.is_empty() {
            return Err(format!("{entity} has no segment of any length"));
        }
        for (i, piece) in pieces.iter().enumerate() {
            let next = &pieces[(i + 1) % pieces.len()];
            if let Some(gap) = apart(piece.3, next.2) {
                let e = geo.curve_entities[next.0.index()];
                return Err(format!("{entity}: segment {e} starts {gap:.3e} from where the one before it ends"));
            }
        }
        let topo = &mut self.model.topology;
        let first = topo.vertices.len() as u32;
        for &(curve, _, p, _) in &pieces {
            let entity = self.model.geometry.curve_entities[curve.index()];
            topo.vertices.push(Vertex { entity, point: p });
        }
        let n = pieces.len() as u32;
        let mut edges = Vec::with_capacity(pieces.len());
        for (i, &(curve, same_sense, _, _)) in pieces.iter().enumerate() {
            let (from, to) = (VertexId(first + i as u32), VertexId(first + (i as u32 + 1) % n));
            let (start, end) = if same_sense { (from, to) } else { (to, from) };
            let entity = self.model.geometry.curve_entities[curve.index()];
            topo.edges.push(Edge { entity, start, end, curve: Some(curve), same_sense: true });
            edges.push(OrientedEdge { edge: EdgeId(topo.edges.len() as u32 - 1), orientation: same_sense });
        }
        Ok(Loop::Edges(edges))
    }

    /// A face (`ADVANCED_FACE`, `FACE_SURFACE`, faceted `FACE`); `ORIENTED_FACE` is unwrapped by
    /// the shell.
    pub fn face(&mut self, e: Entity<'r, 'a>) -> MapResult<FaceId> {
        match self.memoized(e, |cx, e| {
            let is_surface_face = e.is("ADVANCED_FACE") || e.is("FACE_SURFACE");
            if !is_surface_face && !e.is("FACE") {
                return Err(format!("{} is a {}, not a face", e.id(), e.type_name()));
            }
            let a = e.args();
            let name = a.get(0).and_then(|p| p.string()).unwrap_or_default();
            let mut bounds = Vec::new();
            if let Some(list) = a.get(1).and_then(|p| p.list()) {
                for p in list.iter() {
                    match cx.bound(Some(p)) {
                        Ok(b) => bounds.push(b),
                        Err(m) => cx.warn(e, format!("face bound skipped: {m}")),
                    }
                }
            }
            let (surface, same_sense) = if is_surface_face {
                let s = match cx.surface(a.get(2), "face geometry") {
                    Ok(s) => Some(s),
                    Err(m) => {
                        cx.warn(e, format!("face kept without geometry: {m}"));
                        None
                    }
                };
                (s, a.get(3).and_then(|p| p.logical()).unwrap_or(true))
            } else {
                (None, true)
            };
            cx.model.topology.faces.push(Face { entity: e.id(), name, surface, same_sense, bounds, colour: None });
            Ok(Memo::Face(cx.model.topology.faces.len() as u32 - 1))
        })? {
            Memo::Face(i) => Ok(FaceId(i)),
            m => Err(format!("{} is not a face ({m:?})", e.id())),
        }
    }

    fn bound(&mut self, p: Option<Param<'r, 'a>>) -> MapResult<Bound> {
        let e = deref(p, "face bound")?;
        if !e.is("FACE_BOUND") && !e.is("FACE_OUTER_BOUND") {
            return Err(format!("{} is a {}, not a FACE_BOUND", e.id(), e.type_name()));
        }
        let a = e.args();
        let lp_e = deref(a.get(1), "bound loop")?;
        let lp = self.face_loop(lp_e)?;
        Ok(Bound {
            entity: e.id(),
            lp,
            orientation: a.get(2).and_then(|p| p.logical()).unwrap_or(true),
            is_outer: e.is("FACE_OUTER_BOUND"),
        })
    }

    /// A shell (`CLOSED_SHELL`, `OPEN_SHELL`, `CONNECTED_FACE_SET`, or an oriented one; the
    /// orientation flag of an oriented shell is returned alongside).
    pub fn shell(&mut self, p: Option<Param<'r, 'a>>) -> MapResult<(ShellId, bool)> {
        let e = deref(p, "shell")?;
        if e.is("ORIENTED_CLOSED_SHELL") || e.is("ORIENTED_OPEN_SHELL") {
            let a = e.args();
            let (inner, o) = self.shell(a.get(2))?;
            let orientation = a.get(3).and_then(|p| p.logical()).unwrap_or(true);
            return Ok((inner, o == orientation));
        }
        match self.memoized(e, |cx, e| {
            let closed = e.is("CLOSED_SHELL");
            if !closed && !e.is("OPEN_SHELL") && !e.is("CONNECTED_FACE_SET") {
                return Err(format!("{} is a {}, not a shell", e.id(), e.type_name()));
            }
            let list = e.args().get(1).and_then(|p| p.list()).ok_or("shell without faces")?;
            let mut faces = Vec::with_capacity(list.len());
            for p in list.iter() {
                let r = deref(Some(p), "shell face").and_then(|fe| {
                    if fe.is("ORIENTED_FACE") {
                        let fa = fe.args();
                        let inner = deref(fa.get(2), "face element")?;
                        let orientation = fa.get(3).and_then(|p| p.logical()).unwrap_or(true);
                        Ok(ShellFace { face: cx.face(inner)?, orientation })
                    } else {
                        Ok(ShellFace { face: cx.face(fe)?, orientation: true })
                    }
                });
                match r {
                    Ok(f) => faces.push(f),
                    Err(m) => cx.warn(e, format!("face skipped: {m}")),
                }
            }
            cx.model.topology.shells.push(Shell { entity: e.id(), faces, is_closed: closed, colour: None });
            Ok(Memo::Shell(cx.model.topology.shells.len() as u32 - 1))
        })? {
            Memo::Shell(i) => Ok((ShellId(i), true)),
            m => Err(format!("{} is not a shell ({m:?})", e.id())),
        }
    }

    /// A solid (`MANIFOLD_SOLID_BREP`, `BREP_WITH_VOIDS`, `FACETED_BREP`).
    pub fn solid(&mut self, e: Entity<'r, 'a>) -> MapResult<SolidId> {
        match self.memoized(e, |cx, e| {
            let kind = if e.is("BREP_WITH_VOIDS") {
                SolidKind::WithVoids
            } else if e.is("FACETED_BREP") {
                SolidKind::Faceted
            } else if e.is("MANIFOLD_SOLID_BREP") {
                SolidKind::Manifold
            } else {
                return Err(format!("{} is a {}, not a solid", e.id(), e.type_name()));
            };
            let a = e.args();
            let name = a.get(0).and_then(|p| p.string()).unwrap_or_default();
            let (outer, _) = cx.shell(a.get(1))?;
            let mut voids = Vec::new();
            if kind == SolidKind::WithVoids {
                if let Some(list) = a.get(2).and_then(|p| p.list()) {
                    for p in list.iter() {
                        match cx.shell(Some(p)) {
                            Ok((s, _)) => voids.push(s),
                            Err(m) => cx.warn(e, format!("void skipped: {m}")),
                        }
                    }
                }
            }
            cx.model.topology.solids.push(Solid { entity: e.id(), name, kind, outer, voids, colour: None });
            Ok(Memo::Solid(cx.model.topology.solids.len() as u32 - 1))
        })? {
            Memo::Solid(i) => Ok(SolidId(i)),
            m => Err(format!("{} is not a solid ({m:?})", e.id())),
        }
    }
}
