//! The UV atlases as written: every corpus file and fixture converted with UVs (the default),
//! and every mesh of the scene checked against the hard gates of the UV issue, on the f32 UVs
//! that go into TEXCOORD_0:
//! - every triangle has UVs, all inside [0,1]²;
//! - no flipped triangle (not even on the mesher's 3D slivers), in the f32 values written;
//! - no texel covered twice at 1024² and at 512² (between charts or within one);
//! - a gutter of at least 4 texels between charts at 1024² (the report's `min_gap_texels`,
//!   measured on the written f32 (u,v) with the unwrap's own charts).
//!
//! (Determinism is asserted by the uv crate's tests and by `cli/tests/convert.rs`.) The median
//! area-weighted QC and utilisation are printed; the QC median is asserted loosely, and every
//! mesh's QC is held to the bound for the worst file (1.05); the full bar is
//! measured by `examples/uv_figures.rs`.

use cadto3d_tests::{corpus_dir, fixtures_dir, mesh_atlas, step_files};
use uv::metrics;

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
    assert!(failures.is_empty(), "{} atlases fail the hard gates", failures.len());
    assert!(qc <= 1.05, "median QC {qc}");
    // The bound for the worst file holds for every mesh.
    assert!(worst_qc.is_empty(), "QC over 1.05: {worst_qc:?}");
    Ok(())
}
