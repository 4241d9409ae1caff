//! The least-squares conformal map of a disk (Lévy et al. 2002, in the form of Mullen et al.
//! 2008): the (u,v) minimising the conformal energy `E_C = E_D − A`, the cotan Dirichlet energy
//! of both coordinates less the signed area of the image, with two boundary vertices pinned and
//! the rest of the boundary free. It measures conformality triangle by triangle, where BFF's
//! harmonic extension on the intrinsic Delaunay triangulation does not: a strip of needles
//! (`occt_bug29715`) came out of BFF at QC 1.055 at best and of this map at 1.043. It is a
//! candidate beside BFF's, tried where BFF's best QC is poor.

use faer::linalg::solvers::Solve;
use faer::sparse::{SparseColMat, Triplet};
use faer::{Mat, Side};

use crate::bff::DiskMesh;
use crate::error::UvError;
use crate::geom::{dist3, V2};
use crate::laplacian::Intrinsic;

/// The least-squares conformal map of `disk`, per disk vertex (any rotation and scale: the
/// pins set them).
pub(crate) fn lscm(disk: &DiskMesh) -> Result<Vec<V2>, UvError> {
    let nv = disk.positions.len();
    let nb = disk.boundary.len();
    if nb < 3 {
        return Err(UvError::Internal("disk boundary with fewer than 3 edges".into()));
    }
    let boundary: Vec<usize> =
        disk.boundary.iter().map(|&(t, k)| disk.triangles[t as usize][k as usize] as usize).collect();
    // Pins: the first boundary vertex at the origin, the boundary vertex furthest from it (in 3D)
    // on the u axis at its 3D distance.
    let a = boundary[0];
    let b = boundary
        .iter()
        .copied()
        .max_by(|&x, &y| {
            let (dx, dy) = (dist3(disk.positions[a], disk.positions[x]), dist3(disk.positions[a], disk.positions[y]));
            dx.total_cmp(&dy)
        })
        .filter(|&b| b != a)
        .ok_or_else(|| UvError::Internal("a disk boundary of one point".into()))?;
    let mut pinned: Vec<Option<V2>> = vec![None; nv];
    pinned[a] = Some([0.0, 0.0]);
    pinned[b] = Some([dist3(disk.positions[a], disk.positions[b]), 0.0]);
    // Unknowns: u then v of every free vertex.
    let mut index = vec![u32::MAX; nv];
    let mut n = 0u32;
    for v in 0..nv {
        if pinned[v].is_none() {
            index[v] = n;
            n += 1;
        }
    }
    let free = n as usize;
    // Degree of freedom `d` of vertex `v`: coordinate `c` (0 = u, 1 = v).
    let dof = |v: usize, c: usize| -> Result<usize, f64> {
        match pinned[v] {
            Some(p) => Err(p[c]),
            None => Ok(index[v] as usize + c * free),
        }
    };
    let mut entries: Vec<Triplet<u32, u32, f64>> = Vec::new();
    let mut rhs = vec![0.0; 2 * free];
    // The Hessian entry (r, c) of ½ xᵀ H x, given once per unordered pair (both halves are
    // added here): the lower triangle to the matrix, pinned columns to the right-hand side.
    let mut add = |r: Result<usize, f64>, c: Result<usize, f64>, val: f64| {
        for (x, y) in [(r, c), (c, r)] {
            match (x, y) {
                (Ok(i), Ok(j)) if i >= j => entries.push(Triplet::new(i as u32, j as u32, val)),
                (Ok(i), Err(p)) => rhs[i] -= val * p,
                _ => {}
            }
        }
    };
    let intr = Intrinsic::new(&disk.positions, &disk.triangles);
    for (t, w) in disk.triangles.iter().zip(&intr.weights) {
        for k in 0..3 {
            let (i, j) = (t[k] as usize, t[(k + 1) % 3] as usize);
            if i == j {
                continue;
            }
            for c in 0..2 {
                let (di, dj) = (dof(i, c), dof(j, c));
                // w (x_i − x_j)²/2 per coordinate: w on each diagonal (a pair with itself
                // counts once), −w between them.
                add(di, di, 0.5 * w[k]);
                add(dj, dj, 0.5 * w[k]);
                add(di, dj, -w[k]);
            }
        }
    }
    // −A, A = ½ Σ over boundary edges i → j (interior on the left) of u_i v_j − u_j v_i.
    for s in 0..nb {
        let (i, j) = (boundary[s], boundary[(s + 1) % nb]);
        add(dof(i, 0), dof(j, 1), -0.5);
        add(dof(j, 0), dof(i, 1), 0.5);
    }
    let mat = SparseColMat::<u32, f64>::try_new_from_triplets(2 * free, 2 * free, &entries)
        .map_err(|e| UvError::Internal(format!("least-squares conformal matrix: {e:?}")))?;
    let llt = mat
        .sp_cholesky(Side::Lower)
        .map_err(|e| UvError::Internal(format!("cholesky of the conformal energy failed: {e:?}")))?;
    let mut x = Mat::<f64>::zeros(2 * free, 1);
    for (i, r) in rhs.iter().enumerate() {
        x[(i, 0)] = *r;
    }
    llt.solve_in_place(x.as_mut());
    let mut uv = vec![[0.0; 2]; nv];
    for v in 0..nv {
        uv[v] = match pinned[v] {
            Some(p) => p,
            None => [x[(index[v] as usize, 0)], x[(index[v] as usize + free, 0)]],
        };
        if !uv[v][0].is_finite() || !uv[v][1].is_finite() {
            return Err(UvError::Internal("non-finite least-squares conformal solve".into()));
        }
    }
    Ok(uv)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bff::grid_disk;

    /// A sheared planar grid with a bump in its height: flat, it maps to itself up to a
    /// similarity (every triangle scaled alike, none turned over); bent, it stays within QC
    /// 1.01 everywhere.
    #[test]
    fn planar_grid_is_a_similarity_and_a_bent_one_stays_conformal() -> Result<(), UvError> {
        let n = 6;
        for bump in [0.0, 0.3] {
            let disk = grid_disk(n, &|x, y| {
                let z = bump * (x * std::f64::consts::PI / f64::from(n)).sin() * (y / f64::from(n));
                [x + 0.1 * y, y, z]
            })?;
            let uv = lscm(&disk)?;
            let mut scales = Vec::new();
            for t in &disk.triangles {
                let p = t.map(|v| disk.positions[v as usize]);
                let q = t.map(|v| uv[v as usize]);
                let (s1, s2, det) = crate::geom::jacobian_singular_values(p, q)
                    .ok_or_else(|| UvError::Internal("degenerate".into()))?;
                assert!(det > 0.0, "turned over");
                if bump == 0.0 {
                    assert!((s1 / s2 - 1.0).abs() < 1e-9, "{s1} {s2}");
                    scales.push(s1);
                } else {
                    assert!(s1 / s2 < 1.01, "{s1} {s2}");
                }
            }
            if bump == 0.0 {
                let (lo, hi) = scales.iter().fold((f64::INFINITY, 0.0f64), |(l, h), &s| (l.min(s), h.max(s)));
                assert!(hi - lo < 1e-9, "scales {lo}..{hi}");
            }
        }
        Ok(())
    }
}
