//! Meshing a shell: faces share the edge polylines, and vertices are welded by topological
//! identity (a B-rep vertex, or the k-th point of an edge's polyline), never by distance. A closed
//! shell whose faces all mesh is therefore a closed 2-manifold.
//!
//! **Status:** planar faces (no interior points, as DESIGN.md asks) and curved faces whose
//! loops close in (u,v) and avoid poles: meshed in the metric-scaled parameter plane and refined
//! to the chord and angle. Loops that wind around a periodic direction without a seam edge,
//! loops through a pole or apex, and faces bounded only by their natural boundary are reported
//! as not meshed yet.

use crate::edge_sampler::{EdgeBounds, EdgePolyline};
use crate::MeshError;
use nurbs::{EdgeId, FaceId, InversionOptions, Loop, Model, ShellId, Surface, Vec3, VertexId};
use spade::{ConstrainedDelaunayTriangulation, Point2, Triangulation};
use std::collections::HashMap;

/// A mesh of one shell.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ShellMesh {
    /// The shell.
    pub shell: Option<ShellId>,
    /// Vertex positions (model units).
    pub positions: Vec<Vec3>,
    /// Triangles, counter-clockwise seen from outside the shell (the faces' outward side).
    pub triangles: Vec<[u32; 3]>,
    /// The B-rep face of each triangle.
    pub face_of_triangle: Vec<FaceId>,
    /// Faces that could not be meshed, with the reason.
    pub failures: Vec<(FaceId, MeshError)>,
}

/// Topological identity of a mesh vertex.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
enum Key {
    Vertex(VertexId),
    EdgePoint(EdgeId, u32),
    FacePoint(FaceId, u32),
}

/// A loop as mesh-vertex keys and 3D points, in the loop's direction, without the closing repeat.
fn loop_points(model: &Model, lp: &Loop, polylines: &[Option<EdgePolyline>]) -> Result<Vec<(Key, Vec3)>, String> {
    let topo = &model.topology;
    let mut out: Vec<(Key, Vec3)> = Vec::new();
    match lp {
        Loop::Edges(oes) => {
            for oe in oes {
                let e = &topo.edges[oe.edge.index()];
                let pl = polylines
                    .get(oe.edge.index())
                    .and_then(Option::as_ref)
                    .ok_or_else(|| format!("edge {} has no discretisation", e.entity))?;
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
                for (j, &i) in idx.iter().enumerate() {
                    // Each edge contributes all but its last point; the next edge starts there.
                    if j + 1 < idx.len() {
                        out.push((key(i), pl.points[i]));
                    }
                }
            }
        }
        Loop::Vertex(v) => out.push((Key::Vertex(*v), topo.vertices[v.index()].point)),
        Loop::Poly(_) => return Err("faceted faces are not meshed yet".into()),
    }
    Ok(out)
}

type Cdt = ConstrainedDelaunayTriangulation<Point2<f64>>;
type InnerFace = spade::handles::FixedFaceHandle<spade::handles::InnerTag>;

/// The triangles inside the face's loops, found topologically: a flood fill from the convex
/// hull that toggles inside/outside on crossing a constraint (boundary) edge. No floating-point
/// point-in-polygon test, so slivers along the boundary are classified exactly.
fn inside_faces(cdt: &Cdt) -> std::collections::HashSet<InnerFace> {
    use std::collections::{HashSet, VecDeque};
    let mut seen: HashSet<InnerFace> = HashSet::new();
    let mut inside: HashSet<InnerFace> = HashSet::new();
    let mut queue: VecDeque<(InnerFace, bool)> = VecDeque::new();
    for e in cdt.convex_hull() {
        // `convex_hull` edges have the outer face on their left; the inner face is across.
        if let Some(f) = e.rev().face().as_inner() {
            let fixed = f.fix();
            if seen.insert(fixed) {
                queue.push_back((fixed, cdt.is_constraint_edge(e.as_undirected().fix())));
            }
        }
    }
    while let Some((f, is_in)) = queue.pop_front() {
        if is_in {
            inside.insert(f);
        }
        for e in cdt.face(f).adjacent_edges() {
            if let Some(n) = e.rev().face().as_inner() {
                let fixed = n.fix();
                if seen.insert(fixed) {
                    queue.push_back((fixed, is_in ^ cdt.is_constraint_edge(e.as_undirected().fix())));
                }
            }
        }
    }
    inside
}

