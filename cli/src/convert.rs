//! `convert`: STEP bytes → meshes → a scene → GLB / glTF / OBJ / STL, with a report.

use crate::scene_build::build_scene;
use export::{Scene, Up};
use mesher::{MeshOptions, MeshProgress, ModelMesh};
use serde::Serialize;
use std::path::Path;
use std::time::Instant;

/// The schema name of [`Report`] as JSON.
pub const REPORT_SCHEMA: &str = "cadto3d.report/1";

/// An output format.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Format {
    /// Binary glTF (one file).
    #[default]
    Glb,
    /// glTF JSON with a `.bin` beside it.
    Gltf,
    /// Wavefront OBJ with an `.mtl` beside it.
    Obj,
    /// Binary STL.
    Stl,
}

impl Format {
    /// The format an output path's extension asks for.
    pub fn from_path(path: &Path) -> Option<Format> {
        match path.extension()?.to_str()?.to_ascii_lowercase().as_str() {
            "glb" => Some(Format::Glb),
            "gltf" => Some(Format::Gltf),
            "obj" => Some(Format::Obj),
            "stl" => Some(Format::Stl),
            _ => None,
        }
    }
}

/// Everything a conversion can be told.
#[derive(Clone, Debug)]
pub struct Options {
    /// How finely to tessellate (chord, angle, max edge, crease angle).
    pub mesh: MeshOptions,
    /// Reading options (lenient by default: malformed records are skipped with a warning).
    pub read: step_parser::ReadOptions,
    /// The up axis of the STEP data (CAD files are Z-up). glTF output is always +Y up.
    pub up: Up,
    /// Size of one OBJ / STL output unit in metres (1.0: metres). glTF is always in metres.
    pub output_unit_in_metres: f64,
    /// An absolute chord in metres, converted to the file's unit once it is read (overrides
    /// `mesh.chord`). `None`: `mesh.chord` as it is.
    pub chord_in_metres: Option<f64>,
    /// A longest edge in metres, converted like `chord_in_metres` (overrides `mesh.max_edge`).
    pub max_edge_in_metres: Option<f64>,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            mesh: MeshOptions::default(),
            read: step_parser::ReadOptions::default(),
            up: Up::Z,
            output_unit_in_metres: 1.0,
            chord_in_metres: None,
            max_edge_in_metres: None,
        }
    }
}

