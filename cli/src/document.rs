//! A read STEP file kept in memory, to be tessellated any number of times: the whole model, one
//! part or a set of parts, each with its own settings, at one or more levels of detail, without
//! reading the file again. What does not depend on the tolerances (the parsed geometry, the
//! parts' shells and faces, each face's surface preparation) is done once, when the document is
//! opened.

use crate::settings::{Resolver, Settings, SettingsError};
use crate::ConvertError;
use mesher::{MeshProgress, MeshTimings, PartMesh, Prepared};
use nurbs::{Model, PartId};
use std::time::Instant;

/// The assembly paths of every part: per part index, one path per placed instance, made of the
/// instance names (instance-else-product, as the scene's nodes are named) from the root down,
/// like `/top/sub/bolt`.
pub fn assembly_paths(model: &Model) -> Vec<Vec<String>> {
    let mut out: Vec<Vec<String>> = vec![Vec::new(); model.parts.len()];
    let instances = model.instances();
    let mut path_of: Vec<String> = Vec::with_capacity(instances.len());
    for inst in &instances {
        // A `/` inside a name would read as a level: it is written `_` in paths.
        let name = crate::scene_build::instance_name(model, inst).replace('/', "_");
        let parent = inst.parent.map_or("", |p| path_of[p as usize].as_str());
        let path = format!("{parent}/{name}");
        if let Some(paths) = out.get_mut(inst.part.index()) {
            paths.push(path.clone());
        }
        path_of.push(path);
    }
    out
}

/// One part's current mesh, with the rules that decided its options.
#[derive(Clone, Debug, PartialEq)]
pub struct MeshedPart {
    /// The meshes and the options they were made with.
    pub mesh: PartMesh,
    /// The patterns of the rules that matched, least specific first.
    pub rules: Vec<String>,
    /// Whether it gets a UV atlas.
    pub uv: bool,
    /// Its forced UV chart merges and splits.
    pub uv_layout: crate::UvLayout,
    /// Seconds its edges, faces and welding took, summed over threads (a measurement; see
    /// [`mesher::ModelMesh::part_seconds`]).
    pub seconds: f64,
}

/// The meshes of a document's parts at one level of detail. Parts keep their mesh until they are
/// meshed again.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Tessellation {
    /// Per part index, its mesh (`None`: not meshed yet).
    pub parts: Vec<Option<MeshedPart>>,
    /// Edges that could not be discretised, from every run that made the current meshes.
    pub edge_failures: Vec<String>,
    /// Time per phase of the last run.
    pub timings: MeshTimings,
}

impl Tessellation {
    /// Takes the parts `newer` meshed; the others keep their meshes.
    pub fn update(&mut self, newer: Tessellation) {
        if self.parts.len() < newer.parts.len() {
            self.parts.resize(newer.parts.len(), None);
        }
        let all = newer.parts.iter().all(Option::is_some);
        for (i, p) in newer.parts.into_iter().enumerate() {
            if p.is_some() {
                self.parts[i] = p;
            }
        }
        if all {
            self.edge_failures = newer.edge_failures;
        } else {
            for e in newer.edge_failures {
                if !self.edge_failures.contains(&e) {
                    self.edge_failures.push(e);
                }
            }
        }
        self.timings = newer.timings;
    }

    /// For a coarser level of detail: a part whose mesh has at least as many triangles as in
    /// `finer`, or more failed faces, takes `finer`'s mesh instead. That mesh meets the coarser
    /// bounds too (they are looser), so triangle counts never grow from one level to the next
    /// and a level never loses faces its finer level has. Returns how many parts were taken.
    pub fn at_most(&mut self, finer: &Tessellation) -> usize {
        let mut taken = 0;
        for (mine, theirs) in self.parts.iter_mut().zip(&finer.parts) {
            if let (Some(m), Some(f)) = (mine.as_mut(), theirs) {
                let more_failures = m.mesh.failures().count() > f.mesh.failures().count();
                if (m.mesh.triangle_count() >= f.mesh.triangle_count() || more_failures) && m.mesh != f.mesh {
                    *m = f.clone();
                    taken += 1;
                }
            }
        }
        taken
    }

    /// The meshed parts, in part order.
    pub fn meshed(&self) -> impl Iterator<Item = &MeshedPart> {
        self.parts.iter().flatten()
    }

    /// Triangles over all meshed parts, once per part.
    pub fn triangle_count(&self) -> usize {
        self.meshed().map(|p| p.mesh.triangle_count()).sum()
    }
}

