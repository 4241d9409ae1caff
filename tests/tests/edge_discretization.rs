//! Every edge of every corpus file and fixture is discretised once, within the chord: checked
//! by dense sampling of the exact curve against each segment. Ends are the vertices.

use cadto3d_tests::{corpus_dir, fixtures_dir, step_files};
use mesher::{discretize_edges, Chord, MeshOptions, Quality};

/// Probes per segment for the independent check (the sampler itself uses three).
const PROBES: usize = 16;

#[test]
fn every_edge_is_discretised_within_the_chord() -> Result<(), Box<dyn std::error::Error>> {
    let dirs: Vec<_> = [corpus_dir(), fixtures_dir()].into_iter().flatten().collect();
    if dirs.is_empty() {
        eprintln!("skipped: neither CADTO3D_CORPUS nor CADTO3D_FIXTURES is set");
        return Ok(());
    }
    let (mut edges, mut segments, mut failures) = (0usize, 0usize, Vec::new());
    let mut worst: f64 = 0.0; // max deviation / chord
    let mut worst_at = String::new();
    for dir in dirs {
        for path in step_files(&dir) {
            let Ok(read) = step_parser::read(&std::fs::read(&path)?) else { continue };
            // Its damaged records leave an edge without a curve, which is reported, not meshed.
            let damaged = path.file_name().is_some_and(|n| n == "occt_bug32314_corrupted.stp");
            let m = &read.model;
            let mm = m.units.length.si_factor * 1000.0;
            for opts in
                [MeshOptions::preset(Quality::Medium), MeshOptions::default().with_chord(Chord::Absolute(0.05 / mm))]
            {
                let d = discretize_edges(m, &opts)?;
                let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
                if !damaged {
                    failures.extend(d.failures.iter().map(|f| format!("{name}: {f}")));
                }
                for p in d.polylines.iter().flatten() {
                    edges += 1;
                    segments += p.points.len() - 1;
                    let e = &m.topology.edges[p.edge.index()];
                    assert_eq!(
                        p.points[0],
                        m.topology.vertices[e.start.index()].point,
                        "{name}: edge {} start",
                        e.entity
                    );
                    assert_eq!(*p.points.last().ok_or("empty")?, m.topology.vertices[e.end.index()].point);
                    let c = e.curve.ok_or("no curve")?;
                    let n = p.params.len();
                    for k in 0..n - 1 {
                        let (t0, t1) = (p.params[k], p.params[k + 1]);
                        // Points follow the edge; params follow the curve.
                        let (a, b) = if p.reversed {
                            (p.points[n - 1 - k], p.points[n - 2 - k])
                        } else {
                            (p.points[k], p.points[k + 1])
                        };
                        for j in 1..PROBES {
                            let t = t0 + (t1 - t0) * j as f64 / PROBES as f64;
                            let dom = m.geometry.curve_domain(c)?;
                            let t = if dom.period.is_none() && t > dom.end { t - (dom.end - dom.start) } else { t };
                            let q = m.geometry.curve_point(c, t)?.point;
                            let ab = b - a;
                            let s = ((q - a).dot(ab) / ab.dot(ab).max(f64::MIN_POSITIVE)).clamp(0.0, 1.0);
                            let dev = (a + ab * s - q).length();
                            if dev / d.chord > worst {
                                worst = dev / d.chord;
                                worst_at = format!(
                                    "{name} edge {} ({}) segment {k}/{} t={t} chord {}",
                                    e.entity,
                                    m.geometry.curves[c.index()].type_name(),
                                    n - 1,
                                    d.chord
                                );
                            }
                        }
                    }
                }
            }
        }
    }
    eprintln!("{edges} edge discretisations, {segments} segments; worst deviation {worst:.3} × chord at {worst_at}; {} failures", failures.len());
    for f in failures.iter().take(20) {
        eprintln!("  {f}");
    }
    assert!(failures.is_empty(), "{} edges failed", failures.len());
    assert!(worst <= 1.0, "worst deviation {worst} × chord at {worst_at}");
    Ok(())
}
