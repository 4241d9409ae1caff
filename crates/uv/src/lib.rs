//! `uv` — automatic UVs for any triangle mesh: charts from CAD faces or normal
//! discontinuities, disk topology, Boundary First Flattening, packing into \[0,1\]².
//!
//! **Status: not implemented yet.** This crate holds no code so far; the UV issue fills it.
#![deny(missing_docs)]
#![forbid(unsafe_code)]
#![deny(rustdoc::broken_intra_doc_links)]
