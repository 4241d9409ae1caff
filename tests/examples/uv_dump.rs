//! Writes the UV stage's input for each item mesh of a file, in the JSON that `uv`'s
//! `check_dump` example reads (positions, triangles, groups by B-rep face, native (u,v)), so
//! that one atlas can be studied alone:
//!
//! ```text
//! cargo run --release -p cadto3d-tests --example uv_dump -- FILE.step OUT_DIR [--chord-rel X]
//! cargo run --release -p uv --example check_dump -- OUT_DIR
//! ```
//!
//! Close to what `convert` gives the UV stage, not the same: items are in their own
//! coordinates (no placement, no mirroring turned back), and a tessellated item has no groups
//! (convert groups its triangles by STEP face).
//!
//! The meshes come from the default settings (or `--chord-rel`), one file per item mesh with at
//! least one triangle, named `STEM.PART.ITEM.json`. Items are unwrapped alone here, where
//! `convert` unwraps a part's visible items together.

use cadto3d_tests::take_option;
use serde_json::json;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let chord_rel: Option<f64> = take_option(&mut args, "--chord-rel")?;
    let [file, out] = args.as_slice() else {
        return Err("usage: uv_dump FILE.step OUT_DIR [--chord-rel X]".into());
    };
    let bytes = std::fs::read(file)?;
    let doc = cadto3d::Document::open(&bytes, &cadto3d::ReadOptions::default())?;
    let mut settings = cadto3d::Settings::default();
    if let Some(c) = chord_rel {
        settings.defaults.chord = Some(cadto3d::ChordSetting::Relative(c));
    }
    let tess = doc.tessellate(None, &settings, &|_| {})?;
    let stem = std::path::Path::new(file).file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    std::fs::create_dir_all(out)?;
    let mut written = 0;
    for mp in tess.meshed() {
        for (k, it) in mp.mesh.items.iter().enumerate() {
            let sm = &it.mesh;
            if sm.triangles.is_empty() {
                continue;
            }
            let positions: Vec<[f64; 3]> = sm.positions.iter().map(|p| p.to_array()).collect();
            let mut dump = json!({ "positions": positions, "triangles": sm.triangles });
            if sm.face_of_triangle.len() == sm.triangles.len() {
                dump["groups"] = json!(sm.face_of_triangle.iter().map(|f| f.index()).collect::<Vec<_>>());
            }
            if sm.corner_uvs.len() == sm.triangles.len() {
                dump["native_uv"] = json!(sm.corner_uvs);
            }
            let path = std::path::Path::new(out).join(format!("{stem}.{}.{k}.json", mp.mesh.part.index()));
            std::fs::write(&path, serde_json::to_vec(&dump)?)?;
            written += 1;
        }
    }
    println!("{written} item meshes written to {out}");
    Ok(())
}
