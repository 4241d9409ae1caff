//! Shortest paths on the edge graph of a chart (Dijkstra, deterministic tie-breaking by
//! vertex id), used to place cuts and to split charts.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use crate::geom::{dist3, V3};

/// Undirected weighted vertex graph in compressed rows.
pub(crate) struct Graph {
    start: Vec<usize>,
    adj: Vec<(u32, f64)>,
}

#[derive(PartialEq)]
struct Item(f64, u32);
impl Eq for Item {}
impl Ord for Item {
    fn cmp(&self, o: &Self) -> Ordering {
        // Min-heap on distance, then on vertex id.
        o.0.total_cmp(&self.0).then_with(|| o.1.cmp(&self.1))
    }
}
impl PartialOrd for Item {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}

impl Graph {
    /// Graph of the given undirected edges, weighted by 3D length.
    pub(crate) fn new(nv: usize, edges: &[(u32, u32)], positions: &[V3]) -> Self {
        let mut deg = vec![0usize; nv + 1];
        for &(a, b) in edges {
            deg[a as usize] += 1;
            deg[b as usize] += 1;
        }
        let mut start = vec![0usize; nv + 1];
        for v in 0..nv {
            start[v + 1] = start[v] + deg[v];
        }
        let mut fill = start.clone();
        let mut adj = vec![(0u32, 0.0f64); start[nv]];
        for &(a, b) in edges {
            let w = dist3(positions[a as usize], positions[b as usize]);
            adj[fill[a as usize]] = (b, w);
            fill[a as usize] += 1;
            adj[fill[b as usize]] = (a, w);
            fill[b as usize] += 1;
        }
        for v in 0..nv {
            adj[start[v]..start[v + 1]].sort_unstable_by_key(|x| x.0);
        }
        Self { start, adj }
    }

    /// Multi-source Dijkstra. Stops when a vertex with `is_target` is settled and returns it;
    /// `dist` and `pred` hold the tree. With no target (`None` returned), runs to completion.
    pub(crate) fn dijkstra(
        &self,
        sources: &[u32],
        is_target: &dyn Fn(u32) -> bool,
        dist: &mut Vec<f64>,
        pred: &mut Vec<u32>,
    ) -> Option<u32> {
        let nv = self.start.len() - 1;
        dist.clear();
        dist.resize(nv, f64::INFINITY);
        pred.clear();
        pred.resize(nv, u32::MAX);
        let mut heap = BinaryHeap::new();
        for &s in sources {
            dist[s as usize] = 0.0;
            heap.push(Item(0.0, s));
        }
        while let Some(Item(d, v)) = heap.pop() {
            if d > dist[v as usize] {
                continue;
            }
            if is_target(v) {
                return Some(v);
            }
            for &(w, l) in &self.adj[self.start[v as usize]..self.start[v as usize + 1]] {
                let nd = d + l;
                if nd < dist[w as usize] {
                    dist[w as usize] = nd;
                    pred[w as usize] = v;
                    heap.push(Item(nd, w));
                }
            }
        }
        None
    }
}

/// Follows `pred` from `v` back to a source; returns the path's edges.
pub(crate) fn path_edges(pred: &[u32], mut v: u32) -> Vec<(u32, u32)> {
    let mut out = Vec::new();
    while pred[v as usize] != u32::MAX {
        let p = pred[v as usize];
        out.push((p, v));
        v = p;
    }
    out
}

/// The settled vertex farthest from the sources (lowest id among ties), if any is finite.
pub(crate) fn farthest(dist: &[f64]) -> Option<u32> {
    let mut best: Option<(f64, u32)> = None;
    for (v, &d) in dist.iter().enumerate() {
        if d.is_finite() && best.is_none_or(|(bd, _)| d > bd) {
            best = Some((d, v as u32));
        }
    }
    best.map(|b| b.1)
}
