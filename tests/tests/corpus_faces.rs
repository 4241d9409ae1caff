//! Every corpus file is read without panic, and its face count (per placed instance) equals
//! OpenCascade's, from the reference table `tests/data/occt_faces.tsv` that
//! `scripts/occt_faces.py` generated. Skips when `CADTO3D_CORPUS` is unset.

use cadto3d_tests::{corpus_dir, totals};
use std::collections::HashMap;

/// The corrupted file: a clean error or a read with warnings are both acceptable.
const CORRUPTED: &str = "occt_bug32314_corrupted.stp";

/// Files where our count differs from OpenCascade's on purpose: (file, our faces, reason).
const EXCEPTIONS: &[(&str, usize, &str)] = &[
    (
        "sparkfun_inductor_7.3x6.6mm.stp",
        133,
        "Assem1 places 'pin' and 'base' with MAPPED_ITEMs and no NEXT_ASSEMBLY_USAGE_OCCURRENCE; \
         OpenCascade's TransferRoots also transfers both products as free roots, so it counts every face twice (266)",
    ),
    (
        "occt_trj8_b1-ec-214.stp",
        414,
        "the file holds 414 ADVANCED_FACEs; OpenCascade's shape fixing splits one of the two faces bounded by two \
         plain FACE_BOUNDs (#22750, #23052) into two faces (415)",
    ),
];

/// Files whose solid count differs on purpose: (file, reason).
const SOLID_EXCEPTIONS: &[(&str, &str)] = &[(
    "occt_bug28414_bug_toroidal_surface.stp",
    "the file's MANIFOLD_SOLID_BREP has a CLOSED_SHELL of one toroidal face; OpenCascade's healing demotes it to a shell",
)];

struct Row {
    status: String,
    faces: usize,
    solids: usize,
}

fn reference() -> HashMap<String, Row> {
    let text = include_str!("../data/occt_faces.tsv");
    text.lines()
        .filter(|l| !l.starts_with('#') && !l.starts_with("file\t"))
        .filter_map(|l| {
            let c: Vec<&str> = l.split('\t').collect();
            Some((
                c.first()?.to_string(),
                Row { status: c.get(1)?.to_string(), faces: c.get(2)?.parse().ok()?, solids: c.get(4)?.parse().ok()? },
            ))
        })
        .collect()
}

#[test]
fn corpus_face_counts_match_opencascade() -> Result<(), Box<dyn std::error::Error>> {
    let Some(dir) = corpus_dir() else {
        eprintln!("skipped: CADTO3D_CORPUS is not set");
        return Ok(());
    };
    let refs = reference();
    let mut failures = Vec::new();
    let mut matched = 0;
    let files = cadto3d_tests::step_files(&dir);
    assert!(files.len() >= 50, "expected the 58-file corpus in {}", dir.display());
    for path in files {
        let name = path.file_name().and_then(|n| n.to_str()).unwrap_or_default().to_string();
        let bytes = std::fs::read(&path)?;
        let read = step_parser::read(&bytes);
        if name == CORRUPTED {
            match &read {
                Err(e) => eprintln!("{name}: clean error: {e}"),
                Ok(r) => assert!(!r.report.warnings.is_empty(), "{name} read without any warning"),
            }
            continue;
        }
        let read = match read {
            Ok(r) => r,
            Err(e) => {
                failures.push(format!("{name}: {e}"));
                continue;
            }
        };
        let (faces, _shells, solids) = totals(&read.model);
        let Some(row) = refs.get(&name) else {
            failures.push(format!("{name}: not in tests/data/occt_faces.tsv (regenerate it)"));
            continue;
        };
        assert_eq!(row.status, "ok", "{name}: OpenCascade did not read it");
        if let Some((_, ours, reason)) = EXCEPTIONS.iter().find(|(f, _, _)| *f == name) {
            assert_eq!(faces, *ours, "{name}: listed exception changed ({reason})");
            eprintln!("{name}: {faces} faces vs OpenCascade {} — exception: {reason}", row.faces);
            continue;
        }
        if faces != row.faces {
            failures.push(format!("{name}: {faces} faces, OpenCascade {}", row.faces));
        } else if solids != row.solids && !SOLID_EXCEPTIONS.iter().any(|(f, _)| *f == name) {
            failures.push(format!("{name}: {solids} solids, OpenCascade {}", row.solids));
        } else {
            matched += 1;
        }
    }
    eprintln!("{matched} files match OpenCascade's face and solid counts");
    assert!(failures.is_empty(), "mismatches:\n{}", failures.join("\n"));
    Ok(())
}
