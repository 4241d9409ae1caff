//! Fuzz target for the STEP reader: any bytes in, no panic out.
//!
//! Runs the whole read path (lexer, header, arena, mapping) and then walks the model the way the
//! converter does (`part_stats()` per part, `instance_counts()`, `model_bbox()` and the bounded
//! `instances()` walk), so a panic anywhere in reading or in the model queries shows up as a crash.
#![no_main]

use libfuzzer_sys::fuzz_target;
use nurbs::{Model, PartId};
use step_parser::ReadOptions;

/// Walks what the converter walks after a read.
fn exercise(model: &Model) {
    for p in 0..model.parts.len() {
        let part = PartId::from_index(p);
        std::hint::black_box(model.part_stats(part));
        std::hint::black_box(model.part_faces(part));
    }
    std::hint::black_box(model.instance_counts());
    std::hint::black_box(model.model_bbox());
    std::hint::black_box(model.instances().len());
}

fuzz_target!(|data: &[u8]| {
    // Sequential decoding: inputs this small fit in one chunk anyway, and it keeps runs
    // deterministic and free of thread start-up.
    let lenient = ReadOptions::default().with_parallel(false).with_strict(false);
    let strict = lenient.with_strict(true);

    let lenient_ok = match step_parser::read_with(data, &lenient) {
        Ok(step) => {
            exercise(&step.model);
            std::hint::black_box(&step.report);
            true
        }
        Err(e) => {
            // Formatting the error is part of the read path (locations, messages).
            std::hint::black_box(e.to_string());
            false
        }
    };

    match step_parser::read_with(data, &strict) {
        Ok(step) => {
            // Strict accepts a subset of what lenient accepts.
            assert!(lenient_ok, "strict read succeeded where the lenient read failed");
            std::hint::black_box(step.report.num_entities);
        }
        Err(e) => {
            std::hint::black_box(e.to_string());
        }
    }
});
