//! Mutated corpus files (truncations, flipped bytes, deleted lines, a stray quote) give a clean
//! error or a clean read, and files with damaged numbers a clean conversion or error: never a
//! panic, never a hang. Those skip when `CADTO3D_CORPUS` is unset; a hand-written sphere of
//! radius 10³⁰⁰ does not.

use cadto3d_tests::corpus_dir;
use std::sync::mpsc;
use std::time::Duration;

/// Per-read or per-conversion limit; a read of the largest corpus file takes well under a
/// second, and a conversion of the files converted here a few.
const HANG_LIMIT: Duration = Duration::from_secs(60);

/// How `f` ended, run on a thread of its own: `None` when it took longer than [`HANG_LIMIT`]
/// (the thread is left behind), `Some(Err(_))` when it panicked.
fn within_limit<T: Send + 'static>(f: impl FnOnce() -> T + Send + 'static) -> Option<std::thread::Result<T>> {
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)));
    });
    rx.recv_timeout(HANG_LIMIT).ok()
}

/// The GLB of a conversion, or why the writer refused its scene.
fn glb_of(c: &cadto3d::Converted) -> Result<usize, String> {
    export::to_glb(&c.scene).map(|g| g.len()).map_err(|e| e.to_string())
}

/// xorshift64*: seeded, so every run mutates the same way.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

fn mutations(bytes: &[u8], rng: &mut Rng) -> Vec<(String, Vec<u8>)> {
    let mut out = Vec::new();
    for frac in [3, 2] {
        out.push((format!("truncated to 1/{frac}"), bytes[..bytes.len() / frac].to_vec()));
    }
    let cut = rng.below(bytes.len());
    out.push((format!("truncated at {cut}"), bytes[..cut].to_vec()));
    for _ in 0..4 {
        let mut b = bytes.to_vec();
        let at = rng.below(b.len());
        b[at] ^= 0xFF;
        out.push((format!("byte {at} flipped"), b));
    }
    let lines: Vec<&[u8]> = bytes.split(|&c| c == b'\n').collect();
    for _ in 0..3 {
        let drop = rng.below(lines.len());
        let b: Vec<u8> = lines
            .iter()
            .enumerate()
            .filter(|(i, _)| *i != drop)
            .flat_map(|(_, l)| l.iter().copied().chain([b'\n']))
            .collect();
        out.push((format!("line {} deleted", drop + 1), b));
    }
    for _ in 0..2 {
        let mut b = bytes.to_vec();
        let at = rng.below(b.len());
        b.insert(at, b'\'');
        out.push((format!("stray quote at {at}"), b));
    }
    out
}

#[test]
fn mutated_corpus_files_never_panic_or_hang() -> Result<(), Box<dyn std::error::Error>> {
    let Some(dir) = corpus_dir() else {
        eprintln!("skipped: CADTO3D_CORPUS is not set");
        return Ok(());
    };
    let mut rng = Rng(0x5EED_CAD7_03D0_0001);
    let (mut errors, mut reads, mut total) = (0, 0, 0);
    for path in cadto3d_tests::step_files(&dir) {
        let bytes = std::fs::read(&path)?;
        let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        for (what, data) in mutations(&bytes, &mut rng) {
            total += 1;
            let strict = total % 2 == 0;
            let outcome = within_limit(move || {
                let opts = step_parser::ReadOptions::default().with_strict(strict);
                step_parser::read_with(&data, &opts)
                    .map(|m| {
                        // Walk the model as a consumer would.
                        let n: usize = m.model.instances().iter().map(|i| m.model.part_stats(i.part).faces).sum();
                        n
                    })
                    .map_err(|e| e.to_string())
            });
            match outcome {
                Some(Ok(Ok(_))) => reads += 1,
                Some(Ok(Err(msg))) => {
                    errors += 1;
                    assert!(
                        msg.contains("line") || msg.contains("STEP") || msg.contains("DATA"),
                        "{name} ({what}): unclear error {msg}"
                    );
                }
                Some(Err(_)) => panic!("{name} ({what}): the reader panicked"),
                None => panic!("{name} ({what}): no result within {HANG_LIMIT:?}"),
            }
        }
    }
    eprintln!("{total} mutated files: {reads} read (with warnings where damaged), {errors} clean errors");
    Ok(())
}

