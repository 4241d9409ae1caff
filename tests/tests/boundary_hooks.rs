//! Boundaries with micrometre hooks mesh. Skips without the corpus.
//!
//! - `occt_trj4_pm2` at 0.05 mm: an edge that leaves a seam by 1 µm back along it (clamped onto
//!   the seam in (u,v), so overlapping the edge before it, #8060), and edges that curl back on
//!   themselves over 15 µm (#30200, #35613), were sampled at 30 nm by the crossing retries (the
//!   tangent's turn was asked of pieces down to a thousandth of a quartered chord), and their
//!   boundary chords crossed. Pieces under a hundredth of the chord are no longer split for the
//!   turn.
//! - `sparkfun_push_smd` at 0.5 mm: four domes bounded by a 1 µm circle at a seam, 0.4 µm
//!   between its points, where a thousandth of the chord is 0.5 µm: Newton from the first point
//!   was held at the seam and gave its (u,v) back for the second, and two boundary points
//!   coincided. Such a foot is now searched for.

/// The faces of a file that fail at a chord, by entity id.
fn failures(name: &str, chord_mm: f64) -> Result<Option<Vec<u64>>, Box<dyn std::error::Error>> {
    let Some((_, mesh)) = cadto3d_tests::mesh_corpus_file(name, chord_mm)? else { return Ok(None) };
    let mut failed = Vec::new();
    for pm in &mesh.parts {
        for (_, e) in pm.failures() {
            if let mesher::MeshError::Face { entity, .. } = e {
                failed.push(entity.0);
            }
        }
    }
    Ok(Some(failed))
}

#[test]
fn trj4_pm2_meshes_every_face_at_five_hundredths_of_a_millimetre() -> Result<(), Box<dyn std::error::Error>> {
    let Some(failed) = failures("occt_trj4_pm2-ec-214.stp", 0.05)? else { return Ok(()) };
    assert!(failed.is_empty(), "faces not meshed: {failed:?}");
    Ok(())
}

#[test]
fn sparkfun_push_domes_mesh_at_half_a_millimetre() -> Result<(), Box<dyn std::error::Error>> {
    let Some(failed) = failures("sparkfun_push_smd_6.2x6.2mm_h7.0mm.step", 0.5)? else { return Ok(()) };
    assert!(failed.is_empty(), "faces not meshed: {failed:?}");
    Ok(())
}
