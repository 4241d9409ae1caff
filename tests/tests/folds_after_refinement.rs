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

/// A triangle corner: its position's index and its (u,v) on the face.
type Corner = (usize, [f64; 2]);

/// The largest turn (degrees) of the exact surface normal along one face's boundary sides (the
/// sides of a face's triangles that no other triangle of the face shares) at least `shortest`
/// long (model units), over the faces `keep` picks by entity, with the side where it is. A
/// corner where the parametrisation is singular (a pole, an apex) does not count.
fn boundary_turn(
    model: &nurbs::Model,
    mesh: &mesher::ModelMesh,
    keep: &dyn Fn(u64) -> bool,
    shortest: f64,
) -> (f64, String) {
    use std::collections::BTreeMap;
    let mut worst = (0.0, String::new());
    for item in mesh.parts.iter().flat_map(|p| &p.items) {
        let sm = &item.mesh;
        // Per face, per side (welded corners): how many triangles use it, and one use's corners
        // as (position index, (u,v)).
        let mut sides: BTreeMap<(usize, u32, u32), (usize, [Corner; 2])> = BTreeMap::new();
        for (ti, (t, f)) in sm.triangles.iter().zip(&sm.face_of_triangle).enumerate() {
            for k in 0..3 {
                let (i, j) = (t[k] as usize, t[(k + 1) % 3] as usize);
                let (wi, wj) = (sm.welded[i], sm.welded[j]);
                let key = (f.index(), wi.min(wj), wi.max(wj));
                let uv = sm.corner_uvs[ti];
                let e = sides.entry(key).or_insert((0, [(i, uv[k]), (j, uv[(k + 1) % 3])]));
                e.0 += 1;
            }
        }
        for ((f, _, _), (uses, ends)) in sides {
            let face = &model.topology.faces[f];
            let Some(s) = face.surface.filter(|_| uses == 1 && keep(face.entity.0)) else { continue };
            if (sm.positions[ends[0].0] - sm.positions[ends[1].0]).length() < shortest {
                continue;
            }
            // A corner's (u,v) outside the surface's domain (shifted by a closed surface's
            // period) is not evaluated.
            let dom = model.geometry.surface_domain(s).ok();
            let inside = |uv: [f64; 2]| {
                dom.as_ref().is_some_and(|d| {
                    let within =
                        |x: f64, (a, b): (f64, f64)| x >= a - 1e-9 * (b - a).abs() && x <= b + 1e-9 * (b - a).abs();
                    (d.u_period.is_some() || within(uv[0], d.u)) && (d.v_period.is_some() || within(uv[1], d.v))
                })
            };
            let normal = |uv: [f64; 2]| {
                if !inside(uv) {
                    return None;
                }
                let sp = model.geometry.surface_point(s, uv[0], uv[1]).ok()?;
                let (a, b) = (sp.du.length(), sp.dv.length());
                (a > 1e-6 * b && b > 1e-6 * a).then_some(sp.normal)
            };
            if let (Some(n0), Some(n1)) = (normal(ends[0].1), normal(ends[1].1)) {
                let turn = n0.cross(n1).length().atan2(n0.dot(n1)).to_degrees();
                if turn > worst.0 {
                    worst = (turn, format!("face {} from {:?} to {:?}", face.entity, ends[0].1, ends[1].1));
                }
            }
        }
    }
    worst
}

/// `pythonocc_cylinder_block`'s fillets that taper into corners (#11739, #11744, #11750, #11755,
/// #11761, #11764, #11788, #11791): their edges run nearly straight while the fillets twist
/// about them, and the edge sampler, held to the tangent's turn alone, gave one a 3.7 mm side
/// along which the normal turned 46° at 0.5 mm. The triangle on it leaned across the whole
/// turn, and the refinement points beside it folded over: 2 folded triangles on each of six of
/// them. The sampler now holds the normals of the edge's surfaces to the angle too.
#[test]
fn tapering_fillets_of_cylinder_block_turn_within_the_angle_along_their_edges() -> Result<(), Box<dyn std::error::Error>>
{
    let Some((m, mesh)) = cadto3d_tests::mesh_corpus_file("pythonocc_cylinder_block.stp", 0.5)? else { return Ok(()) };
    let fillets = [11739u64, 11744, 11750, 11755, 11761, 11764, 11788, 11791];
    // Sides shorter than a tenth of the chord are not held to the angle (crease knots).
    let shortest = 0.1 * mesh.parts.iter().map(|p| p.chord).fold(f64::INFINITY, f64::min);
    let (turn, where_) = boundary_turn(&m, &mesh, &|e| fillets.contains(&e), shortest);
    assert!(turn <= 20.5, "the normal turns {turn:.1}° along a boundary side: {where_}");
    let (all, _) = boundary_turn(&m, &mesh, &|_| true, shortest);
    assert!(all <= 20.5, "the normal turns {all:.1}° along a boundary side of the block");
    let by_face = cadto3d_tests::folded_triangles_by_face(&m, &mesh);
    let folded: usize =
        [11739u64, 11750, 11761, 11764, 11788, 11791].iter().map(|e| by_face.get(e).map_or(0, |f| f.0)).sum();
    assert_eq!(folded, 0, "folded triangles on the six fillets that had two each");
    Ok(())
}

