//! `export` — the scene type and its writers: glTF 2.0 / GLB (through gltf-json), OBJ + MTL and
//! binary STL. Unit and axis conversion happen here, once, as the data is written: positions are
//! scaled from the scene's unit to the output unit and rotated from the scene's up axis to +Y
//! (a rotation, never a mirror); node transforms are conjugated by the same change of frame.
//!
//! The crate knows meshes only (no CAD types, no geometry algorithms).
//!
//! # Example
//! ```
//! use export::{Material, Mesh, Node, Primitive, Scene, Up};
//! let mut scene = Scene::new(0.001, Up::Z); // millimetres, Z up
//! scene.materials.push(Material::default());
//! scene.meshes.push(Mesh {
//!     name: "triangle".into(),
//!     primitives: vec![Primitive {
//!         positions: vec![[0.0, 0.0, 0.0], [10.0, 0.0, 0.0], [0.0, 10.0, 0.0]],
//!         normals: vec![[0.0, 0.0, 1.0]; 3],
//!         uvs: None,
//!         triangles: vec![[0, 1, 2]],
//!         material: 0,
//!     }],
//! });
//! scene.nodes.push(Node { name: "part".into(), mesh: Some(0), ..Node::default() });
//! scene.roots.push(0);
//! let glb = export::to_glb(&scene)?;
//! assert_eq!(&glb[0..4], b"glTF");
//! # Ok::<(), export::ExportError>(())
//! ```
#![deny(missing_docs)]
#![forbid(unsafe_code)]
#![deny(rustdoc::broken_intra_doc_links)]

mod atomic;
mod error;
mod frame;
mod gltf;
mod obj;
mod scene;
mod stl;

pub use atomic::write_atomic;
pub use error::ExportError;
pub use frame::OutputFrame;
pub use gltf::{to_glb, to_gltf};
pub use obj::to_obj;
pub use scene::{srgb_to_linear, Material, Mesh, Node, Primitive, Scene, Up, IDENTITY};
pub use stl::to_stl;
