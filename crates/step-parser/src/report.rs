//! What the reader saw: entity counts, what it did not interpret, and its warnings.

use crate::arena::Arena;
use crate::error::Warning;
use crate::map::entity_type_label;
use nurbs::EntityId;
use std::collections::{BTreeMap, HashMap};

/// Entity types the mapping stage reads (geometry, topology, structure and presentation).
/// Entity types the mapping stage reads besides the curve and surface kinds, which
/// [`crate::map::geometry`] lists (topology, structure, units and presentation).
const READ_TYPES: &[&str] = &[
    "CARTESIAN_POINT",
    "DIRECTION",
    "VECTOR",
    "AXIS1_PLACEMENT",
    "AXIS2_PLACEMENT_2D",
    "AXIS2_PLACEMENT_3D",
    "COMPOSITE_CURVE_SEGMENT",
    "DEFINITIONAL_REPRESENTATION",
    "VERTEX_POINT",
    "EDGE_CURVE",
    "ORIENTED_EDGE",
    "EDGE_LOOP",
    "VERTEX_LOOP",
    "POLY_LOOP",
    "FACE_BOUND",
    "FACE_OUTER_BOUND",
    "ADVANCED_FACE",
    "FACE_SURFACE",
    "FACE",
    "ORIENTED_FACE",
    "CLOSED_SHELL",
    "OPEN_SHELL",
    "ORIENTED_CLOSED_SHELL",
    "ORIENTED_OPEN_SHELL",
    "CONNECTED_FACE_SET",
    "MANIFOLD_SOLID_BREP",
    "BREP_WITH_VOIDS",
    "FACETED_BREP",
    "SHELL_BASED_SURFACE_MODEL",
    "FACE_BASED_SURFACE_MODEL",
    "COORDINATES_LIST",
    "TRIANGULATED_FACE",
    "COMPLEX_TRIANGULATED_FACE",
    "TRIANGULATED_SURFACE_SET",
    "COMPLEX_TRIANGULATED_SURFACE_SET",
    "TESSELLATED_SHELL",
    "TESSELLATED_SOLID",
    "PRODUCT",
    "PRODUCT_DEFINITION",
    "PRODUCT_DEFINITION_FORMATION",
    "PRODUCT_DEFINITION_FORMATION_WITH_SPECIFIED_SOURCE",
    "PRODUCT_DEFINITION_WITH_ASSOCIATED_DOCUMENTS",
    "PRODUCT_DEFINITION_SHAPE",
    "SHAPE_DEFINITION_REPRESENTATION",
    "SHAPE_REPRESENTATION",
    "ADVANCED_BREP_SHAPE_REPRESENTATION",
    "MANIFOLD_SURFACE_SHAPE_REPRESENTATION",
    "FACETED_BREP_SHAPE_REPRESENTATION",
    "GEOMETRICALLY_BOUNDED_SURFACE_SHAPE_REPRESENTATION",
    "GEOMETRICALLY_BOUNDED_WIREFRAME_SHAPE_REPRESENTATION",
    "TESSELLATED_SHAPE_REPRESENTATION",
    "SHAPE_REPRESENTATION_RELATIONSHIP",
    "NEXT_ASSEMBLY_USAGE_OCCURRENCE",
    "CONTEXT_DEPENDENT_SHAPE_REPRESENTATION",
    "ITEM_DEFINED_TRANSFORMATION",
    "MAPPED_ITEM",
    "REPRESENTATION_MAP",
    "CARTESIAN_TRANSFORMATION_OPERATOR_3D",
    "LENGTH_MEASURE_WITH_UNIT",
    "PLANE_ANGLE_MEASURE_WITH_UNIT",
    "STYLED_ITEM",
    "OVER_RIDING_STYLED_ITEM",
    "PRESENTATION_STYLE_ASSIGNMENT",
    "SURFACE_STYLE_USAGE",
    "SURFACE_SIDE_STYLE",
    "SURFACE_STYLE_FILL_AREA",
    "FILL_AREA_STYLE",
    "FILL_AREA_STYLE_COLOUR",
    "COLOUR_RGB",
    "DRAUGHTING_PRE_DEFINED_COLOUR",
    "SURFACE_STYLE_RENDERING",
    "SURFACE_STYLE_RENDERING_WITH_PROPERTIES",
    "SURFACE_STYLE_TRANSPARENT",
    "PRESENTATION_LAYER_ASSIGNMENT",
    "INVISIBILITY",
    "MECHANICAL_DESIGN_GEOMETRIC_PRESENTATION_REPRESENTATION",
    "PRESENTATION_STYLE_BY_CONTEXT",
];

