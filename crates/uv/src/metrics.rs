//! Atlas quality metrics, usable from other crates' tests: flips, overlap by
//! rasterisation, gutter width, conformal and area distortion, texel-density spread,
//! utilisation and oriented-bounding-box fill.
//!
//! All functions take per-corner (u,v) as produced in [`Atlas::corner_uvs`](crate::Atlas).

use rustc_hash::FxHashMap;

use crate::chart_quality::MAX_RATIO;
use crate::geom::{area3, jacobian_singular_values, orient2, signed_area2, V2, V3};
use crate::pack::obb_rotation;
use crate::segments::{bbox, grid, segment_distance};
use crate::{Atlas, UvInput};

/// Charts below this fraction of the total 3D area are left out of the density spread.
pub const SMALL_CHART_FRACTION: f64 = 1e-3;

/// Triangles whose (u,v) are clockwise (exact orientation test; zero-area ones are not
/// counted).
pub fn flipped_triangles(corner_uvs: &[[V2; 3]]) -> usize {
    corner_uvs.iter().filter(|q| orient2(q[0], q[1], q[2]) < 0.0).count()
}

/// Corners outside \[0,1\]² (or not finite).
pub fn corners_outside_unit_square(corner_uvs: &[[V2; 3]]) -> usize {
    corner_uvs.iter().flatten().filter(|p| !(p.iter().all(|c| (0.0..=1.0).contains(c)))).count()
}

/// Texels of an `n`×`n` raster whose centre lies strictly inside two or more triangles
/// (of the same chart or of different charts). Edges shared by two triangles are not
/// overlaps; centres exactly on an edge count for neither triangle.
pub fn overlap_texels(corner_uvs: &[[V2; 3]], n: u32) -> usize {
    let n = n as usize;
    let mut owner = vec![u32::MAX; n * n];
    let mut overlap = vec![false; n * n];
    let nf = n as f64;
    for (t, q) in corner_uvs.iter().enumerate() {
        let q = if orient2(q[0], q[1], q[2]) < 0.0 { [q[0], q[2], q[1]] } else { *q };
        let lo = |d: usize| q.iter().map(|p| p[d]).fold(f64::INFINITY, f64::min);
        let hi = |d: usize| q.iter().map(|p| p[d]).fold(f64::NEG_INFINITY, f64::max);
        let range = |d: usize| {
            let a = ((lo(d) * nf - 0.5).floor().max(0.0)) as usize;
            let b = ((hi(d) * nf - 0.5).ceil().min(nf - 1.0).max(0.0)) as usize;
            (a, b)
        };
        if !q.iter().flatten().all(|x| x.is_finite()) {
            continue;
        }
        let ((x0, x1), (y0, y1)) = (range(0), range(1));
        for y in y0..=y1 {
            for x in x0..=x1 {
                let c = [(x as f64 + 0.5) / nf, (y as f64 + 0.5) / nf];
                if orient2(q[0], q[1], c) > 0.0 && orient2(q[1], q[2], c) > 0.0 && orient2(q[2], q[0], c) > 0.0 {
                    let i = y * n + x;
                    if owner[i] == u32::MAX {
                        owner[i] = t as u32;
                    } else {
                        overlap[i] = true;
                    }
                }
            }
        }
    }
    overlap.iter().filter(|&&o| o).count()
}

/// Boundary segments of every chart in UV: triangle edges not matched, with identical
/// (u,v) ends, by another triangle edge of the same chart. Returns (segment, chart).
pub fn uv_boundary_segments(corner_uvs: &[[V2; 3]], chart_of_triangle: &[u32]) -> Vec<([V2; 2], u32)> {
    type Key = (u32, [u64; 2], [u64; 2]);
    let bits = |p: V2| [p[0].to_bits(), p[1].to_bits()];
    let mut count: FxHashMap<Key, u32> = FxHashMap::default();
    let key = |c: u32, a: V2, b: V2| {
        let (ka, kb) = (bits(a), bits(b));
        if ka <= kb {
            (c, ka, kb)
        } else {
            (c, kb, ka)
        }
    };
    for (q, &c) in corner_uvs.iter().zip(chart_of_triangle) {
        for k in 0..3 {
            *count.entry(key(c, q[k], q[(k + 1) % 3])).or_default() += 1;
        }
    }
    let mut out = Vec::new();
    for (q, &c) in corner_uvs.iter().zip(chart_of_triangle) {
        for k in 0..3 {
            let (a, b) = (q[k], q[(k + 1) % 3]);
            if count.get(&key(c, a, b)).copied() == Some(1) {
                out.push(([a, b], c));
            }
        }
    }
    out
}