/// Why a conversion failed outright (nothing could be produced).
#[derive(Debug, thiserror::Error)]
pub enum ConvertError {
    /// The file is not readable STEP.
    #[error(transparent)]
    Parse(#[from] step_parser::ParseError),
    /// The options are invalid.
    #[error(transparent)]
    Mesh(#[from] mesher::MeshError),
    /// Writing failed.
    #[error(transparent)]
    Export(#[from] export::ExportError),
}

/// A face that could not be meshed.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct FailureReport {
    /// The face's `#id`.
    pub entity: String,
    /// Its surface type.
    pub surface: String,
    /// Why.
    pub reason: String,
}

/// What one part came out as.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct PartReport {
    /// Part name.
    pub name: String,
    /// Times the part is placed.
    pub instances: u64,
    /// B-rep faces (and tessellated items) of the part.
    pub faces: usize,
    /// Faces meshed.
    pub faces_meshed: usize,
    /// Triangles of one instance.
    pub triangles: usize,
    /// The chord asked for, model units.
    pub chord: f64,
    /// The angle asked for, degrees.
    pub angle_deg: f64,
    /// The largest deviation measured between a triangle and its surface, model units.
    pub max_chord_error: f64,
    /// Closed shells and solids.
    pub closed_items: usize,
    /// Closed items whose mesh is watertight (every welded edge used by exactly two triangles).
    pub watertight_items: usize,
    /// Faces that failed.
    pub failures: Vec<FailureReport>,
}

/// Seconds per phase.
#[derive(Clone, Copy, Debug, Default, Serialize, PartialEq)]
pub struct PhaseTimes {
    /// Reading the STEP file into the model.
    pub read_s: f64,
    /// Edge discretisation.
    pub edges_s: f64,
    /// Face meshing.
    pub faces_s: f64,
    /// Welding and normals.
    pub weld_s: f64,
    /// Building the scene.
    pub scene_s: f64,
    /// Encoding and writing the output (set by the caller that writes).
    pub write_s: f64,
}

/// The report of a conversion (`--report`).
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Report {
    /// [`REPORT_SCHEMA`].
    pub schema: &'static str,
    /// The model's length unit.
    pub unit: String,
    /// Faces over all parts.
    pub faces: usize,
    /// Faces meshed.
    pub faces_meshed: usize,
    /// Triangles over all parts, once per part.
    pub triangles: usize,
    /// Triangles drawn, counting every instance.
    pub triangles_placed: u64,
    /// Warnings from reading (malformed records skipped and the like).
    pub read_warnings: usize,
    /// Edges that could not be discretised.
    pub edge_failures: Vec<String>,
    /// Per part.
    pub parts: Vec<PartReport>,
    /// Seconds per phase.
    pub timings: PhaseTimes,
}

impl Report {
    /// True when some face or edge was not meshed (the output is written without it).
    pub fn has_failures(&self) -> bool {
        self.faces_meshed < self.faces || !self.edge_failures.is_empty()
    }
}

/// A converted model: the scene to write and the report.
#[derive(Clone, Debug)]
pub struct Converted {
    /// The scene, in model units and axes (the writers convert).
    pub scene: Scene,
    /// What happened.
    pub report: Report,
}

/// The report of a meshed model.
pub fn report(model: &nurbs::Model, mesh: &ModelMesh, read_warnings: usize) -> Report {
    let counts = model.instance_counts();
    let mut parts = Vec::new();
    for pm in &mesh.parts {
        let part = &model.parts[pm.part.index()];
        let faces = model.part_faces(pm.part).len()
            + part.items.iter().filter(|i| matches!(i.kind, nurbs::ShapeKind::Mesh(_))).count();
        let failures: Vec<FailureReport> = pm
            .failures()
            .map(|(_, e)| match e {
                mesher::MeshError::Face { entity, surface, reason } => {
                    FailureReport { entity: entity.to_string(), surface: surface.to_string(), reason: reason.clone() }
                }
                other => FailureReport { entity: String::new(), surface: String::new(), reason: other.to_string() },
            })
            .collect();
        let closed: Vec<&mesher::ItemMesh> = pm.items.iter().filter(|i| i.closed).collect();
        parts.push(PartReport {
            name: part.name.clone(),
            instances: counts.get(pm.part.index()).copied().unwrap_or(0),
            faces,
            faces_meshed: faces.saturating_sub(failures.len()),
            triangles: pm.triangle_count(),
            chord: pm.chord,
            angle_deg: pm.options.angle.to_degrees(),
            max_chord_error: pm.max_error(),
            closed_items: closed.len(),
            watertight_items: closed.iter().filter(|i| i.mesh.failures.is_empty() && i.mesh.is_watertight()).count(),
            failures,
        });
    }
    Report {
        schema: REPORT_SCHEMA,
        unit: model.units.length.name.clone(),
        faces: parts.iter().map(|p| p.faces).sum(),
        faces_meshed: parts.iter().map(|p| p.faces_meshed).sum(),
        triangles: parts.iter().map(|p| p.triangles).sum(),
        triangles_placed: parts.iter().map(|p| p.triangles as u64 * p.instances).sum(),
        read_warnings,
        edge_failures: mesh.edge_failures.iter().map(|e| e.to_string()).collect(),
        parts,
        timings: PhaseTimes {
            edges_s: mesh.timings.edges_s,
            faces_s: mesh.timings.faces_s,
            weld_s: mesh.timings.weld_s,
            ..PhaseTimes::default()
        },
    }
}

/// Progress of a conversion.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Progress {
    /// Reading the file.
    Reading,
    /// Meshing: faces done of total.
    Meshing(MeshProgress),
    /// Building the scene.
    Writing,
}

