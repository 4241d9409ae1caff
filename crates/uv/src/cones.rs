//! Cone singularities placed for area distortion (the greedy placement of Ben-Chen, Gotsman
//! and Bunin 2008, as BFF uses it). On a disk, the log scale factors of the conformal map
//! with u = 0 on the boundary solve `L_II u_I = −K_I`: a sphere cut open, a deep cap or a
//! torus band gets large |u| far from its boundary, i.e. a large area distortion. The
//! interior vertex of largest |u| becomes a cone (u = 0 there too, so it keeps its own
//! curvature), and so on until the predicted area distortion meets the target. The cones are
//! then cut open to the boundary along shortest paths, and the cut disk is flattened with
//! the scale factors on its new boundary ([`crate::bff::Boundary::Scale`]): the map stays
//! conformal, and its area distortion is the predicted one.

use std::f64::consts::PI;

use crate::disk::{finish, seams_to_boundary, Prepared};
use crate::error::UvError;
use crate::geom::{area3, V3};
use crate::laplacian::{InteriorSolver, Intrinsic};
use crate::mesh_topology::Topology;

/// A disk with its cones cut open, and the log scale factor of each of its vertices.
pub(crate) struct ConeDisk {
    /// The cut disk (chart corners mapped as in the input disk).
    pub prep: Prepared,
    /// Log scale factor per vertex of `prep.disk` (0 on the input boundary and at the cones).
    pub scale: Vec<f64>,
}

/// Area-weighted mean of max(r, 1/r) over triangles, r the area scale e^{2ū} normalised so
/// that the total area is kept (the figure [`crate::chart_quality`] reports).
fn predicted_area_distortion(positions: &[V3], tris: &[[u32; 3]], u: &[f64]) -> f64 {
    let (mut a_sum, mut ar_sum) = (0.0, 0.0);
    let per: Vec<(f64, f64)> = tris
        .iter()
        .map(|t| {
            let a = area3(positions[t[0] as usize], positions[t[1] as usize], positions[t[2] as usize]);
            let r = (2.0 * (u[t[0] as usize] + u[t[1] as usize] + u[t[2] as usize]) / 3.0).exp();
            a_sum += a;
            ar_sum += a * r;
            (a, r)
        })
        .collect();
    if a_sum <= 0.0 || ar_sum <= 0.0 {
        return 1.0;
    }
    let norm = a_sum / ar_sum;
    per.iter().map(|&(a, r)| a * (r * norm).max(1.0 / (r * norm))).sum::<f64>() / a_sum
}

/// The scale factors `x` corrected to vanish at the cones: `x − Σ λ_c g_c` with `green[c]` the
/// Laplacian's response `L⁻¹e_c` to cone `c`, and λ solving `[g_c(c')] λ = x(C)` (a principal
/// block of `L⁻¹`, symmetric positive definite, so Cholesky).
fn with_cones(x: &[f64], green: &[Vec<f64>], cones: &[u32]) -> Result<Vec<f64>, UvError> {
    let m = cones.len();
    let a = faer::Mat::<f64>::from_fn(m, m, |i, j| green[j][cones[i] as usize]);
    let r = faer::Mat::<f64>::from_fn(m, 1, |i, _| x[cones[i] as usize]);
    let llt = a.llt(faer::Side::Lower).map_err(|e| UvError::Internal(format!("cone system: {e:?}")))?;
    let lambda = faer::linalg::solvers::Solve::solve(&llt, &r);
    let mut u = x.to_vec();
    for (j, g) in green.iter().enumerate() {
        let l = lambda[(j, 0)];
        for (ui, gi) in u.iter_mut().zip(g) {
            *ui -= l * gi;
        }
    }
    if u.iter().any(|v| !v.is_finite()) {
        return Err(UvError::Internal("non-finite cone scale factors".into()));
    }
    for &c in cones {
        u[c as usize] = 0.0;
    }
    Ok(u)
}

