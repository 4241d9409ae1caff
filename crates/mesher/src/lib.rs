//! `mesher` — tessellation of [`nurbs`] B-rep models: edge discretisation shared by the faces
//! that use an edge, face meshing in (u,v) with spade's constrained Delaunay, refinement to the
//! chordal and angular deflection, stitching, normals, per-face failure isolation.
//!
//! **Status: not implemented yet.** This crate holds no code so far; the tessellation issue
//! fills it. Nothing here pretends to mesh.
#![deny(missing_docs)]
#![forbid(unsafe_code)]
#![deny(rustdoc::broken_intra_doc_links)]