/// A boundary point of a face: its weld key, 3D position and (u,v).
type LoopPoint = (Key, Vec3, (f64, f64));

/// Whether the face normal is −S_u×S_v according to its outer loop: the loop of largest
/// (u,v) area, traversed as its bound's orientation says. `None` for a degenerate loop.
fn loop_says_reversed(loops: &[Vec<LoopPoint>], forward: &[bool]) -> Option<bool> {
    let area = |l: &[LoopPoint]| {
        let n = l.len();
        (0..n).map(|i| (l[i].2 .0 * l[(i + 1) % n].2 .1 - l[(i + 1) % n].2 .0 * l[i].2 .1) * 0.5).sum::<f64>()
    };
    let (i, a) = loops.iter().enumerate().map(|(i, l)| (i, area(l))).max_by(|x, y| x.1.abs().total_cmp(&y.1.abs()))?;
    if a == 0.0 || !a.is_finite() {
        return None;
    }
    let ccw = (a > 0.0) == forward.get(i).copied().unwrap_or(true);
    Some(!ccw)
}

/// Most refinement points one face may receive (a guard against runaway refinement).
const MAX_FACE_POINTS: usize = 200_000;
/// Refinement passes (each inserts a point into every triangle still out of bounds).
const MAX_PASSES: usize = 48;

