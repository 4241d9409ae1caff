//! Validity and distortion of one chart's candidate flattening: flips, boundary
//! self-intersection (a flip-free map of a disk with a simple boundary is injective),
//! area-weighted mean quasi-conformal error and area distortion.

use crate::geom::{area3, jacobian_singular_values, orient2, signed_area2, V2, V3};
use crate::mesh_topology::Topology;

/// A ratio above this (or below its inverse) is clamped, so that means stay finite.
pub(crate) const MAX_RATIO: f64 = 1e6;
/// A triangle whose (u,v) is thinner than its 3D shape by more than this factor (aspect
/// 2·area / longest edge²) is collapsed, even when its orientation is still positive.
const MAX_THINNING: f64 = 1e3;
/// A candidate whose collapsed triangles carry more than this fraction of the 3D area is
/// invalid: its (u,v) area says nothing of the 3D area (the packing density would explode).
/// Below it (3D slivers squeezed further), the atlas-level check makes them their own charts
/// if they are at risk of flipping.
const MAX_COLLAPSED_FRACTION: f64 = 1e-4;
/// A candidate with a mean area distortion above this is invalid whatever its size (the
/// split for distortion only applies to large charts): a few triangles would take all the
/// (u,v) area and the packing density of the chart would explode.
pub(crate) const MAX_VALID_AREA_DISTORTION: f64 = 10.0;
/// A triangle whose share of the chart's (u,v) area exceeds its share of the 3D area by
/// more than this factor is inflated (a 3D sliver blown up by a degenerate native (u,v)).
const MAX_INFLATION: f64 = 1e3;
/// A candidate whose inflated triangles carry more than this fraction of the (u,v) area is
/// invalid: the area-weighted distortion (3D weights) does not see them, yet they would set
/// the chart's packing density and starve every other chart.
const MAX_INFLATED_FRACTION: f64 = 1e-2;

/// 2·area / longest edge² of a triangle (0 when degenerate).
fn aspect(a2: f64, l2max: f64) -> f64 {
    if l2max > 0.0 {
        a2 / l2max
    } else {
        0.0
    }
}

fn longest2_3(p: &[V3; 3]) -> f64 {
    (0..3).map(|k| dist2_3(p[k], p[(k + 1) % 3])).fold(0.0, f64::max)
}

fn longest2_2(q: &[V2; 3]) -> f64 {
    (0..3)
        .map(|k| {
            let (a, b) = (q[k], q[(k + 1) % 3]);
            (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)
        })
        .fold(0.0, f64::max)
}

fn dist2_3(a: V3, b: V3) -> f64 {
    (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)
}

/// A 3D triangle thinner than this (2·area / longest edge²; 0.87 for an equilateral one) is
/// a sliver: its corners are collinear up to rounding, so a flattening may turn it either
/// way.
pub(crate) const SLIVER_ASPECT: f64 = 1e-5;
/// A folded sliver whose (u,v) area is below this fraction of its chart's does not make a
/// candidate invalid: the atlas collapses it onto its longest edge (exactly zero area, see
/// [`crate::finish`]), and what its neighbours cover twice is its folded area, under a
/// hundredth of a texel for a chart of 10⁴ texels.
pub(crate) const NEGLIGIBLE_FOLD: f64 = 1e-6;

/// True when a triangle is clockwise (or of zero (u,v) area while not degenerate in 3D, or
/// not finite) in the flattening, unless it is a 3D sliver whose folded (u,v) area is below
/// [`NEGLIGIBLE_FOLD`] of `chart_area_uv`.
pub(crate) fn is_folded(p: &[V3; 3], q: &[V2; 3], chart_area_uv: f64) -> bool {
    let o = orient2(q[0], q[1], q[2]);
    if q.iter().flatten().any(|x| !x.is_finite()) {
        return true;
    }
    let a = area3(p[0], p[1], p[2]);
    let folded = o < 0.0 || (o == 0.0 && a > 0.0);
    let negligible = aspect(2.0 * a, longest2_3(p)) < SLIVER_ASPECT
        && signed_area2(q[0], q[1], q[2]).abs() <= NEGLIGIBLE_FOLD * chart_area_uv.abs();
    folded && !negligible
}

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
    let (mut q, collapsed, inflated) = measure(p3, uv);
    let area_uv = q.area_uv;
    let flipped = p3.iter().zip(uv).any(|(p, t)| is_folded(p, t, area_uv));
    q.valid = !flipped
        && collapsed <= MAX_COLLAPSED_FRACTION * q.area_3d
        && inflated <= MAX_INFLATED_FRACTION * q.area_uv
        && q.area_distortion <= MAX_VALID_AREA_DISTORTION
        && !boundary_self_intersects(topo, uv);
    q
}

