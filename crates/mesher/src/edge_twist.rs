//! The turn of the surface normals along an edge. An edge's own tangent can run straight while
//! the faces on either side twist about it: a fillet that tapers into a corner, a helix on a
//! cylinder. A face cannot split its boundary sides (its neighbour shares them), so a boundary
//! side whose surface normals turn by more than the angle leaves a triangle that leans across
//! the whole turn, and the interior points beside it fold over (`pythonocc_cylinder_block`'s
//! tapering fillets: a 3.7 mm side along which the normal turned 46°). The edge sampler holds
//! the turn between neighbouring samples to the angle on every surface the edge lies on, as it
//! holds the tangent's.

use nurbs::{Geometry, InversionOptions, Loop, Model, Surface, SurfaceId, Vec3};
use rustc_hash::FxHashMap;

/// A side shorter than this fraction of the chord is not asked to turn less than the angle: the
/// faces' refinement holds its sides to the same (`held_to_angle`). Across a crease inside a
/// B-spline surface (a C0 knot) the normal jumps, and splitting there would pile samples into
/// the crease.
pub(crate) const MIN_TWIST_PIECE: f64 = 0.1;

/// A foot further than this many chords from the edge's point is not taken for its normal: a
/// local search can land on another sheet of the surface, and the global one is tried instead.
const FOOT_REACH: f64 = 2.0;

/// A point where one partial derivative is below this fraction of the other is singular (a pole,
/// an apex): its normal depends on the direction of approach and is not compared.
const SINGULAR_DERIVATIVE: f64 = 1e-6;

/// For each edge of the model (by index), the curved surfaces of the faces that use it, each
/// once. Planes are left out: their normal does not turn.
pub fn edge_surfaces(model: &Model) -> Vec<Vec<SurfaceId>> {
    let geo = &model.geometry;
    let mut out: Vec<Vec<SurfaceId>> = vec![Vec::new(); model.topology.edges.len()];
    for face in &model.topology.faces {
        let Some(s) = face.surface else { continue };
        if matches!(geo.surfaces.get(geo.basis_surface(s).index()), Some(Surface::Plane { .. }) | None) {
            continue;
        }
        for b in &face.bounds {
            if let Loop::Edges(es) = &b.lp {
                for oe in es {
                    if let Some(list) = out.get_mut(oe.edge.index()) {
                        if !list.contains(&s) {
                            list.push(s);
                        }
                    }
                }
            }
        }
    }
    out
}

/// One surface's foot of a sample: its (u,v), and its unit normal where the parametrisation is
/// regular.
#[derive(Clone, Copy)]
struct Foot {
    uv: (f64, f64),
    normal: Option<Vec3>,
}

/// The normals of an edge's surfaces at its samples, each found once (by curve parameter), from
/// the (u,v) of a neighbouring sample.
pub(crate) struct Twist<'a> {
    geo: &'a Geometry,
    surfaces: &'a [SurfaceId],
    reach: f64,
    feet: FxHashMap<u64, Vec<Option<Foot>>>,
}

impl<'a> Twist<'a> {
    /// For the edge lying on `surfaces`, discretised to `chord` (model units).
    pub fn new(geo: &'a Geometry, surfaces: &'a [SurfaceId], chord: f64) -> Twist<'a> {
        Twist { geo, surfaces, reach: FOOT_REACH * chord, feet: FxHashMap::default() }
    }

    /// True when there is nothing to measure (no curved surface).
    pub fn is_empty(&self) -> bool {
        self.surfaces.is_empty()
    }

    /// The feet at parameter `t` (curve point `p`), found from those at `near` when known.
    fn feet_at(&mut self, t: f64, p: Vec3, near: f64) -> Vec<Option<Foot>> {
        if let Some(f) = self.feet.get(&t.to_bits()) {
            return f.clone();
        }
        let hints: Vec<Option<(f64, f64)>> = match self.feet.get(&near.to_bits()) {
            Some(f) => f.iter().map(|x| x.map(|x| x.uv)).collect(),
            None => vec![None; self.surfaces.len()],
        };
        let opts = InversionOptions::default();
        let feet: Vec<Option<Foot>> = self
            .surfaces
            .iter()
            .zip(hints)
            .map(|(&s, hint)| {
                let local = hint.and_then(|h| self.geo.surface_foot_near(s, p, h, &opts).ok().flatten());
                let inv = match local {
                    Some(f) if f.distance <= self.reach => f,
                    _ => self.geo.invert_surface(s, p, hint, &opts).ok().filter(|f| f.distance <= self.reach)?,
                };
                let sp = self.geo.surface_point(s, inv.u, inv.v).ok()?;
                let (a, b) = (sp.du.length(), sp.dv.length());
                let regular = a > SINGULAR_DERIVATIVE * b && b > SINGULAR_DERIVATIVE * a;
                Some(Foot { uv: (inv.u, inv.v), normal: regular.then_some(sp.normal) })
            })
            .collect();
        self.feet.insert(t.to_bits(), feet.clone());
        feet
    }

    /// The largest turn (radians) of one surface's normal between the samples at `t0` (point
    /// `p0`, measured first) and `t1` (`p1`), over the surfaces regular at both.
    pub fn turn(&mut self, (t0, p0): (f64, Vec3), (t1, p1): (f64, Vec3)) -> f64 {
        let a = self.feet_at(t0, p0, t1);
        let b = self.feet_at(t1, p1, t0);
        a.iter()
            .zip(&b)
            .filter_map(|(x, y)| match (x.and_then(|x| x.normal), y.and_then(|y| y.normal)) {
                (Some(n0), Some(n1)) => Some(n0.cross(n1).length().atan2(n0.dot(n1))),
                _ => None,
            })
            .fold(0.0, f64::max)
    }
}