/// Types that carry no shape: product metadata, PMI, approvals, drawings. Counted, not read.
const IGNORED_PREFIXES: &[&str] = &[
    "APPLICATION_",
    "APPLIED_",
    "APPROVAL",
    "CALENDAR_DATE",
    "CC_DESIGN_",
    "COORDINATED_UNIVERSAL_TIME",
    "DATE",
    "DESIGN_CONTEXT",
    "DOCUMENT",
    "LOCAL_TIME",
    "MECHANICAL_CONTEXT",
    "ORGANIZATION",
    "PERSON",
    "PRODUCT_CATEGORY",
    "PRODUCT_CONTEXT",
    "PRODUCT_DEFINITION_CONTEXT",
    "PRODUCT_RELATED_PRODUCT_CATEGORY",
    "PRODUCT_TYPE",
    "SECURITY_CLASSIFICATION",
    "ID_ATTRIBUTE",
    "NAME_ATTRIBUTE",
    "OBJECT_ROLE",
    "ROLE_ASSOCIATION",
    "PROPERTY_DEFINITION",
    "GENERAL_PROPERTY",
    "MEASURE_REPRESENTATION_ITEM",
    "DESCRIPTIVE_REPRESENTATION_ITEM",
    "VALUE_",
    "UNCERTAINTY_MEASURE_WITH_UNIT",
    "DIMENSIONAL_",
    "DERIVED_UNIT",
    "CURVE_STYLE",
    "DRAUGHTING_PRE_DEFINED_CURVE_FONT",
    "DRAUGHTING_PRE_DEFINED_TEXT_FONT",
    "SHAPE_ASPECT",
    "GEOMETRIC_ITEM_SPECIFIC_USAGE",
    "DATUM",
    "TOLERANCE",
    "PLUS_MINUS_TOLERANCE",
    "DRAUGHTING_",
    "ANNOTATION_",
    "TESSELLATED_ANNOTATION_OCCURRENCE",
    "TESSELLATED_CURVE_SET",
    "TESSELLATED_GEOMETRIC_SET",
    "GEOMETRIC_SET",
    "GEOMETRIC_CURVE_SET",
    "CAMERA_",
    "VIEW_VOLUME",
    "PLANAR_BOX",
    "PRESENTATION_VIEW",
    "PRESENTATION_SET",
    "CHARACTERIZED_",
    "REPRESENTATION",
    "INTEGER_REPRESENTATION_ITEM",
    "TEXT_",
    "SYMBOL_",
    "SHAPE_DIMENSION_REPRESENTATION",
    "SHAPE_REPRESENTATION_WITH_PARAMETERS",
    "PROPERTY_DEFINITION_REPRESENTATION",
    "MEASURE_",
    "LENGTH_MEASURE",
    "COLOUR",
    "CONSTRUCTIVE_GEOMETRY",
    "MAKE_FROM_USAGE_OPTION",
    "PRODUCT_DEFINITION_RELATIONSHIP",
    "GROUP",
    "ITEM_IDENTIFIED_REPRESENTATION_USAGE",
    "BOOLEAN_REPRESENTATION_ITEM",
    "CENTRE_OF_SYMMETRY",
    "FLATNESS_TOLERANCE",
    "PERPENDICULARITY_TOLERANCE",
    "SURFACE_PROFILE_TOLERANCE",
    "PLACED_DATUM_TARGET_FEATURE",
    "COMPOSITE_GROUP_SHAPE_ASPECT",
    "PERSONAL_ADDRESS",
    "LEADER_",
    "CURVE_STYLE_FONT",
    "PRE_DEFINED_",
    "DEFINED_SYMBOL",
    "COMPOSITE_TEXT",
    "SURFACE_STYLE_",
    "EXTERNAL_",
    "PRE_DEFINED_MARKER",
    "POINT_STYLE",
    "ALL_AROUND_SHAPE_ASPECT",
];

