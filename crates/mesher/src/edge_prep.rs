//! What discretising an edge needs that does not depend on the tolerances, found once per model
//! ([`crate::Prepared`]) and reused by every re-tessellation: the curved surfaces it lies on, its
//! curve's parameter range (its vertices inverted onto the curve), and the foot on each of those
//! surfaces of the curve's point at the range's start (a global search: the first sample has no
//! neighbour to start Newton from). On `occt_trj8_b1`, a B-spline part without pcurves, those
//! first searches were 1851 of the 7307 global surface searches of a tessellation, and the
//! vertices' inversions onto their curves a tenth of `occt_as1`'s mesh time.

use crate::edge_sampler::edge_range_wrapped;
use crate::edge_twist::edge_surfaces;
use crate::MeshError;
use nurbs::{CurveId, EdgeId, InversionOptions, Model, SurfaceId, SurfaceInversion};
use rayon::prelude::*;

/// An edge's curve and its parameter interval on it, in the curve's direction, with the length
/// to subtract from parameters past the domain's end (0 if none; see
/// [`crate::EdgePolyline::params`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct EdgeRange {
    pub curve: CurveId,
    pub start: f64,
    pub end: f64,
    pub wrap: f64,
}

/// One edge, prepared.
#[derive(Clone, Debug)]
pub(crate) struct EdgePrep {
    /// The curved surfaces of the faces using it (planes left out), each once.
    pub surfaces: Vec<SurfaceId>,
    /// Its parameter range, or why it has none; `None` when not prepared (an edge of no part
    /// prepared): [`EdgePrep::range`] finds it then.
    range: Option<Result<EdgeRange, MeshError>>,
    /// Per surface of `surfaces`, the foot of the curve's point at the range's start found by
    /// the global search (`None` where the search failed); empty when not prepared.
    pub start_feet: Vec<Option<SurfaceInversion>>,
}

impl EdgePrep {
    /// Prepares `edge`, lying on `surfaces`.
    pub fn new(model: &Model, edge: EdgeId, surfaces: Vec<SurfaceId>) -> EdgePrep {
        let range = edge_range_wrapped(model, edge);
        let geo = &model.geometry;
        let start_feet = match &range {
            Ok(r) => {
                let p = geo.curve_point(r.curve, r.start).ok().map(|c| c.point);
                let opts = InversionOptions::default();
                surfaces.iter().map(|&s| p.and_then(|p| geo.invert_surface(s, p, None, &opts).ok())).collect()
            }
            Err(_) => vec![None; surfaces.len()],
        };
        EdgePrep { surfaces, range: Some(range), start_feet }
    }

    /// The edge's parameter range (`edge` is the edge prepared): the one prepared, else found
    /// now.
    pub fn range(&self, model: &Model, edge: EdgeId) -> Result<EdgeRange, MeshError> {
        match &self.range {
            Some(r) => r.clone(),
            None => edge_range_wrapped(model, edge),
        }
    }

    /// An edge not prepared: its surfaces only.
    pub fn surfaces_only(surfaces: Vec<SurfaceId>) -> EdgePrep {
        EdgePrep { surfaces, range: None, start_feet: Vec::new() }
    }
}

/// Every edge of the model, by edge index, prepared (in parallel) where `wanted` (by edge
/// index), else with its surfaces only.
pub(crate) fn edge_preps(model: &Model, wanted: &[bool]) -> Vec<EdgePrep> {
    edge_surfaces(model)
        .into_par_iter()
        .enumerate()
        .map(|(i, s)| match wanted.get(i) {
            Some(true) => EdgePrep::new(model, EdgeId::from_index(i), s),
            _ => EdgePrep::surfaces_only(s),
        })
        .collect()
}