/// Triangulates one face into `mesh`, welding through `index`. Planar faces get no interior
/// points. Other faces are meshed in their (u,v) domain scaled by the surface metric, and refined
/// by inserting triangle centroids until each triangle's centroid and edge midpoints lie within
/// the chord of the exact surface and the normals at its corners within the angle.
#[allow(clippy::too_many_arguments)]
fn mesh_face(
    model: &Model,
    face: FaceId,
    flip: bool,
    polylines: &[Option<EdgePolyline>],
    bounds: &EdgeBounds,
    index: &mut HashMap<Key, u32>,
    mesh: &mut ShellMesh,
) -> Result<(), String> {
    let f = &model.topology.faces[face.index()];
    let s = f.surface.ok_or("no surface")?;
    let geo = &model.geometry;
    let plane = match &geo.surfaces[s.index()] {
        Surface::Plane { frame } => Some(*frame),
        _ => None,
    };
    let dom = geo.surface_domain(s).map_err(|e| e.to_string())?;
    let opts = InversionOptions::default();
    // Boundary loops in (u,v): planes by projection, others by inversion from the previous
    // point, which keeps a loop continuous across periodic seams.
    let mut loops: Vec<Vec<LoopPoint>> = Vec::new();
    let mut loop_flags: Vec<bool> = Vec::new();
    for b in &f.bounds {
        let pts = loop_points(model, &b.lp, polylines)?;
        if pts.len() < 3 {
            continue; // a vertex loop or a degenerate loop bounds no area
        }
        loop_flags.push(b.orientation);
        let mut out = Vec::with_capacity(pts.len());
        let mut hint: Option<(f64, f64)> = None;
        for (k, p) in pts {
            let uv = match plane {
                Some(fr) => {
                    let d = p - fr.origin;
                    (d.dot(fr.x), d.dot(fr.y))
                }
                None => {
                    let inv = geo.invert_surface(s, p, hint, &opts).map_err(|e| e.to_string())?;
                    if inv.distance > 10.0 * bounds.chord {
                        return Err(format!("a boundary point lies {} off the surface", inv.distance));
                    }
                    (inv.u, inv.v)
                }
            };
            hint = Some(uv);
            out.push((k, p, uv));
        }
        for (per, pick) in [(dom.u_period, 0usize), (dom.v_period, 1usize)] {
            if let Some(per) = per {
                let c = |q: (f64, f64)| if pick == 0 { q.0 } else { q.1 };
                let closing = c(out[0].2) - c(out[out.len() - 1].2);
                if closing.abs() > 0.5 * per {
                    return Err("a loop winds around a periodic direction (no seam edge): not meshed yet".into());
                }
            }
        }
        if !dom.collapsed_u.is_empty() || !dom.collapsed_v.is_empty() {
            let near_pole = out.iter().any(|(_, _, (u, v))| {
                dom.collapsed_u.iter().any(|x| (u - x).abs() < 1e-9)
                    || dom.collapsed_v.iter().any(|x| (v - x).abs() < 1e-9)
            });
            if near_pole {
                return Err("a loop touches a pole or apex: not meshed yet".into());
            }
        }
        loops.push(out);
    }
    if loops.is_empty() {
        return Err("no boundary loop encloses an area (natural boundaries are not meshed yet)".into());
    }
    // Inner loops into the outer loop's periodic window: a hole found one period away is moved
    // by whole periods into the outer loop's range; one that straddles the range's edge (a hole
    // across the seam) cannot be represented without splitting it.
    if loops.len() > 1 {
        let area = |l: &[LoopPoint]| {
            let n = l.len();
            (0..n).map(|i| l[i].2 .0 * l[(i + 1) % n].2 .1 - l[(i + 1) % n].2 .0 * l[i].2 .1).sum::<f64>().abs()
        };
        let outer = (0..loops.len()).max_by(|&a, &b| area(&loops[a]).total_cmp(&area(&loops[b]))).unwrap_or(0);
        for (per, pick) in [(dom.u_period, 0usize), (dom.v_period, 1usize)] {
            let Some(per) = per else { continue };
            let c = |q: &(f64, f64)| if pick == 0 { q.0 } else { q.1 };
            let range = |l: &[LoopPoint]| {
                l.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| (lo.min(c(&p.2)), hi.max(c(&p.2))))
            };
            let (lo, hi) = range(&loops[outer]);
            for (i, l) in loops.iter_mut().enumerate() {
                if i == outer {
                    continue;
                }
                let (a, b) = range(l);
                let mid = 0.5 * (a + b);
                let k = if mid < lo {
                    ((lo - mid) / per).ceil()
                } else if mid > hi {
                    -((mid - hi) / per).ceil()
                } else {
                    0.0
                };
                if k != 0.0 {
                    for p in l.iter_mut() {
                        if pick == 0 {
                            p.2 .0 += k * per;
                        } else {
                            p.2 .1 += k * per;
                        }
                    }
                }
                let (a, b) = range(l);
                if a < lo || b > hi {
                    return Err("a hole crosses the periodic seam: not meshed yet".into());
                }
            }
        }
    }
    // Metric scale: triangles well shaped in 3D.
    let (mut su, mut sv) = (1.0, 1.0);
    if plane.is_none() {
        let (mut a, mut b, mut n) = (0.0, 0.0, 0.0);
        for l in &loops {
            for (_, _, (u, v)) in l {
                let sp = geo.surface_point(s, *u, *v).map_err(|e| e.to_string())?;
                a += sp.du.length();
                b += sp.dv.length();
                n += 1.0;
            }
        }
        if a > 0.0 && b > 0.0 {
            (su, sv) = (a / n, b / n);
        }
    }
    let scaled = |(u, v): (f64, f64)| Point2::new(u * su, v * sv);
    let mut cdt: ConstrainedDelaunayTriangulation<Point2<f64>> = ConstrainedDelaunayTriangulation::new();
    let mut handle_key: HashMap<usize, Key> = HashMap::new();
    let mut pos: HashMap<usize, Vec3> = HashMap::new();
    for l in &loops {
        let mut handles = Vec::with_capacity(l.len());
        for (k, p, uv) in l {
            let h = cdt.insert(scaled(*uv)).map_err(|e| format!("point rejected by the triangulation: {e:?}"))?;
            if let Some(old) = handle_key.insert(h.index(), *k) {
                if old != *k {
                    return Err("two boundary points coincide in the parameter plane".into());
                }
            }
            pos.insert(h.index(), *p);
            handles.push(h);
        }
        for i in 0..handles.len() {
            let (a, b) = (handles[i], handles[(i + 1) % handles.len()]);
            if a == b {
                continue;
            }
            if !cdt.can_add_constraint(a, b) {
                return Err("boundary segments cross in the parameter plane".into());
            }
            cdt.add_constraint(a, b);
        }
    }
    let unscale = |p: Point2<f64>| (p.x / su, p.y / sv);
    if plane.is_none() {
        let mut added = 0usize;
        let mut normals: HashMap<usize, Vec3> = HashMap::new();
        for _ in 0..MAX_PASSES {
            let mut todo: Vec<Point2<f64>> = Vec::new();
            let inner = inside_faces(&cdt);
            for tri in cdt.inner_faces() {
                if !inner.contains(&tri.fix()) {
                    continue;
                }
                let vs = tri.vertices();
                let q: Vec<Point2<f64>> = vs.iter().map(|v| v.position()).collect();
                let c = Point2::new((q[0].x + q[1].x + q[2].x) / 3.0, (q[0].y + q[1].y + q[2].y) / 3.0);
                let p3: Vec<Vec3> = vs.iter().map(|v| pos[&v.fix().index()]).collect();
                let (cu, cv) = unscale(c);
                let sc = geo.surface_point(s, cu, cv).map_err(|e| e.to_string())?;
                let mut bad = (sc.point - (p3[0] + p3[1] + p3[2]) / 3.0).length() > bounds.chord;
                for k in 0..3 {
                    if bad {
                        break;
                    }
                    let m = Point2::new(0.5 * (q[k].x + q[(k + 1) % 3].x), 0.5 * (q[k].y + q[(k + 1) % 3].y));
                    let (mu, mv) = unscale(m);
                    let sm = geo.surface_point(s, mu, mv).map_err(|e| e.to_string())?;
                    bad = (sm.point - (p3[k] + p3[(k + 1) % 3]) * 0.5).length() > bounds.chord;
                }
                if !bad {
                    let mut ns = [Vec3::ZERO; 3];
                    for (n, v) in ns.iter_mut().zip(vs.iter()) {
                        let i = v.fix().index();
                        *n = match normals.get(&i) {
                            Some(n) => *n,
                            None => {
                                let (u, w) = unscale(v.position());
                                let n = geo.surface_point(s, u, w).map_err(|e| e.to_string())?.normal;
                                normals.insert(i, n);
                                n
                            }
                        };
                    }
                    let ang = |a: Vec3, b: Vec3| a.cross(b).length().atan2(a.dot(b));
                    bad = ang(ns[0], ns[1]) > bounds.angle
                        || ang(ns[1], ns[2]) > bounds.angle
                        || ang(ns[0], ns[2]) > bounds.angle;
                }
                if !bad {
                    bad = bounds.max_edge.is_some_and(|m| (0..3).any(|k| (p3[k] - p3[(k + 1) % 3]).length() > m));
                }
                if bad {
                    todo.push(c);
                }
            }
            if todo.is_empty() {
                break;
            }
            for c in todo {
                if added >= MAX_FACE_POINTS {
                    return Err(format!("refinement needs more than {MAX_FACE_POINTS} points"));
                }
                // A point on a constraint edge would split the boundary (a T-junction with the
                // neighbouring face): such a point is not inserted.
                if let spade::PositionInTriangulation::OnEdge(e) = cdt.locate(c) {
                    if cdt.is_constraint_edge(e.as_undirected()) {
                        continue;
                    }
                }
                let (u, v) = unscale(c);
                let sp = geo.surface_point(s, u, v).map_err(|e| e.to_string())?;
                let h = cdt.insert(c).map_err(|e| format!("point rejected by the triangulation: {e:?}"))?;
                if !handle_key.contains_key(&h.index()) && !pos.contains_key(&h.index()) {
                    pos.insert(h.index(), sp.point);
                    handle_key.insert(h.index(), Key::FacePoint(face, h.index() as u32));
                    added += 1;
                }
            }
        }
    }
    // The boundary must come out as it went in: every segment one constraint edge.
    let segments: usize = loops.iter().map(Vec::len).sum();
    if cdt.num_constraints() != segments {
        return Err(format!(
            "the triangulation split the boundary ({} constraints for {segments} segments)",
            cdt.num_constraints()
        ));
    }
    // The face's outward side. ISO 10303-42 puts the face on the left of its loops seen from
    // the face normal, so the outer loop (the largest in (u,v), with its bound's orientation)
    // running counter-clockwise in (u,v) means the normal is S_u × S_v. Valid files agree with
    // `same_sense`; where a file does not (an ASCON export), the loops win, because they are
    // what the neighbouring faces share. The shell's use of the face flips it again.
    let reverse = loop_says_reversed(&loops, &loop_flags).unwrap_or(!f.same_sense) ^ flip;
    let before = mesh.triangles.len();
    let inner = inside_faces(&cdt);
    for tri in cdt.inner_faces() {
        if !inner.contains(&tri.fix()) {
            continue;
        }
        let vs = tri.vertices();
        let mut ids = [0u32; 3];
        for (slot, v) in ids.iter_mut().zip(vs.iter()) {
            let i = v.fix().index();
            let key = *handle_key.get(&i).ok_or("unkeyed triangulation vertex")?;
            let next = mesh.positions.len() as u32;
            let id = *index.entry(key).or_insert(next);
            if id == next {
                mesh.positions.push(pos[&i]);
            }
            *slot = id;
        }
        if reverse {
            ids.swap(1, 2);
        }
        mesh.triangles.push(ids);
        mesh.face_of_triangle.push(face);
    }
    if mesh.triangles.len() == before {
        return Err("the face produced no triangle".into());
    }
    // Self-check of the face's triangulation in welded (key) space: a boundary segment is used
    // by as many triangles as the loops traverse it (twice for a seam), every other edge by
    // exactly two. Anything else (a doubly periodic face glued wrongly, a missing sliver) is
    // an error for this face rather than a hole in the shell.
    let mut expected: HashMap<(u32, u32), i64> = HashMap::new();
    for l in &loops {
        for i in 0..l.len() {
            let (a, b) = (l[i].0, l[(i + 1) % l.len()].0);
            if let (Some(&a), Some(&b)) = (index.get(&a), index.get(&b)) {
                *expected.entry((a.min(b), a.max(b))).or_default() += 1;
            }
        }
    }
    let mut used: HashMap<(u32, u32), i64> = HashMap::new();
    for t in &mesh.triangles[before..] {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            if a == b {
                return Err("a triangle collapses in 3D (two corners weld to one vertex)".into());
            }
            *used.entry((a.min(b), a.max(b))).or_default() += 1;
        }
    }
    for (e, n) in &used {
        let want = expected.get(e).copied().unwrap_or(2);
        if *n != want {
            return Err(format!("the triangulation uses an edge {n} times instead of {want}"));
        }
    }
    if expected.keys().any(|e| !used.contains_key(e)) {
        return Err("a boundary segment is not covered by a triangle".into());
    }
    Ok(())
}