/// How far under the gap found (in (u,v) units of the unit square) two segments' boxes must be
/// apart for [`min_gap_texels`] to skip measuring them: far over the rounding of a distance
/// (ulps of 1), far under a texel at any resolution.
const GAP_SLACK: f64 = 1e-12;

/// Smallest distance between two different charts, in texels at `resolution`, searched up
/// to `max_texels` (returned when no two charts are closer; `f64::INFINITY` with fewer than
/// two charts). Measured between chart boundaries; containment is caught by
/// [`overlap_texels`] instead.
pub fn min_gap_texels(corner_uvs: &[[V2; 3]], chart_of_triangle: &[u32], resolution: u32, max_texels: f64) -> f64 {
    let segs = uv_boundary_segments(corner_uvs, chart_of_triangle);
    let first = segs.first().map(|s| s.1);
    if segs.iter().all(|s| Some(s.1) == first) {
        return f64::INFINITY;
    }
    let radius = max_texels / resolution as f64;
    let plain: Vec<[V2; 2]> = segs.iter().map(|s| s.0).collect();
    let g = grid(&plain, radius.max(1e-12), 0.5 * radius);
    let mut best = radius;
    // A pair whose boxes are at least `best` apart on an axis is no nearer: the distance is
    // measured only for the others. (A distance can round a few ulps under its boxes' gap:
    // the slack keeps such a pair measured, so the minimum is the one every pair gives.)
    let boxes: Vec<(V2, V2)> = plain.iter().map(|s| bbox(std::slice::from_ref(s))).collect();
    let apart = |(alo, ahi): &(V2, V2), (blo, bhi): &(V2, V2)| {
        (alo[0] - bhi[0]).max(blo[0] - ahi[0]).max(alo[1] - bhi[1]).max(blo[1] - ahi[1])
    };
    // The minimum does not depend on the visiting order.
    for list in g.iter() {
        for (i, &a) in list.iter().enumerate() {
            for &b in &list[i + 1..] {
                let (sa, sb) = (&segs[a as usize], &segs[b as usize]);
                let near = best.is_nan() || apart(&boxes[a as usize], &boxes[b as usize]) < best + GAP_SLACK;
                if sa.1 != sb.1 && near {
                    best = best.min(segment_distance(sa.0, sb.0));
                }
            }
        }
    }
    best * resolution as f64
}

fn corner_positions(positions: &[V3], tri: [u32; 3]) -> [V3; 3] {
    tri.map(|v| positions[v as usize])
}

/// Area-weighted (3D) mean of σ₁/σ₂ over the triangles with positive 3D area.
pub fn qc_mean(positions: &[V3], triangles: &[[u32; 3]], corner_uvs: &[[V2; 3]]) -> f64 {
    let (mut s, mut w) = (0.0, 0.0);
    for (t, q) in triangles.iter().zip(corner_uvs) {
        let p = corner_positions(positions, *t);
        let a = area3(p[0], p[1], p[2]);
        if a <= 0.0 {
            continue;
        }
        let k = match jacobian_singular_values(p, *q) {
            Some((s1, s2, _)) if s2 > 0.0 => (s1 / s2).min(MAX_RATIO),
            _ => MAX_RATIO,
        };
        s += a * k;
        w += a;
    }
    if w > 0.0 {
        s / w
    } else {
        1.0
    }
}

