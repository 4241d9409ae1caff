//! Untangling of a flattening with a few folded triangles. CAD meshes carry 3D slivers (near a
//! B-spline's singular parametrisation, along a thread); their intrinsic lengths say little
//! about their shape, and BFF's harmonic extension can fold them and their neighbours. The
//! interior vertices of the folded triangles, then of their neighbours ring by ring, are moved
//! to the average of their neighbours (a local Tutte embedding with the rest held fixed) until
//! no triangle is folded. Only small folds are untangled: the region grows at most a few rings.

use crate::bff::DiskMesh;
use crate::chart_quality::is_folded;
use crate::geom::V2;

/// Rings of neighbours added to the moving region before giving up.
const MAX_RINGS: usize = 4;
/// Gauss–Seidel sweeps per ring.
const SWEEPS: usize = 64;
/// Untangling is tried only when the folded triangles are at most this fraction of all.
const MAX_FOLDED_FRACTION: f64 = 0.05;

fn folded(disk: &DiskMesh, uv: &[V2], t: usize, chart_area_uv: f64) -> bool {
    let tri = disk.triangles[t];
    is_folded(&tri.map(|v| disk.positions[v as usize]), &tri.map(|v| uv[v as usize]), chart_area_uv)
}

/// Moves interior vertices of `uv` (per disk vertex) so that none of the first
/// `chart_triangles` triangles (the chart's own; hole fillers follow them and are dropped) is
/// folded. Returns false (with `uv` changed or not) when that fails or the folds are not few.
pub(crate) fn untangle(disk: &DiskMesh, chart_triangles: usize, uv: &mut [V2]) -> bool {
    let nt = chart_triangles.min(disk.triangles.len());
    let nv = uv.len();
    let area: f64 = (0..nt)
        .map(|t| {
            let q = disk.triangles[t].map(|v| uv[v as usize]);
            crate::geom::signed_area2(q[0], q[1], q[2])
        })
        .sum();
    let bad: Vec<usize> = (0..nt).filter(|&t| folded(disk, uv, t, area)).collect();
    if bad.is_empty() {
        return true;
    }
    if bad.len() as f64 > MAX_FOLDED_FRACTION * nt as f64 {
        return false;
    }
    let mut on_boundary = vec![false; nv];
    for &(t, k) in &disk.boundary {
        on_boundary[disk.triangles[t as usize][k as usize] as usize] = true;
    }
    let mut neighbours: Vec<Vec<u32>> = vec![Vec::new(); nv];
    let mut tris_of: Vec<Vec<u32>> = vec![Vec::new(); nv];
    for (t, tri) in disk.triangles.iter().enumerate() {
        for k in 0..3 {
            let (a, b) = (tri[k] as usize, tri[(k + 1) % 3]);
            neighbours[a].push(b);
            neighbours[b as usize].push(tri[k]);
            tris_of[a].push(t as u32);
        }
    }
    for n in &mut neighbours {
        n.sort_unstable();
        n.dedup();
    }
    let mut moving = vec![false; nv];
    let mut region: Vec<u32> = Vec::new();
    let add = |v: u32, moving: &mut Vec<bool>, region: &mut Vec<u32>| {
        if !on_boundary[v as usize] && !moving[v as usize] {
            moving[v as usize] = true;
            region.push(v);
        }
    };
    for &t in &bad {
        for v in disk.triangles[t] {
            add(v, &mut moving, &mut region);
        }
    }
    for _ in 0..MAX_RINGS {
        for _ in 0..SWEEPS {
            for &v in &region {
                let n = &neighbours[v as usize];
                let mut c = [0.0, 0.0];
                for &w in n {
                    c[0] += uv[w as usize][0];
                    c[1] += uv[w as usize][1];
                }
                let k = n.len().max(1) as f64;
                uv[v as usize] = [c[0] / k, c[1] / k];
            }
        }
        let still: Vec<usize> = region
            .iter()
            .flat_map(|&v| tris_of[v as usize].iter().map(|&t| t as usize))
            .chain(bad.iter().copied())
            .filter(|&t| t < nt && folded(disk, uv, t, area))
            .collect();
        if still.is_empty() {
            return (0..nt).all(|t| !folded(disk, uv, t, area));
        }
        // Grow the region by one ring of neighbours.
        let ring: Vec<u32> = region.iter().flat_map(|&v| neighbours[v as usize].iter().copied()).collect();
        for v in ring {
            add(v, &mut moving, &mut region);
        }
    }
    false
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh_topology::Topology;

    /// A planar grid whose interior vertex is pushed across its neighbour (a few folded
    /// triangles) comes back flip-free, and its boundary does not move.
    #[test]
    fn a_pushed_vertex_comes_back() -> Result<(), crate::UvError> {
        let n = 10u32;
        let id = |i: u32, j: u32| j * (n + 1) + i;
        let mut positions = Vec::new();
        for j in 0..=n {
            for i in 0..=n {
                positions.push([i as f64, j as f64, 0.0]);
            }
        }
        let mut triangles = Vec::new();
        for j in 0..n {
            for i in 0..n {
                triangles.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
                triangles.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
            }
        }
        let topo = Topology::build(&triangles, &|_, _| false)?;
        let boundary = topo.loops[0].iter().map(|h| (h.tri, h.slot)).collect();
        let disk = DiskMesh { positions: positions.clone(), triangles, boundary };
        let mut uv: Vec<V2> = positions.iter().map(|p| [p[0], p[1]]).collect();
        uv[id(5, 5) as usize] = [6.6, 5.3];
        let folded_before = (0..disk.triangles.len()).filter(|&t| folded(&disk, &uv, t, 100.0)).count();
        assert!(folded_before >= 2, "{folded_before}");
        assert!(untangle(&disk, disk.triangles.len(), &mut uv));
        assert!((0..disk.triangles.len()).all(|t| !folded(&disk, &uv, t, 100.0)));
        assert_eq!(uv[id(0, 3) as usize], [0.0, 3.0]);
        Ok(())
    }
}
