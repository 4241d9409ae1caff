//! The UV issue's figures on real files: converts each file with UVs (the default options, and
//! once more with a 2-texel gutter for the utilisation figure) and prints, per file, the part
//! meshes' charts per B-rep face, area-weighted QC (mean of meshes and worst), area distortion,
//! texel-density spread across charts (p95 / p5), utilisation at 4 and at 2 texels, the fill of
//! the cylindrical faces' charts in their oriented boxes (and, for the charts of one face, the
//! fill of that face unrolled without distortion, (u × radius, v): what its outline allows),
//! flipped triangles, overlapping texels
//! at 1024², and the UV time per 100k triangles (the report's `uv_s`, the atlases' wall time,
//! measuring included, so the meshing's noise is not in it); then medians and worst over files,
//! and the charts per face and seconds per 100k triangles of all files together.
//!
//! `cargo run --release -p cadto3d-tests --example uv_figures -- FILE_OR_DIR... [--quality Q]
//! [--repeat N]` (`Q` one of low, medium, high, max; the default options otherwise; with `N` >
//! 1 each file's default conversion is made N times, the 2-texel one still once, and its UV
//! time is the least of the N: on a shared machine the same binary's UV time over all files
//! moved by a fifth between runs minutes apart, and the least is the run least disturbed)
//! (run with `RAYON_NUM_THREADS=1` for the single-threaded speed figure)

use cadto3d_tests::{mesh_atlas, step_files, uv_charts};
use uv::metrics;

fn median(v: &[f64]) -> f64 {
    let mut v: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    v.sort_by(f64::total_cmp);
    v.get(v.len() / 2).copied().unwrap_or(f64::NAN)
}