/// Area-weighted mean of max(r, 1/r), r = (uv area / 3D area) divided by the same ratio
/// over the whole input (one global scale).
pub fn area_distortion_mean(positions: &[V3], triangles: &[[u32; 3]], corner_uvs: &[[V2; 3]]) -> f64 {
    let areas: Vec<(f64, f64)> = triangles
        .iter()
        .zip(corner_uvs)
        .map(|(t, q)| {
            let p = corner_positions(positions, *t);
            (area3(p[0], p[1], p[2]), signed_area2(q[0], q[1], q[2]).abs())
        })
        .collect();
    let (a3, auv): (f64, f64) = areas.iter().fold((0.0, 0.0), |s, a| (s.0 + a.0, s.1 + a.1));
    if a3 <= 0.0 || auv <= 0.0 {
        return 1.0;
    }
    let norm = a3 / auv;
    let (mut s, mut w) = (0.0, 0.0);
    for &(a, u) in &areas {
        if a <= 0.0 {
            continue;
        }
        let r = (u * norm / a).clamp(1.0 / MAX_RATIO, MAX_RATIO);
        s += a * r.max(1.0 / r);
        w += a;
    }
    s / w
}

/// Texel density per chart, sqrt(uv area / 3D area), and 3D area per chart.
fn chart_densities(
    positions: &[V3],
    triangles: &[[u32; 3]],
    corner_uvs: &[[V2; 3]],
    chart_of_triangle: &[u32],
) -> Vec<(f64, f64)> {
    let n = chart_of_triangle.iter().map(|&c| c as usize + 1).max().unwrap_or(0);
    let mut acc = vec![(0.0, 0.0); n];
    for ((t, q), &c) in triangles.iter().zip(corner_uvs).zip(chart_of_triangle) {
        let p = corner_positions(positions, *t);
        acc[c as usize].0 += area3(p[0], p[1], p[2]);
        acc[c as usize].1 += signed_area2(q[0], q[1], q[2]).abs();
    }
    acc.into_iter().map(|(a3, auv)| (if a3 > 0.0 { (auv / a3).sqrt() } else { 0.0 }, a3)).collect()
}

/// p95 / p5 of the per-chart texel density, leaving out charts below
/// [`SMALL_CHART_FRACTION`] of the 3D area (1 when fewer than two charts remain).
pub fn texel_density_spread(
    positions: &[V3],
    triangles: &[[u32; 3]],
    corner_uvs: &[[V2; 3]],
    chart_of_triangle: &[u32],
) -> f64 {
    let d = chart_densities(positions, triangles, corner_uvs, chart_of_triangle);
    let total: f64 = d.iter().map(|x| x.1).sum();
    let mut v: Vec<f64> = d.iter().filter(|x| x.1 >= SMALL_CHART_FRACTION * total && x.0 > 0.0).map(|x| x.0).collect();
    if v.len() < 2 {
        return 1.0;
    }
    v.sort_by(f64::total_cmp);
    let at = |p: f64| v[((v.len() - 1) as f64 * p).round() as usize];
    at(0.95) / at(0.05)
}

/// Sum of the triangles' (u,v) areas: the fraction of the unit square used.
pub fn utilisation(corner_uvs: &[[V2; 3]]) -> f64 {
    corner_uvs.iter().map(|q| signed_area2(q[0], q[1], q[2]).abs()).sum()
}

/// (u,v) area of the triangles divided by the area of their minimum oriented bounding box.
pub fn obb_fill(corner_uvs: &[[V2; 3]]) -> f64 {
    let pts: Vec<V2> = corner_uvs.iter().flatten().copied().collect();
    let (obb, _, _) = obb_rotation(&pts);
    if obb > 0.0 && obb.is_finite() {
        utilisation(corner_uvs) / obb
    } else {
        0.0
    }
}

/// All metrics of an atlas at once.
#[derive(Debug, Clone, PartialEq)]
pub struct AtlasReport {
    /// Number of charts.
    pub num_charts: usize,
    /// [`flipped_triangles`].
    pub flipped: usize,
    /// [`corners_outside_unit_square`].
    pub outside: usize,
    /// [`overlap_texels`] at the resolution.
    pub overlap_texels: usize,
    /// [`min_gap_texels`] at the resolution, searched up to 16 texels.
    pub min_gap_texels: f64,
    /// [`qc_mean`].
    pub qc_mean: f64,
    /// [`area_distortion_mean`].
    pub area_distortion: f64,
    /// [`texel_density_spread`].
    pub density_spread: f64,
    /// [`utilisation`].
    pub utilisation: f64,
}

/// Gap search radius of [`report`], in texels.
pub const REPORT_GAP_SEARCH: f64 = 16.0;

