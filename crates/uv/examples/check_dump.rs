//! Runs `uv::unwrap` on a JSON dump of an input mesh and prints the hard gates and quality:
//! `cargo run --release -p uv --example check_dump -- FILE.json|DIR [...]` (a directory
//! stands for its `*.json` files, sorted by name).
//!
//! `UV_DUMP_PADDINGS=2,4` runs every file at each padding (texels; default `4`) and ends
//! with the median utilisation per padding and the total time.
//!
//! The dump is `{"positions": [[x,y,z],...], "triangles": [[a,b,c],...],
//! "groups": [g,...], "native_uv": [[[u,v],[u,v],[u,v]],...]}` (groups and native_uv
//! optional). With `UV_DUMP_VERBOSE=1` every flipped triangle is listed.

use std::time::Instant;

use serde_json::Value;
use uv::{metrics, UvInput, UvOptions};

type Dump = (Vec<[f64; 3]>, Vec<[u32; 3]>, Option<Vec<u32>>, Option<Vec<[[f64; 2]; 3]>>);

fn num(v: &Value) -> Result<f64, String> {
    v.as_f64().ok_or_else(|| format!("not a number: {v}"))
}

fn arr(v: &Value) -> Result<&Vec<Value>, String> {
    v.as_array().ok_or_else(|| "not an array".to_string())
}

fn load(path: &str) -> Result<Dump, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{path}: {e}"))?;
    let v: Value = serde_json::from_str(&text).map_err(|e| format!("{path}: {e}"))?;
    let positions = arr(&v["positions"])?
        .iter()
        .map(|p| {
            let p = arr(p)?;
            Ok([num(&p[0])?, num(&p[1])?, num(&p[2])?])
        })
        .collect::<Result<Vec<_>, String>>()?;
    let idx = |x: &Value| x.as_u64().map(|x| x as u32).ok_or_else(|| format!("not an index: {x}"));
    let triangles = arr(&v["triangles"])?
        .iter()
        .map(|t| {
            let t = arr(t)?;
            Ok([idx(&t[0])?, idx(&t[1])?, idx(&t[2])?])
        })
        .collect::<Result<Vec<_>, String>>()?;
    let groups = match &v["groups"] {
        Value::Null => None,
        g => Some(arr(g)?.iter().map(idx).collect::<Result<Vec<_>, String>>()?),
    };
    let native = match &v["native_uv"] {
        Value::Null => None,
        n => Some(
            arr(n)?
                .iter()
                .map(|t| {
                    let t = arr(t)?;
                    let c = |k: usize| -> Result<[f64; 2], String> {
                        let c = arr(&t[k])?;
                        Ok([num(&c[0])?, num(&c[1])?])
                    };
                    Ok([c(0)?, c(1)?, c(2)?])
                })
                .collect::<Result<Vec<_>, String>>()?,
        ),
    };
    Ok((positions, triangles, groups, native))
}

fn area3(p: [[f64; 3]; 3]) -> f64 {
    let (e1, e2) = ([0, 1, 2].map(|d| p[1][d] - p[0][d]), [0, 1, 2].map(|d| p[2][d] - p[0][d]));
    let c = [e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]];
    0.5 * (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt()
}