/// Places up to `max_cones` cones on `prep`'s disk until the predicted area distortion is at
/// most `target`, and cuts them open. `None` when no cone is needed or the cut fails.
/// `solver` is the disk's `L_II` on its input triangulation with the boundary fixed.
pub(crate) fn place_cones(
    prep: &Prepared,
    solver: &InteriorSolver,
    target: f64,
    max_cones: usize,
) -> Result<Option<ConeDisk>, UvError> {
    let disk = &prep.disk;
    let nv = disk.positions.len();
    let tris = &disk.triangles;
    let intr = Intrinsic::new(&disk.positions, tris);
    let sums = intr.angle_sums(tris, nv);
    let mut fixed = vec![false; nv];
    for &(t, k) in &disk.boundary {
        fixed[tris[t as usize][k as usize] as usize] = true;
    }
    // The one factorisation, with the boundary fixed (the caller's). Fixing a cone too (u = 0 there) is solved on
    // it as a correction: with x = L⁻¹(−K) and g_c = L⁻¹e_c per cone, u = x − Σ λ_c g_c where
    // the small system [g_c(c')] λ = x(C) makes u vanish at the cones. Then L u = −K holds at
    // every other vertex, so u is the solution with the cones' rows and columns removed,
    // without refactorising for each cone.
    let minus_k: Vec<f64> = (0..nv).map(|v| if fixed[v] { 0.0 } else { sums[v] - 2.0 * PI }).collect();
    let x = solver.solve(&[minus_k])?.remove(0);
    let mut cones: Vec<u32> = Vec::new();
    let mut green: Vec<Vec<f64>> = Vec::new();
    let mut u = x.clone();
    loop {
        if cones.len() >= max_cones || predicted_area_distortion(&disk.positions, tris, &u) <= target {
            break;
        }
        let worst = (0..nv).filter(|&v| !fixed[v]).max_by(|&a, &b| u[a].abs().total_cmp(&u[b].abs()).then(b.cmp(&a)));
        match worst {
            Some(v) if u[v] != 0.0 => {
                fixed[v] = true;
                cones.push(v as u32);
                let mut unit = vec![0.0; nv];
                unit[v] = 1.0;
                green.push(solver.solve(&[unit])?.remove(0));
                u = with_cones(&x, &green, &cones)?;
            }
            _ => break,
        }
    }
    if cones.is_empty() {
        return Ok(None);
    }
    // Cut the cones open on the disk's own topology (its local vertices map back to the
    // disk's vertices through `vertex_source`).
    let topo = Topology::build(tris, &|_, _| false)?;
    let mut local = vec![u32::MAX; nv];
    for (l, &v) in topo.vertex_source.iter().enumerate() {
        local[v as usize] = l as u32;
    }
    let local_cones: Vec<u32> = cones.iter().map(|&c| local[c as usize]).collect();
    if local_cones.contains(&u32::MAX) {
        return Ok(None);
    }
    let lpos: Vec<V3> = topo.vertex_source.iter().map(|&v| disk.positions[v as usize]).collect();
    let Some(seams) = seams_to_boundary(&topo, &lpos, &local_cones) else { return Ok(None) };
    let seam = |a: u32, b: u32| seams.contains(&(a.min(b), a.max(b)));
    let cut = Topology::build(&topo.triangles, &seam)?;
    let source = |v: u32| topo.vertex_source[cut.vertex_source[v as usize] as usize] as usize;
    let cpos: Vec<V3> = (0..cut.num_vertices() as u32).map(|v| disk.positions[source(v)]).collect();
    let scale: Vec<f64> = (0..cut.num_vertices() as u32).map(|v| u[source(v)]).collect();
    let nt = prep.chart_corner.len() / 3;
    Ok(finish(cut, cpos, nt, &[]).map(|prep| ConeDisk { prep, scale }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bff::{flatten, Boundary};
    use crate::disk::{prepare, Diskify};

    /// A hemisphere (a deep cap) flattened with u = 0 on its rim has an area distortion
    /// near 1.4; cones bring the prediction, and the actual flattening, under the target.
    #[test]
    fn cones_bring_a_hemisphere_under_the_target() -> Result<(), UvError> {
        let (n_lat, n_lon) = (16, 48);
        let mut positions: Vec<V3> = vec![[0.0, 0.0, 1.0]];
        for i in 1..=n_lat {
            let th = 0.5 * PI * i as f64 / n_lat as f64;
            for j in 0..n_lon {
                let ph = 2.0 * PI * j as f64 / n_lon as f64;
                positions.push([th.sin() * ph.cos(), th.sin() * ph.sin(), th.cos()]);
            }
        }
        let id = |i: u32, j: u32| 1 + (i - 1) * n_lon + j % n_lon;
        let mut tris = Vec::new();
        for j in 0..n_lon {
            tris.push([0, id(1, j), id(1, j + 1)]);
        }
        for i in 1..n_lat {
            for j in 0..n_lon {
                tris.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
                tris.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
            }
        }
        let topo = Topology::build(&tris, &|_, _| false)?;
        let pos: Vec<V3> = topo.vertex_source.iter().map(|&v| positions[v as usize]).collect();
        let prep = prepare(&topo, &pos, Diskify::AsIs)?.ok_or_else(|| UvError::Internal("no disk".into()))?;
        let target = 1.05;
        let input = crate::bff::Flattener::new(&prep.disk, false)?;
        let cd = place_cones(&prep, input.solver(), target, 24)?.ok_or_else(|| UvError::Internal("no cones".into()))?;
        let uv = flatten(&cd.prep.disk, Boundary::Scale(&cd.scale), true)?;
        let p3: Vec<[V3; 3]> = topo.triangles.iter().map(|t| t.map(|v| pos[v as usize])).collect();
        let per_corner: Vec<[[f64; 2]; 3]> =
            (0..p3.len()).map(|t| [0, 1, 2].map(|k| uv[cd.prep.chart_corner[3 * t + k] as usize])).collect();
        let q = crate::chart_quality::evaluate(&topo, &p3, &per_corner);
        let plain = flatten(&prep.disk, Boundary::MinArea, true)?;
        let plain: Vec<[[f64; 2]; 3]> =
            (0..p3.len()).map(|t| [0, 1, 2].map(|k| plain[prep.chart_corner[3 * t + k] as usize])).collect();
        let q0 = crate::chart_quality::evaluate(&topo, &p3, &plain);
        assert!(q0.area_distortion > 1.2, "without cones {}", q0.area_distortion);
        assert!(q.valid && q.area_distortion < 1.1, "with cones: {q:?}");
        assert!(q.qc < 1.05, "{q:?}");
        Ok(())
    }
}
