//! The GLBs import into a real engine-side client. Where `blender-import` (from ../shared/tools,
//! with Blender installed) is on PATH, converted files are imported headless and checked: the
//! world box in metres (Y up) matches the model's box × its unit, coloured files keep their
//! colours, assemblies keep their hierarchy (one object per placed instance), and a part placed
//! several times is one mesh shared by several objects. Skips cleanly without the tool.

use cadto3d_tests::{corpus_dir, fixtures_dir};
use std::path::{Path, PathBuf};
use std::process::Command;

fn tool() -> Option<PathBuf> {
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path).map(|d| d.join("blender-import")).find(|p| p.is_file())
}

fn check(tool: &Path, step: &Path, scratch: &Path) -> Result<bool, Box<dyn std::error::Error>> {
    let name = step.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let bytes = std::fs::read(step)?;
    let out = cadto3d::convert(&bytes, &cadto3d::Options::default())?;
    let glb = scratch.join(format!("{name}.glb"));
    cadto3d::write_scene(&out.scene, &glb, cadto3d::Format::Glb, 1.0)?;
    let json = scratch.join(format!("{name}.json"));
    let run = Command::new(tool).arg(&glb).arg("--json").arg(&json).output()?;
    let stderr = String::from_utf8_lossy(&run.stderr);
    if stderr.contains("blender not found") {
        eprintln!("skipped: {stderr}");
        return Ok(false);
    }
    assert!(run.status.success(), "{name}: Blender import failed: {stderr}");
    let r: serde_json::Value = serde_json::from_slice(&std::fs::read(&json)?)?;
    assert_eq!(r["ok"], true, "{name}");
    let read = cadto3d::read(&bytes)?;
    let m = &read.model;
    // Box: the model's (from its B-rep boundary) in metres, Z up → Y up.
    let b = m.model_bbox();
    let unit = m.units.length.si_factor;
    let want = [(b.max.x - b.min.x) * unit, (b.max.z - b.min.z) * unit, (b.max.y - b.min.y) * unit];
    let got: Vec<f64> = (0..3).map(|k| r["world_bbox_yup"]["size"][k].as_f64().unwrap_or(-1.0)).collect();
    let diag = (want[0] * want[0] + want[1] * want[1] + want[2] * want[2]).sqrt();
    for k in 0..3 {
        assert!((got[k] - want[k]).abs() <= 0.01 * diag, "{name}: box {got:?} m, model {want:?} m");
    }
    // Hierarchy: one object per placed instance (the importer may add nothing else).
    let instances = m.instances().len();
    assert_eq!(r["object_count"].as_u64(), Some(instances as u64), "{name}: objects vs instances");
    // Instancing: meshes shared when a part is placed more than once.
    let placed_meshes = r["mesh_object_count"].as_u64().unwrap_or(0);
    let meshes = r["mesh_count"].as_u64().unwrap_or(0);
    if m.instance_counts().iter().zip(&m.parts).any(|(&n, p)| n > 1 && !p.items.is_empty()) {
        assert!(meshes < placed_meshes, "{name}: {meshes} meshes for {placed_meshes} placed objects");
    }
    // Colours: a file with colours gets non-default materials.
    if !m.colours.is_empty() {
        let coloured = r["materials"]
            .as_array()
            .map(|a| a.iter().filter(|x| !x["name"].as_str().unwrap_or("").starts_with("default")).count())
            .unwrap_or(0);
        assert!(coloured > 0, "{name}: colours lost");
    }
    eprintln!("{name}: Blender imported {} objects, {meshes} meshes, box {got:?} m", r["object_count"]);
    Ok(true)
}

#[test]
fn glbs_import_in_blender_with_box_colours_hierarchy_and_instancing() -> Result<(), Box<dyn std::error::Error>> {
    let Some(tool) = tool() else {
        eprintln!("skipped: blender-import is not on PATH (../shared/tools/setup --clients)");
        return Ok(());
    };
    let mut files: Vec<PathBuf> = Vec::new();
    if let Some(f) = fixtures_dir() {
        files.extend(["assembly_colours.step", "inches.step", "box_holes_fillets.step"].map(|n| f.join(n)));
    }
    if let Some(c) = corpus_dir() {
        // Assemblies with colours and repeated parts from three exporters.
        files.extend(
            [
                "occt_as1-oc-214-mat.stp",
                "cadquery_nested.step",
                "sparkfun_inductor_7.3x6.6mm.stp",
                "pythonocc_as1_pe_203.stp",
            ]
            .map(|n| c.join(n)),
        );
    }
    let scratch = std::env::temp_dir().join(format!("cadto3d-blender-{}", std::process::id()));
    std::fs::create_dir_all(&scratch)?;
    for f in files.iter().filter(|f| f.exists()) {
        if !check(&tool, f, &scratch)? {
            break;
        }
    }
    std::fs::remove_dir_all(&scratch)?;
    Ok(())
}
