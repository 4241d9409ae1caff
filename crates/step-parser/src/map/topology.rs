//! Vertices, edges, loops, faces, shells and solids.

use super::{deref, Ctx, MapResult, Memo};
use crate::arena::{Entity, Param};
use nurbs::{
    Bound, Edge, EdgeId, Face, FaceId, Loop, OrientedEdge, Shell, ShellFace, ShellId, Solid, SolidId, SolidKind,
    Vertex, VertexId,
};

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
