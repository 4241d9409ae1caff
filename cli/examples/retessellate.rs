//! Benchmark of re-tessellation through the library ([`cadto3d::Document`]), printing ratios:
//!
//! - whole model: re-tessellating a document already read, against reading the file and
//!   tessellating it (what a fresh `convert` does), target ≤ 0.8;
//! - one part: re-tessellating one part alone, against that part's share of a full tessellation
//!   (the full wall time × the part's share of the summed CPU time of edges, faces and welding),
//!   target ≤ 1.5. Each round re-tessellates the whole model and then each part alone, and a
//!   part's ratio is the median over the rounds of its time against that round's whole.
//!
//! ```text
//! cargo run --release -p cadto3d --example retessellate -- \
//!     FILE... [--chord-rel 0.0005] [--repeat 3] [--verbose]
//! ```
//! Each timing is the median of `--repeat` runs, after one untimed run of each file. The
//! whole-model ratio (`whole`) is the median over the runs of each run's own ratio, the file's
//! read and tessellation followed by the re-tessellation, so it need not equal `remesh_s` over
//! `file_s` of its row: the same file's mesh time moved by up to 1.45× between runs a minute
//! apart on this shared machine. Parts whose share is under 1 ms are not timed alone (their
//! time would be the call's fixed cost); `timed` counts the others. `--verbose` prints each
//! timed part's figures.

use cadto3d::{ChordSetting, Document, PartSettings, Settings};
use std::time::Instant;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    if v.is_empty() {
        return f64::NAN;
    }
    v[v.len() / 2]
}

fn time<T>(f: impl FnOnce() -> T) -> (T, f64) {
    let t = Instant::now();
    let r = f();
    (r, t.elapsed().as_secs_f64())
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut files = Vec::new();
    let mut chord_rel = 5e-4;
    let mut repeat = 3usize;
    let mut verbose = false;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--chord-rel" => chord_rel = args.next().ok_or("--chord-rel needs a value")?.parse()?,
            "--verbose" => verbose = true,
            "--repeat" => repeat = args.next().ok_or("--repeat needs a value")?.parse::<usize>()?.max(1),
            _ => files.push(a),
        }
    }
    if files.is_empty() {
        return Err("usage: retessellate FILE... [--chord-rel X] [--repeat N] [--verbose]".into());
    }
    let settings = Settings {
        defaults: PartSettings { chord: Some(ChordSetting::Relative(chord_rel)), ..PartSettings::default() },
        ..Settings::default()
    };
    println!(
        "{:<40} {:>6} {:>8} {:>8} {:>8} {:>8} {:>8} {:>7} {:>6} {:>8} {:>8}",
        "file", "parts", "read_s", "prep_s", "mesh_s", "file_s", "remesh_s", "whole", "timed", "part_med", "part_max"
    );
    let mut whole_ratios = Vec::new();
    let mut all_part_ratios = Vec::new();
    for file in &files {
        let bytes = std::fs::read(file)?;
        let name = std::path::Path::new(file).file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        // Untimed: the first run of a file pays for the thread pool and the first page faults.
        Document::open(&bytes, &cadto3d::ReadOptions::default())?.tessellate(None, &settings, &|_| {})?;
        // From the file (read + prepare + tessellate, as a fresh conversion does), then the whole
        // model again from that document, in pairs: the ratio is the median of the pairs'
        // ratios, so that a slow minute of a shared machine weighs on both sides of a pair.
        let mut from_file = Vec::new();
        let mut reads = Vec::new();
        let mut preps = Vec::new();
        let mut meshes = Vec::new();
        let mut again = Vec::new();
        let mut pairs = Vec::new();
        let mut kept = None;
        for _ in 0..repeat {
            let (d, t_open) = time(|| Document::open(&bytes, &cadto3d::ReadOptions::default()));
            let d = d?;
            let (t, t_mesh) = time(|| d.tessellate(None, &settings, &|_| {}));
            let t = t?;
            let (r, p) = d.open_seconds();
            reads.push(r);
            preps.push(p);
            meshes.push(t_mesh);
            from_file.push(t_open + t_mesh);
            let (t2, s) = time(|| d.tessellate(None, &settings, &|_| {}));
            t2?;
            again.push(s);
            pairs.push(s / (t_open + t_mesh));
            kept = Some((d, t));
        }
        let Some((doc, full)) = kept else { continue };
        let (t_file, t_again, t_full) = (median(from_file), median(again), median(meshes.clone()));
        let whole = median(pairs);
        whole_ratios.push(whole);
        // Each part alone, against its share of the full tessellation, in rounds: a whole-model
        // re-tessellation, then each part alone right after it, each run's ratio taken against
        // that round's whole (the median over the rounds is the part's ratio).
        let total_cpu: f64 = full.meshed().map(|p| p.seconds).sum();
        let timed: Vec<(&cadto3d::MeshedPart, f64)> = full
            .meshed()
            .map(|mp| (mp, mp.seconds / total_cpu.max(1e-12)))
            .filter(|(mp, share)| !mp.mesh.items.is_empty() && t_full * share >= 1e-3)
            .collect();
        let mut rounds: Vec<Vec<(f64, f64)>> = vec![Vec::new(); timed.len()];
        for _ in 0..repeat {
            let (t, s_whole) = time(|| doc.tessellate(None, &settings, &|_| {}));
            t?;
            for ((mp, share), runs) in timed.iter().zip(&mut rounds) {
                let (t, s) = time(|| doc.tessellate(Some(&[mp.mesh.part]), &settings, &|_| {}));
                t?;
                runs.push((s, s / (s_whole * share)));
            }
        }
        let mut ratios = Vec::new();
        for ((mp, share), runs) in timed.iter().zip(rounds) {
            let alone = median(runs.iter().map(|r| r.0).collect());
            let ratio = median(runs.iter().map(|r| r.1).collect());
            if verbose {
                let part = &doc.model().parts[mp.mesh.part.index()];
                let tris = mp.mesh.triangle_count();
                println!(
                    "  part {:<36} {tris:>8} triangles  share {:.4} s  alone {:.4} s  {ratio:.2}",
                    part.name,
                    t_again * share,
                    alone
                );
            }
            ratios.push(ratio);
        }
        let part_max = ratios.iter().copied().fold(f64::NAN, f64::max);
        println!(
            "{:<40} {:>6} {:>8.3} {:>8.3} {:>8.3} {:>8.3} {:>8.3} {:>7.2} {:>6} {:>8.2} {:>8.2}",
            name,
            doc.model().parts.len(),
            median(reads),
            median(preps),
            t_full,
            t_file,
            t_again,
            whole,
            ratios.len(),
            median(ratios.clone()),
            part_max
        );
        all_part_ratios.extend(ratios);
    }
    println!(
        "\nwhole-model re-tessellation / (read + tessellate): median {:.2}, max {:.2} over {} files (target <= 0.8)",
        median(whole_ratios.clone()),
        whole_ratios.iter().copied().fold(f64::NAN, f64::max),
        whole_ratios.len()
    );
    println!(
        "one part re-tessellated / its share of the full tessellation: median {:.2}, p90 {:.2}, max {:.2} over {} parts (target <= 1.5)",
        median(all_part_ratios.clone()),
        {
            let mut v = all_part_ratios.clone();
            v.sort_by(f64::total_cmp);
            v.get(((v.len() as f64) * 0.9) as usize).copied().unwrap_or(f64::NAN)
        },
        all_part_ratios.iter().copied().fold(f64::NAN, f64::max),
        all_part_ratios.len()
    );
    Ok(())
}
