//! The `cadto3d info` summary: a versioned, serialisable description of a read file.

use nurbs::{BBox, Model, PartId, ShapeKind};
use serde::Serialize;
use std::collections::BTreeMap;
use step_parser::StepModel;

/// Version tag of the JSON schema written by `cadto3d info --json`.
pub const INFO_SCHEMA: &str = "cadto3d.info/1";

/// Everything `cadto3d info` shows. Totals are counted per placed instance: a part used three
/// times counts its faces three times, as OpenCascade's explorer does.
#[derive(Clone, Debug, Serialize)]
pub struct Summary {
    /// Always [`INFO_SCHEMA`].
    pub schema: &'static str,
    /// File size in bytes.
    pub bytes: usize,
    /// `FILE_SCHEMA` names.
    pub step_schemas: Vec<String>,
    /// `FILE_NAME.originating_system`.
    pub originating_system: String,
    /// `FILE_NAME.preprocessor_version`.
    pub preprocessor: String,
    /// `FILE_DESCRIPTION.description`.
    pub description: Vec<String>,
    /// Model units.
    pub units: UnitsSummary,
    /// Data records.
    pub entities: usize,
    /// Complex instances.
    pub complex_entities: usize,
    /// Records per type.
    pub entity_counts: BTreeMap<String, usize>,
    /// Types not interpreted that may carry shape.
    pub unsupported: BTreeMap<String, usize>,
    /// Types deliberately not interpreted (metadata, PMI).
    pub ignored: BTreeMap<String, usize>,
    /// Faces, per placed instance.
    pub faces: usize,
    /// Shells, per placed instance.
    pub shells: usize,
    /// Solids, per placed instance.
    pub solids: usize,
    /// Placed part instances.
    pub instances: usize,
    /// Triangles of tessellated (AP242) items, per placed instance.
    pub tessellated_triangles: usize,
    /// Faces by surface type, per placed instance.
    pub surface_types: BTreeMap<String, usize>,
    /// Parts, each counted once.
    pub parts: Vec<PartSummary>,
    /// The assembly tree from the roots.
    pub assembly: Vec<NodeSummary>,
    /// Distinct colours.
    pub colours: Vec<ColourSummary>,
    /// Presentation layers.
    pub layers: Vec<LayerSummary>,
    /// Model box over all instances, in model units (from B-rep boundaries).
    pub bbox: Option<BoxSummary>,
    /// Number of warnings.
    pub num_warnings: usize,
    /// The warnings (the first 1000).
    pub warnings: Vec<WarningSummary>,
}

/// Units.
#[derive(Clone, Debug, Serialize)]
pub struct UnitsSummary {
    /// Length unit name.
    pub length: String,
    /// Metres per model unit.
    pub length_in_metres: f64,
    /// Whether the file declared it (else millimetre is assumed).
    pub length_declared: bool,
    /// Plane angle unit the file used.
    pub plane_angle: String,
    /// Radians per angle unit.
    pub plane_angle_in_radians: f64,
}

/// One part.
#[derive(Clone, Debug, Serialize)]
pub struct PartSummary {
    /// Index in `parts`.
    pub index: usize,
    /// Name.
    pub name: String,
    /// `PRODUCT.id`.
    pub product_id: String,
    /// `#n` of the product definition (or representation).
    pub entity: u64,
    /// Times placed.
    pub instances: usize,
    /// Solids in the part.
    pub solids: usize,
    /// Shells in the part.
    pub shells: usize,
    /// Faces in the part.
    pub faces: usize,
    /// Items hidden by a layer or style.
    pub invisible_items: usize,
    /// Box in part coordinates.
    pub bbox: Option<BoxSummary>,
}

/// A node of the assembly tree.
#[derive(Clone, Debug, Serialize)]
pub struct NodeSummary {
    /// Occurrence name, else the part name.
    pub name: String,
    /// Index into `parts`.
    pub part: usize,
    /// Child nodes.
    pub children: Vec<NodeSummary>,
}

/// A colour.
#[derive(Clone, Debug, Serialize)]
pub struct ColourSummary {
    /// sRGB.
    pub rgb: [f64; 3],
    /// 0 = opaque.
    pub transparency: f64,
    /// Name.
    pub name: String,
}

/// A layer.
#[derive(Clone, Debug, Serialize)]
pub struct LayerSummary {
    /// Name.
    pub name: String,
    /// Items assigned.
    pub items: usize,
    /// Made invisible.
    pub invisible: bool,
}

/// A box.
#[derive(Clone, Debug, Serialize)]
pub struct BoxSummary {
    /// Minimum corner.
    pub min: [f64; 3],
    /// Maximum corner.
    pub max: [f64; 3],
}

/// A warning.
#[derive(Clone, Debug, Serialize)]
pub struct WarningSummary {
    /// `#n`.
    pub entity: u64,
    /// Line.
    pub line: u32,
    /// Entity type.
    #[serde(rename = "type")]
    pub entity_type: String,
    /// Message.
    pub message: String,
}

fn bbox(b: &BBox) -> Option<BoxSummary> {
    (!b.is_empty()).then(|| BoxSummary { min: b.min.to_array(), max: b.max.to_array() })
}