/// Evaluates every metric of `atlas` at `resolution`.
pub fn report(input: &UvInput, atlas: &Atlas, resolution: u32) -> AtlasReport {
    let uv = &atlas.corner_uvs;
    AtlasReport {
        num_charts: atlas.charts.len(),
        flipped: flipped_triangles(uv),
        outside: corners_outside_unit_square(uv),
        overlap_texels: overlap_texels(uv, resolution),
        min_gap_texels: min_gap_texels(uv, &atlas.chart_of_triangle, resolution, REPORT_GAP_SEARCH),
        qc_mean: qc_mean(input.positions, input.triangles, uv),
        area_distortion: area_distortion_mean(input.positions, input.triangles, uv),
        density_spread: texel_density_spread(input.positions, input.triangles, uv, &atlas.chart_of_triangle),
        utilisation: utilisation(uv),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The gap between charts skips far pairs but finds what measuring every pair of their
    /// boundary segments finds: lone triangles (all their sides boundary) a few random
    /// texels apart, in two, five or forty charts.
    #[test]
    fn the_gap_is_every_pairs_least() {
        let mut seed = 12345u64;
        let mut next = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        for charts in [2u32, 5, 40] {
            let mut uv = Vec::new();
            let mut chart = Vec::new();
            // One triangle in each cell of a 10 × 10 grid, its corners a random few
            // thousandths in from the cell's: neighbours a few texels apart, none crossing.
            for t in 0..100u32 {
                let (x, y) = (f64::from(t % 10) * 0.09, f64::from(t / 10) * 0.09);
                let mut inset = || 0.001 + 0.004 * next();
                uv.push([
                    [x + inset(), y + inset()],
                    [x + 0.09 - inset(), y + inset()],
                    [x + inset(), y + 0.09 - inset()],
                ]);
                chart.push(t % charts);
            }
            let max_texels = 8.0;
            let gap = min_gap_texels(&uv, &chart, 1024, max_texels);
            let segs = uv_boundary_segments(&uv, &chart);
            let mut least = max_texels / 1024.0;
            for (i, a) in segs.iter().enumerate() {
                for b in &segs[i + 1..] {
                    if a.1 != b.1 {
                        least = least.min(segment_distance(a.0, b.0));
                    }
                }
            }
            assert_eq!(gap, least * 1024.0, "{charts} charts");
        }
    }

    #[test]
    fn detects_flip_overlap_and_gap() {
        let a = [[0.1, 0.1], [0.5, 0.1], [0.1, 0.5]];
        let b = [[0.2, 0.2], [0.6, 0.2], [0.2, 0.6]];
        let flipped = [[0.7, 0.7], [0.7, 0.9], [0.9, 0.7]];
        assert_eq!(flipped_triangles(&[a, b, flipped]), 1);
        assert!(overlap_texels(&[a, b], 64) > 0);
        assert_eq!(overlap_texels(&[a, flipped], 64), 0);
        // Two triangles of one chart sharing an edge do not overlap.
        let c = [[0.5, 0.1], [0.5, 0.5], [0.1, 0.5]];
        assert_eq!(overlap_texels(&[a, c], 256), 0);
        // Gap between a and `flipped`: from (0.5, 0.1)–(0.1, 0.5) to (0.7, 0.7) is
        // |0.7 + 0.7 − 0.6| / √2.
        let g = min_gap_texels(&[a, flipped], &[0, 1], 100, 1000.0);
        assert!((g - 100.0 * 0.8 / 2f64.sqrt()).abs() < 1e-9, "{g}");
        assert!(min_gap_texels(&[a, c], &[0, 0], 100, 10.0).is_infinite());
    }

    #[test]
    fn obb_fill_of_a_rotated_square_is_one() {
        let (c, s) = (0.6f64, 0.8f64);
        let r = |p: V2| [c * p[0] - s * p[1] + 0.5, s * p[0] + c * p[1] + 0.2];
        let q = [[[0.0, 0.0], [0.2, 0.0], [0.2, 0.2]].map(r), [[0.0, 0.0], [0.2, 0.2], [0.0, 0.2]].map(r)];
        assert!((obb_fill(&q) - 1.0).abs() < 1e-12);
        // A right triangle alone fills half its box.
        assert!((obb_fill(&q[..1]) - 0.5).abs() < 1e-12);
    }
}
