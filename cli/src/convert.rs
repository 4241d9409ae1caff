//! `convert`: STEP bytes → meshes → a scene → GLB / glTF / OBJ / STL, with a report.

use crate::document::{Document, Tessellation};
use crate::scene_build::build_scene_with_uvs;
use crate::settings::{Length, Resolver, Settings, SettingsError};
use export::{Scene, Up};
use mesher::MeshProgress;
use serde::Serialize;
use std::path::Path;
use std::time::Instant;

/// The schema name of [`Report`] as JSON.
pub const REPORT_SCHEMA: &str = "cadto3d.report/2";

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
    /// How finely to tessellate: defaults and per-part rules (chord, angle, max edge, crease).
    pub settings: Settings,
    /// Levels of detail: the chord of each level, finest first. Empty: one level, from
    /// `settings`. Otherwise level 0 uses `lods[0]` as the default chord and level i scales every
    /// resolved chord by `lods[i] / lods[0]` and every angle by its square root (at most 60°). A
    /// part that comes out with no fewer triangles than at the finer level keeps the finer mesh,
    /// which meets the looser bounds too.
    pub lods: Vec<Length>,
    /// With levels of detail: one scene per level in [`Converted::level_scenes`] instead.
    pub lod_files: bool,
    /// The UV atlas options; `None` writes no UVs. Parts whose settings say `uv: off` get none
    /// either. Default: one atlas per part mesh at 1024² with a 4-texel gutter.
    pub uv: Option<uv::UvOptions>,
    /// Reading options (lenient by default: malformed records are skipped with a warning).
    pub read: step_parser::ReadOptions,
    /// The up axis of the STEP data (CAD files are Z-up). glTF output is always +Y up.
    pub up: Up,
    /// Size of one OBJ / STL output unit in metres (1.0: metres). glTF is always in metres.
    pub output_unit_in_metres: f64,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            settings: Settings::default(),
            lods: Vec::new(),
            lod_files: false,
            uv: Some(uv::UvOptions::default()),
            read: step_parser::ReadOptions::default(),
            up: Up::Z,
            output_unit_in_metres: 1.0,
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
    /// The settings are invalid.
    #[error(transparent)]
    Settings(#[from] SettingsError),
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
    /// The longest edge asked for, model units.
    pub max_edge: Option<f64>,
    /// The crease angle, degrees.
    pub crease_deg: f64,
    /// The patterns of the rules that set this part's options, least specific first.
    pub rules: Vec<String>,
    /// Its UV atlas (`None`: no UVs asked for).
    pub uv: Option<crate::UvReport>,
    /// The largest deviation measured between a triangle and its surface, model units.
    pub max_chord_error: f64,
    /// Closed shells and solids.
    pub closed_items: usize,
    /// Closed items whose mesh is watertight (every welded edge used by exactly two triangles).
    pub watertight_items: usize,
    /// Faces that failed.
    pub failures: Vec<FailureReport>,
    /// Faces meshed with a tangent tip of their boundary straightened in (u,v) (their `#id`s,
    /// once per use, as `failures`): a last resort where two of a face's edges leave a vertex
    /// closer together than their chords' sag (see `mesher::ShellMesh::straightened`).
    pub straightened_faces: Vec<String>,
}

/// Seconds per phase.
#[derive(Clone, Copy, Debug, Default, Serialize, PartialEq)]
pub struct PhaseTimes {
    /// Reading the STEP file into the model.
    pub read_s: f64,
    /// Preparing what does not depend on the tolerances.
    pub prepare_s: f64,
    /// Edge discretisation.
    pub edges_s: f64,
    /// Face meshing.
    pub faces_s: f64,
    /// Welding and normals.
    pub weld_s: f64,
    /// Building the scene, UV atlases included.
    pub scene_s: f64,
    /// Of `scene_s`, the UV atlases (all parts of all levels, unwrapped in parallel).
    pub uv_s: f64,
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
    /// Per part (of level 0 when there are levels of detail).
    pub parts: Vec<PartReport>,
    /// Per level of detail, finest first (empty without levels).
    pub levels: Vec<LevelReport>,
    /// Seconds per phase (meshing summed over the levels).
    pub timings: PhaseTimes,
}

/// One level of detail.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct LevelReport {
    /// 0 for the finest.
    pub level: usize,
    /// The factor its chords are of level 0's.
    pub chord_scale: f64,
    /// Triangles over all parts, once per part.
    pub triangles: usize,
    /// Faces meshed.
    pub faces_meshed: usize,
    /// Per part.
    pub parts: Vec<PartReport>,
}

