//! Reads a STEP file several ways and prints timings as JSON, for `scripts/bench_read.py`.
//!
//! `read_speed FILE [--json] [--repeat N]`: best of N runs of the lexer + arena on one thread
//! and on all threads, and of the full model build. `--memory`: one full read only, for
//! measuring the peak RSS of a read from outside.

use std::time::Instant;

/// Best time of `n` runs; each result is dropped before the next run so that peak memory is
/// that of one read.
fn best<T>(n: usize, mut f: impl FnMut() -> T) -> (f64, T) {
    let mut best = f64::INFINITY;
    let mut last = None;
    for _ in 0..n {
        drop(last.take());
        let t = Instant::now();
        let r = f();
        best = best.min(t.elapsed().as_secs_f64());
        last = Some(r);
    }
    (best, last.expect("n >= 1"))
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let path = args.iter().find(|a| !a.starts_with("--")).ok_or("usage: read_speed FILE [--json] [--repeat N]")?;
    let repeat = args
        .iter()
        .position(|a| a == "--repeat")
        .and_then(|i| args.get(i + 1))
        .and_then(|s| s.parse().ok())
        .unwrap_or(3usize)
        .max(1);
    let bytes = std::fs::read(path)?;
    if args.iter().any(|a| a == "--memory") {
        // One full read and nothing else, so that the process' peak RSS is that of a read.
        let t = Instant::now();
        let read = step_parser::read(&bytes)?;
        let out = serde_json::json!({
            "bytes": bytes.len(),
            "entities": read.report.num_entities,
            "model_s": t.elapsed().as_secs_f64(),
            "mode": "memory",
        });
        println!("{out}");
        return Ok(());
    }
    let (lex_single, n) = best(repeat, || step_parser::decode_only(&bytes, false));
    let entities = n?;
    let (lex_parallel, _) = best(repeat, || step_parser::decode_only(&bytes, true));
    let (model_s, read) = best(repeat, || step_parser::read(&bytes));
    let read = read?;
    let m = &read.model;
    let faces: u64 = m
        .instance_counts()
        .iter()
        .enumerate()
        .map(|(i, n)| n * m.part_stats(nurbs::PartId::from_index(i)).faces as u64)
        .sum();
    let out = serde_json::json!({
        "bytes": bytes.len(),
        "entities": entities,
        "lex_single_s": lex_single,
        "lex_parallel_s": lex_parallel,
        "model_s": model_s,
        "threads": rayon_threads(),
        "faces": faces,
        "warnings": read.report.warnings.len(),
        "stage_lex_s": read.timings.lex.as_secs_f64(),
        "stage_arena_s": read.timings.arena.as_secs_f64(),
        "stage_model_s": read.timings.model.as_secs_f64(),
    });
    if args.iter().any(|a| a == "--json") {
        println!("{out}");
    } else {
        println!("{}", serde_json::to_string_pretty(&out)?);
    }
    Ok(())
}

fn rayon_threads() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}