/// Distortion and areas of `uv` against `p3`, without the validity check (`valid` is true):
/// for (u,v) already known valid, such as a piece of a valid chart.
pub(crate) fn distortion(p3: &[[V3; 3]], uv: &[[V2; 3]]) -> Quality {
    measure(p3, uv).0
}

/// Distortion and areas of `uv` against `p3` (no validity check: `valid` is true), and the
/// 3D area of the collapsed triangles (thinned by more than [`MAX_THINNING`]) and the (u,v)
/// area of the inflated ones (by more than [`MAX_INFLATION`]).
fn measure(p3: &[[V3; 3]], uv: &[[V2; 3]]) -> (Quality, f64, f64) {
    let (mut a3, mut auv) = (0.0, 0.0);
    let mut areas = Vec::with_capacity(uv.len());
    let mut collapsed = 0.0;
    for (p, q) in p3.iter().zip(uv) {
        let a = area3(p[0], p[1], p[2]);
        let s = signed_area2(q[0], q[1], q[2]);
        let kept = MAX_THINNING * aspect(2.0 * s, longest2_2(q));
        if a > 0.0 && (kept.is_nan() || kept < aspect(2.0 * a, longest2_3(p))) {
            collapsed += a;
        }
        a3 += a;
        auv += s;
        areas.push((a, s));
    }
    let (mut qc, mut ad, mut w) = (0.0, 0.0, 0.0);
    let norm = if auv > 0.0 && a3 > 0.0 { a3 / auv } else { 1.0 };
    let inflated: f64 = areas.iter().filter(|&&(a, s)| s > 0.0 && s * norm > MAX_INFLATION * a).map(|&(_, s)| s).sum();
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
    (Quality { valid: true, qc, area_distortion: ad, area_3d: a3, area_uv: auv }, collapsed, inflated)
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

#[cfg(test)]
mod tests {
    use super::*;

    /// A native (u,v) that squeezes a proper triangle onto a line (still counter-clockwise
    /// by a hair) is collapsed: invalid, else its (u,v) area would set the chart's packing
    /// density and shrink every other chart to nothing.
    #[test]
    fn squeezed_triangle_is_invalid() -> Result<(), crate::UvError> {
        let p3 = [[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]];
        let topo = Topology::build(&[[0, 1, 2]], &|_, _| false)?;
        let good = evaluate(&topo, &p3, &[[[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]]);
        assert!(good.valid);
        let squeezed = [[[0.0, 0.0], [1.0, 0.0], [0.5, 1e-9]]];
        assert!(orient2(squeezed[0][0], squeezed[0][1], squeezed[0][2]) > 0.0);
        assert!(!evaluate(&topo, &p3, &squeezed).valid);
        Ok(())
    }

    /// A degenerate native (u,v) (one axis scaled by 10¹³ to fit a collapsed triangle, as on
    /// a B-spline face) blows a 3D sliver up to most of the chart's (u,v) area: the 3D-weighted
    /// distortion hardly sees it, but the candidate is invalid (it would starve the atlas).
    #[test]
    fn inflated_sliver_is_invalid() -> Result<(), crate::UvError> {
        let p3 = [
            [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
            [[1.0, 0.0, 0.0], [2.0, 0.0, 0.0], [1.5, 1e-12, 0.0]],
        ];
        let topo = Topology::build(&[[0, 1, 2], [1, 3, 4]], &|_, _| false)?;
        let fine = [[[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]], [[1.0, 0.0], [2.0, 0.0], [1.5, 1e-12]]];
        assert!(evaluate(&topo, &p3, &fine).valid);
        let inflated = [[[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]], [[1.0, 0.0], [2.0, 0.0], [1.5, 2.0]]];
        let q = evaluate(&topo, &p3, &inflated);
        assert!(q.area_distortion <= MAX_VALID_AREA_DISTORTION, "{}", q.area_distortion);
        assert!(!q.valid);
        Ok(())
    }
}
