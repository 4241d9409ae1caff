//! The UV atlases as written: every corpus file and fixture converted with UVs (the default),
//! and every mesh of the scene checked against the hard gates of the UV issue, on the f32 UVs
//! that go into TEXCOORD_0:
//! - every triangle has UVs, all inside [0,1]²;
//! - no flipped triangle (not even on the mesher's 3D slivers), in the f32 values written;
//! - no texel covered twice at 1024² and at 512² (between charts or within one);
//! - a gutter of at least 4 texels between charts at 1024² (the report's `min_gap_texels`,
//!   measured on the written f32 (u,v) with the unwrap's own charts).
//!
//! Parts whose atlases split long charts' triangles (`UvReport::triangles_added`, a rod's
//! needles from end to end) are also converted without UVs, and each written mesh must stay
//! closed by position where it was (an open one gains open edges where its border is split),
//! with the same area and bounding box, and use at least 0.45 of the square (0.0017 to 0.34
//! unrefined over the corpus); the fixture rod must be refined.
//!
//! (Determinism is asserted by the uv crate's tests and by `cli/tests/convert.rs`.) The median
//! area-weighted QC and utilisation are printed; the QC median is asserted loosely, and every
//! mesh's QC is held to the bound for the worst file (1.05); the full bar is
//! measured by `examples/uv_figures.rs`.

use cadto3d_tests::{closure_by_position, corpus_dir, fixtures_dir, mesh_atlas, step_files};
use uv::metrics;

/// A written mesh's triangles over its primitives' positions.
fn written(mesh: &export::Mesh) -> (Vec<nurbs::Vec3>, Vec<[u32; 3]>) {
    let (mut positions, mut triangles) = (Vec::new(), Vec::new());
    for p in &mesh.primitives {
        let base = positions.len() as u32;
        positions.extend(p.positions.iter().map(|q| nurbs::Vec3::new(q[0], q[1], q[2])));
        triangles.extend(p.triangles.iter().map(|t| t.map(|v| v + base)));
    }
    (positions, triangles)
}

/// Open edges by position, area and bounding box of a written mesh.
fn shape_of(mesh: &export::Mesh) -> (usize, f64, [f64; 6]) {
    let (p, t) = written(mesh);
    let area: f64 = t
        .iter()
        .map(|t| 0.5 * (p[t[1] as usize] - p[t[0] as usize]).cross(p[t[2] as usize] - p[t[0] as usize]).length())
        .sum();
    let mut bounds =
        [f64::INFINITY, f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY];
    for q in &p {
        for (k, c) in [q.x, q.y, q.z].into_iter().enumerate() {
            bounds[k] = bounds[k].min(c);
            bounds[k + 3] = bounds[k + 3].max(c);
        }
    }
    (closure_by_position(&p, &t), area, bounds)
}

