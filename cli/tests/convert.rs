//! `cadto3d convert` as a user runs it: formats by extension, the report, exit codes, atomic
//! output, and byte-identical output whatever the thread count.

mod common;

use std::path::PathBuf;
use std::process::Command;

fn cadto3d() -> Command {
    Command::new(env!("CARGO_BIN_EXE_cadto3d"))
}

const EXAMPLE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../examples/bracket.step");

fn scratch(name: &str) -> Result<PathBuf, std::io::Error> {
    let d = std::env::temp_dir().join(format!("cadto3d-convert-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d)?;
    Ok(d)
}

/// The JSON chunk of a GLB.
fn glb_json(glb: &[u8]) -> Result<serde_json::Value, Box<dyn std::error::Error>> {
    assert_eq!(&glb[0..4], b"glTF");
    assert_eq!(u32::from_le_bytes(glb[4..8].try_into()?), 2);
    assert_eq!(u32::from_le_bytes(glb[8..12].try_into()?) as usize, glb.len());
    let n = u32::from_le_bytes(glb[12..16].try_into()?) as usize;
    assert_eq!(&glb[16..20], b"JSON");
    Ok(serde_json::from_slice(&glb[20..20 + n])?)
}

#[test]
fn converts_the_example_to_a_watertight_glb_in_metres_y_up() -> Result<(), Box<dyn std::error::Error>> {
    let d = scratch("example")?;
    let (out, report) = (d.join("bracket.glb"), d.join("report.json"));
    let run = cadto3d().args(["convert", EXAMPLE, "-o"]).arg(&out).arg("--report").arg(&report).output()?;
    assert_eq!(run.status.code(), Some(0), "{}", String::from_utf8_lossy(&run.stderr));
    let r: serde_json::Value = serde_json::from_slice(&std::fs::read(&report)?)?;
    assert_eq!(r["schema"], "cadto3d.report/2");
    assert_eq!(r["faces"], 26);
    assert_eq!(r["faces_meshed"], 26);
    let part = &r["parts"][0];
    assert_eq!(part["closed_items"], 1);
    assert_eq!(part["watertight_items"], 1);
    assert_eq!(part["straightened_faces"], serde_json::json!([]));
    assert!(part["max_chord_error"].as_f64().unwrap_or(f64::MAX) <= part["chord"].as_f64().unwrap_or(0.0));
    let g = glb_json(&std::fs::read(&out)?)?;
    assert_eq!(g["asset"]["version"], "2.0");
    assert!(g["asset"]["generator"].as_str().unwrap_or("").starts_with("cadto3d"));
    // The bracket is 50 × 40 × 40 mm with Z up: 0.05 × 0.04 (height) × 0.04 m after conversion.
    let acc = &g["accessors"][0];
    let (lo, hi) = (&acc["min"], &acc["max"]);
    let ext: Vec<f64> = (0..3).map(|k| hi[k].as_f64().unwrap_or(0.0) - lo[k].as_f64().unwrap_or(0.0)).collect();
    assert!((ext[0] - 0.05).abs() < 1e-6 && (ext[1] - 0.04).abs() < 1e-6 && (ext[2] - 0.04).abs() < 1e-6, "{ext:?}");
    assert!(hi[1].as_f64().unwrap_or(0.0) > 0.0, "Z up became +Y");
    // u16 indices for a small mesh, targets on the views.
    let prim = &g["meshes"][0]["primitives"][0];
    let idx = &g["accessors"][prim["indices"].as_u64().unwrap_or(0) as usize];
    assert_eq!(idx["componentType"], 5123);
    assert!(g["bufferViews"].as_array().map(|v| v.iter().all(|b| b.get("target").is_some())).unwrap_or(false));
    std::fs::remove_dir_all(&d)?;
    Ok(())
}

#[test]
fn other_formats_by_extension() -> Result<(), Box<dyn std::error::Error>> {
    let d = scratch("formats")?;
    for ext in ["gltf", "obj", "stl"] {
        let out = d.join(format!("b.{ext}"));
        let run = cadto3d().args(["convert", EXAMPLE, "--units", "mm", "-o"]).arg(&out).output()?;
        assert_eq!(run.status.code(), Some(0), "{ext}: {}", String::from_utf8_lossy(&run.stderr));
        assert!(std::fs::metadata(&out)?.len() > 0);
    }
    assert!(d.join("b.bin").exists() && d.join("b.mtl").exists());
    let stl = std::fs::read(d.join("b.stl"))?;
    let n = u32::from_le_bytes(stl[80..84].try_into()?) as usize;
    assert_eq!(stl.len(), 84 + 50 * n);
    let obj = std::fs::read_to_string(d.join("b.obj"))?;
    assert!(obj.lines().filter(|l| l.starts_with("f ")).count() == n);
    std::fs::remove_dir_all(&d)?;
    Ok(())
}

#[test]
fn output_is_identical_on_one_thread_and_on_many() -> Result<(), Box<dyn std::error::Error>> {
    let d = scratch("determinism")?;
    let mut outs = Vec::new();
    for threads in ["1", "4"] {
        let out = d.join(format!("t{threads}.glb"));
        let run =
            cadto3d().args(["convert", EXAMPLE, "--quality", "high", "--threads", threads, "-o"]).arg(&out).output()?;
        assert!(run.status.success());
        outs.push(std::fs::read(&out)?);
    }
    assert_eq!(outs[0], outs[1]);
    std::fs::remove_dir_all(&d)?;
    Ok(())
}

#[test]
fn a_failing_face_is_reported_and_the_rest_written_with_exit_code_3() -> Result<(), Box<dyn std::error::Error>> {
    let d = scratch("failing")?;
    // A cylinder whose radius disagrees with its boundary edges by 1 mm: that face cannot be
    // meshed, the other 25 can.
    let text =
        std::fs::read_to_string(EXAMPLE)?.replace("CYLINDRICAL_SURFACE('',#78,9.)", "CYLINDRICAL_SURFACE('',#78,10.)");
    let step = d.join("broken.step");
    std::fs::write(&step, text)?;
    let (out, report) = (d.join("broken.glb"), d.join("r.json"));
    let run = cadto3d().args(["convert"]).arg(&step).arg("-o").arg(&out).arg("--report").arg(&report).output()?;
    assert_eq!(run.status.code(), Some(3), "{}", String::from_utf8_lossy(&run.stderr));
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(err.contains("face #") && err.contains("CYLINDRICAL_SURFACE"), "{err}");
    let r: serde_json::Value = serde_json::from_slice(&std::fs::read(&report)?)?;
    assert_eq!(r["faces_meshed"], 25);
    assert_eq!(r["parts"][0]["failures"][0]["surface"], "CYLINDRICAL_SURFACE");
    assert!(glb_json(&std::fs::read(&out)?)?["meshes"].as_array().is_some_and(|m| !m.is_empty()));
    std::fs::remove_dir_all(&d)?;
    Ok(())
}

#[test]
fn unreadable_input_fails_with_exit_1_and_keeps_an_earlier_output() -> Result<(), Box<dyn std::error::Error>> {
    let d = scratch("bad")?;
    let out = d.join("x.glb");
    std::fs::write(&out, b"earlier")?;
    let step = d.join("bad.step");
    std::fs::write(&step, b"not a step file")?;
    let run = cadto3d().args(["convert"]).arg(&step).arg("-o").arg(&out).output()?;
    assert_eq!(run.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&run.stderr).contains("error:"));
    assert_eq!(std::fs::read(&out)?, b"earlier");
    // Bad options are refused before anything is read.
    let run = cadto3d().args(["convert", EXAMPLE, "--chord", "5 parsecs", "-o"]).arg(&out).output()?;
    assert_eq!(run.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&run.stderr).contains("unknown unit"));
    std::fs::remove_dir_all(&d)?;
    Ok(())
}

