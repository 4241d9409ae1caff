//! Validity and distortion of one chart's candidate flattening: flips, boundary
//! self-intersection (a flip-free map of a disk with a simple boundary is injective),
//! area-weighted mean quasi-conformal error and area distortion.

use crate::geom::{area3, jacobian_singular_values, orient2, signed_area2, V2, V3};
use crate::mesh_topology::Topology;

/// A ratio above this (or below its inverse) is clamped, so that means stay finite.
pub(crate) const MAX_RATIO: f64 = 1e6;

/// Quality of a candidate.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Quality {
    /// No flipped or collapsed triangle and no boundary self-intersection.
    pub valid: bool,
    /// Area-weighted mean σ₁/σ₂.
    pub qc: f64,
    /// Area-weighted mean max(r, 1/r) of the area ratio after normalising the chart's scale.
    pub area_distortion: f64,
    /// 3D area.
    pub area_3d: f64,
    /// UV area.
    pub area_uv: f64,
}

/// Evaluates `uv` (per corner of `topo.triangles`) against the 3D `positions` (per corner).
pub(crate) fn evaluate(topo: &Topology, p3: &[[V3; 3]], uv: &[[V2; 3]]) -> Quality {
    let mut valid = true;
    let (mut a3, mut auv) = (0.0, 0.0);
    let mut areas = Vec::with_capacity(uv.len());
    for (p, q) in p3.iter().zip(uv) {
        let a = area3(p[0], p[1], p[2]);
        let o = orient2(q[0], q[1], q[2]);
        if o < 0.0 || (o == 0.0 && a > 0.0) || q.iter().flatten().any(|x| !x.is_finite()) {
            valid = false;
        }
        let s = signed_area2(q[0], q[1], q[2]);
        a3 += a;
        auv += s;
        areas.push((a, s));
    }
    let (mut qc, mut ad, mut w) = (0.0, 0.0, 0.0);
    let norm = if auv > 0.0 && a3 > 0.0 { a3 / auv } else { 1.0 };
    for ((p, q), &(a, s)) in p3.iter().zip(uv).zip(&areas) {
        if a <= 0.0 {
            continue;
        }
        let k = match jacobian_singular_values(*p, *q) {
            Some((s1, s2, _)) if s2 > 0.0 => (s1 / s2).min(MAX_RATIO),
            _ => MAX_RATIO,
        };
        let r = (s.max(0.0) * norm / a).clamp(1.0 / MAX_RATIO, MAX_RATIO);
        qc += a * k;
        ad += a * r.max(1.0 / r);
        w += a;
    }
    let (qc, ad) = if w > 0.0 { (qc / w, ad / w) } else { (1.0, 1.0) };
    if valid {
        valid = !boundary_self_intersects(topo, uv);
    }
    Quality { valid, qc, area_distortion: ad, area_3d: a3, area_uv: auv }
}

/// UV boundary segments: topological boundary half-edges, plus both sides of every interior
/// edge whose two triangles disagree on the (u,v) of its ends.
pub(crate) fn uv_boundary(topo: &Topology, uv: &[[V2; 3]]) -> Vec<[V2; 2]> {
    let mut segs = Vec::new();
    for lp in &topo.loops {
        for h in lp {
            let q = uv[h.tri as usize];
            segs.push([q[h.slot as usize], q[(h.slot as usize + 1) % 3]]);
        }
    }
    for &(ta, ka, tb, kb) in &topo.interior {
        let (qa, qb) = (uv[ta as usize], uv[tb as usize]);
        let (ka, kb) = (ka as usize, kb as usize);
        let (a0, a1) = (qa[ka], qa[(ka + 1) % 3]);
        let (b0, b1) = (qb[kb], qb[(kb + 1) % 3]);
        if a0 != b1 || a1 != b0 {
            segs.push([a0, a1]);
            segs.push([b0, b1]);
        }
    }
    segs
}

fn boundary_self_intersects(topo: &Topology, uv: &[[V2; 3]]) -> bool {
    let segs = uv_boundary(topo, uv);
    crate::segments::any_proper_intersection(&segs)
}
