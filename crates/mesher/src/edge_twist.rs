//! The turn of the surface normals along an edge. An edge's own tangent can run straight while
//! the faces on either side twist about it: a fillet that tapers into a corner, a helix on a
//! cylinder. A face cannot split its boundary sides (its neighbour shares them), so a boundary
//! side whose surface normals turn by more than the angle leaves a triangle that leans across
//! the whole turn, and the interior points beside it fold over (`pythonocc_cylinder_block`'s
//! tapering fillets: a 3.7 mm side along which the normal turned 46°). The edge sampler holds
//! the turn between neighbouring samples to the angle on every surface the edge lies on, as it
//! holds the tangent's.

use crate::edge_sampler::angle_between;
use nurbs::{FaceId, Geometry, InversionOptions, Model, Surface, SurfaceId, SurfaceInversion, Vec3};
use rustc_hash::FxHashMap;

/// A side shorter than this fraction of the chord is not asked to turn less than the angle, by
/// the edge sampler against the surfaces (here) and by the faces' refinement (`held_to_angle`):
/// across a crease inside a B-spline surface (a C0 knot) the normal jumps, and splitting there
/// would pile samples into the crease.
pub(crate) const MIN_TURN_SIDE: f64 = 0.1;

/// A foot further than this many chords from the edge's point is not taken for its normal (an
/// edge lying that far off its surface).
const FOOT_REACH: f64 = 2.0;

/// Newton's foot from a neighbouring sample's (u,v) is taken when it lies within this fraction
/// of the chord of the point, or within twice the neighbour's own distance (an edge lying a
/// file's tolerance off its surface): otherwise it may have landed on another sheet (a thin
/// fin) or stopped at a closed surface's boundary, and the global search decides.
const NEWTON_ACCEPT: f64 = 1e-3;

/// A point where one partial derivative is below this fraction of the other is singular (a pole,
/// an apex): its normal depends on the direction of approach and is not compared (nor held to
/// the angle by the faces' refinement).
pub(crate) const SINGULAR_DERIVATIVE: f64 = 1e-6;

/// For each edge of the model (by index), the curved surfaces of the faces that use it, each
/// once. Planes are left out: their normal does not turn.
pub(crate) fn edge_surfaces(model: &Model) -> Vec<Vec<SurfaceId>> {
    let geo = &model.geometry;
    let mut out: Vec<Vec<SurfaceId>> = vec![Vec::new(); model.topology.edges.len()];
    for (i, face) in model.topology.faces.iter().enumerate() {
        let Some(s) = face.surface else { continue };
        if matches!(geo.surfaces.get(geo.basis_surface(s).index()), Some(Surface::Plane { .. }) | None) {
            continue;
        }
        for e in model.topology.face_edges(FaceId::from_index(i)) {
            if let Some(list) = out.get_mut(e.index()) {
                if !list.contains(&s) {
                    list.push(s);
                }
            }
        }
    }
    out
}

/// One surface's foot of a sample: its (u,v), its distance from the sample, and its unit normal
/// where the parametrisation is regular.
#[derive(Clone, Copy)]
struct Foot {
    uv: (f64, f64),
    distance: f64,
    normal: Option<Vec3>,
}

/// The normals of an edge's surfaces at its samples, each found once (by curve parameter), from
/// the foot of a neighbouring sample.
pub(crate) struct Twist<'a> {
    geo: &'a Geometry,
    surfaces: &'a [SurfaceId],
    chord: f64,
    feet: FxHashMap<u64, Vec<Option<Foot>>>,
    /// Per surface: no foot was found for a sample (the edge lies off it): it is not asked again
    /// for this edge, each sample of which would otherwise search it whole.
    lost: Vec<bool>,
    /// The curve parameter at the start of the edge's range, and per surface the global
    /// search's foot of the point there, found beforehand (`crate::edge_prep`).
    start: Option<(f64, &'a [Option<SurfaceInversion>])>,
}