/// Real numbers of a file replaced by values a damaged file can hold: zero, negative, 10³⁰⁰,
/// 10⁻³⁰⁰, a thousand times larger or smaller. Each yields (what it changed, the bytes).
fn number_mutations(bytes: &[u8], rng: &mut Rng, count: usize) -> Vec<(String, Vec<u8>)> {
    // Start and end of every real literal (digits, a point, digits, an exponent) that is not
    // part of a name or an entity reference.
    let mut reals = Vec::new();
    let mut i = 0;
    while i < bytes.len() {
        let starts = (bytes[i].is_ascii_digit() || bytes[i] == b'-')
            && (i == 0 || !(bytes[i - 1].is_ascii_alphanumeric() || matches!(bytes[i - 1], b'#' | b'.' | b'_')));
        if !starts {
            i += 1;
            continue;
        }
        let s = i;
        i += 1;
        while i < bytes.len() && (bytes[i].is_ascii_digit() || matches!(bytes[i], b'.' | b'E' | b'e' | b'-' | b'+')) {
            i += 1;
        }
        if bytes[s..i].contains(&b'.') {
            reals.push((s, i));
        }
    }
    let values: [&[u8]; 6] = [b"0.", b"-1.", b"1.E300", b"1.E-300", b"1.E3", b"-1.E-3"];
    let mut out = Vec::new();
    if reals.is_empty() {
        return out;
    }
    for _ in 0..count {
        let mut picks: Vec<usize> = (0..1 + rng.below(3)).map(|_| rng.below(reals.len())).collect();
        picks.sort_unstable();
        picks.dedup();
        let mut b = Vec::with_capacity(bytes.len() + 16);
        let mut at = 0;
        let mut what = Vec::new();
        for &k in &picks {
            let (s, e) = reals[k];
            let v = values[rng.below(values.len())];
            b.extend_from_slice(&bytes[at..s]);
            b.extend_from_slice(v);
            at = e;
            what.push(format!(
                "{} → {} at byte {s}",
                String::from_utf8_lossy(&bytes[s..e]),
                String::from_utf8_lossy(v)
            ));
        }
        b.extend_from_slice(&bytes[at..]);
        out.push((what.join(", "), b));
    }
    out
}

/// Converting (reading, meshing, unwrapping) corpus files with damaged numbers gives a GLB,
/// never a fatal error, a panic or a hang: a damaged number costs its own items (a face, a
/// placement, a triangle; `damaged_records_cost_only_their_items`), not the file. The smaller
/// half of the corpus, two mutations each, seeded. A B-spline control point moved to 10³⁰⁰ once
/// took a conversion past 120 s.
#[test]
fn files_with_damaged_numbers_still_convert() -> Result<(), Box<dyn std::error::Error>> {
    let Some(dir) = corpus_dir() else {
        eprintln!("skipped: CADTO3D_CORPUS is not set");
        return Ok(());
    };
    let mut files: Vec<(u64, std::path::PathBuf)> = cadto3d_tests::step_files(&dir)
        .into_iter()
        .filter_map(|p| std::fs::metadata(&p).ok().map(|m| (m.len(), p)))
        .collect();
    files.sort();
    files.truncate(files.len() / 2);
    let mut rng = Rng(0x5EED_CAD7_03D0_0002);
    let (mut converted, mut total) = (0, 0);
    for (_, path) in files {
        let bytes = std::fs::read(&path)?;
        let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        for (what, data) in number_mutations(&bytes, &mut rng, 2) {
            total += 1;
            match within_limit(move || cadto3d::convert(&data, &cadto3d::Options::default()).map(|c| glb_of(&c))) {
                Some(Ok(Ok(Ok(_)))) => converted += 1,
                Some(Ok(Ok(Err(e)))) => panic!("{name} ({what}): converted, but the GLB writer refused it: {e}"),
                Some(Ok(Err(e))) => panic!("{name} ({what}): the whole file failed: {e}"),
                Some(Err(_)) => panic!("{name} ({what}): the conversion panicked"),
                None => panic!("{name} ({what}): no result within {HANG_LIMIT:?}"),
            }
        }
    }
    eprintln!("{total} files with damaged numbers: {converted} converted");
    Ok(())
}

