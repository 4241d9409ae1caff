//! Topology of one chart: corners glued across manifold edges into local vertices,
//! interior edges, boundary loops, Euler characteristic, connected components.
//!
//! Built from triangles over (welded) vertex ids. An edge is *interior* when exactly two
//! triangles use it with opposite orientations and it is not a seam; every other edge use is
//! a boundary half-edge. Local vertices are classes of corners glued across interior edges,
//! so non-manifold edges and bow-tie vertices are split rather than rejected, and a seam
//! (a cut) is just an edge declared non-interior.

use crate::buckets::Buckets;
use crate::error::UvError;
use crate::union_find::UnionFind;

/// An interior edge: `(triangle a, edge slot in a, triangle b, edge slot in b)`. Edge slot
/// `k` of a triangle goes from corner `k` to corner `(k + 1) % 3`.
pub(crate) type InteriorEdge = (u32, u8, u32, u8);

/// A boundary half-edge: the triangle and its edge slot.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct HalfEdge {
    pub tri: u32,
    pub slot: u8,
}

/// Topology of a set of triangles.
#[derive(Debug, Clone)]
pub(crate) struct Topology {
    /// Local vertex of each corner (`3 * t + k`).
    pub corner_vertex: Vec<u32>,
    /// Input vertex id of each local vertex.
    pub vertex_source: Vec<u32>,
    /// Triangles over local vertices.
    pub triangles: Vec<[u32; 3]>,
    /// Interior edges.
    pub interior: Vec<InteriorEdge>,
    /// Boundary loops, each a cycle of half-edges in order (interior on the left).
    pub loops: Vec<Vec<HalfEdge>>,
    /// Component of each triangle, and the number of components.
    pub component: Vec<u32>,
    /// Number of components.
    pub num_components: usize,
}

/// The half-edges of `tris` keyed by undirected edge, (low vertex, high vertex, half-edge) in
/// one integer that orders as the tuple does, sorted.
///
/// When the vertex numbers are few beside the half-edges (a chart numbered on its own, not
/// within a larger mesh), the half-edges are bucketed by low vertex (a counting sort), and
/// each bucket, one vertex's few edges, is sorted on its own.
fn sorted_half_edges(tris: &[[u32; 3]]) -> Result<Vec<u128>, UvError> {
    let key = |a: u32, b: u32, h: usize| (u128::from(a.min(b)) << 64) | (u128::from(a.max(b)) << 32) | h as u128;
    for (t, tri) in tris.iter().enumerate() {
        if tri[0] == tri[1] || tri[1] == tri[2] || tri[2] == tri[0] {
            return Err(UvError::Internal(format!("triangle {t} repeats a vertex")));
        }
    }
    let nv = tris.iter().flatten().max().map_or(0, |&v| v as usize + 1);
    if nv > 3 * tris.len() {
        let mut packed: Vec<u128> =
            (0..3 * tris.len()).map(|h| key(tris[h / 3][h % 3], tris[h / 3][(h + 1) % 3], h)).collect();
        packed.sort_unstable();
        return Ok(packed);
    }
    let sides =
        || tris.iter().enumerate().flat_map(|(t, tri)| (0..3).map(move |k| (3 * t + k, tri[k], tri[(k + 1) % 3])));
    let mut by_low = Buckets::new(
        nv,
        sides().map(|(_, a, b)| a.min(b) as usize),
        sides().map(|(h, a, b)| (a.min(b) as usize, key(a, b, h))),
    );
    for v in 0..nv {
        by_low.get_mut(v).sort_unstable();
    }
    Ok(by_low.items)
}