impl<'a> Twist<'a> {
    /// For the edge lying on `surfaces`, discretised to `chord` (model units).
    pub fn new(geo: &'a Geometry, surfaces: &'a [SurfaceId], chord: f64) -> Twist<'a> {
        Twist { geo, surfaces, chord, feet: FxHashMap::default(), lost: vec![false; surfaces.len()], start: None }
    }

    /// Takes the feet at parameter `t`, per surface, from `feet` (the global search's, as
    /// [`Geometry::invert_surface`] without a hint gives them) instead of searching again.
    pub fn starting_at(mut self, t: f64, feet: &'a [Option<SurfaceInversion>]) -> Twist<'a> {
        if feet.len() == self.surfaces.len() {
            self.start = Some((t, feet));
        }
        self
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
        let hints: Vec<Option<Foot>> = match self.feet.get(&near.to_bits()) {
            Some(f) => f.clone(),
            None => vec![None; self.surfaces.len()],
        };
        let opts = InversionOptions::default();
        let (geo, chord) = (self.geo, self.chord);
        // The feet found beforehand at the range's start, which a search without a hint gives.
        let known = self.start.filter(|(at, _)| at.to_bits() == t.to_bits()).map(|(_, f)| f);
        let feet: Vec<Option<Foot>> = self
            .surfaces
            .iter()
            .zip(hints)
            .zip(self.lost.iter_mut())
            .enumerate()
            .map(|(i, ((&s, hint), lost))| {
                if *lost {
                    return None;
                }
                let local = hint.and_then(|h| {
                    let accept = (NEWTON_ACCEPT * chord).max(2.0 * h.distance);
                    geo.surface_foot_near(s, p, h.uv, &opts).ok().flatten().filter(|f| f.distance <= accept)
                });
                let found = local.or_else(|| {
                    let inv = match (hint, known) {
                        (None, Some(k)) => k[i],
                        _ => geo.invert_surface(s, p, hint.map(|h| h.uv), &opts).ok(),
                    };
                    inv.filter(|f| f.distance <= FOOT_REACH * chord)
                });
                let Some(inv) = found else {
                    *lost = true;
                    return None;
                };
                let sp = geo.surface_point(s, inv.u, inv.v).ok()?;
                let (a, b) = (sp.du.length(), sp.dv.length());
                let regular = a > SINGULAR_DERIVATIVE * b && b > SINGULAR_DERIVATIVE * a;
                Some(Foot { uv: (inv.u, inv.v), distance: inv.distance, normal: regular.then_some(sp.normal) })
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
                (Some(n0), Some(n1)) => Some(angle_between(n0, n1)),
                _ => None,
            })
            .fold(0.0, f64::max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nurbs::{Bound, EntityId, Face, Frame, Loop, OrientedEdge};

    /// A cylinder's face bounded by a seam edge (used twice) and a plane's face sharing another
    /// edge: the seam lists the cylinder once, and the plane is listed nowhere.
    #[test]
    fn edges_list_their_curved_surfaces_once() {
        let mut m = Model::default();
        m.geometry.surfaces.push(Surface::Cylinder { frame: Frame::default(), radius: 1.0 });
        m.geometry.surfaces.push(Surface::Plane { frame: Frame::default() });
        m.geometry.surface_entities.extend([EntityId(1), EntityId(2)]);
        for _ in 0..2 {
            m.topology.edges.push(nurbs::Edge {
                entity: EntityId(3),
                start: nurbs::VertexId(0),
                end: nurbs::VertexId(0),
                curve: None,
                same_sense: true,
            });
        }
        let oe = |e: u32, orientation: bool| OrientedEdge { edge: nurbs::EdgeId(e), orientation };
        let bound = |es: Vec<OrientedEdge>| Bound {
            entity: EntityId(6),
            lp: Loop::Edges(es),
            orientation: true,
            is_outer: true,
        };
        let face = |entity: u64, s: u32, es: Vec<OrientedEdge>| Face {
            entity: EntityId(entity),
            name: String::new(),
            surface: Some(SurfaceId(s)),
            same_sense: true,
            bounds: vec![bound(es)],
            colour: None,
        };
        m.topology.faces.push(face(4, 0, vec![oe(0, true), oe(1, true), oe(0, false)]));
        m.topology.faces.push(face(5, 1, vec![oe(1, false)]));
        assert_eq!(edge_surfaces(&m), vec![vec![SurfaceId(0)], vec![SurfaceId(0)]]);
    }
}