/// A sphere of radius 10³⁰⁰ (its vertex moved with it): its face fails with its reason within
/// a second or so, and the conversion goes on. Its seam was being cut into 2^24 pieces.
#[test]
fn a_sphere_of_radius_1e300_fails_its_face_and_the_conversion_goes_on() -> Result<(), Box<dyn std::error::Error>> {
    let step = cadto3d_tests::ball_step("1.E300");
    let out = within_limit(move || cadto3d::convert(&step, &cadto3d::Options::default()))
        .ok_or(format!("no result within {HANG_LIMIT:?}"))?
        .map_err(|_| "the conversion panicked")??;
    let failures: Vec<&String> = out.report.parts.iter().flat_map(|p| &p.failures).map(|f| &f.reason).collect();
    assert_eq!(out.report.faces_meshed, 0);
    assert!(failures.iter().any(|r| r.contains("points would be needed")), "{failures:?}");
    Ok(())
}

/// Damage that once cost a whole file or a minute, each in the corpus file it was found in:
/// the file converts within the limit, its GLB is written, and what was left out is reported
/// (a face not meshed, or a read warning).
#[test]
fn damaged_records_cost_only_their_items() -> Result<(), Box<dyn std::error::Error>> {
    let Some(dir) = corpus_dir() else {
        eprintln!("skipped: CADTO3D_CORPUS is not set");
        return Ok(());
    };
    // (file, record as written, record damaged, faces at least meshed)
    let cases: [(&str, &str, &str, usize); 4] = [
        // A B-spline control point at 1e300: 2^24 pieces per edge, and an infinite diagonal.
        (
            "occt_trj4_k1_geo-tc-214.stp",
            "#346=CARTESIAN_POINT('#346',(1.27836006,0.03748652254,0.19647109281))",
            "#346=CARTESIAN_POINT('#346',(1.27836006,1.E300,0.19647109281))",
            58,
        ),
        // A vertex at 1e300 meshed into its faces: the GLB writer refused the scene.
        (
            "sparkfun_sot-490.step",
            "#708=CARTESIAN_POINT('',(0.4,-0.15,0.275))",
            "#708=CARTESIAN_POINT('',(0.4,1.E300,0.275))",
            27,
        ),
        // A tessellated point at 1e300: the same.
        ("occt_bug33638.stp", "COORDINATES_LIST(' ',8,((0.,0.,100.)", "COORDINATES_LIST(' ',8,((1.E300,0.,100.)", 6),
        // An assembly placement at 1e300: a node matrix out of f32, the same.
        (
            "occt_as1-oc-214-mat.stp",
            "#46 = CARTESIAN_POINT('',(-10.,-7.5,185.))",
            "#46 = CARTESIAN_POINT('',(1.E300,-7.5,185.))",
            53,
        ),
    ];
    for (name, was, damaged, faces) in cases {
        let text = String::from_utf8_lossy(&std::fs::read(dir.join(name))?).into_owned();
        assert_eq!(text.matches(was).count(), 1, "{name}: {was} is not in the file once");
        let data = text.replace(was, damaged).into_bytes();
        let c = within_limit(move || cadto3d::convert(&data, &cadto3d::Options::default()))
            .ok_or(format!("{name}: no result within {HANG_LIMIT:?}"))?
            .map_err(|_| format!("{name}: the conversion panicked"))??;
        glb_of(&c).map_err(|e| format!("{name}: the GLB writer refused the scene: {e}"))?;
        let failed = c.report.parts.iter().map(|p| p.failures.len()).sum::<usize>();
        assert!(failed + c.report.read_warnings > 0, "{name}: nothing reported");
        assert!(c.report.faces_meshed >= faces, "{name}: {} faces meshed", c.report.faces_meshed);
    }
    Ok(())
}