impl Topology {
    /// Builds the topology. `tris` are over arbitrary vertex ids (no repeated id inside a
    /// triangle); `is_seam(a, b)` declares the undirected edge {a, b} cut.
    pub(crate) fn build(tris: &[[u32; 3]], is_seam: &dyn Fn(u32, u32) -> bool) -> Result<Self, UvError> {
        let nt = tris.len();
        let packed = sorted_half_edges(tris)?;
        // Runs of one edge share the bits above the half-edge.
        let (edge_of, half_of) = (|p: u128| p >> 32, |p: u128| p as u32);
        let mut corners = UnionFind::new(3 * nt);
        let mut faces = UnionFind::new(nt);
        let mut interior = Vec::new();
        let mut is_boundary = vec![true; 3 * nt];
        let mut i = 0;
        while i < packed.len() {
            let mut j = i + 1;
            while j < packed.len() && edge_of(packed[j]) == edge_of(packed[i]) {
                j += 1;
            }
            if j - i == 2 && !is_seam((packed[i] >> 64) as u32, (packed[i] >> 32) as u32) {
                let (h0, h1) = (half_of(packed[i]), half_of(packed[i + 1]));
                let (t0, k0) = (h0 / 3, h0 % 3);
                let (t1, k1) = (h1 / 3, h1 % 3);
                let a0 = tris[t0 as usize][k0 as usize];
                let a1 = tris[t1 as usize][k1 as usize];
                if a0 != a1 {
                    // Opposite orientation: glue corner at a0 of t0 with the corner at a0 of t1.
                    let c0_start = 3 * t0 + k0;
                    let c0_end = 3 * t0 + (k0 + 1) % 3;
                    let c1_start = 3 * t1 + k1;
                    let c1_end = 3 * t1 + (k1 + 1) % 3;
                    corners.union(c0_start, c1_end);
                    corners.union(c0_end, c1_start);
                    faces.union(t0, t1);
                    is_boundary[h0 as usize] = false;
                    is_boundary[h1 as usize] = false;
                    interior.push((t0, k0 as u8, t1, k1 as u8));
                }
            }
            i = j;
        }
        let (corner_vertex, nv) = corners.labels();
        let mut vertex_source = vec![0u32; nv];
        for (c, &v) in corner_vertex.iter().enumerate() {
            vertex_source[v as usize] = tris[c / 3][c % 3];
        }
        let triangles: Vec<[u32; 3]> =
            (0..nt).map(|t| [corner_vertex[3 * t], corner_vertex[3 * t + 1], corner_vertex[3 * t + 2]]).collect();
        let (component, num_components) = faces.labels();
        let loops = boundary_loops(&triangles, &is_boundary, nv)?;
        Ok(Self { corner_vertex, vertex_source, triangles, interior, loops, component, num_components })
    }

    /// Each interior edge once, as its two local vertices.
    pub(crate) fn interior_vertex_pairs(&self) -> Vec<(u32, u32)> {
        self.interior
            .iter()
            .map(|&(t, k, _, _)| {
                let tri = self.triangles[t as usize];
                (tri[k as usize], tri[(k as usize + 1) % 3])
            })
            .collect()
    }

    /// Number of local vertices.
    pub(crate) fn num_vertices(&self) -> usize {
        self.vertex_source.len()
    }

    /// Euler characteristic V − E + F.
    pub(crate) fn euler(&self) -> i64 {
        let nb: usize = self.loops.iter().map(Vec::len).sum();
        self.num_vertices() as i64 - (self.interior.len() + nb) as i64 + self.triangles.len() as i64
    }

    /// Genus of a connected topology: χ = 2 − 2g − b.
    pub(crate) fn genus(&self) -> i64 {
        (2 - self.euler() - self.loops.len() as i64) / 2
    }

    /// True for a single disk (one component, one loop, χ = 1).
    pub(crate) fn is_disk(&self) -> bool {
        self.num_components == 1 && self.loops.len() == 1 && self.euler() == 1
    }

    /// Start vertex of a half-edge.
    pub(crate) fn start(&self, h: HalfEdge) -> u32 {
        self.triangles[h.tri as usize][h.slot as usize]
    }
    /// End vertex of a half-edge.
    pub(crate) fn end(&self, h: HalfEdge) -> u32 {
        self.triangles[h.tri as usize][(h.slot as usize + 1) % 3]
    }
}

