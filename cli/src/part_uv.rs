//! The UV atlas of one part mesh: every visible item's triangles, placed as they are written,
//! unwrapped together into one [0,1]² atlas (`crates/uv`), one chart group per B-rep face and
//! item (per STEP face for a tessellated item, none for a surface set's triangles, which are
//! split at creases), with the face's own (u,v) as the fallback candidate. Where the atlas asks
//! for points on its long charts' triangles ([`uv::Atlas::splits`]), the part's mesh is split at
//! them and unwrapped again, and the refined mesh is the one written when it packs tighter.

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
    /// Triangles added by splitting a long chart's triangles where its pieces are cut apart
    /// (a rod's cylinder meshed in needles from end to end), so that the pieces pack apart; the
    /// part's triangle count includes them. The points lie on the triangles: the surface and
    /// its deviation are unchanged.
    pub triangles_added: usize,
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
    written_indices(model, pm).map(move |i| &pm.items[i])
}

/// The indices in `pm.items` of [`written_items`].
fn written_indices<'a>(model: &'a Model, pm: &'a PartMesh) -> impl Iterator<Item = usize> + 'a {
    let part = &model.parts[pm.part.index()];
    (0..pm.items.len())
        .filter(move |&i| !part.items[pm.items[i].item].invisible && !pm.items[i].mesh.triangles.is_empty())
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

/// A part mesh's written items as one mesh for the UV stage: positions placed, triangles as
/// written, one group per face (see [`GroupKey`]), the faces' own (u,v), and per item where its
/// triangles and vertices start and whether its placement mirrors.
struct PartInput {
    positions: Vec<[f64; 3]>,
    triangles: Vec<[u32; 3]>,
    groups: Vec<u32>,
    native: Vec<[[f64; 2]; 3]>,
    spans: Vec<Span>,
}

/// Where one written item sits in a [`PartInput`].
struct Span {
    first_triangle: usize,
    first_vertex: u32,
    mirrored: bool,
}

impl PartInput {
    /// `origin`, for a part mesh refined from another ([`refined_part`]), gives per written
    /// item the triangle of the original item each triangle comes from: a tessellated item's
    /// STEP faces are those of the original triangles.
    fn new(model: &Model, pm: &PartMesh, layout: &crate::UvLayout, origin: Option<&[Vec<u32>]>) -> PartInput {
        let part = &model.parts[pm.part.index()];
        let mut input = PartInput {
            positions: Vec::new(),
            triangles: Vec::new(),
            groups: Vec::new(),
            native: Vec::new(),
            spans: Vec::new(),
        };
        let mut group_of: BTreeMap<(usize, GroupKey), u32> = BTreeMap::new();
        for (w, item) in written_items(model, pm).enumerate() {
            let t = &part.items[item.item].transform;
            let mirrored = is_mirroring(t);
            let tessellated = match part.items[item.item].kind {
                nurbs::ShapeKind::Mesh(m) => Some(&model.topology.meshes[m.index()]),
                _ => None,
            };
            let base = input.positions.len() as u32;
            input.positions.extend(item.mesh.positions.iter().map(|p| t.apply_point(*p).to_array()));
            input.spans.push(Span { first_triangle: input.triangles.len(), first_vertex: base, mirrored });
            for (ti, tri) in item.mesh.triangles.iter().enumerate() {
                let mut tri = tri.map(|v| v + base);
                let mut uv = item.mesh.corner_uvs.get(ti).copied().unwrap_or([[0.0; 2]; 3]);
                // As written: a mirroring placement has its triangles turned back.
                if mirrored {
                    tri.swap(1, 2);
                    uv.swap(1, 2);
                }
                // One group per (item, B-rep face), or per item for the faces a merge rule
                // joins; a tessellated item's triangles are grouped by their STEP face, and
                // those of a surface set are split at creases.
                let source = origin.and_then(|o| o.get(w)).and_then(|o| o.get(ti)).map_or(ti, |&t| t as usize);
                let key = match (
                    item.mesh.face_of_triangle.get(ti),
                    tessellated.and_then(|m| m.face_of_triangle.get(source)),
                ) {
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
                        input.groups.push(*group_of.entry((item.item, key)).or_insert(next));
                    }
                    None => input.groups.push(uv::UNGROUPED),
                }
                input.triangles.push(tri);
                input.native.push(uv);
            }
        }
        input
    }

    fn view(&self) -> uv::UvInput<'_> {
        uv::UvInput::new(&self.positions, &self.triangles).with_groups(&self.groups).with_native_uv(&self.native)
    }

    /// The triangles of written item `w`.
    fn triangle_range(&self, w: usize) -> std::ops::Range<usize> {
        let end = self.spans.get(w + 1).map_or(self.triangles.len(), |s| s.first_triangle);
        self.spans[w].first_triangle..end
    }
}

/// A refined atlas is kept when it uses this much more of the square than the first: the
/// points add triangles.
const REFINE_GAIN: f64 = 1.1;

