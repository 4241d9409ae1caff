//! Meshes every face of STEP files one by one and prints the slow ones and the failures by
//! reason: a diagnostic for the mesher.
//!
//! `cargo run --release -p cadto3d-tests --example mesh_faces -- FILE_OR_DIR... [--slow SECONDS]`

use std::collections::BTreeMap;
use std::time::Instant;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let slow: f64 = cadto3d_tests::take_option(&mut args, "--slow")?.unwrap_or(0.5);
    let mut files = Vec::new();
    for a in &args {
        let p = std::path::PathBuf::from(a);
        if p.is_dir() {
            files.extend(cadto3d_tests::step_files(&p));
        } else {
            files.push(p);
        }
    }
    let mut reasons: BTreeMap<String, usize> = BTreeMap::new();
    let (mut faces, mut ok) = (0usize, 0usize);
    for path in files {
        let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        let read = match step_parser::read(&std::fs::read(&path)?) {
            Ok(r) => r,
            Err(e) => {
                println!("{name}: read error {e}");
                continue;
            }
        };
        let m = &read.model;
        let opts = mesher::MeshOptions::default();
        let t = Instant::now();
        let mesh = mesher::mesh_model(m, &opts)?;
        let dt = t.elapsed().as_secs_f64();
        let mut n_faces = 0;
        let mut tris = 0;
        for p in &mesh.parts {
            for it in &p.items {
                tris += it.mesh.triangles.len();
                n_faces += it.mesh.failures.len();
                for (_, e) in &it.mesh.failures {
                    let r = e.to_string();
                    let r = r.split_once("): ").map_or(r.clone(), |(_, x)| x.to_string());
                    *reasons.entry(r).or_default() += 1;
                    if std::env::var_os("VERBOSE").is_some() {
                        println!("  {name}: {e}");
                    }
                }
            }
        }
        if dt > slow {
            for (f, t) in mesh.slowest_faces.iter().take(6) {
                let face = &m.topology.faces[f.index()];
                let st = face.surface.map_or("-", |s| m.geometry.surfaces[s.index()].type_name());
                let tris: usize = mesh
                    .parts
                    .iter()
                    .flat_map(|p| &p.items)
                    .map(|i| i.mesh.face_of_triangle.iter().filter(|x| *x == f).count())
                    .sum();
                println!("    slow face {} {st}: {t:.2}s, {tris} triangles", face.entity);
            }
        }
        if std::env::var_os("COLLAPSED").is_some() {
            let mut per: BTreeMap<nurbs::FaceId, usize> = BTreeMap::new();
            for it in mesh.parts.iter().flat_map(|p| &p.items) {
                for (t, f) in it.mesh.triangles.iter().zip(&it.mesh.face_of_triangle) {
                    let p = t.map(|i| it.mesh.positions[i as usize]);
                    if (0..3).any(|k| (p[k] - p[(k + 1) % 3]).length() < 1e-9) {
                        *per.entry(*f).or_default() += 1;
                    }
                }
            }
            for (f, n) in &per {
                let face = &m.topology.faces[f.index()];
                let st = face.surface.map_or("-", |s| m.geometry.surfaces[s.index()].type_name());
                println!("    collapsed in face {} {st}: {n} triangles", face.entity);
            }
        }
        if std::env::var_os("BIGGEST").is_some() {
            let mut per: BTreeMap<nurbs::FaceId, usize> = BTreeMap::new();
            for it in mesh.parts.iter().flat_map(|p| &p.items) {
                for f in &it.mesh.face_of_triangle {
                    *per.entry(*f).or_default() += 1;
                }
            }
            let mut v: Vec<_> = per.into_iter().collect();
            v.sort_by_key(|e| std::cmp::Reverse(e.1));
            for (f, n) in v.iter().take(6) {
                let face = &m.topology.faces[f.index()];
                let st = face.surface.map_or("-", |s| m.geometry.surfaces[s.index()].type_name());
                println!("    big face {} {st}: {n} triangles", face.entity);
            }
        }
        let total: usize = mesh.parts.iter().map(|p| m.part_faces(p.part).len()).sum();
        faces += total;
        ok += total.saturating_sub(n_faces);
        let mark = if dt > slow { " SLOW" } else { "" };
        println!(
            "{name}: {tris} triangles, {} failed of {total} faces, {dt:.2}s (edges {:.2}, faces {:.2}, weld {:.2}){mark}",
            n_faces, mesh.timings.edges_s, mesh.timings.faces_s, mesh.timings.weld_s
        );
    }
    println!("faces meshed {ok}/{faces}");
    for (r, n) in &reasons {
        println!("  {n:>5} {r}");
    }
    Ok(())
}