/// Maximum warnings listed (all are counted).
const MAX_WARNINGS: usize = 1000;

/// Builds the summary of a read file.
pub fn summarize(read: &StepModel) -> Summary {
    let m = &read.model;
    let r = &read.report;
    let counts = m.instance_counts();
    let stats: Vec<_> = (0..m.parts.len()).map(|i| m.part_stats(PartId::from_index(i))).collect();
    let count: Vec<usize> = counts.iter().map(|&c| usize::try_from(c).unwrap_or(usize::MAX)).collect();
    let total = |f: &dyn Fn(&nurbs::PartStats) -> usize| {
        stats.iter().zip(&count).fold(0usize, |acc, (s, &n)| acc.saturating_add(f(s).saturating_mul(n)))
    };
    let (faces, shells, solids) = (total(&|s| s.faces), total(&|s| s.shells), total(&|s| s.solids));
    let tris = total(&|s| s.tessellated_triangles);
    let num_instances = count.iter().fold(0usize, |a, &n| a.saturating_add(n));
    let model_box = m.model_bbox();
    let mut surface_types = BTreeMap::new();
    for (pi, &n) in count.iter().enumerate() {
        if n == 0 {
            continue;
        }
        for f in m.part_faces(PartId::from_index(pi)) {
            let face = &m.topology.faces[f.index()];
            let t = match face.surface {
                Some(s) => m.geometry.surfaces[s.index()].type_name(),
                None if face.bounds.iter().any(|b| matches!(b.lp, nurbs::Loop::Poly(_))) => "POLYGON (faceted)",
                None => "NONE (unreadable surface)",
            };
            let e: &mut usize = surface_types.entry(t.to_string()).or_default();
            *e = e.saturating_add(n);
        }
        for item in &m.parts[pi].items {
            if let ShapeKind::Mesh(me) = item.kind {
                *surface_types.entry("TESSELLATED".to_string()).or_default() +=
                    n * m.topology.meshes[me.index()].num_faces as usize;
            }
        }
    }
    let parts = m
        .parts
        .iter()
        .enumerate()
        .map(|(i, p)| PartSummary {
            index: i,
            name: p.name.clone(),
            product_id: p.product_id.clone(),
            entity: p.entity.0,
            instances: count[i],
            solids: stats[i].solids,
            shells: stats[i].shells,
            faces: stats[i].faces,
            invisible_items: p.items.iter().filter(|it| it.invisible).count(),
            bbox: bbox(&stats[i].bbox),
        })
        .collect();
    Summary {
        schema: INFO_SCHEMA,
        bytes: r.bytes,
        step_schemas: m.header.schemas.clone(),
        originating_system: m.header.originating_system.clone(),
        preprocessor: m.header.preprocessor_version.clone(),
        description: m.header.description.clone(),
        units: UnitsSummary {
            length: m.units.length.name.clone(),
            length_in_metres: m.units.length.si_factor,
            length_declared: m.units.length_declared,
            plane_angle: m.units.plane_angle.name.clone(),
            plane_angle_in_radians: m.units.plane_angle.si_factor,
        },
        entities: r.num_entities,
        complex_entities: r.num_complex,
        entity_counts: r.entity_counts.clone(),
        unsupported: r.unsupported.clone(),
        ignored: r.ignored.clone(),
        faces,
        shells,
        solids,
        instances: num_instances,
        tessellated_triangles: tris,
        surface_types,
        parts,
        assembly: {
            let mut children = vec![Vec::new(); m.parts.len()];
            for o in &m.occurrences {
                children[o.parent.index()].push(o);
            }
            let mut budget = MAX_TREE_NODES;
            m.roots.iter().map(|&p| tree(m, &children, p, None, 0, &mut budget)).collect()
        },
        colours: m
            .colours
            .iter()
            .map(|c| ColourSummary { rgb: c.rgb, transparency: c.transparency, name: c.name.clone() })
            .collect(),
        layers: m
            .layers
            .iter()
            .map(|l| LayerSummary { name: l.name.clone(), items: l.num_items, invisible: l.invisible })
            .collect(),
        bbox: bbox(&model_box),
        num_warnings: r.warnings.len(),
        warnings: r
            .warnings
            .iter()
            .take(MAX_WARNINGS)
            .map(|w| WarningSummary {
                entity: w.entity.0,
                line: w.line,
                entity_type: w.entity_type.clone(),
                message: w.message.clone(),
            })
            .collect(),
    }
}

/// Most nodes the summary's assembly tree lists.
const MAX_TREE_NODES: usize = 100_000;

fn tree(
    m: &Model,
    children: &[Vec<&nurbs::Occurrence>],
    part: PartId,
    name: Option<&str>,
    depth: usize,
    budget: &mut usize,
) -> NodeSummary {
    *budget = budget.saturating_sub(1);
    let mut kids = Vec::new();
    if depth <= 64 {
        for o in &children[part.index()] {
            if *budget == 0 {
                break;
            }
            kids.push(tree(m, children, o.child, Some(&o.name), depth + 1, budget));
        }
    }
    let pname = &m.parts[part.index()].name;
    let name = name.filter(|n| !n.is_empty()).unwrap_or(pname).to_string();
    NodeSummary { name, part: part.index(), children: kids }
}