/// Converts STEP bytes into a scene and a report. A face that fails is left out and listed in the
/// report; only unreadable input or invalid options fail the call.
///
/// ```
/// # fn main() -> Result<(), Box<dyn std::error::Error>> {
/// let step = std::fs::read(concat!(env!("CARGO_MANIFEST_DIR"), "/../examples/bracket.step"))?;
/// let out = cadto3d::convert(&step, &cadto3d::Options::default())?;
/// assert_eq!(out.report.faces_meshed, out.report.faces);
/// let glb = cadto3d::export::to_glb(&out.scene)?;
/// assert_eq!(&glb[..4], b"glTF");
/// # Ok(())
/// # }
/// ```
pub fn convert(bytes: &[u8], options: &Options) -> Result<Converted, ConvertError> {
    convert_with_progress(bytes, options, &|_| {})
}

/// [`convert`] with a progress callback (called from worker threads).
pub fn convert_with_progress(
    bytes: &[u8],
    options: &Options,
    progress: &(dyn Fn(Progress) + Sync),
) -> Result<Converted, ConvertError> {
    options.mesh.validate()?;
    progress(Progress::Reading);
    let t = Instant::now();
    let read = step_parser::read_with(bytes, &options.read)?;
    let read_s = t.elapsed().as_secs_f64();
    let model = &read.model;
    let unit = model.units.length.si_factor;
    let mut mesh_options = options.mesh;
    if let Some(c) = options.chord_in_metres {
        mesh_options.chord = mesher::Chord::Absolute(c / unit);
    }
    if let Some(m) = options.max_edge_in_metres {
        mesh_options.max_edge = Some(m / unit);
    }
    mesh_options.validate()?;
    let parts: Vec<nurbs::PartId> = (0..model.parts.len()).map(nurbs::PartId::from_index).collect();
    let mesh = mesher::mesh_parts(model, &parts, &|_| mesh_options, &|p| progress(Progress::Meshing(p)))?;
    progress(Progress::Writing);
    let t = Instant::now();
    let scene = build_scene(model, &mesh, options.up);
    let mut report = report(model, &mesh, read.report.warnings.len());
    report.timings.read_s = read_s;
    report.timings.scene_s = t.elapsed().as_secs_f64();
    Ok(Converted { scene, report })
}

/// A file name as a relative URI: everything but unreserved characters percent-encoded.
fn uri_encode(name: &str) -> String {
    let mut out = String::with_capacity(name.len());
    for b in name.bytes() {
        if b.is_ascii_alphanumeric() || b"-._~".contains(&b) {
            out.push(b as char);
        } else {
            out.push_str(&format!("%{b:02X}"));
        }
    }
    out
}

/// Writes a scene to `path` in `format`, atomically; side files (`.bin`, `.mtl`) go beside it.
pub fn write_scene(scene: &Scene, path: &Path, format: Format, output_unit_in_metres: f64) -> Result<(), ConvertError> {
    let side = |ext: &str| path.with_extension(ext);
    let name = |p: &Path| p.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    match format {
        Format::Glb => export::write_atomic(path, &export::to_glb(scene)?)?,
        Format::Gltf => {
            let bin = side("bin");
            let (json, data) = export::to_gltf(scene, &uri_encode(&name(&bin)))?;
            if !data.is_empty() {
                export::write_atomic(&bin, &data)?;
            }
            export::write_atomic(path, &json)?;
        }
        Format::Obj => {
            let mtl = side("mtl");
            let (obj, m) = export::to_obj(scene, &name(&mtl), output_unit_in_metres)?;
            export::write_atomic(&mtl, m.as_bytes())?;
            export::write_atomic(path, obj.as_bytes())?;
        }
        Format::Stl => export::write_atomic(path, &export::to_stl(scene, output_unit_in_metres)?)?,
    }
    Ok(())
}
