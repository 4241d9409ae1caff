//! Folds made while refinement is still under way are split, not given up on. A torus face of
//! `occt_trj4_pm2` (#942, a quarter tube) had 12 folded triangles after the first refinement
//! pass and 114 four passes later, while a hundred sides a pass were still split for the chord
//! and the angle. Counted from the first pass's 12, the fold splitting stopped after six passes
//! without fewer, and 26 triangles were left folded over the surface (flat normal against the
//! exact normal at a corner): slivers along the tube's latitudes that an engine shades black
//! and the judge counts as flipped. A pass still refining for the bounds now starts that count
//! afresh, and none is left.

#[test]
fn torus_face_of_trj4_pm2_has_no_folds_at_half_a_millimetre() -> Result<(), Box<dyn std::error::Error>> {
    let Some((m, mesh)) = cadto3d_tests::mesh_corpus_file("occt_trj4_pm2-ec-214.stp", 0.5)? else { return Ok(()) };
    let (folded, triangles) = cadto3d_tests::folded_triangles(&m, &mesh, &|e| e == 942);
    assert!(triangles > 1000, "face #942 meshed with {triangles} triangles");
    assert_eq!(folded, 0, "{folded} of face #942's {triangles} triangles fold over the surface");
    Ok(())
}