/// A cylindrical face's triangles in its own (u,v), unrolled to lengths: (u × radius, v). A
/// vertex on the seam carries one of its two u (a period apart), so each corner takes the copy
/// within the face's period that keeps its triangle narrowest.
fn unroll(native: &[[[f64; 2]; 3]], radius: f64) -> Vec<[[f64; 2]; 3]> {
    let tau = std::f64::consts::TAU;
    let span = |q: &[[f64; 2]; 3]| {
        let (lo, hi) = q.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), p| (l.min(p[0]), h.max(p[0])));
        hi - lo
    };
    // The period starts at the narrow triangles' lowest u, or a period below their highest
    // (seam vertices may all carry the high copy).
    let (lo, hi) = native
        .iter()
        .filter(|q| span(q) < 0.5 * tau)
        .flatten()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), p| (l.min(p[0]), h.max(p[0])));
    let lo = lo.min(hi - tau);
    let eps = 1e-9 * tau;
    native
        .iter()
        .map(|q| {
            let copies = |u: f64| [u - tau, u, u + tau].into_iter().filter(|c| *c >= lo - eps && *c <= lo + tau + eps);
            let mut best = *q;
            let mut narrowest = f64::INFINITY;
            for a in copies(q[0][0]) {
                for b in copies(q[1][0]) {
                    for c in copies(q[2][0]) {
                        let t = [[a, q[0][1]], [b, q[1][1]], [c, q[2][1]]];
                        if span(&t) < narrowest {
                            (narrowest, best) = (span(&t), t);
                        }
                    }
                }
            }
            best.map(|[u, v]| [u * radius, v])
        })
        .collect()
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let mut base = cadto3d::Options::default();
    if let Some(q) = cadto3d_tests::take_option::<String>(&mut args, "--quality")? {
        base.settings.defaults = cadto3d::PartSettings::parse_list(&format!("quality:{q}"))?;
    }
    let repeat = cadto3d_tests::take_option::<usize>(&mut args, "--repeat")?.unwrap_or(1).max(1);
    let mut files = Vec::new();
    for a in args {
        let p = std::path::PathBuf::from(a);
        if p.is_dir() {
            files.extend(step_files(&p));
        } else {
            files.push(p);
        }
    }
    println!(
        "{:<44} {:>7} {:>6} {:>7} {:>7} {:>7} {:>6} {:>6} {:>6} {:>6} {:>6} {:>5} {:>6} {:>7}",
        "file",
        "tris",
        "ch/f",
        "qc",
        "qc_max",
        "area",
        "spread",
        "util4",
        "util2",
        "cylfil",
        "unroll",
        "flip",
        "ovlap",
        "s/100k"
    );
    let mut cols: Vec<Vec<f64>> = vec![Vec::new(); 10];
    // Over all files together: charts, faces, triangles and UV seconds.
    let (mut all_charts, mut all_faces, mut all_tris, mut all_uv_s) = (0usize, 0usize, 0usize, 0.0f64);
    for path in files {
        let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        let bytes = std::fs::read(&path)?;
        let Ok(doc) = cadto3d::Document::open(&bytes, &cadto3d::ReadOptions::default()) else { continue };
        let out = cadto3d::convert_document(&doc, &base, &|_| {})?;
        let mut uv_s = out.report.timings.uv_s;
        for _ in 1..repeat {
            uv_s = uv_s.min(cadto3d::convert_document(&doc, &base, &|_| {})?.report.timings.uv_s);
        }
        let pad2 =
            cadto3d::Options { uv: Some(uv::UvOptions { padding: 2.0, ..uv::UvOptions::default() }), ..base.clone() };
        let out2 = cadto3d::convert_document(&doc, &pad2, &|_| {})?;
        let faces: usize = out.report.parts.iter().map(|p| p.faces_meshed).sum();
        let charts: usize = out.report.parts.iter().filter_map(|p| p.uv.as_ref()).map(|u| u.charts).sum();
        let (mut tris, mut flips, mut overlap) = (0usize, 0usize, 0usize);
        let (mut qc, mut qc_max, mut area, mut spread, mut u4, mut u2, mut wsum) =
            (0.0, 1.0f64, 0.0, 1.0f64, 0.0, 0.0, 0.0);
        for (m, m2) in out.scene.meshes.iter().zip(&out2.scene.meshes) {
            let (Some((pos, t, uv)), Some((_, _, uv2))) = (mesh_atlas(m), mesh_atlas(m2)) else { continue };
            if t.is_empty() {
                continue;
            }
            let w = t.len() as f64;
            let q = metrics::qc_mean(&pos, &t, &uv);
            qc += w * q;
            qc_max = qc_max.max(q);
            area += w * metrics::area_distortion_mean(&pos, &t, &uv);
            let ch = uv_charts(&t, &uv);
            spread = spread.max(metrics::texel_density_spread(&pos, &t, &uv, &ch));
            u4 += w * metrics::utilisation(&uv);
            u2 += w * metrics::utilisation(&uv2);
            wsum += w;
            tris += t.len();
            flips += metrics::flipped_triangles(&uv);
            overlap += metrics::overlap_texels(&uv, 1024);
        }
        // Charts of cylindrical faces: from the plain mesh's face ids, per part, level 0.
        let (mut fills, mut unrolled) = (Vec::new(), Vec::new());
        let mut unsorted = 0usize;
        let t_doc = doc.tessellate(None, &cadto3d::Settings::default(), &|_| {})?;
        for mp in t_doc.meshed() {
            for it in &mp.mesh.items {
                let sm = &it.mesh;
                if sm.face_of_triangle.is_empty() {
                    continue;
                }
                let pos: Vec<[f64; 3]> = sm.positions.iter().map(|p| p.to_array()).collect();
                let groups: Vec<u32> = sm.face_of_triangle.iter().map(|f| f.index() as u32).collect();
                let input = uv::UvInput::new(&pos, &sm.triangles).with_groups(&groups).with_native_uv(&sm.corner_uvs);
                let Ok(atlas) = uv::unwrap(&input, &uv::UvOptions::default()) else { continue };
                // Per chart: its (u,v) as unwrapped, its faces' own (u,v), their faces and radius.
                type Corners = Vec<[[f64; 2]; 3]>;
                let mut by_chart: std::collections::BTreeMap<u32, (Corners, Corners, Vec<usize>, f64)> =
                    Default::default();
                for (i, &c) in atlas.chart_of_triangle.iter().enumerate() {
                    let f = sm.face_of_triangle[i];
                    let radius = doc.model().topology.faces[f.index()].surface.and_then(|s| {
                        match &doc.model().geometry.surfaces[s.index()] {
                            nurbs::Surface::Cylinder { radius, .. } => Some(*radius),
                            _ => None,
                        }
                    });
                    if let Some(r) = radius {
                        let e = by_chart.entry(c).or_default();
                        e.0.push(atlas.corner_uvs[i]);
                        e.1.push(sm.corner_uvs[i]);
                        e.3 = r;
                        e.2.push(f.index());
                    }
                }
                // Triangles per face, to tell the charts that hold a whole face.
                let mut face_tris: std::collections::BTreeMap<usize, usize> = Default::default();
                for f in &sm.face_of_triangle {
                    *face_tris.entry(f.index()).or_default() += 1;
                }
                for (uv, native, faces, r) in by_chart.values() {
                    fills.push(metrics::obb_fill(uv));
                    // The unrolled face is the flattening without distortion; its fill is what
                    // the face's own outline allows (charts of one whole face only).
                    if faces.iter().all(|&f| f == faces[0]) && face_tris.get(&faces[0]) == Some(&faces.len()) {
                        // Over 1, the triangles overlap: a face whose seam copies `unroll` does
                        // not sort out, left out and counted.
                        let fill = metrics::obb_fill(&unroll(native, *r));
                        if fill <= 1.0 + 1e-9 {
                            unrolled.push(fill);
                        } else {
                            unsorted += 1;
                        }
                    }
                }
            }
        }
        (all_charts, all_faces, all_tris, all_uv_s) =
            (all_charts + charts, all_faces + faces, all_tris + tris, all_uv_s + uv_s);
        let row = [
            charts as f64 / faces.max(1) as f64,
            qc / wsum,
            qc_max,
            area / wsum,
            spread,
            u4 / wsum,
            u2 / wsum,
            median(&fills),
            median(&unrolled),
            uv_s / (tris.max(1) as f64 / 1e5),
        ];
        println!(
            "{:<44} {:>7} {:>6.3} {:>7.4} {:>7.4} {:>7.4} {:>6.3} {:>6.3} {:>6.3} {:>6.3} {:>6.3} {:>5} {:>6} {:>7.3}",
            name, tris, row[0], row[1], row[2], row[3], row[4], row[5], row[6], row[7], row[8], flips, overlap, row[9]
        );
        if unsorted > 0 {
            println!("  ({unsorted} cylindrical charts left out of `unroll`: their seam copies overlapped)");
        }
        for (c, v) in cols.iter_mut().zip(row) {
            c.push(v);
        }
    }
    let names = ["charts/face", "qc", "qc_max", "area", "spread", "util4", "util2", "cyl fill", "unrolled", "s/100k"];
    println!();
    for (n, c) in names.iter().zip(&cols) {
        let worst = if matches!(*n, "util4" | "util2" | "cyl fill" | "unrolled") {
            c.iter().copied().filter(|x| x.is_finite()).fold(f64::INFINITY, f64::min)
        } else {
            c.iter().copied().filter(|x| x.is_finite()).fold(f64::NEG_INFINITY, f64::max)
        };
        println!("{n:<12} median {:.4}  worst {:.4}  over {} files", median(c), worst, c.len());
    }
    println!(
        "all files: {all_charts} charts for {all_faces} faces ({:.4} per face), {all_tris} triangles unwrapped in {all_uv_s:.2} s ({:.3} s per 100k)",
        all_charts as f64 / all_faces.max(1) as f64,
        all_uv_s / (all_tris.max(1) as f64 / 1e5)
    );
    Ok(())
}