/// A product whose only shape is a wireframe: one line in a GEOMETRIC_CURVE_SET, no faces.
const WIREFRAME: &str = "ISO-10303-21;\nHEADER;\nFILE_DESCRIPTION((''),'2;1');\n\
FILE_NAME('w.stp','2026-12-20T00:00:00',(''),(''),'','','');\n\
FILE_SCHEMA(('AUTOMOTIVE_DESIGN { 1 0 10303 214 1 1 1 1 }'));\nENDSEC;\nDATA;\n\
#1=APPLICATION_CONTEXT('automotive design');\n\
#2=PRODUCT_CONTEXT('',#1,'mechanical');\n\
#3=PRODUCT('wire','wire','',(#2));\n\
#4=PRODUCT_DEFINITION_FORMATION('','',#3);\n\
#5=PRODUCT_DEFINITION_CONTEXT('part definition',#1,'design');\n\
#6=PRODUCT_DEFINITION('design','',#4,#5);\n\
#7=PRODUCT_DEFINITION_SHAPE('','',#6);\n\
#8=SHAPE_DEFINITION_REPRESENTATION(#7,#9);\n\
#9=GEOMETRICALLY_BOUNDED_WIREFRAME_SHAPE_REPRESENTATION('',(#10),#20);\n\
#10=GEOMETRIC_CURVE_SET('',(#11));\n\
#11=LINE('',#12,#13);\n\
#12=CARTESIAN_POINT('',(0.,0.,0.));\n\
#13=VECTOR('',#14,10.);\n\
#14=DIRECTION('',(1.,0.,0.));\n\
#20=(GEOMETRIC_REPRESENTATION_CONTEXT(3) GLOBAL_UNIT_ASSIGNED_CONTEXT((#21,#22)) REPRESENTATION_CONTEXT('',''));\n\
#21=(LENGTH_UNIT() NAMED_UNIT(*) SI_UNIT(.MILLI.,.METRE.));\n\
#22=(NAMED_UNIT(*) PLANE_ANGLE_UNIT() SI_UNIT($,.RADIAN.));\n\
ENDSEC;\nEND-ISO-10303-21;\n";

