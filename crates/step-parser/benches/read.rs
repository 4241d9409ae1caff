//! Criterion benches: the lexer + arena and the full model build, on corpus files
//! (`CADTO3D_CORPUS`, default `../shared/corpus`) and on a generated file.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use std::path::PathBuf;

fn corpus_files() -> Vec<PathBuf> {
    let dir = std::env::var_os("CADTO3D_CORPUS")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared/corpus")));
    [
        "pythonocc_cylinder_block.stp",
        "sparkfun_ag9900m_mt.stp",
        "sparkfun_fpc_2x12-1mp_p0.4mm.stp",
        "trimesh_box_sides.step",
    ]
    .iter()
    .map(|f| dir.join(f))
    .filter(|p| p.exists())
    .collect()
}

fn bench(c: &mut Criterion) {
    let files = corpus_files();
    if files.is_empty() {
        eprintln!("no corpus files found; set CADTO3D_CORPUS");
    }
    for path in files {
        let Ok(bytes) = std::fs::read(&path) else { continue };
        let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        let mut g = c.benchmark_group(name);
        g.throughput(Throughput::Bytes(bytes.len() as u64));
        g.sample_size(10);
        g.bench_function("lex+arena 1 thread", |b| b.iter(|| step_parser::decode_only(&bytes, false)));
        g.bench_function("lex+arena all threads", |b| b.iter(|| step_parser::decode_only(&bytes, true)));
        g.bench_function("full model", |b| b.iter(|| step_parser::read(&bytes).map(|m| m.model.topology.faces.len())));
        g.finish();
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
