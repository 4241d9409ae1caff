//! Re-tessellation through the library and levels of detail, on real input:
//! - one part of the generated 60-part assembly re-tessellated alone follows its own settings
//!   (more triangles, its achieved chord error within its own chord, the rule recorded) while
//!   every other part keeps its mesh exactly; meshing them again with the first settings gives
//!   the first meshes back, and meshing with a reused `Prepared` equals a one-off `mesh_parts`;
//! - levels of detail (`--lod 0.05,0.5,2mm` in the library) lose triangles level by level, and
//!   every level is watertight and within its own chord wherever the finest level is, and
//!   validator clean where the Khronos validator is installed. The coarse levels are the
//!   regression tests of two mesher fixes: a sphere at 2 mm / 60° used to lose its only face
//!   (collapsed triangles across the seam were dropped, not split), and the m6 screw at 0.5 mm
//!   lost a face to boundary chords crossing in (u,v) (now its edges are refined and retried).

use cadto3d::{Document, Length, Options, Rule, Settings};
use cadto3d_tests::{corpus_dir, fixture_file, fixtures_dir, gltf_validator, validate_gltf};
use std::path::PathBuf;

#[test]
fn one_part_follows_its_own_settings_and_the_others_keep_their_meshes() -> Result<(), Box<dyn std::error::Error>> {
    let Some(path) = fixture_file("assembly_parts.step") else { return Ok(()) };
    let doc = Document::open(&std::fs::read(&path)?, &cadto3d::ReadOptions::default())?;
    assert!(doc.model().parts.len() >= 50, "the fixture has at least 50 distinct parts");
    let coarse = Settings { rules: vec![Rule::parse("*=chord:0.2mm")?], ..Settings::default() };
    let before = doc.tessellate(None, &coarse, &|_| {})?;
    let picked = doc.select("part_1[0-4]")?;
    assert_eq!(picked.len(), 5);
    let fine = Settings { rules: vec![Rule::parse("part_1[0-4]=chord:0.002mm")?], ..Settings::default() };
    let mut after = before.clone();
    after.update(doc.tessellate(Some(&picked), &fine, &|_| {})?);
    for (i, (b, a)) in before.parts.iter().zip(&after.parts).enumerate() {
        let (Some(b), Some(a)) = (b, a) else { continue };
        let name = &doc.model().parts[i].name;
        if picked.iter().any(|p| p.index() == i) {
            assert!((a.mesh.chord - 0.002).abs() < 1e-12, "{name}: chord {}", a.mesh.chord);
            assert!(a.mesh.max_error() <= a.mesh.chord, "{name}: error {} over {}", a.mesh.max_error(), a.mesh.chord);
            assert!(
                a.mesh.triangle_count() > b.mesh.triangle_count(),
                "{name}: {} triangles at 0.002 mm, {} at 0.2 mm",
                a.mesh.triangle_count(),
                b.mesh.triangle_count()
            );
            assert_eq!(a.rules, ["part_1[0-4]"]);
        } else {
            assert_eq!(a, b, "{name} was not re-tessellated and keeps its mesh");
        }
    }
    // Meshing the picked parts again with the first settings gives back the first meshes: the
    // prepared work reused by the document changes nothing.
    let mut back = after.clone();
    back.update(doc.tessellate(Some(&picked), &coarse, &|_| {})?);
    for (b, a) in before.parts.iter().zip(&back.parts) {
        assert_eq!(a.as_ref().map(|m| &m.mesh), b.as_ref().map(|m| &m.mesh));
    }
    // And the document's meshes are those of a one-off `mesh_parts` without the preparation.
    let model = doc.model();
    let parts: Vec<nurbs::PartId> = picked.clone();
    let options = mesher::MeshOptions::default().with_chord(mesher::Chord::Absolute(0.2));
    let one_off = mesher::mesh_parts(model, &parts, &|_| options, &|_| {})?;
    let prepared = mesher::Prepared::new(model);
    let reused = mesher::mesh_prepared(model, &prepared, &parts, &|_| options, &|_| {})?;
    assert_eq!(one_off.parts, reused.parts);
    Ok(())
}

fn lod_inputs() -> Vec<PathBuf> {
    let mut v = vec![PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../examples/bracket.step"))];
    if let Some(d) = fixtures_dir() {
        for f in ["assembly_parts.step", "box_holes_fillets.step", "revolved_holes.step", "sphere.step", "torus.step"] {
            v.push(d.join(f));
        }
    }
    if let Some(d) = corpus_dir() {
        for f in ["occt_as1-oc-214-mat.stp", "build123d_m6_countersunk_screw.step", "pythonocc_cylinder_block.stp"] {
            v.push(d.join(f));
        }
    }
    v.retain(|p| p.is_file());
    v
}

#[test]
fn levels_of_detail_coarsen_and_stay_watertight_within_their_chords() -> Result<(), Box<dyn std::error::Error>> {
    let validator = gltf_validator();
    let scratch = std::env::temp_dir().join(format!("cadto3d-lod-{}", std::process::id()));
    std::fs::create_dir_all(&scratch)?;
    for path in lod_inputs() {
        let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        let options = Options {
            lods: vec![Length::Metres(0.05e-3), Length::Metres(0.5e-3), Length::Metres(2e-3)],
            ..Options::default()
        };
        let out = cadto3d::convert(&std::fs::read(&path)?, &options)?;
        let levels = &out.report.levels;
        assert_eq!(levels.len(), 3, "{name}");
        for w in levels.windows(2) {
            assert!(
                w[1].triangles <= w[0].triangles,
                "{name}: LOD{} has {} triangles, LOD{} {}",
                w[1].level,
                w[1].triangles,
                w[0].level,
                w[0].triangles
            );
            for (p1, p0) in w[1].parts.iter().zip(&w[0].parts) {
                assert!(p1.triangles <= p0.triangles, "{name} {}: LOD{} has more triangles", p1.name, w[1].level);
            }
        }
        assert!(levels[2].triangles < levels[0].triangles, "{name}: the coarsest level is no coarser");
        for l in levels {
            for (p, p0) in l.parts.iter().zip(&levels[0].parts) {
                // The mesher's own defects (closed_shells.rs and the OpenCascade comparison
                // track them) are not this test's: a level is held to what the finest achieves.
                if p0.max_chord_error <= p0.chord {
                    let (e, c) = (p.max_chord_error, p.chord);
                    assert!(e <= c, "{name} LOD{} {}: {e} over {c}", l.level, p.name);
                }
                if p0.watertight_items == p0.closed_items {
                    assert_eq!(p.watertight_items, p.closed_items, "{name} LOD{} {}: not watertight", l.level, p.name);
                }
            }
        }
        // Every instance is a group of LOD children.
        let lod_nodes = out.scene.nodes.iter().filter(|n| n.name.ends_with("_LOD2")).count();
        assert!(lod_nodes > 0, "{name}: no _LOD2 node");
        assert!(out.scene.nodes.iter().filter(|n| n.name.contains("_LOD")).all(|n| n.mesh.is_some()));
        if let Some(v) = &validator {
            let glb = scratch.join(format!("{name}.glb"));
            cadto3d::write_scene(&out.scene, &glb, cadto3d::Format::Glb, 1.0)?;
            let text = validate_gltf(v, &glb)?;
            assert!(text.contains("errors=0 warnings=0"), "{name}: validator says {text}");
        }
        eprintln!("{name}: LOD triangles {:?}", levels.iter().map(|l| l.triangles).collect::<Vec<_>>());
    }
    std::fs::remove_dir_all(&scratch)?;
    Ok(())
}