fn main() -> Result<(), String> {
    let verbose = std::env::var("UV_DUMP_VERBOSE").is_ok_and(|v| v == "1");
    let paddings: Vec<f64> = std::env::var("UV_DUMP_PADDINGS")
        .unwrap_or_else(|_| "4".into())
        .split(',')
        .map(|p| p.trim().parse::<f64>().map_err(|e| format!("UV_DUMP_PADDINGS: {e}")))
        .collect::<Result<_, _>>()?;
    let mut paths = Vec::new();
    for arg in std::env::args().skip(1) {
        if std::path::Path::new(&arg).is_dir() {
            let mut files: Vec<String> = std::fs::read_dir(&arg)
                .map_err(|e| format!("{arg}: {e}"))?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.extension().is_some_and(|x| x == "json"))
                .map(|p| p.to_string_lossy().into_owned())
                .collect();
            files.sort();
            paths.extend(files);
        } else {
            paths.push(arg);
        }
    }
    let mut utils: Vec<Vec<f64>> = vec![Vec::new(); paddings.len()];
    let mut times = vec![0.0; paddings.len()];
    for path in paths {
        let (positions, triangles, groups, native) = load(&path)?;
        for (pi, &padding) in paddings.iter().enumerate() {
            let input = UvInput {
                positions: &positions,
                triangles: &triangles,
                groups: groups.as_deref(),
                native_uv: native.as_deref(),
            };
            let t0 = Instant::now();
            let options = UvOptions { padding, ..Default::default() };
            let atlas = uv::unwrap(&input, &options).map_err(|e| format!("{path}: {e}"))?;
            let secs = t0.elapsed().as_secs_f64();
            times[pi] += secs;
            let uv = &atlas.corner_uvs;
            let uv32: Vec<[[f64; 2]; 3]> = uv.iter().map(|q| q.map(|c| c.map(|x| x as f32 as f64))).collect();
            let flipped = metrics::flipped_triangles(uv);
            let flipped32 = metrics::flipped_triangles(&uv32);
            let overlap1024 = metrics::overlap_texels(uv, 1024);
            let overlap512 = metrics::overlap_texels(uv, 512);
            let gap = metrics::min_gap_texels(uv, &atlas.chart_of_triangle, 1024, padding.max(4.0));
            let outside = metrics::corners_outside_unit_square(uv);
            let qc = metrics::qc_mean(&positions, &triangles, uv);
            let qc32 = metrics::qc_mean(&positions, &triangles, &uv32);
            let util = metrics::utilisation(uv);
            utils[pi].push(util);
            let name =
                std::path::Path::new(&path).file_name().map_or(path.clone(), |n| n.to_string_lossy().into_owned());
            let gap_ok = if gap >= padding { "" } else { " GAP<PADDING" };
            println!(
            "{name} pad {padding}: triangles {} charts {} flipped {flipped} (f32 {flipped32}) overlap@1024 {overlap1024} \
             overlap@512 {overlap512} gap {gap} outside {outside} qc {qc:.4} (f32 {qc32:.4}) util {util:.4} time {secs:.2}s{gap_ok}",
            triangles.len(),
            atlas.charts.len(),
        );
            if verbose {
                let mut boxes: Vec<(f64, usize)> = Vec::new();
                let n = atlas.charts.len();
                let (mut lo, mut hi) = (vec![[f64::INFINITY; 2]; n], vec![[f64::NEG_INFINITY; 2]; n]);
                for (q, &c) in uv.iter().zip(&atlas.chart_of_triangle) {
                    for p in q {
                        for d in 0..2 {
                            lo[c as usize][d] = lo[c as usize][d].min(p[d]);
                            hi[c as usize][d] = hi[c as usize][d].max(p[d]);
                        }
                    }
                }
                for c in 0..n {
                    boxes.push(((hi[c][0] - lo[c][0]).max(hi[c][1] - lo[c][1]), c));
                }
                boxes.sort_by(|a, b| b.0.total_cmp(&a.0));
                if let Some(ch) = std::env::var("UV_DUMP_CHART").ok().and_then(|c| c.parse::<u32>().ok()) {
                    for (t, &c) in atlas.chart_of_triangle.iter().enumerate() {
                        if c == ch {
                            let p = triangles[t].map(|v| positions[v as usize]);
                            println!(
                                "  chart {ch} t {t} {:?} p {:?} native {:?} uv {:?}",
                                triangles[t],
                                p,
                                native.as_ref().map(|n| n[t]),
                                uv[t]
                            );
                        }
                    }
                }
                for &(a, c) in boxes.iter().take(5) {
                    println!("  box {a:.4} chart {c} {:?}", atlas.charts[c]);
                }
                let total: f64 = triangles.iter().map(|t| area3(t.map(|v| positions[v as usize]))).sum();
                let mut hist = std::collections::BTreeMap::new();
                let mut contrib = 0.0;
                for (t, q) in uv.iter().enumerate() {
                    let o = (q[1][0] - q[0][0]) * (q[2][1] - q[0][1]) - (q[1][1] - q[0][1]) * (q[2][0] - q[0][0]);
                    let p = triangles[t].map(|v| positions[v as usize]);
                    let a = area3(p);
                    if o == 0.0 && a > 0.0 {
                        let l2 = (0..3)
                            .map(|k| (0..3).map(|d| (p[k][d] - p[(k + 1) % 3][d]).powi(2)).sum::<f64>())
                            .fold(0.0, f64::max);
                        let asp = 2.0 * a / l2;
                        *hist.entry(asp.log10().floor() as i32).or_insert(0) += 1;
                        contrib += a * 1e6 / total;
                    }
                }
                println!("  collapsed by 3D aspect decade {hist:?} qc contribution {contrib:.4}");
                for (t, (q, q32)) in uv.iter().zip(&uv32).enumerate() {
                    let o = |q: &[[f64; 2]; 3]| {
                        (q[1][0] - q[0][0]) * (q[2][1] - q[0][1]) - (q[1][1] - q[0][1]) * (q[2][0] - q[0][0])
                    };
                    if metrics::flipped_triangles(&[*q, *q32]) > 0 {
                        let c = &atlas.charts[atlas.chart_of_triangle[t] as usize];
                        println!(
                            "  t {t} chart {} {:?} n {} level {} uv2a {:e} uv2a32 {:e}",
                            atlas.chart_of_triangle[t],
                            c.candidate,
                            c.num_triangles,
                            c.split_level,
                            o(q),
                            o(q32)
                        );
                    }
                }
            }
        }
    }
    for (pi, padding) in paddings.iter().enumerate() {
        let mut u = utils[pi].clone();
        u.sort_by(f64::total_cmp);
        let median = match u.len() {
            0 => f64::NAN,
            n if n % 2 == 1 => u[n / 2],
            n => 0.5 * (u[n / 2 - 1] + u[n / 2]),
        };
        println!("padding {padding}: files {} median util {median:.4} total time {:.2}s", u.len(), times[pi]);
    }
    Ok(())
}