/// Counts and diagnostics of one read.
#[derive(Clone, Debug, Default)]
pub struct ReadReport {
    /// Size of the input in bytes.
    pub bytes: usize,
    /// Number of data records.
    pub num_entities: usize,
    /// Number of complex instances `#n=(A() B())`.
    pub num_complex: usize,
    /// Records per type; complex instances under their parts joined by `+`.
    pub entity_counts: BTreeMap<String, usize>,
    /// Types the reader does not interpret that may carry shape, with counts.
    pub unsupported: BTreeMap<String, usize>,
    /// Types deliberately not interpreted (metadata, PMI, drawings), with counts.
    pub ignored: BTreeMap<String, usize>,
    /// The records of unsupported types, kept raw.
    pub unsupported_records: Vec<RawRecord>,
    /// Items skipped or approximated.
    pub warnings: Vec<Warning>,
}

/// A record the reader did not interpret, kept as text.
#[derive(Clone, Debug, PartialEq)]
pub struct RawRecord {
    /// The instance.
    pub entity: EntityId,
    /// Its line.
    pub line: u32,
    /// Its type label.
    pub entity_type: String,
    /// The record's text (lossy UTF-8), without the closing `;`.
    pub text: String,
}

fn is_read_type(t: &str) -> bool {
    use crate::map::geometry::{BSPLINE_CURVE_TYPES, BSPLINE_SURFACE_TYPES, CURVE_TYPES, SURFACE_TYPES};
    [READ_TYPES, CURVE_TYPES, BSPLINE_CURVE_TYPES, SURFACE_TYPES, BSPLINE_SURFACE_TYPES]
        .iter()
        .any(|list| list.iter().any(|r| r.eq_ignore_ascii_case(t)))
}

fn is_ignored_type(t: &str) -> bool {
    IGNORED_PREFIXES.iter().any(|p| t.len() >= p.len() && t[..p.len()].eq_ignore_ascii_case(p))
}

/// Maximum raw records kept (the counts are always complete).
const MAX_RAW_RECORDS: usize = 10_000;

pub(crate) fn count(arena: &Arena<'_>, bytes: usize, warnings: Vec<Warning>) -> ReadReport {
    let mut r = ReadReport { bytes, num_entities: arena.len(), warnings, ..ReadReport::default() };
    let mut unsupported_slots = Vec::new();
    // Simple records: one decision per distinct type.
    for (name, n) in arena.simple_type_counts() {
        *r.entity_counts.entry(name.to_string()).or_default() += n;
        if is_read_type(name) {
            continue;
        }
        if is_ignored_type(name) {
            *r.ignored.entry(name.to_string()).or_default() += n;
        } else {
            *r.unsupported.entry(name.to_string()).or_default() += n;
            unsupported_slots.extend_from_slice(arena.slots_of_simple_type(name));
        }
    }
    // Complex instances are read when any part is (units, rational B-splines, contexts,
    // relations). Decided once per distinct sequence of part names.
    let mut kinds: HashMap<Vec<&str>, (String, bool, usize)> = HashMap::new();
    let mut names: Vec<&str> = Vec::new();
    for e in arena.complex() {
        names.clear();
        names.extend(e.parts().map(|(n, _)| n));
        r.num_complex += 1;
        if !kinds.contains_key(names.as_slice()) {
            let read = names.iter().any(|n| {
                is_read_type(n)
                    || n.ends_with("_UNIT")
                    || n.ends_with("_CONTEXT")
                    || n.starts_with("B_SPLINE")
                    || n.ends_with("REPRESENTATION_RELATIONSHIP")
                    || n.ends_with("STYLED_ITEM")
            });
            kinds.insert(names.clone(), (entity_type_label(&e), read, 0));
        }
        if let Some(k) = kinds.get_mut(names.as_slice()) {
            k.2 += 1;
            if !k.1 {
                unsupported_slots.push(e.slot());
            }
        }
    }
    for (label, read, n) in kinds.into_values() {
        if !read {
            *r.unsupported.entry(label.clone()).or_default() += n;
        }
        *r.entity_counts.entry(label).or_default() += n;
    }
    unsupported_slots.sort_unstable();
    for &s in unsupported_slots.iter().take(MAX_RAW_RECORDS) {
        let e = arena.at(s);
        r.unsupported_records.push(RawRecord {
            entity: e.id(),
            line: e.line(),
            entity_type: entity_type_label(&e),
            text: String::from_utf8_lossy(arena.text_of(s)).into_owned(),
        });
    }
    r
}