/// The part mesh with its written items' triangles split as `refined` says (`input` is what it
/// was refined from; see [`mesher::ShellMesh::with_side_points`]), and per written item the
/// item triangle each new triangle comes from. `None` when the pieces do not fit their items,
/// or when a closed item that was watertight would not be.
fn refined_part(
    model: &Model,
    pm: &PartMesh,
    input: &PartInput,
    refined: &uv::Refined,
) -> Option<(PartMesh, Vec<Vec<u32>>)> {
    let mut out = pm.clone();
    let n_input = input.positions.len() as u32;
    let mut origin = Vec::with_capacity(input.spans.len());
    let mut cursor = 0;
    for (w, idx) in written_indices(model, pm).enumerate() {
        let (span, range) = (&input.spans[w], input.triangle_range(w));
        let old = &pm.items[idx].mesh;
        let n = old.positions.len() as u32;
        // The item's pieces over its own vertices and its own points (numbered from `n` in the
        // order of first use), with the item's winding.
        let (mut points, mut local_of) = (Vec::new(), BTreeMap::new());
        let (mut triangles, mut parent) = (Vec::new(), Vec::new());
        while cursor < refined.triangles.len() && range.contains(&(refined.parent[cursor] as usize)) {
            let mut tri = [0u32; 3];
            for (k, &v) in refined.triangles[cursor].iter().enumerate() {
                tri[k] = match v.checked_sub(n_input) {
                    None => v.checked_sub(span.first_vertex)?,
                    Some(j) => *local_of.entry(j).or_insert_with(|| {
                        let p = refined.points[j as usize];
                        points.push((p.a, p.b, p.t));
                        n + points.len() as u32 - 1
                    }),
                };
            }
            if span.mirrored {
                tri.swap(1, 2);
            }
            triangles.push(tri);
            parent.push(refined.parent[cursor] - range.start as u32);
            cursor += 1;
        }
        let points: Vec<mesher::SidePoint> = points
            .into_iter()
            .map(|(a, b, t)| {
                let (a, b) = (a.checked_sub(span.first_vertex)?, b.checked_sub(span.first_vertex)?);
                Some(mesher::SidePoint { a, b, t })
            })
            .collect::<Option<_>>()?;
        let mesh = old.with_side_points(&points, &triangles, &parent)?;
        if pm.items[idx].closed && old.is_watertight() && !mesh.is_watertight() {
            return None;
        }
        out.items[idx].mesh = mesh;
        origin.push(parent);
    }
    Some((out, origin))
}

/// Unwraps a part mesh. Returns, per written item (in [`written_items`] order), the (u,v) of
/// each triangle corner in the item's own corner order, the report, and the part mesh refined
/// for the atlas when its long charts' triangles were split (see [`uv::refine`]): that mesh is
/// the one to write, and the (u,v) are its triangles'. `refine: false` keeps the mesh as it is.
pub(crate) fn unwrap_part(
    model: &Model,
    pm: &PartMesh,
    options: &uv::UvOptions,
    layout: &crate::UvLayout,
    refine: bool,
) -> (Option<ItemUvs>, UvReport, Option<PartMesh>) {
    let t = std::time::Instant::now();
    let first = PartInput::new(model, pm, layout, None);
    let atlas = match uv::unwrap(&first.view(), options) {
        Ok(a) => a,
        Err(e) => {
            let seconds = t.elapsed().as_secs_f64();
            return (None, UvReport { error: Some(e.to_string()), seconds, ..UvReport::default() }, None);
        }
    };
    let used = |a: &uv::Atlas| a.charts.iter().map(|c| c.area_uv).sum::<f64>();
    // Long charts whose triangles run across the cuts between their pieces (a rod's needles):
    // the part's triangles are split where the cuts cross them and unwrapped again, kept when
    // that packs much tighter.
    let again = |(mesh, origin): (PartMesh, Vec<Vec<u32>>)| {
        let second = PartInput::new(model, &mesh, layout, Some(&origin));
        uv::unwrap(&second.view(), options)
            .ok()
            .filter(|a| used(a) > REFINE_GAIN * used(&atlas))
            .map(|a| (a, second, mesh))
    };
    let retried = if refine && !atlas.splits.is_empty() {
        refined_part(model, pm, &first, &uv::refine(&first.view(), &atlas.splits)).and_then(again)
    } else {
        None
    };
    let (atlas, input, refined) = match retried {
        Some((a, input, mesh)) => (a, input, Some(mesh)),
        None => (atlas, first, None),
    };
    let mut report = UvReport {
        charts: atlas.charts.len(),
        triangles_added: refined.as_ref().map_or(0, |m| m.triangle_count().saturating_sub(pm.triangle_count())),
        ..UvReport::default()
    };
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
    let mut per_item = Vec::with_capacity(input.spans.len());
    for (w, span) in input.spans.iter().enumerate() {
        per_item.push(
            atlas.corner_uvs[input.triangle_range(w)]
                .iter()
                .map(|c| {
                    let mut c = c.map(|[u, v]| [u as f32, v as f32]);
                    if span.mirrored {
                        c.swap(1, 2);
                    }
                    c
                })
                .collect(),
        );
    }
    (Some(per_item), report, refined)
}