#[test]
fn a_file_without_faces_is_written_empty_with_a_warning() -> Result<(), Box<dyn std::error::Error>> {
    let d = scratch("wireframe")?;
    let (step, out) = (d.join("wire.step"), d.join("wire.glb"));
    std::fs::write(&step, WIREFRAME)?;
    let run = cadto3d().args(["convert"]).arg(&step).arg("-o").arg(&out).output()?;
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(0), "{stderr}");
    assert!(stderr.contains("has no faces or tessellated shapes to mesh"), "{stderr}");
    let g = glb_json(&std::fs::read(&out)?)?;
    assert!(g["meshes"].as_array().is_none_or(|m| m.is_empty()), "{g}");
    // A file with faces gets no such warning.
    let run = cadto3d().args(["convert", EXAMPLE, "-o"]).arg(d.join("bracket.glb")).output()?;
    assert!(!String::from_utf8_lossy(&run.stderr).contains("no faces"));
    std::fs::remove_dir_all(&d)?;
    Ok(())
}

#[test]
fn chord_with_a_unit_is_converted_to_the_file_unit() -> Result<(), Box<dyn std::error::Error>> {
    let d = scratch("chord")?;
    let mut counts = Vec::new();
    for chord in ["0.5mm", "0.05mm", "0.00005m"] {
        let (out, report) = (d.join("c.glb"), d.join("c.json"));
        let run = cadto3d()
            .args(["convert", EXAMPLE, "--angle", "80", "--chord", chord, "-o"])
            .arg(&out)
            .arg("--report")
            .arg(&report)
            .output()?;
        assert!(run.status.success());
        let r: serde_json::Value = serde_json::from_slice(&std::fs::read(&report)?)?;
        let p = &r["parts"][0];
        assert!(p["max_chord_error"].as_f64().unwrap_or(f64::MAX) <= p["chord"].as_f64().unwrap_or(0.0));
        counts.push((p["chord"].as_f64().unwrap_or(0.0), r["triangles"].as_u64().unwrap_or(0)));
    }
    assert!((counts[0].0 - 0.5).abs() < 1e-12 && (counts[1].0 - 0.05).abs() < 1e-12);
    assert!((counts[1].0 - counts[2].0).abs() < 1e-12 && counts[1].1 == counts[2].1, "{counts:?}");
    assert!(counts[0].1 < counts[1].1, "{counts:?}");
    std::fs::remove_dir_all(&d)?;
    Ok(())
}

/// The report of a run, as JSON.
fn run_report(args: &[&str], report: &std::path::Path) -> Result<serde_json::Value, Box<dyn std::error::Error>> {
    let run = cadto3d().args(args).arg("--report").arg(report).output()?;
    assert_eq!(run.status.code(), Some(0), "{}", String::from_utf8_lossy(&run.stderr));
    Ok(serde_json::from_slice(&std::fs::read(report)?)?)
}

fn part<'a>(r: &'a serde_json::Value, name: &str) -> &'a serde_json::Value {
    r["parts"].as_array().and_then(|ps| ps.iter().find(|p| p["name"] == name)).unwrap_or(&serde_json::Value::Null)
}