/// Meshes the faces of a shell to the bounds; faces that cannot be meshed yet are reported.
pub fn mesh_shell(model: &Model, shell: ShellId, polylines: &[Option<EdgePolyline>], bounds: &EdgeBounds) -> ShellMesh {
    let mut mesh = ShellMesh { shell: Some(shell), ..ShellMesh::default() };
    let mut index: HashMap<Key, u32> = HashMap::new();
    for sf in model.topology.shell_faces(shell) {
        let entity = model.topology.faces[sf.face.index()].entity;
        // One face never sinks the shell: on an error, or a panic inside the triangulation (a
        // library bug on near-degenerate input), whatever the face added is rolled back.
        let (np, nt) = (mesh.positions.len(), mesh.triangles.len());
        let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            mesh_face(model, sf.face, !sf.orientation, polylines, bounds, &mut index, &mut mesh)
        }));
        let reason = match r {
            Ok(Ok(())) => continue,
            Ok(Err(reason)) => reason,
            Err(_) => "the triangulation panicked".to_string(),
        };
        mesh.positions.truncate(np);
        mesh.triangles.truncate(nt);
        mesh.face_of_triangle.truncate(nt);
        index.retain(|_, v| (*v as usize) < np);
        mesh.failures.push((sf.face, MeshError::Face { entity, reason }));
    }
    mesh
}
