//! Boundary First Flattening (Sawhney & Crane 2017) of a disk-topology mesh, with the
//! minimal-area-distortion boundary condition u = 0 on the boundary (or given boundary scale
//! factors, or prescribed turning angles, see [`Boundary`]):
//!
//! 1. interior log scale factors from the Poisson problem `L_II u_I = −K_I − L_IB u_B`;
//! 2. target boundary curvature from the Cherrier condition `k̃ = k + (L u)_B`;
//! 3. a closed boundary polygon from the tangent angles `φ_i = Σ_{j≤i} k̃_j` and the lengths
//!    projected (in the 1/ℓ-weighted norm) onto those that close the curve;
//! 4. harmonic extension of the polygon into the interior with the same factorised `L_II`.
//!
//! One Cholesky factorisation, three back-substitutions (one with two right-hand sides).

use std::f64::consts::PI;

use crate::error::UvError;
use crate::geom::{V2, V3};
use crate::laplacian::{InteriorSolver, Intrinsic};

/// A disk mesh ready to flatten.
pub(crate) struct DiskMesh {
    /// Vertex positions.
    pub positions: Vec<V3>,
    /// Triangles over those vertices.
    pub triangles: Vec<[u32; 3]>,
    /// The boundary loop as `(triangle, slot)` half-edges in order, interior on the left.
    pub boundary: Vec<(u32, u8)>,
}

impl DiskMesh {
    pub(crate) fn boundary_vertex(&self, i: usize) -> u32 {
        let (t, k) = self.boundary[i];
        self.triangles[t as usize][k as usize]
    }

    /// Σ |π − θ_v| over the boundary vertices v not in `except` (θ_v their 3D angle sums): how far
    /// the boundary is from straight between those vertices, in radians.
    pub(crate) fn boundary_turning(&self, except: &[usize]) -> f64 {
        let sums = Intrinsic::new(&self.positions, &self.triangles).angle_sums(&self.triangles, self.positions.len());
        (0..self.boundary.len())
            .filter(|i| !except.contains(i))
            .map(|i| (PI - sums[self.boundary_vertex(i) as usize]).abs())
            .sum()
    }
}

/// Boundary edge lengths scaled by the log scale factors `u` at their ends: e^{(u_a+u_b)/2}·ℓ.
fn scaled_lengths(disk: &DiskMesh, u: &[f64], lengths0: &[f64]) -> Result<Vec<f64>, UvError> {
    let nb = disk.boundary.len();
    let lengths: Vec<f64> = (0..nb)
        .map(|i| {
            let (a, b) = (disk.boundary_vertex(i) as usize, disk.boundary_vertex((i + 1) % nb) as usize);
            (0.5 * (u[a] + u[b])).exp() * lengths0[i]
        })
        .collect();
    if lengths.iter().any(|l| !l.is_finite()) {
        return Err(UvError::Internal("scale factors overflow".into()));
    }
    Ok(lengths)
}