#[test]
fn a_part_rule_changes_that_part_only() -> Result<(), Box<dyn std::error::Error>> {
    let Some(fixture) = common::fixture("assembly_colours.step") else { return Ok(()) };
    let d = scratch("part-rule")?;
    let file = fixture.to_string_lossy().into_owned();
    let out = d.join("a.glb").to_string_lossy().into_owned();
    let plain = run_report(&["convert", &file, "-o", &out, "--chord", "0.1mm"], &d.join("plain.json"))?;
    let ruled = run_report(
        &["convert", &file, "-o", &out, "--chord", "0.1mm", "--part", "pin*=chord:0.002mm,angle:8"],
        &d.join("ruled.json"),
    )?;
    // The same rule from a settings file.
    let toml = d.join("settings.toml");
    std::fs::write(
        &toml,
        "[defaults]\nchord = \"0.1mm\"\n\n[[part]]\nmatch = \"pin*\"\nchord = \"0.002mm\"\nangle = 8\n",
    )?;
    let filed =
        run_report(&["convert", &file, "-o", &out, "--settings", &toml.to_string_lossy()], &d.join("filed.json"))?;
    for r in [&ruled, &filed] {
        let (pin, pin0) = (part(r, "pin_1"), part(&plain, "pin_1"));
        assert!((pin["chord"].as_f64().unwrap_or(0.0) - 0.002).abs() < 1e-12, "{pin}");
        assert!((pin["angle_deg"].as_f64().unwrap_or(0.0) - 8.0).abs() < 1e-9);
        assert!(pin["max_chord_error"].as_f64().unwrap_or(1.0) <= 0.002);
        assert_eq!(pin["rules"], serde_json::json!(["pin*"]));
        assert!(
            pin["triangles"].as_u64() > pin0["triangles"].as_u64(),
            "{} vs {}",
            pin["triangles"],
            pin0["triangles"]
        );
        let (plate, plate0) = (part(r, "plate"), part(&plain, "plate"));
        assert_eq!(plate["triangles"], plate0["triangles"]);
        assert_eq!(plate["chord"], plate0["chord"]);
        assert_eq!(plate["rules"], serde_json::json!([]));
    }
    // Mistakes fail the run (exit 1, nothing written) with a message naming the rule.
    let bad = cadto3d().args(["convert", &file, "-o", &out, "--part", "pin*=chrod:1"]).output()?;
    assert_eq!(bad.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("chrod"));
    std::fs::remove_dir_all(&d)?;
    Ok(())
}

#[test]
fn levels_of_detail_as_groups_or_as_files() -> Result<(), Box<dyn std::error::Error>> {
    let d = scratch("lod")?;
    let out = d.join("b.glb");
    let r =
        run_report(&["convert", EXAMPLE, "-o", &out.to_string_lossy(), "--lod", "0.05,0.5,2mm"], &d.join("r.json"))?;
    let levels = r["levels"].as_array().cloned().unwrap_or_default();
    assert_eq!(levels.len(), 3);
    let tris: Vec<u64> = levels.iter().map(|l| l["triangles"].as_u64().unwrap_or(0)).collect();
    assert!(tris[0] > tris[1] && tris[1] > tris[2], "{tris:?}");
    let g = glb_json(&std::fs::read(&out)?)?;
    let names: Vec<&str> =
        g["nodes"].as_array().map(|n| n.iter().filter_map(|x| x["name"].as_str()).collect()).unwrap_or_default();
    for i in 0..3 {
        assert!(names.iter().any(|n| n.ends_with(&format!("_LOD{i}"))), "{names:?}");
    }
    assert_eq!(g["meshes"].as_array().map(Vec::len), Some(3));
    // One file per level.
    let files = d.join("f.glb");
    run_report(
        &["convert", EXAMPLE, "-o", &files.to_string_lossy(), "--lod", "0.05,0.5,2mm", "--lod-files"],
        &d.join("f.json"),
    )?;
    let mut sizes = Vec::new();
    for i in 0..3 {
        let g = glb_json(&std::fs::read(d.join(format!("f_LOD{i}.glb")))?)?;
        assert_eq!(g["meshes"].as_array().map(Vec::len), Some(1));
        sizes.push(std::fs::metadata(d.join(format!("f_LOD{i}.glb")))?.len());
    }
    assert!(sizes[0] > sizes[1] && sizes[1] > sizes[2], "{sizes:?}");
    assert!(!files.exists(), "--lod-files writes the levels only");
    std::fs::remove_dir_all(&d)?;
    Ok(())
}

