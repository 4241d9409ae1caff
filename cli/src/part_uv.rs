//! The UV atlas of one part mesh: every visible item's triangles, placed as they are written,
//! unwrapped together into one [0,1]² atlas (`crates/uv`), one chart group per B-rep face and
//! item (per STEP face for a tessellated item, none for a surface set's triangles, which are
//! split at creases), with the face's own (u,v) as the fallback candidate.

use mesher::PartMesh;
use nurbs::Model;
use serde::Serialize;
use std::collections::BTreeMap;

/// How a part's atlas came out (`--report`).
#[derive(Clone, Debug, Default, Serialize, PartialEq)]
pub struct UvReport {
    /// Charts in the atlas.
    pub charts: usize,
    /// Charts per winning method (disk, hole_fill, cut, rectangle, native, ...).
    pub methods: BTreeMap<String, usize>,
    /// Area-weighted mean quasi-conformal error over the charts (1 = conformal).
    pub qc_mean: f64,
    /// Area-weighted mean area distortion over the charts (1 = none).
    pub area_distortion: f64,
    /// Fraction of the unit square the charts cover.
    pub utilisation: f64,
    /// The narrowest gutter between two charts, in texels at the atlas resolution, measured on
    /// the (u,v) as written (f32); searched up to twice the padding asked for (that value means
    /// no two charts are closer; infinite with one chart).
    pub min_gap_texels: f64,
    /// Why the part has no UVs, when unwrapping failed (the mesh is written without them).
    pub error: Option<String>,
    /// Wall seconds of this part's atlas, unwrapping and measuring it. Exact single-threaded;
    /// on several threads, one waiting on this part's charts may run other parts' meanwhile,
    /// and that time counts here too.
    pub seconds: f64,
}

/// Per written item, per triangle, the (u,v) of its corners as written (f32).
pub(crate) type ItemUvs = Vec<Vec<[[f32; 2]; 3]>>;

/// Is a placement mirroring (negative determinant)?
pub(crate) fn is_mirroring(t: &nurbs::Transform) -> bool {
    let m = &t.m;
    let det = m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
        + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
    det < 0.0
}

/// The items of a part mesh that are written: visible and not empty.
pub(crate) fn written_items<'a>(model: &'a Model, pm: &'a PartMesh) -> impl Iterator<Item = &'a mesher::ItemMesh> + 'a {
    let part = &model.parts[pm.part.index()];
    pm.items.iter().filter(move |i| !part.items[i.item].invisible && !i.mesh.triangles.is_empty())
}

/// What a UV group stands for within an item.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum GroupKey {
    /// A B-rep face.
    Face(nurbs::FaceId),
    /// The faces one merge rule joins.
    Merge(usize),
    /// A tessellated item's STEP face (its index within the item).
    TessellatedFace(u32),
}

/// Unwraps a part mesh. Returns, per written item (in [`written_items`] order), the (u,v) of
/// each triangle corner in the item's own corner order, and the report.
pub(crate) fn unwrap_part(
    model: &Model,
    pm: &PartMesh,
    options: &uv::UvOptions,
    layout: &crate::UvLayout,
) -> (Option<ItemUvs>, UvReport) {
    let part = &model.parts[pm.part.index()];
    let mut positions: Vec<[f64; 3]> = Vec::new();
    let mut triangles: Vec<[u32; 3]> = Vec::new();
    let mut groups: Vec<u32> = Vec::new();
    let mut native: Vec<[[f64; 2]; 3]> = Vec::new();
    let mut spans: Vec<(usize, bool)> = Vec::new();
    let mut group_of: BTreeMap<(usize, GroupKey), u32> = BTreeMap::new();
    for item in written_items(model, pm) {
        let t = &part.items[item.item].transform;
        let mirrored = is_mirroring(t);
        let tessellated = match part.items[item.item].kind {
            nurbs::ShapeKind::Mesh(m) => Some(&model.topology.meshes[m.index()]),
            _ => None,
        };
        let base = positions.len() as u32;
        positions.extend(item.mesh.positions.iter().map(|p| t.apply_point(*p).to_array()));
        spans.push((triangles.len(), mirrored));
        for (ti, tri) in item.mesh.triangles.iter().enumerate() {
            let mut tri = tri.map(|v| v + base);
            let mut uv = item.mesh.corner_uvs.get(ti).copied().unwrap_or([[0.0; 2]; 3]);
            // As written: a mirroring placement has its triangles turned back.
            if mirrored {
                tri.swap(1, 2);
                uv.swap(1, 2);
            }
            // One group per (item, B-rep face), or per item for the faces a merge rule joins;
            // a tessellated item's triangles are grouped by their STEP face, and those of a
            // surface set are split at creases.
            let key = match (item.mesh.face_of_triangle.get(ti), tessellated.and_then(|m| m.face_of_triangle.get(ti))) {
                (Some(&face), _) => match layout.merge_group(model.topology.faces[face.index()].entity.0) {
                    Some(g) => Some(GroupKey::Merge(g)),
                    None => Some(GroupKey::Face(face)),
                },
                (None, Some(&f)) if f != nurbs::TriangleMesh::NO_FACE => Some(GroupKey::TessellatedFace(f)),
                _ => None,
            };
            match key {
                Some(key) => {
                    let next = group_of.len() as u32;
                    groups.push(*group_of.entry((item.item, key)).or_insert(next));
                }
                None => groups.push(uv::UNGROUPED),
            }
            triangles.push(tri);
            native.push(uv);
        }
    }
    let t = std::time::Instant::now();
    let input = uv::UvInput::new(&positions, &triangles).with_groups(&groups).with_native_uv(&native);
    let atlas = match uv::unwrap(&input, options) {
        Ok(a) => a,
        Err(e) => {
            let seconds = t.elapsed().as_secs_f64();
            return (None, UvReport { error: Some(e.to_string()), seconds, ..UvReport::default() });
        }
    };
    let mut report = UvReport { charts: atlas.charts.len(), ..UvReport::default() };
    let area: f64 = atlas.charts.iter().map(|c| c.area_3d).sum();
    for c in &atlas.charts {
        *report.methods.entry(format!("{:?}", c.candidate).to_lowercase()).or_default() += 1;
        let w = if area > 0.0 { c.area_3d / area } else { 0.0 };
        report.qc_mean += w * c.qc_mean;
        report.area_distortion += w * c.area_distortion;
        report.utilisation += c.area_uv;
    }
    let written: Vec<[[f64; 2]; 3]> =
        atlas.corner_uvs.iter().map(|c| c.map(|p| p.map(|x| f64::from(x as f32)))).collect();
    report.min_gap_texels = uv::metrics::min_gap_texels(
        &written,
        &atlas.chart_of_triangle,
        options.resolution,
        2.0 * options.padding.max(1.0),
    );
    report.seconds = t.elapsed().as_secs_f64();
    let mut per_item = Vec::with_capacity(spans.len());
    for (k, &(start, mirrored)) in spans.iter().enumerate() {
        let end = spans.get(k + 1).map_or(triangles.len(), |s| s.0);
        per_item.push(
            atlas.corner_uvs[start..end]
                .iter()
                .map(|c| {
                    let mut c = c.map(|[u, v]| [u as f32, v as f32]);
                    if mirrored {
                        c.swap(1, 2);
                    }
                    c
                })
                .collect(),
        );
    }
    (Some(per_item), report)
}