/// A read STEP file, prepared for tessellation.
///
/// ```
/// # fn main() -> Result<(), Box<dyn std::error::Error>> {
/// use cadto3d::{Document, Rule, Settings};
/// let step = std::fs::read(concat!(env!("CARGO_MANIFEST_DIR"), "/../examples/bracket.step"))?;
/// let doc = Document::open(&step, &cadto3d::ReadOptions::default())?;
/// let coarse = Settings { rules: vec![Rule::parse("*=chord:0.5mm")?], ..Settings::default() };
/// let mut t = doc.tessellate(None, &coarse, &|_| {})?;
/// let before = t.triangle_count();
/// // Re-tessellate every part whose name matches, finer, without reading the file again.
/// let fine = Settings { rules: vec![Rule::parse("*=chord:0.01mm")?], ..Settings::default() };
/// let parts = doc.select("*")?;
/// t.update(doc.tessellate(Some(&parts), &fine, &|_| {})?);
/// assert!(t.triangle_count() > before);
/// # Ok(())
/// # }
/// ```
pub struct Document {
    step: step_parser::StepModel,
    prepared: Prepared,
    paths: Vec<Vec<String>>,
    read_s: f64,
    prepare_s: f64,
}

impl Document {
    /// Reads STEP bytes and prepares every part.
    pub fn open(bytes: &[u8], options: &step_parser::ReadOptions) -> Result<Document, ConvertError> {
        let t = Instant::now();
        let step = step_parser::read_with(bytes, options)?;
        let read_s = t.elapsed().as_secs_f64();
        Ok(Document::from_read(step, read_s))
    }

    /// Prepares an already read model; `read_s` is how long reading took (for the report).
    pub fn from_read(step: step_parser::StepModel, read_s: f64) -> Document {
        let t = Instant::now();
        let prepared = Prepared::new(&step.model);
        let prepare_s = t.elapsed().as_secs_f64();
        let paths = assembly_paths(&step.model);
        Document { step, prepared, paths, read_s, prepare_s }
    }

    /// The model.
    pub fn model(&self) -> &Model {
        &self.step.model
    }

    /// What reading reported.
    pub fn read_report(&self) -> &step_parser::ReadReport {
        &self.step.report
    }

    /// Seconds spent reading and preparing.
    pub fn open_seconds(&self) -> (f64, f64) {
        (self.read_s, self.prepare_s)
    }

    /// Per part index, its assembly paths (see [`assembly_paths`]).
    pub fn paths(&self) -> &[Vec<String>] {
        &self.paths
    }

    /// The parts a pattern matches (the pattern syntax of [`Settings`]).
    pub fn select(&self, pattern: &str) -> Result<Vec<PartId>, SettingsError> {
        let settings = Settings {
            rules: vec![crate::Rule { pattern: pattern.to_string(), settings: Default::default() }],
            ..Settings::default()
        };
        let r = Resolver::new(&settings, self.model().units.length.si_factor)?;
        Ok((0..self.model().parts.len())
            .filter(|&i| !r.resolve(&self.model().parts[i].name, &self.paths[i]).rules.is_empty())
            .map(PartId::from_index)
            .collect())
    }

    /// Meshes the given parts (`None`: all) with their resolved settings. The result holds only
    /// those parts; [`Tessellation::update`] merges it into an earlier one.
    pub fn tessellate(
        &self,
        parts: Option<&[PartId]>,
        settings: &Settings,
        progress: &(dyn Fn(MeshProgress) + Sync),
    ) -> Result<Tessellation, ConvertError> {
        let resolver = Resolver::new(settings, self.model().units.length.si_factor)?;
        self.tessellate_with(parts, &resolver, progress)
    }

    /// [`Document::tessellate`] with a resolver (one scaled for a level of detail, say).
    pub fn tessellate_with(
        &self,
        parts: Option<&[PartId]>,
        resolver: &Resolver<'_>,
        progress: &(dyn Fn(MeshProgress) + Sync),
    ) -> Result<Tessellation, ConvertError> {
        let model = self.model();
        let all: Vec<PartId>;
        let parts = match parts {
            Some(p) => p,
            None => {
                all = (0..model.parts.len()).map(PartId::from_index).collect();
                &all
            }
        };
        if let Some(bad) = parts.iter().find(|p| p.index() >= model.parts.len()) {
            return Err(ConvertError::Mesh(mesher::MeshError::BadOptions(format!(
                "part {} does not exist (the model has {})",
                bad.index(),
                model.parts.len()
            ))));
        }
        let resolved: Vec<crate::settings::Resolved> =
            (0..model.parts.len()).map(|i| resolver.resolve(&model.parts[i].name, &self.paths[i])).collect();
        let mesh = mesher::mesh_prepared(model, &self.prepared, parts, &|p| resolved[p.index()].mesh, progress)?;
        let mut out = Tessellation { parts: vec![None; model.parts.len()], ..Tessellation::default() };
        out.edge_failures = mesh.edge_failures.iter().map(|e| e.to_string()).collect();
        out.timings = mesh.timings;
        for (pm, secs) in mesh.parts.into_iter().zip(mesh.part_seconds) {
            let i = pm.part.index();
            let r = &resolved[i];
            out.parts[i] = Some(MeshedPart {
                rules: r.rules.clone(),
                uv: r.uv,
                uv_layout: r.uv_layout.clone(),
                mesh: pm,
                seconds: secs,
            });
        }
        Ok(out)
    }
}
