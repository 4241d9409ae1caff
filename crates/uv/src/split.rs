//! Splitting a chart into `k` parts: geodesic Voronoi regions (along mesh edges) of `k`
//! seeds picked by farthest-point sampling (the first seed is the far end of a sweep from
//! vertex 0, so two seeds approximate the diameter).

use crate::geom::V3;
use crate::mesh_topology::Topology;
use crate::paths::{farthest, Graph};

/// Part (0..k) of each triangle; fewer parts when the chart has fewer vertices.
pub(crate) fn split_into(topo: &Topology, positions: &[V3], k: usize) -> Vec<u32> {
    let mut edges: Vec<(u32, u32)> = Vec::with_capacity(3 * topo.triangles.len());
    for t in &topo.triangles {
        for s in 0..3 {
            let (a, b) = (t[s], t[(s + 1) % 3]);
            edges.push((a.min(b), a.max(b)));
        }
    }
    edges.sort_unstable();
    edges.dedup();
    let nv = topo.num_vertices();
    let g = Graph::new(nv, &edges, positions);
    let (mut d, mut pred) = (Vec::new(), Vec::new());
    g.dijkstra(&[0], &|_| false, &mut d, &mut pred);
    let mut seed = farthest(&d).unwrap_or(0);
    let mut mind = vec![f64::INFINITY; nv];
    let mut label = vec![0u32; nv];
    for part in 0..k.max(1) as u32 {
        g.dijkstra(&[seed], &|_| false, &mut d, &mut pred);
        for v in 0..nv {
            if d[v] < mind[v] {
                mind[v] = d[v];
                label[v] = part;
            }
        }
        match farthest(&mind) {
            Some(s) if mind[s as usize] > 0.0 => seed = s,
            _ => break,
        }
    }
    topo.triangles
        .iter()
        .map(|t| {
            // Majority label of the corners, ties to the lowest label.
            let l = t.map(|v| label[v as usize]);
            if l[1] == l[2] {
                l[1]
            } else if l[0] == l[1] || l[0] == l[2] {
                l[0]
            } else {
                l[0].min(l[1]).min(l[2])
            }
        })
        .collect()
}
