//! `export` — the scene type and its writers: glTF 2.0 / GLB (gltf-json), OBJ + MTL, binary STL.
//! Unit and axis conversion happen here, once.
//!
//! **Status: not implemented yet.** This crate holds no code so far; the export issue fills it.
#![deny(missing_docs)]
#![forbid(unsafe_code)]
#![deny(rustdoc::broken_intra_doc_links)]