/// Chains boundary half-edges into loops. In a manifold topology every boundary vertex has
/// exactly one outgoing boundary half-edge; the construction guarantees this, and a
/// violation is reported as an internal error.
fn boundary_loops(triangles: &[[u32; 3]], is_boundary: &[bool], nv: usize) -> Result<Vec<Vec<HalfEdge>>, UvError> {
    let mut outgoing = vec![u32::MAX; nv];
    for (h, &b) in is_boundary.iter().enumerate() {
        if b {
            let v = triangles[h / 3][h % 3] as usize;
            if outgoing[v] != u32::MAX {
                return Err(UvError::Internal("vertex with two outgoing boundary half-edges".into()));
            }
            outgoing[v] = h as u32;
        }
    }
    let mut used = vec![false; is_boundary.len()];
    let mut loops = Vec::new();
    for h0 in 0..is_boundary.len() {
        if !is_boundary[h0] || used[h0] {
            continue;
        }
        let mut lp = Vec::new();
        let mut h = h0;
        loop {
            if used[h] {
                return Err(UvError::Internal("boundary loop does not close".into()));
            }
            used[h] = true;
            lp.push(HalfEdge { tri: (h / 3) as u32, slot: (h % 3) as u8 });
            let end = triangles[h / 3][(h % 3 + 1) % 3] as usize;
            let next = outgoing[end];
            if next == u32::MAX {
                return Err(UvError::Internal("boundary loop is open".into()));
            }
            h = next as usize;
            if h == h0 {
                break;
            }
        }
        loops.push(lp);
    }
    Ok(loops)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn no_seam(_: u32, _: u32) -> bool {
        false
    }

    /// The half-edges come out in the same order whether bucketed by vertex (few vertex
    /// numbers) or sorted whole (numbers from a larger mesh): a grid of quads, renumbered by
    /// a large offset.
    #[test]
    fn half_edges_sort_alike_by_bucket_and_whole() -> Result<(), UvError> {
        let n = 6u32;
        let at = |i: u32, j: u32| j * (n + 1) + i;
        let tris: Vec<[u32; 3]> = (0..n * n)
            .flat_map(|q| {
                let (i, j) = (q % n, q / n);
                [[at(i, j), at(i + 1, j), at(i + 1, j + 1)], [at(i, j), at(i + 1, j + 1), at(i, j + 1)]]
            })
            .collect();
        let far = 1_000_000u32;
        let shifted: Vec<[u32; 3]> = tris.iter().map(|t| t.map(|v| v + far)).collect();
        let (a, b) = (sorted_half_edges(&tris)?, sorted_half_edges(&shifted)?);
        let shift = (u128::from(far) << 64) | (u128::from(far) << 32);
        assert_eq!(a.iter().map(|&p| p + shift).collect::<Vec<_>>(), b);
        assert!(a.windows(2).all(|w| w[0] < w[1]));
        Ok(())
    }

    #[test]
    fn square_is_disk() -> Result<(), UvError> {
        let t = Topology::build(&[[0, 1, 2], [0, 2, 3]], &no_seam)?;
        assert!(t.is_disk());
        assert_eq!(t.loops[0].len(), 4);
        Ok(())
    }

    #[test]
    fn tetrahedron_is_closed_sphere() -> Result<(), UvError> {
        let t = Topology::build(&[[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]], &no_seam)?;
        assert_eq!(t.loops.len(), 0);
        assert_eq!(t.euler(), 2);
        assert_eq!(t.genus(), 0);
        Ok(())
    }

    #[test]
    fn bowtie_vertex_is_split() -> Result<(), UvError> {
        // Two triangles sharing only vertex 0.
        let t = Topology::build(&[[0, 1, 2], [0, 3, 4]], &no_seam)?;
        assert_eq!(t.num_vertices(), 6);
        assert_eq!(t.num_components, 2);
        Ok(())
    }

    #[test]
    fn non_manifold_edge_is_split() -> Result<(), UvError> {
        // Three triangles on edge 0-1.
        let t = Topology::build(&[[0, 1, 2], [1, 0, 3], [1, 0, 4]], &no_seam)?;
        assert_eq!(t.interior.len(), 0);
        assert_eq!(t.num_components, 3);
        Ok(())
    }

    #[test]
    fn seam_cuts_a_square() -> Result<(), UvError> {
        let seam = |a: u32, b: u32| (a, b) == (0, 2);
        let t = Topology::build(&[[0, 1, 2], [0, 2, 3]], &seam)?;
        assert_eq!(t.num_components, 2);
        assert_eq!(t.loops.len(), 2);
        Ok(())
    }
}