impl Report {
    /// True when some face or edge was not meshed, at any level (the output is written without
    /// it).
    pub fn has_failures(&self) -> bool {
        self.faces_meshed < self.faces
            || !self.edge_failures.is_empty()
            || self.levels.iter().any(|l| l.faces_meshed < self.faces)
    }

    /// Sums the parts' triangles into each level's, the report's and the placed count.
    fn count_triangles(&mut self) {
        for l in &mut self.levels {
            l.triangles = l.parts.iter().map(|p| p.triangles).sum();
        }
        self.triangles = self.parts.iter().map(|p| p.triangles).sum();
        self.triangles_placed = self.parts.iter().map(|p| p.triangles as u64 * p.instances).sum();
    }
}

/// A converted model: the scene to write and the report.
#[derive(Clone, Debug)]
pub struct Converted {
    /// The scene, in model units and axes (the writers convert). With levels of detail, every
    /// level is in it as `Name_LOD0..n` children of each instance's node (with
    /// [`Options::lod_files`]: level 0 alone).
    pub scene: Scene,
    /// With [`Options::lod_files`], one scene per level, finest first; else empty.
    pub level_scenes: Vec<Scene>,
    /// What happened.
    pub report: Report,
}

/// The per-part reports of a tessellation.
fn part_reports(model: &nurbs::Model, tess: &Tessellation) -> Vec<PartReport> {
    let counts = model.instance_counts();
    let mut parts = Vec::new();
    for mp in tess.meshed() {
        let pm = &mp.mesh;
        let part = &model.parts[pm.part.index()];
        // A tessellated item counts its STEP faces (a bare surface set counts as one).
        let tessellated_faces: usize = part
            .items
            .iter()
            .filter_map(|i| match i.kind {
                nurbs::ShapeKind::Mesh(m) => Some(model.topology.meshes[m.index()].num_faces.max(1) as usize),
                _ => None,
            })
            .sum();
        let faces = model.part_faces(pm.part).len() + tessellated_faces;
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
            max_edge: pm.options.max_edge,
            crease_deg: pm.options.crease_angle.to_degrees(),
            rules: mp.rules.clone(),
            uv: None,
            max_chord_error: pm.max_error(),
            closed_items: closed.len(),
            watertight_items: closed.iter().filter(|i| i.mesh.failures.is_empty() && i.mesh.is_watertight()).count(),
            failures,
            straightened_faces: pm
                .straightened()
                .filter_map(|f| model.topology.faces.get(f.index()))
                .map(|f| f.entity.to_string())
                .collect(),
        });
    }
    parts
}

/// The report of a tessellated model: `levels` finest first, with their chord scales (one
/// level without levels of detail).
pub fn report(model: &nurbs::Model, levels: &[(&Tessellation, f64)], read_warnings: usize) -> Report {
    let mut level_reports: Vec<LevelReport> = levels
        .iter()
        .enumerate()
        .map(|(level, (t, scale))| {
            let parts = part_reports(model, t);
            LevelReport {
                level,
                chord_scale: *scale,
                triangles: 0,
                faces_meshed: parts.iter().map(|p| p.faces_meshed).sum(),
                parts,
            }
        })
        .collect();
    let parts = level_reports.first().map(|l| l.parts.clone()).unwrap_or_default();
    if levels.len() <= 1 {
        level_reports.clear();
    }
    let sum = |f: &dyn Fn(&mesher::MeshTimings) -> f64| levels.iter().map(|(t, _)| f(&t.timings)).sum::<f64>();
    let mut report = Report {
        schema: REPORT_SCHEMA,
        unit: model.units.length.name.clone(),
        faces: parts.iter().map(|p| p.faces).sum(),
        faces_meshed: parts.iter().map(|p| p.faces_meshed).sum(),
        triangles: 0,
        triangles_placed: 0,
        read_warnings,
        edge_failures: {
            let mut all: Vec<String> = levels.iter().flat_map(|(t, _)| t.edge_failures.iter().cloned()).collect();
            all.sort();
            all.dedup();
            all
        },
        parts,
        levels: level_reports,
        timings: PhaseTimes {
            edges_s: sum(&|t| t.edges_s),
            faces_s: sum(&|t| t.faces_s),
            weld_s: sum(&|t| t.weld_s),
            ..PhaseTimes::default()
        },
    };
    report.count_triangles();
    report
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
    progress(Progress::Reading);
    let doc = Document::open(bytes, &options.read)?;
    convert_document(&doc, options, progress)
}