/// What is prescribed on the boundary.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Boundary<'a> {
    /// The minimal-area-distortion default: u = 0 on the boundary (lengths kept).
    MinArea,
    /// Log scale factors u per disk vertex (only the boundary entries are read), e.g. those of
    /// a conformal map whose cones were cut open: the boundary lengths scale by e^u.
    Scale(&'a [f64]),
    /// A turning angle per boundary vertex in loop order (summing to 2π), e.g. π/2 at four
    /// corners for a rectangle; the boundary scale factors then come from the Neumann problem
    /// (a second factorisation, of the full Laplacian grounded at one vertex).
    Curvature(&'a [f64]),
}

/// Flattens the disk with the given boundary condition (one [`Flattener`] used once).
#[cfg(test)]
pub(crate) fn flatten(disk: &DiskMesh, boundary: Boundary, delaunay: bool) -> Result<Vec<V2>, UvError> {
    Flattener::new(disk, delaunay)?.flatten(disk, boundary)
}

/// A disk's Laplacian, factorised with the boundary fixed, for any number of flattenings of
/// that disk with different boundary conditions (a free boundary and a rectangle share it).
///
/// With `delaunay`, the Laplacian lives on the intrinsic Delaunay triangulation (same
/// vertices, boundary and metric): slivers and needles of a CAD mesh then no longer amplify
/// small curvature errors, but a 3D sliver of the input may come out flipped (its error
/// tolerance is its thickness), so the caller falls back to the input triangulation.
pub(crate) struct Flattener {
    /// The input triangulation's edge lengths (the boundary lengths come from them: boundary
    /// edges are never flipped).
    input_lengths: Vec<[f64; 3]>,
    tris: Vec<[u32; 3]>,
    intr: Intrinsic,
    fixed: Vec<bool>,
    sums: Vec<f64>,
    solver: InteriorSolver,
    /// The triangulation is the input's: made without `delaunay`, or no edge needed a flip (the
    /// flattener is then the one the input triangulation would give, bit for bit).
    on_input: bool,
    /// The full Laplacian grounded at the first boundary vertex, for prescribed turning angles;
    /// factorised when first needed.
    neumann: std::cell::OnceCell<InteriorSolver>,
}

impl Flattener {
    /// Factorises `disk`'s Laplacian with its boundary fixed.
    pub(crate) fn new(disk: &DiskMesh, delaunay: bool) -> Result<Self, UvError> {
        let nv = disk.positions.len();
        let nb = disk.boundary.len();
        if nb < 3 {
            return Err(UvError::Internal("disk boundary with fewer than 3 edges".into()));
        }
        let input = Intrinsic::new(&disk.positions, &disk.triangles);
        let (tris, intr) =
            if delaunay { input.delaunay(&disk.triangles) } else { (disk.triangles.clone(), input.clone()) };
        let mut fixed = vec![false; nv];
        for i in 0..nb {
            fixed[disk.boundary_vertex(i) as usize] = true;
        }
        let solver = InteriorSolver::new(&intr, &tris, &fixed)?;
        let sums = intr.angle_sums(&tris, nv);
        let on_input = tris == disk.triangles;
        Ok(Flattener {
            input_lengths: input.lengths,
            tris,
            intr,
            fixed,
            sums,
            solver,
            on_input,
            neumann: Default::default(),
        })
    }

    /// True when the flattener is on the input triangulation (see [`Flattener::new`]'s
    /// `delaunay`): a flattener of the same disk without `delaunay` would be the same.
    pub(crate) fn on_input(&self) -> bool {
        self.on_input
    }

    /// The factorised `L_II` with the boundary fixed (of the input triangulation when the
    /// flattener was made without `delaunay`, or flipped nothing: see [`Flattener::on_input`]).
    pub(crate) fn solver(&self) -> &InteriorSolver {
        &self.solver
    }

    /// Flattens `disk` (the one the flattener was made for) with the given boundary condition.
    pub(crate) fn flatten(&self, disk: &DiskMesh, boundary: Boundary) -> Result<Vec<V2>, UvError> {
        let (tris, intr, fixed, sums, solver) = (&self.tris, &self.intr, &self.fixed, &self.sums, &self.solver);
        let nv = disk.positions.len();
        let nb = disk.boundary.len();
        if fixed.len() != nv {
            return Err(UvError::Internal("flattener made for another disk".into()));
        }
        let lengths0: Vec<f64> =
            disk.boundary.iter().map(|&(t, k)| self.input_lengths[t as usize][k as usize]).collect();
        // Turning angles k̃ at the boundary vertices (loop order) and target boundary lengths.
        let (ktilde, lengths): (Vec<f64>, Vec<f64>) = match boundary {
            Boundary::Curvature(k) if k.len() == nb => {
                // Neumann → Dirichlet: (L u)_I = −K_I, (L u)_B = k̃ − k, grounded at one vertex
                // (the right-hand side sums to zero when Σk̃ = 2π, so dropping a row is exact).
                let neumann = match self.neumann.get() {
                    Some(n) => n,
                    None => {
                        let ground = disk.boundary_vertex(0) as usize;
                        let mut only_ground = vec![false; nv];
                        only_ground[ground] = true;
                        let n = InteriorSolver::new(intr, tris, &only_ground)?;
                        self.neumann.get_or_init(|| n)
                    }
                };
                let mut rhs: Vec<f64> = (0..nv).map(|v| sums[v] - 2.0 * PI).collect();
                for (i, &kt) in k.iter().enumerate() {
                    let v = disk.boundary_vertex(i) as usize;
                    rhs[v] = kt - (PI - sums[v]);
                }
                let u = neumann.solve(&[rhs])?.remove(0);
                (k.to_vec(), scaled_lengths(disk, &u, &lengths0)?)
            }
            Boundary::Curvature(_) => return Err(UvError::Internal("target curvature length".into())),
            Boundary::Scale(u) if u.len() != nv => return Err(UvError::Internal("scale factor length".into())),
            Boundary::MinArea | Boundary::Scale(_) => {
                // Dirichlet → Neumann: L_II u_I = −K_I − L_IB u_B, then k̃ = k + (L u)_B.
                let mut u: Vec<f64> = match boundary {
                    Boundary::Scale(s) => (0..nv).map(|v| if fixed[v] { s[v] } else { 0.0 }).collect(),
                    _ => vec![0.0; nv],
                };
                let mut lub = vec![0.0; nv];
                intr.apply(tris, &u, &mut lub);
                let rhs: Vec<f64> = (0..nv).map(|v| if fixed[v] { 0.0 } else { sums[v] - 2.0 * PI - lub[v] }).collect();
                let ui = solver.solve(&[rhs])?.remove(0);
                for v in 0..nv {
                    if !fixed[v] {
                        u[v] = ui[v];
                    }
                }
                let mut lu = vec![0.0; nv];
                intr.apply(tris, &u, &mut lu);
                let kt = (0..nb)
                    .map(|i| {
                        let v = disk.boundary_vertex(i) as usize;
                        (PI - sums[v]) + lu[v]
                    })
                    .collect();
                (kt, scaled_lengths(disk, &u, &lengths0)?)
            }
        };

        // Unit tangents.
        let mut phi = 0.0;
        let tangents: Vec<V2> = ktilde
            .iter()
            .map(|&k| {
                phi += k;
                [phi.cos(), phi.sin()]
            })
            .collect();
        // Close the curve: l̃ = l* − N⁻¹Tᵀ(T N⁻¹ Tᵀ)⁻¹ T l*, with N⁻¹ = diag(l*).
        let (mut m00, mut m01, mut m11, mut r0, mut r1) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for (l, t) in lengths.iter().zip(&tangents) {
            m00 += l * t[0] * t[0];
            m01 += l * t[0] * t[1];
            m11 += l * t[1] * t[1];
            r0 += l * t[0];
            r1 += l * t[1];
        }
        let det = m00 * m11 - m01 * m01;
        if det == 0.0 || !det.is_finite() {
            return Err(UvError::Internal("boundary tangents do not span the plane".into()));
        }
        let s0 = (m11 * r0 - m01 * r1) / det;
        let s1 = (m00 * r1 - m01 * r0) / det;
        let mut gamma = [vec![0.0; nv], vec![0.0; nv]];
        let mut p = [0.0, 0.0];
        for i in 0..nb {
            let v = disk.boundary_vertex(i) as usize;
            gamma[0][v] = p[0];
            gamma[1][v] = p[1];
            let t = tangents[i];
            let lt = lengths[i] - lengths[i] * (t[0] * s0 + t[1] * s1);
            p[0] += lt * t[0];
            p[1] += lt * t[1];
        }

        // Harmonic extension: L_II x_I = −L_IB γ_B.
        let mut rhs = [vec![0.0; nv], vec![0.0; nv]];
        for c in 0..2 {
            intr.apply(tris, &gamma[c], &mut rhs[c]);
            rhs[c].iter_mut().for_each(|x| *x = -*x);
        }
        let x = solver.solve(&rhs)?;
        let uv: Vec<V2> =
            (0..nv).map(|v| if fixed[v] { [gamma[0][v], gamma[1][v]] } else { [x[0][v], x[1][v]] }).collect();
        Ok(uv)
    }
}

/// An `n` × `n` grid of unit cells placed in 3D by `place(i, j)`, two triangles per cell, as a
/// disk (for the flattening tests).
#[cfg(test)]
pub(crate) fn grid_disk(n: u32, place: &dyn Fn(f64, f64) -> V3) -> Result<DiskMesh, UvError> {
    let mut positions = Vec::new();
    for j in 0..=n {
        for i in 0..=n {
            positions.push(place(f64::from(i), f64::from(j)));
        }
    }
    let id = |i: u32, j: u32| j * (n + 1) + i;
    let mut tris = Vec::new();
    for j in 0..n {
        for i in 0..n {
            tris.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
            tris.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
        }
    }
    let topo = crate::mesh_topology::Topology::build(&tris, &|_, _| false)?;
    if !topo.is_disk() {
        return Err(UvError::Internal("the grid is not a disk".into()));
    }
    Ok(DiskMesh {
        positions: topo.vertex_source.iter().map(|&v| positions[v as usize]).collect(),
        triangles: topo.triangles.clone(),
        boundary: topo.loops[0].iter().map(|h| (h.tri, h.slot)).collect(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A planar grid flattens to itself up to a rigid motion: QC exactly 1 within 1e-9.
    #[test]
    fn planar_grid_is_isometric() -> Result<(), UvError> {
        let disk = grid_disk(6, &|x, y| [x + 0.1 * y, y, 0.0])?;
        let uv = flatten(&disk, Boundary::MinArea, true)?;
        for t in &disk.triangles {
            let p = t.map(|v| disk.positions[v as usize]);
            let q = t.map(|v| uv[v as usize]);
            let (s1, s2, det) =
                crate::geom::jacobian_singular_values(p, q).ok_or_else(|| UvError::Internal("degenerate".into()))?;
            assert!(det > 0.0);
            assert!((s1 - 1.0).abs() < 1e-9 && (s2 - 1.0).abs() < 1e-9, "{s1} {s2}");
        }
        Ok(())
    }

    /// A planar square's boundary is straight but at its four corners (π/2 each); bent into a
    /// zigzag (every other boundary point of one side pushed out), it turns on that side too.
    #[test]
    fn boundary_turning_is_zero_on_straight_sides() -> Result<(), UvError> {
        let square = grid_disk(4, &|x, y| [x, y, 0.0])?;
        let corners: Vec<usize> = (0..square.boundary.len())
            .filter(|&i| {
                let p = square.positions[square.boundary_vertex(i) as usize];
                (p[0] == 0.0 || p[0] == 4.0) && (p[1] == 0.0 || p[1] == 4.0)
            })
            .collect();
        assert_eq!(corners.len(), 4);
        assert!((square.boundary_turning(&[]) - 2.0 * PI).abs() < 1e-12);
        assert!(square.boundary_turning(&corners) < 1e-12);
        let zigzag = grid_disk(4, &|x, y| [x, if y == 0.0 && x % 2.0 == 1.0 { -0.3 } else { y }, 0.0])?;
        assert!(zigzag.boundary_turning(&corners) > 1.0);
        Ok(())
    }
}