/// Samples the edge sampler adds for the turn of a surface can make a face's boundary cross
/// itself in (u,v) where two of its edges run a few µm apart: `occt_bug32596`'s face #161, a
/// rational B-spline with such a sliver, failed so at every chord. A face whose boundary crosses
/// has its edges sampled to their curves alone first, then finer (`CROSSING_RETRIES`). Face
/// #281 of the file crossed at every sampling: its edges #27 and #28 leave a vertex tangent,
/// 0.1 µm apart over 2 mm, and the chords of both cross. As a last resort it takes that tip
/// straightened in (u,v) (`tangent_tips`), and the solid is closed. At these chords #161 is
/// cured by the retries and #281 alone is straightened.
#[test]
fn bug32596_meshes_every_face_and_closes() -> Result<(), Box<dyn std::error::Error>> {
    for chord in [0.5, 0.05] {
        let Some((m, mesh)) = cadto3d_tests::mesh_corpus_file("occt_bug32596_abc_0_13.step", chord)? else {
            return Ok(());
        };
        let entity = |f: nurbs::FaceId| m.topology.faces[f.index()].entity.0;
        let failed: Vec<u64> = mesh.parts.iter().flat_map(|p| p.failures()).map(|(f, _)| entity(*f)).collect();
        assert!(failed.is_empty(), "at {chord} mm, faces not meshed: {failed:?}");
        let straightened: Vec<u64> = mesh.parts.iter().flat_map(|p| p.straightened()).map(entity).collect();
        assert_eq!(straightened, [281], "at {chord} mm, faces straightened");
        let items: Vec<&mesher::ItemMesh> = mesh.parts.iter().flat_map(|p| &p.items).collect();
        assert!(!items.is_empty() && items.iter().all(|i| i.mesh.is_watertight()), "at {chord} mm, a shell is open");
    }
    Ok(())
}

/// The report names the faces meshed with a straightened tip. At the default (relative) chord
/// `occt_bug32596`'s #161 takes one too, where the retries do not cure it: this records that
/// weakness, and a better retry would change the expected list to #281 alone.
#[test]
fn bug32596_report_names_its_straightened_faces() -> Result<(), Box<dyn std::error::Error>> {
    let Some(path) = cadto3d_tests::corpus_file("occt_bug32596_abc_0_13.step") else {
        return Ok(());
    };
    let options = cadto3d::Options { uv: None, ..cadto3d::Options::default() };
    let report = cadto3d::convert(&std::fs::read(path)?, &options)?.report;
    let named: Vec<&str> = report.parts.iter().flat_map(|p| &p.straightened_faces).map(String::as_str).collect();
    assert_eq!(named, ["#281", "#161"]);
    assert_eq!(report.faces_meshed, report.faces);
    Ok(())
}

/// A fold turned well over (its flat normal more than about 101.5° from a corner's normal) is
/// split down to 0.3 of the chord, where one nearer edge-on stops at the chord (`SEVERE_FOLD`):
/// `pythonocc_cylinder_block`'s fillets that taper into corners are meshed in triangles smaller
/// than the chord, and 22 were left folded at 0.5 mm (this test's count: against the written
/// normals, averaged across tangent edges); now 15 at 0.5 mm and 4 at 0.05 mm.
#[test]
fn cylinder_block_hardly_folds() -> Result<(), Box<dyn std::error::Error>> {
    for (chord, most) in [(0.5, 16), (0.05, 5)] {
        let Some((m, mesh)) = cadto3d_tests::mesh_corpus_file("pythonocc_cylinder_block.stp", chord)? else {
            return Ok(());
        };
        let (folded, triangles) = cadto3d_tests::folded_triangles(&m, &mesh, &|_| true);
        eprintln!("{folded} of {triangles} triangles folded at {chord} mm");
        assert!(folded <= most, "{folded} of {triangles} triangles fold over the surface at {chord} mm");
    }
    Ok(())
}