/// [`convert`] of a document already read: every part meshed at every level.
pub fn convert_document(
    doc: &Document,
    options: &Options,
    progress: &(dyn Fn(Progress) + Sync),
) -> Result<Converted, ConvertError> {
    let model = doc.model();
    let unit = model.units.length.si_factor;
    // Levels: (settings, chord scale). Level 0 takes the first LOD chord as the default chord.
    let mut settings = options.settings.clone();
    let mut scales = vec![1.0];
    if let Some(first) = options.lods.first() {
        let chords: Vec<f64> = options.lods.iter().map(|l| l.in_model(unit)).collect();
        if chords.iter().any(|c| !(c.is_finite() && *c > 0.0)) || chords.windows(2).any(|w| w[1] <= w[0]) {
            return Err(SettingsError::Value(format!(
                "levels of detail need positive chords growing from level to level, got {chords:?} (model units)"
            ))
            .into());
        }
        settings.defaults.chord = Some(crate::settings::ChordSetting::Length(*first));
        scales = chords.iter().map(|c| c / chords[0]).collect();
    }
    let mut levels: Vec<Tessellation> = Vec::with_capacity(scales.len());
    for &scale in &scales {
        let resolver = Resolver::new(&settings, unit)?.with_scale(scale);
        let mut level = doc.tessellate_with(None, &resolver, &|p| progress(Progress::Meshing(p)))?;
        if let Some(finer) = levels.last() {
            level.at_most(finer);
        }
        levels.push(level);
    }
    progress(Progress::Writing);
    let t = Instant::now();
    let all: Vec<Vec<&mesher::PartMesh>> = levels.iter().map(|l| l.meshed().map(|m| &m.mesh).collect()).collect();
    // UVs per part as level 0 resolved them (the same settings at every level).
    let uv_of = |p: nurbs::PartId| -> Option<(uv::UvOptions, crate::UvLayout)> {
        let mp = levels.first()?.parts.get(p.index())?.as_ref()?;
        Some((options.uv?, mp.uv_layout.clone())).filter(|_| mp.uv)
    };
    let mut uv_reports: Vec<Vec<Option<crate::UvReport>>> = Vec::new();
    let mut uv_s = 0.0;
    let (scene, level_scenes) = if options.lod_files && all.len() > 1 {
        let mut scenes = Vec::with_capacity(all.len());
        for l in &all {
            let mut built = build_scene_with_uvs(model, std::slice::from_ref(l), options.up, &uv_of);
            uv_reports.append(&mut built.uv);
            uv_s += built.uv_seconds;
            scenes.push(built.scene);
        }
        (scenes[0].clone(), scenes)
    } else {
        let built = build_scene_with_uvs(model, &all, options.up, &uv_of);
        uv_reports = built.uv;
        uv_s = built.uv_seconds;
        (built.scene, Vec::new())
    };
    let with_scales: Vec<(&Tessellation, f64)> = levels.iter().zip(scales.iter().copied()).collect();
    let mut report = report(model, &with_scales, doc.read_report().warnings.len());
    report.timings.uv_s = uv_s;
    // The atlases' figures, per level and part (in the same part order as the meshes).
    for (l, ur) in uv_reports.into_iter().enumerate() {
        if l == 0 {
            for (p, u) in report.parts.iter_mut().zip(&ur) {
                p.uv = u.clone();
            }
        }
        if let Some(level) = report.levels.get_mut(l) {
            for (p, u) in level.parts.iter_mut().zip(ur) {
                p.uv = u;
            }
        }
    }
    // Triangles written: with those the atlases added (`UvReport::triangles_added`).
    let added = |p: &PartReport| p.uv.as_ref().map_or(0, |u| u.triangles_added);
    for p in report.parts.iter_mut().chain(report.levels.iter_mut().flat_map(|l| l.parts.iter_mut())) {
        p.triangles += added(p);
    }
    report.count_triangles();
    let (read_s, prepare_s) = doc.open_seconds();
    report.timings.read_s = read_s;
    report.timings.prepare_s = prepare_s;
    report.timings.scene_s = t.elapsed().as_secs_f64();
    Ok(Converted { scene, level_scenes, report })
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
