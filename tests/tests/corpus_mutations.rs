//! Mutated corpus files (truncations, flipped bytes, deleted lines, a stray quote) give a clean
//! error or a clean read: never a panic, never a hang. Skips when `CADTO3D_CORPUS` is unset.

use cadto3d_tests::corpus_dir;
use std::sync::mpsc;
use std::time::Duration;

/// Per-read limit; a read of the largest corpus file takes well under a second.
const HANG_LIMIT: Duration = Duration::from_secs(60);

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
            let (tx, rx) = mpsc::channel();
            let strict = total % 2 == 0;
            std::thread::spawn(move || {
                let opts = step_parser::ReadOptions::default().with_strict(strict);
                let r = std::panic::catch_unwind(|| {
                    step_parser::read_with(&data, &opts).map(|m| {
                        // Walk the model as a consumer would.
                        let n: usize = m.model.instances().iter().map(|i| m.model.part_stats(i.part).faces).sum();
                        n
                    })
                });
                let _ = tx.send(r.map(|r| r.map_err(|e| e.to_string())));
            });
            match rx.recv_timeout(HANG_LIMIT) {
                Ok(Ok(Ok(_))) => reads += 1,
                Ok(Ok(Err(msg))) => {
                    errors += 1;
                    assert!(
                        msg.contains("line") || msg.contains("STEP") || msg.contains("DATA"),
                        "{name} ({what}): unclear error {msg}"
                    );
                }
                Ok(Err(_)) => panic!("{name} ({what}): the reader panicked"),
                Err(_) => panic!("{name} ({what}): no result within {HANG_LIMIT:?}"),
            }
        }
    }
    eprintln!("{total} mutated files: {reads} read (with warnings where damaged), {errors} clean errors");
    Ok(())
}