/// The STEP ids of a planar face of the example and a cylindrical face meeting it tangentially
/// (a bend fillet): their normals agree at a shared vertex.
fn tangent_plane_and_cylinder() -> Result<(u64, u64), Box<dyn std::error::Error>> {
    let read = cadto3d::read(&std::fs::read(EXAMPLE)?)?;
    let (topo, geo) = (&read.model.topology, &read.model.geometry);
    let kind = |f: usize| topo.faces[f].surface.map(|s| geo.surfaces[s.index()].type_name());
    let mut faces_of_edge: std::collections::BTreeMap<usize, Vec<usize>> = Default::default();
    for (fi, f) in topo.faces.iter().enumerate() {
        for b in &f.bounds {
            if let cadto3d::nurbs::Loop::Edges(es) = &b.lp {
                for oe in es {
                    faces_of_edge.entry(oe.edge.index()).or_default().push(fi);
                }
            }
        }
    }
    let normal = |f: usize, p: cadto3d::nurbs::Point3| -> Option<cadto3d::nurbs::Vec3> {
        let s = topo.faces[f].surface?;
        let inv = geo.invert_surface(s, p, None, &Default::default()).ok()?;
        let sp = geo.surface_point(s, inv.u, inv.v).ok()?;
        sp.du.cross(sp.dv).try_normalize()
    };
    for (e, fs) in &faces_of_edge {
        let [a, b] = fs[..] else { continue };
        let (plane, cyl) = match (kind(a), kind(b)) {
            (Some("PLANE"), Some("CYLINDRICAL_SURFACE")) => (a, b),
            (Some("CYLINDRICAL_SURFACE"), Some("PLANE")) => (b, a),
            _ => continue,
        };
        let p = topo.vertices[topo.edges[*e].start.index()].point;
        if let (Some(n1), Some(n2)) = (normal(plane, p), normal(cyl, p)) {
            if n1.dot(n2).abs() > 0.9999 {
                return Ok((topo.faces[plane].entity.0, topo.faces[cyl].entity.0));
            }
        }
    }
    Err("no tangent plane and cylinder in the example".into())
}

#[test]
fn uvs_by_default_and_off_on_request() -> Result<(), Box<dyn std::error::Error>> {
    let d = scratch("uv")?;
    let (on, off) = (d.join("on.glb"), d.join("off.glb"));
    let r = run_report(&["convert", EXAMPLE, "-o", &on.to_string_lossy()], &d.join("on.json"))?;
    let uv = &r["parts"][0]["uv"];
    assert!(uv["charts"].as_u64().unwrap_or(0) >= 26, "one chart or more per face: {uv}");
    assert!(uv["qc_mean"].as_f64().unwrap_or(9.0) < 1.05, "{uv}");
    assert!(uv["error"].is_null());
    let g = glb_json(&std::fs::read(&on)?)?;
    let prim = &g["meshes"][0]["primitives"][0];
    let acc = &g["accessors"][prim["attributes"]["TEXCOORD_0"].as_u64().ok_or("no TEXCOORD_0")? as usize];
    assert_eq!(acc["type"], "VEC2");
    run_report(&["convert", EXAMPLE, "-o", &off.to_string_lossy(), "--uv", "off"], &d.join("off.json"))?;
    let g = glb_json(&std::fs::read(&off)?)?;
    assert!(g["meshes"][0]["primitives"][0]["attributes"].get("TEXCOORD_0").is_none());
    // Forced merges and splits from the settings file. A plane and the fillet tangent to it
    // develop onto one chart: merged, the part has one chart fewer; a split rule undoes it.
    let charts = |r: &serde_json::Value| r["parts"][0]["uv"]["charts"].as_u64().unwrap_or(0);
    let per_face = charts(&r);
    let (plane, fillet) = tangent_plane_and_cylinder()?;
    let merge = d.join("merge.toml");
    std::fs::write(&merge, format!("[[uv.merge]]\nmatch = \"*\"\nfaces = [{plane}, {fillet}]\n"))?;
    let merged = run_report(
        &["convert", EXAMPLE, "-o", &on.to_string_lossy(), "--settings", &merge.to_string_lossy()],
        &d.join("merged.json"),
    )?;
    assert_eq!(charts(&merged), per_face - 1, "faces #{plane} and #{fillet} merged");
    std::fs::write(
        &merge,
        format!("[[uv.merge]]\nmatch = \"*\"\nfaces = [{plane}, {fillet}]\n\n[[uv.split]]\nmatch = \"*\"\nfaces = [{fillet}]\n"),
    )?;
    let split = run_report(
        &["convert", EXAMPLE, "-o", &on.to_string_lossy(), "--settings", &merge.to_string_lossy()],
        &d.join("split.json"),
    )?;
    assert_eq!(charts(&split), per_face);
    // A part rule switches it off too.
    run_report(&["convert", EXAMPLE, "-o", &off.to_string_lossy(), "--part", "*=uv:off"], &d.join("rule.json"))?;
    let g = glb_json(&std::fs::read(&off)?)?;
    assert!(g["meshes"][0]["primitives"][0]["attributes"].get("TEXCOORD_0").is_none());
    std::fs::remove_dir_all(&d)?;
    Ok(())
}
