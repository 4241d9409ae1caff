//! Initial segmentation into charts: vertices welded by exact position, then triangles
//! grouped across manifold edges inside one group (or, without groups, across edges whose
//! dihedral angle is below the crease angle; triangles of the group [`crate::UNGROUPED`] are
//! joined only across such edges). Each connected piece is one chart.

use rustc_hash::FxHashMap;

use crate::geom::{cross3, dot3, norm3, sub3, V3};
use crate::options::UvInput;
use crate::union_find::UnionFind;

/// The welded mesh and its initial charts.
pub(crate) struct Segmentation {
    /// Triangles over welded vertex ids (ids index `UvInput::positions`).
    pub welded: Vec<[u32; 3]>,
    /// Charts as sorted lists of triangle ids, ordered by their first triangle.
    pub charts: Vec<Vec<u32>>,
}

/// Welds vertices with bit-identical positions; returns the representative of each vertex.
pub(crate) fn weld(positions: &[V3]) -> Vec<u32> {
    let mut first: FxHashMap<[u64; 3], u32> = FxHashMap::with_capacity_and_hasher(positions.len(), Default::default());
    positions
        .iter()
        .enumerate()
        .map(|(i, p)| {
            // +0.0 and -0.0 are the same point.
            let key = p.map(|c| if c == 0.0 { 0u64 } else { c.to_bits() });
            *first.entry(key).or_insert(i as u32)
        })
        .collect()
}

fn normal(p: &[V3], t: [u32; 3]) -> Option<V3> {
    let n = cross3(sub3(p[t[1] as usize], p[t[0] as usize]), sub3(p[t[2] as usize], p[t[0] as usize]));
    let l = norm3(n);
    (l > 0.0 && l.is_finite()).then(|| [n[0] / l, n[1] / l, n[2] / l])
}

pub(crate) fn segment(input: &UvInput, crease_angle: f64) -> Segmentation {
    let rep = weld(input.positions);
    let welded: Vec<[u32; 3]> = input.triangles.iter().map(|t| t.map(|v| rep[v as usize])).collect();
    let nt = welded.len();
    let degenerate: Vec<bool> = welded.iter().map(|t| t[0] == t[1] || t[1] == t[2] || t[0] == t[2]).collect();
    let normals: Vec<Option<V3>> = welded.iter().map(|&t| normal(input.positions, t)).collect();
    let cos_crease = crease_angle.cos();

    let mut keys: Vec<(u32, u32, u32)> = Vec::with_capacity(3 * nt);
    for (t, tri) in welded.iter().enumerate() {
        if degenerate[t] {
            continue;
        }
        for k in 0..3 {
            let (a, b) = (tri[k], tri[(k + 1) % 3]);
            keys.push((a.min(b), a.max(b), (3 * t + k) as u32));
        }
    }
    keys.sort_unstable();
    let mut uf = UnionFind::new(nt);
    let mut i = 0;
    while i < keys.len() {
        let mut j = i + 1;
        while j < keys.len() && keys[j].0 == keys[i].0 && keys[j].1 == keys[i].1 {
            j += 1;
        }
        // An edge used by two triangles, or (a part whose items touch, welded by position)
        // by exactly two triangles of one group, for each such group.
        let mut pairs: Vec<(usize, usize)> = Vec::new();
        if j - i == 2 {
            pairs.push((keys[i].2 as usize, keys[i + 1].2 as usize));
        } else if let (Some(g), true) = (input.groups, j - i > 2) {
            let group = |h: u32| g[h as usize / 3];
            let run = &keys[i..j];
            for (n, a) in run.iter().enumerate() {
                let same: Vec<u32> = run.iter().filter(|b| group(b.2) == group(a.2)).map(|b| b.2).collect();
                // Each pair once: from its first half-edge in the run.
                let first = run.iter().position(|b| group(b.2) == group(a.2)) == Some(n);
                if first && same.len() == 2 && group(a.2) != crate::UNGROUPED {
                    pairs.push((same[0] as usize, same[1] as usize));
                }
            }
        }
        for (h0, h1) in pairs {
            let (t0, t1) = (h0 / 3, h1 / 3);
            let opposite = welded[t0][h0 % 3] != welded[t1][h1 % 3];
            let flat = match (normals[t0], normals[t1]) {
                (Some(n0), Some(n1)) => dot3(n0, n1) > cos_crease,
                _ => true,
            };
            let joinable = match input.groups {
                Some(g) => g[t0] == g[t1] && (g[t0] != crate::UNGROUPED || flat),
                None => flat,
            };
            if opposite && joinable && t0 != t1 {
                uf.union(t0 as u32, t1 as u32);
            }
        }
        i = j;
    }
    let (label, k) = uf.labels();
    let mut charts = vec![Vec::new(); k];
    for (t, &l) in label.iter().enumerate() {
        charts[l as usize].push(t as u32);
    }
    Segmentation { welded, charts }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crease_splits_a_folded_pair() {
        // Two triangles folded at 90° along edge 0-1.
        let p = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        let t = [[0, 1, 2], [1, 0, 3]];
        let s = segment(&UvInput::new(&p, &t), 30f64.to_radians());
        assert_eq!(s.charts.len(), 2);
        let s = segment(&UvInput::new(&p, &t), 100f64.to_radians());
        assert_eq!(s.charts.len(), 1);
    }

    #[test]
    fn duplicate_vertices_are_welded() {
        let p = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [1.0, 1.0, 0.0]];
        let t = [[0, 1, 2], [4, 3, 5]];
        let s = segment(&UvInput::new(&p, &t), 0.5);
        assert_eq!(s.charts.len(), 1);
    }
}