#[test]
fn written_atlases_pass_the_hard_gates() -> Result<(), Box<dyn std::error::Error>> {
    let dirs: Vec<_> = [corpus_dir(), fixtures_dir()].into_iter().flatten().collect();
    let mut files = vec![std::path::PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../examples/bracket.step"))];
    for d in &dirs {
        files.extend(step_files(d));
    }
    let mut failures: Vec<String> = Vec::new();
    let (mut meshes, mut triangles) = (0usize, 0usize);
    let mut qcs = Vec::new();
    let mut utils = Vec::new();
    let mut worst_qc: Vec<String> = Vec::new();
    let mut refined: Vec<String> = Vec::new();
    for path in files {
        let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        let bytes = std::fs::read(&path)?;
        let out = match cadto3d::convert(&bytes, &cadto3d::Options::default()) {
            Ok(o) => o,
            Err(e) => {
                eprintln!("{name}: skipped, not convertible: {e}");
                continue;
            }
        };
        // Parts refined for their atlas, against the same file without UVs.
        let added: Vec<&str> = out
            .report
            .parts
            .iter()
            .filter(|p| p.uv.as_ref().is_some_and(|u| u.triangles_added > 0))
            .map(|p| p.name.as_str())
            .collect();
        if !added.is_empty() {
            let plain = cadto3d::convert(&bytes, &cadto3d::Options { uv: None, ..cadto3d::Options::default() })?;
            for (m, m0) in out.scene.meshes.iter().zip(&plain.scene.meshes) {
                let part = m.name.as_str();
                if !added.contains(&part) {
                    continue;
                }
                refined.push(format!("{name} {part}"));
                let ((open, area, bounds), (open0, area0, bounds0)) = (shape_of(m), shape_of(m0));
                let bounds_moved = bounds.iter().zip(&bounds0).any(|(a, b)| (a - b).abs() > 1e-9 * (1.0 + b.abs()));
                if (open0 == 0 && open > 0) || (area - area0).abs() > 1e-9 * area0 || bounds_moved {
                    failures.push(format!(
                        "{name} {part}: refined for its atlas, {open} open edges (unrefined {open0}), area {area} ({area0})"
                    ));
                }
            }
            for p in out.report.parts.iter().filter(|p| added.contains(&p.name.as_str())) {
                let used = p.uv.as_ref().map_or(0.0, |u| u.utilisation);
                if used < 0.45 {
                    failures.push(format!("{name} {}: refined for its atlas, uses only {used:.3}", p.name));
                }
            }
        }
        for part in &out.report.parts {
            match &part.uv {
                Some(u) if u.error.is_some() => {
                    failures.push(format!("{name} {}: no UVs: {:?}", part.name, u.error));
                }
                Some(u) if u.min_gap_texels < 4.0 - 1e-6 => {
                    failures.push(format!("{name} {}: gutter {:.2} texels", part.name, u.min_gap_texels));
                }
                _ => {}
            }
        }
        for mesh in &out.scene.meshes {
            // The part's atlas spans all its primitives.
            let Some((positions, tris, corner_uvs)) = mesh_atlas(mesh) else {
                failures.push(format!("{name} {}: a primitive without UVs", mesh.name));
                continue;
            };
            if tris.is_empty() {
                continue;
            }
            meshes += 1;
            triangles += tris.len();
            let what = format!("{name} {}", mesh.name);
            let flipped = metrics::flipped_triangles(&corner_uvs);
            let outside = metrics::corners_outside_unit_square(&corner_uvs);
            let overlap = metrics::overlap_texels(&corner_uvs, 1024) + metrics::overlap_texels(&corner_uvs, 512);
            if flipped + outside + overlap > 0 {
                failures.push(format!(
                    "{what}: {flipped} flipped, {outside} corners outside, {overlap} overlapping texels"
                ));
            }
            let qc = metrics::qc_mean(&positions, &tris, &corner_uvs);
            if qc.is_nan() || qc > 1.05 {
                worst_qc.push(format!("{what}: QC {qc:.4}"));
            }
            qcs.push(qc);
            utils.push(metrics::utilisation(&corner_uvs));
        }
    }
    let median = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v.get(v.len() / 2).copied().unwrap_or(f64::NAN)
    };
    let (qc, util) = (median(&mut qcs), median(&mut utils));
    eprintln!(
        "{meshes} meshes, {triangles} triangles: median QC {qc:.4}, worst {:.4}; median utilisation {util:.3}, worst {:.3}: {} failures",
        qcs.last().copied().unwrap_or(f64::NAN),
        utils.first().copied().unwrap_or(f64::NAN),
        failures.len()
    );
    for f in &failures {
        eprintln!("  {f}");
    }
    eprintln!("refined for their atlases: {refined:?}");
    if fixtures_dir().is_some() {
        assert!(refined.iter().any(|r| r.starts_with("rod.step")), "the rod fixture is not refined");
    }
    assert!(failures.is_empty(), "{} atlases fail the hard gates", failures.len());
    assert!(qc <= 1.05, "median QC {qc}");
    // The bound for the worst file holds for every mesh.
    assert!(worst_qc.is_empty(), "QC over 1.05: {worst_qc:?}");
    Ok(())
}
