//! Folds that refinement leaves are mended afterwards: diagonals swapped, refinement points
//! collapsed, and a face still folded meshed again on finer edges where that folds less
//! (`mesher`'s `unfold` and `fold_retry`). Two files where they were the judge's flipped
//! triangles, at 0.5 mm:
//! - `pythonocc_cylinder_block`'s torus #11810, bounded by a crest circle whose 2.8 mm chords
//!   cut 0.07 mm inside it: the rows of refinement points beside the crest lay outside those
//!   chords in 3D, and 23 of its triangles faced into the part (mended since by the metric's
//!   crest rule, `CREST_SAG`: 264 triangles, none folded, where the unfolding and the finer
//!   edges had left 1190);
//! - `occt_trj8_b1`, whose B-spline faces bunch their rows along their boundaries: 160
//!   triangles folded over all its faces.
//!
//! And one where fold splits made a coarser chord cost more triangles (`build123d_m6`).
//!
//! A triangle counts as folded when its flat normal points against the written normal at one
//! of its corners (the exact surface normal, averaged across tangent edges).

use cadto3d_tests::FoldsByFace;

/// Folded and all triangles of a corpus file at 0.5 mm, on the faces `keep` picks by entity.
fn folds(file: &str, keep: &dyn Fn(u64) -> bool) -> Result<Option<(usize, usize)>, Box<dyn std::error::Error>> {
    Ok(cadto3d_tests::mesh_corpus_file(file, 0.5)?.map(|(m, mesh)| cadto3d_tests::folded_triangles(&m, &mesh, keep)))
}

#[test]
fn torus_crest_of_cylinder_block_hardly_folds() -> Result<(), Box<dyn std::error::Error>> {
    let Some((folded, triangles)) = folds("pythonocc_cylinder_block.stp", &|e| e == 11810)? else { return Ok(()) };
    assert!(triangles > 200, "face #11810 meshed with {triangles} triangles");
    assert!(folded <= 4, "{folded} of face #11810's {triangles} triangles fold over the surface");
    Ok(())
}

#[test]
fn trj8_b1_hardly_folds() -> Result<(), Box<dyn std::error::Error>> {
    let Some((folded, triangles)) = folds("occt_trj8_b1-ec-214.stp", &|_| true)? else { return Ok(()) };
    assert!(triangles > 10_000, "meshed with {triangles} triangles");
    assert!(folded <= 10, "{folded} of {triangles} triangles fold over the surface");
    Ok(())
}

/// A coarser chord gives fewer triangles, not more from fold splits: on `build123d_m6`'s two
/// torus-like surfaces of revolution (#86 and #3790, a 0.225 mm tube on a 5 mm circle, where
/// the angle bounds both directions), the long sides the angle allowed along the tube sagged as
/// much as the tube's rows were apart, and fold splits gave each about 828 triangles at 0.5 mm
/// against 500 at 0.05 mm (the whole screw 3994 against 3372; now 3036 against 3136). LODs
/// need the coarse level to be the smaller one. The two faces are not left folded either.
#[test]
fn coarser_chord_gives_m6_fewer_triangles() -> Result<(), Box<dyn std::error::Error>> {
    let file = "build123d_m6_countersunk_screw.step";
    let (Some(coarse), Some(fine)) = (folds_at(file, 0.5)?, folds_at(file, 0.05)?) else { return Ok(()) };
    for (faces, what) in [(&[86u64, 3790][..], "faces #86 and #3790"), (&[][..], "the screw")] {
        let count = |by_face: &FoldsByFace| -> (usize, usize) {
            by_face
                .iter()
                .filter(|(e, _)| faces.is_empty() || faces.contains(e))
                .fold((0, 0), |(f, t), (_, &(a, b))| (f + a, t + b))
        };
        let ((cf, ct), (ff, ft)) = (count(&coarse), count(&fine));
        assert!(ct < ft, "{what}: {ct} triangles at 0.5 mm, {ft} at 0.05 mm");
        if !faces.is_empty() {
            assert_eq!((cf, ff), (0, 0), "{what}: folded triangles at 0.5 and 0.05 mm");
        }
    }
    Ok(())
}

/// Folded and all triangles by face of a corpus file at a chord in millimetres.
fn folds_at(file: &str, chord_mm: f64) -> Result<Option<FoldsByFace>, Box<dyn std::error::Error>> {
    Ok(cadto3d_tests::mesh_corpus_file(file, chord_mm)?
        .map(|(m, mesh)| cadto3d_tests::folded_triangles_by_face(&m, &mesh)))
}
