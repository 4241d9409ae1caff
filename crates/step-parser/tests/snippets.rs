//! Hand-written STEP snippets for the reader's edge cases: syntax, strings, units, assembly,
//! presentation, tessellation, and how bad input is reported.

use nurbs::{Curve, ShapeKind, Surface};
use step_parser::{read, read_with, ParseError, ReadOptions};

const HEADER: &str = "ISO-10303-21;\nHEADER;\n/* a comment */\nFILE_DESCRIPTION(('snippet','two'),'2;1');\n\
FILE_NAME('s.stp','2026-12-13T00:00:00',('me'),('org'),'pre 1.0','Snippet CAD 9','');\n\
FILE_SCHEMA(('AUTOMOTIVE_DESIGN { 1 0 10303 214 1 1 1 1 }','CONFIG_CONTROL_DESIGN'));\nENDSEC;\nDATA;\n";

/// Units context #900 (mm, radian) and a one-face sphere solid #9 of radius 5 at the origin.
const SPHERE: &str = "#900=(GEOMETRIC_REPRESENTATION_CONTEXT(3) GLOBAL_UNIT_ASSIGNED_CONTEXT((#901,#902))
REPRESENTATION_CONTEXT('',''));
#901=(LENGTH_UNIT() NAMED_UNIT(*) SI_UNIT(.MILLI.,.METRE.));
#902=(NAMED_UNIT(*) PLANE_ANGLE_UNIT() SI_UNIT($,.RADIAN.));
#1=CARTESIAN_POINT('',(0.,0.,0.));
#2=VERTEX_POINT('',#1);
#3=SPHERICAL_SURFACE('',#4,5.);
#4=AXIS2_PLACEMENT_3D('',#1,$,$);
#5=VERTEX_LOOP('',#2);
#6=FACE_OUTER_BOUND('',#5,.T.);
#7=ADVANCED_FACE('',(#6),#3,.T.);
#8=CLOSED_SHELL('',(#7));
#9=MANIFOLD_SOLID_BREP('ball',#8);
";

fn file(data: &str) -> Vec<u8> {
    format!("{HEADER}{data}ENDSEC;\nEND-ISO-10303-21;\n").into_bytes()
}

/// A product 'name' (#p..) whose shape representation holds `items`.
fn product(id: u32, name: &str, items: &str) -> String {
    format!(
        "#{a}=PRODUCT('{name}','{name}','',(#{b}));\n#{b}=PRODUCT_CONTEXT('',#{c},'mechanical');\n\
         #{c}=APPLICATION_CONTEXT('design');\n#{d}=PRODUCT_DEFINITION_FORMATION('','',#{a});\n\
         #{e}=PRODUCT_DEFINITION('design','',#{d},#{f});\n#{f}=PRODUCT_DEFINITION_CONTEXT('part definition',#{c},'design');\n\
         #{g}=PRODUCT_DEFINITION_SHAPE('','',#{e});\n#{h}=SHAPE_DEFINITION_REPRESENTATION(#{g},#{i});\n\
         #{i}=SHAPE_REPRESENTATION('{name}',({items}),#900);\n",
        a = id,
        b = id + 1,
        c = id + 2,
        d = id + 3,
        e = id + 4,
        f = id + 5,
        g = id + 6,
        h = id + 7,
        i = id + 8,
    )
}

#[test]
fn header_schemas_and_names() -> Result<(), ParseError> {
    let r = read(&file(&format!("{SPHERE}{}", product(100, "ball part", "#9"))))?;
    let h = &r.model.header;
    assert_eq!(h.description, ["snippet", "two"]);
    assert_eq!(h.originating_system, "Snippet CAD 9");
    assert_eq!(h.preprocessor_version, "pre 1.0");
    assert_eq!(h.schemas.len(), 2);
    assert_eq!(r.model.parts.len(), 1);
    assert_eq!(r.model.parts[0].name, "ball part");
    assert!(r.report.warnings.is_empty(), "{:?}", r.report.warnings);
    Ok(())
}

#[test]
fn crlf_comments_and_encoded_names() -> Result<(), ParseError> {
    let name = "'caf\\X\\E9 \\X2\\041F0440\\X0\\ \\X4\\0001F600\\X0\\ it''s \\S\\i'";
    let data =
        format!("{SPHERE}{}", product(100, "x", "#9")).replace("PRODUCT('x','x'", &format!("PRODUCT('x',{name}"));
    let bytes = String::from_utf8(file(&data)).map_err(|_| ParseError::NoData)?.replace('\n', "\r\n/* c */");
    let r = read(bytes.as_bytes())?;
    assert_eq!(r.model.parts[0].name, "café Пр \u{1F600} it's é");
    Ok(())
}

#[test]
fn raw_latin1_bytes_are_read_leniently() -> Result<(), ParseError> {
    let mut bytes = file(&format!("{SPHERE}{}", product(100, "Gr\u{fc}n", "#9")));
    // Replace the UTF-8 'ü' (C3 BC) by a raw Latin-1 byte FC.
    let at = bytes.windows(2).position(|w| w == [0xC3, 0xBC]).ok_or(ParseError::NoData)?;
    bytes.splice(at..at + 2, [0xFC]);
    let r = read(&bytes)?;
    assert_eq!(r.model.parts[0].name, "Grün");
    Ok(())
}

#[test]
fn unknown_entities_enums_binaries_and_typed_params_are_kept() -> Result<(), ParseError> {
    let data = format!(
        "{SPHERE}{}#50=VENDOR_THING('v',.SOME_ENUM.,\"0FF\",*,$,LENGTH_MEASURE(1.5),(1,2.,'s'));\n#51=VENDOR_THING('w',.U.,\"3\",*,$,POSITIVE_LENGTH_MEASURE(2.),());\n",
        product(100, "p", "#9")
    );
    let r = read(&file(&data))?;
    assert_eq!(r.report.unsupported.get("VENDOR_THING"), Some(&2));
    assert_eq!(r.report.unsupported_records.len(), 2);
    assert!(r.report.unsupported_records[0].text.contains("\"0FF\""));
    assert_eq!(r.report.entity_counts.get("CARTESIAN_POINT"), Some(&1));
    assert!(r.report.num_complex >= 3);
    Ok(())
}

#[test]
fn malformed_record_names_line_column_and_id() {
    let data = format!("{SPHERE}#60=CIRCLE('',#4,,2.);\n{}", product(100, "p", "#9"));
    let bytes = file(&data);
    match read_with(&bytes, &ReadOptions::default().with_strict(true)) {
        Err(ParseError::Syntax { location, entity, message }) => {
            assert_eq!(entity, Some(nurbs::EntityId(60)));
            assert_eq!(location.line, 22, "{message}");
            assert!(location.column > 10);
        }
        other => panic!("expected a syntax error, got {other:?}"),
    }
    // Lenient (the default): the record is skipped with a warning naming it; the rest is read.
    let r = read(&bytes).expect("lenient read");
    assert_eq!(r.report.warnings.len(), 1);
    assert_eq!(r.report.warnings[0].entity, nurbs::EntityId(60));
    assert!(r.report.warnings[0].message.contains("line 22, column"), "{}", r.report.warnings[0]);
    assert_eq!(r.model.topology.faces.len(), 1);
}

#[test]
fn not_step_no_data_and_duplicates_are_errors() {
    assert!(matches!(read(b"solid cube\nfacet normal 0 0 1\n"), Err(ParseError::NotStep { .. })));
    assert!(matches!(read(b"ISO-10303-21;\nHEADER;\nENDSEC;\nEND-ISO-10303-21;\n"), Err(ParseError::NoData)));
    let dup = file("#1=CARTESIAN_POINT('',(0.,0.,0.));\n#1=CARTESIAN_POINT('',(1.,0.,0.));\n");
    match read(&dup) {
        Err(ParseError::DuplicateEntity { entity, location, first }) => {
            assert_eq!(entity, nurbs::EntityId(1));
            assert_eq!((first.line, location.line), (9, 10));
        }
        other => panic!("expected a duplicate error, got {other:?}"),
    }
    assert!(read(b"").is_err());
    assert!(read(b"ISO-10303-21;\nHEADER;\nFILE_NAME('unterminated);\n").is_err());
}

#[test]
fn dangling_and_wrong_typed_references_skip_only_their_item() -> Result<(), ParseError> {
    // A second solid whose shell lists a missing face and a face with a string as its surface.
    let data = format!(
        "{SPHERE}#20=CLOSED_SHELL('',(#7,#999,#21));\n#21=ADVANCED_FACE('',(#6),'not a surface',.T.);\n\
         #22=MANIFOLD_SOLID_BREP('broken',#20);\n#23=CIRCLE('',#4,'wide');\n#24=EDGE_CURVE('',#2,#2,#23,.T.);\n\
         #25=EDGE_LOOP('',(#26));\n#26=ORIENTED_EDGE('',*,*,#24,.T.);\n#27=FACE_BOUND('',#25,.T.);\n\
         #28=ADVANCED_FACE('',(#6,#27),#3,.T.);\n#29=OPEN_SHELL('',(#28));\n#30=SHELL_BASED_SURFACE_MODEL('',(#29));\n{}",
        product(100, "p", "#9,#22,#30")
    );
    let r = read(&file(&data))?;
    let w: Vec<String> = r.report.warnings.iter().map(|w| w.to_string()).collect();
    assert!(w.iter().any(|m| m.contains("#20") && m.contains("#999")), "{w:?}");
    assert!(w.iter().any(|m| m.contains("#21") && m.contains("face geometry")), "{w:?}");
    assert!(w.iter().any(|m| m.contains("#24") && m.contains("radius")), "{w:?}");
    let m = &r.model;
    // The good solid, the broken one (two of its three faces), the surface model.
    assert_eq!(m.parts[0].items.len(), 3);
    assert_eq!(m.part_stats(nurbs::PartId(0)).faces, 1 + 2 + 1);
    let e = &m.topology.edges[0];
    assert!(e.curve.is_none(), "the edge is kept without its broken circle");
    Ok(())
}

#[test]
fn self_reference_does_not_hang() -> Result<(), ParseError> {
    let data = format!("{SPHERE}#40=TRIMMED_CURVE('',#40,(0.),(1.),.T.,.PARAMETER.);\n#41=EDGE_CURVE('',#2,#2,#40,.T.);\n#42=EDGE_LOOP('',(#43));\n#43=ORIENTED_EDGE('',*,*,#41,.T.);\n#44=FACE_BOUND('',#42,.T.);\n#45=ADVANCED_FACE('',(#44),#3,.T.);\n#46=OPEN_SHELL('',(#45));\n#47=SHELL_BASED_SURFACE_MODEL('',(#46));\n{}", product(100, "p", "#47"));
    let r = read(&file(&data))?;
    assert!(r.report.warnings.iter().any(|w| w.message.contains("refers to itself")), "{:?}", r.report.warnings);
    Ok(())
}

#[test]
fn inch_and_degree_units_convert_angles() -> Result<(), ParseError> {
    let data = "#900=(GEOMETRIC_REPRESENTATION_CONTEXT(3) GLOBAL_UNIT_ASSIGNED_CONTEXT((#901,#903))
REPRESENTATION_CONTEXT('',''));
#901=(CONVERSION_BASED_UNIT('INCH',#904) LENGTH_UNIT() NAMED_UNIT(#905));
#904=LENGTH_MEASURE_WITH_UNIT(LENGTH_MEASURE(25.4),#906);
#906=(LENGTH_UNIT() NAMED_UNIT(*) SI_UNIT(.MILLI.,.METRE.));
#905=DIMENSIONAL_EXPONENTS(1.,0.,0.,0.,0.,0.,0.);
#903=(CONVERSION_BASED_UNIT('DEGREE',#907) NAMED_UNIT(#908) PLANE_ANGLE_UNIT());
#907=PLANE_ANGLE_MEASURE_WITH_UNIT(PLANE_ANGLE_MEASURE(0.0174532925199433),#909);
#909=(NAMED_UNIT(*) PLANE_ANGLE_UNIT() SI_UNIT($,.RADIAN.));
#908=DIMENSIONAL_EXPONENTS(0.,0.,0.,0.,0.,0.,0.);
#1=CARTESIAN_POINT('',(0.,0.,0.));
#2=VERTEX_POINT('',#1);
#4=AXIS2_PLACEMENT_3D('',#1,$,$);
#3=CONICAL_SURFACE('',#4,1.,30.);
#10=CIRCLE('',#4,2.);
#11=TRIMMED_CURVE('',#10,(PARAMETER_VALUE(0.)),(PARAMETER_VALUE(90.)),.T.,.PARAMETER.);
#12=EDGE_CURVE('',#2,#2,#11,.T.);
#13=EDGE_LOOP('',(#14));
#14=ORIENTED_EDGE('',*,*,#12,.T.);
#15=FACE_OUTER_BOUND('',#13,.T.);
#16=ADVANCED_FACE('',(#15),#3,.T.);
#17=OPEN_SHELL('',(#16));
#18=SHELL_BASED_SURFACE_MODEL('',(#17));
"
    .to_string()
        + &product(100, "cone", "#18");
    let r = read(&file(&data))?;
    let m = &r.model;
    assert_eq!(m.units.length.name, "inch");
    assert!((m.units.length.si_factor - 0.0254).abs() < 1e-15);
    assert_eq!(m.units.plane_angle.name, "degree");
    let Some(Surface::Cone { semi_angle, radius, .. }) = m.geometry.surfaces.first() else { panic!("no cone") };
    assert!((semi_angle - std::f64::consts::FRAC_PI_6).abs() < 1e-12);
    assert_eq!(*radius, 1.0, "lengths stay in the model unit (inch)");
    let trims: Vec<_> = m
        .geometry
        .curves
        .iter()
        .filter_map(|c| match c {
            Curve::Trimmed { t1, t2, .. } => Some((*t1, *t2)),
            _ => None,
        })
        .collect();
    assert_eq!(trims.len(), 1);
    assert!(trims[0].0.abs() < 1e-12 && (trims[0].1 - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
    Ok(())
}

#[test]
fn rational_bspline_complex_instances() -> Result<(), ParseError> {
    let data = "#1=CARTESIAN_POINT('',(0.,0.,0.));
#2=CARTESIAN_POINT('',(1.,1.,0.));
#3=CARTESIAN_POINT('',(2.,0.,0.));
#5=(BOUNDED_CURVE() B_SPLINE_CURVE(2,(#1,#2,#3),.UNSPECIFIED.,.F.,.U.) B_SPLINE_CURVE_WITH_KNOTS((3,3),(0.,1.),.UNSPECIFIED.)
CURVE() GEOMETRIC_REPRESENTATION_ITEM() RATIONAL_B_SPLINE_CURVE((1.,0.5,1.)) REPRESENTATION_ITEM(''));
#6=VERTEX_POINT('',#1);
#7=VERTEX_POINT('',#3);
#8=EDGE_CURVE('',#6,#7,#5,.T.);
#9=(BOUNDED_SURFACE() B_SPLINE_SURFACE(1,1,((#1,#2),(#3,#1)),.UNSPECIFIED.,.F.,.F.,.F.)
B_SPLINE_SURFACE_WITH_KNOTS((2,2),(2,2),(0.,1.),(0.,1.),.UNSPECIFIED.) GEOMETRIC_REPRESENTATION_ITEM()
RATIONAL_B_SPLINE_SURFACE(((1.,2.),(1.,1.))) REPRESENTATION_ITEM('') SURFACE());
#10=ORIENTED_EDGE('',*,*,#8,.T.);
#11=EDGE_LOOP('',(#10));
#12=FACE_OUTER_BOUND('',#11,.T.);
#13=ADVANCED_FACE('',(#12),#9,.F.);
#14=OPEN_SHELL('',(#13));
#15=SHELL_BASED_SURFACE_MODEL('',(#14));
"
    .to_string()
        + "#900=(GEOMETRIC_REPRESENTATION_CONTEXT(3) GLOBAL_UNIT_ASSIGNED_CONTEXT((#901)) REPRESENTATION_CONTEXT('',''));\n#901=(LENGTH_UNIT() NAMED_UNIT(*) SI_UNIT(.MILLI.,.METRE.));\n"
        + &product(100, "patch", "#15");
    let r = read(&file(&data))?;
    assert!(r.report.warnings.is_empty(), "{:?}", r.report.warnings);
    let m = &r.model;
    let Some(Curve::BSpline(c)) = m.geometry.curves.first() else { panic!("no B-spline curve") };
    assert_eq!(c.closed, Some(false));
    assert_eq!(c.weights.as_deref(), Some(&[1.0, 0.5, 1.0][..]));
    // Rational quadratic with w=0.5 in the middle: the mid point is pulled towards the chord.
    let mid = c.point(0.5);
    assert!((mid.x - 1.0).abs() < 1e-12 && (mid.y - 1.0 / 3.0).abs() < 1e-12, "{mid:?}");
    let Some(Surface::BSpline(s)) = m.geometry.surfaces.first() else { panic!("no B-spline surface") };
    assert_eq!((s.num_u, s.num_v), (2, 2));
    assert_eq!(s.weights.as_deref(), Some(&[1.0, 2.0, 1.0, 1.0][..]));
    assert!(!m.topology.faces[0].same_sense);
    Ok(())
}

#[test]
fn assembly_with_cdsr_and_mapped_items() -> Result<(), ParseError> {
    // Root 'asm' holds 'ball' twice: once by NAUO + CDSR (x += 10), once by a MAPPED_ITEM (y += 20);
    // it also maps a product-less representation #70 (with the ball solid) at z += 30, inlined.
    let mut data = String::from(SPHERE);
    data += &product(100, "asm", "#60,#80");
    data += &product(200, "ball", "#9");
    data += "#50=CARTESIAN_POINT('',(10.,0.,0.));
#51=AXIS2_PLACEMENT_3D('',#50,$,$);
#52=NEXT_ASSEMBLY_USAGE_OCCURRENCE('1','ball-1','',#104,#204,$);
#53=PRODUCT_DEFINITION_SHAPE('','',#52);
#54=(REPRESENTATION_RELATIONSHIP('','',#208,#108) REPRESENTATION_RELATIONSHIP_WITH_TRANSFORMATION(#55) SHAPE_REPRESENTATION_RELATIONSHIP());
#55=ITEM_DEFINED_TRANSFORMATION('','',#4,#51);
#56=CONTEXT_DEPENDENT_SHAPE_REPRESENTATION(#54,#53);
#57=CARTESIAN_POINT('',(0.,20.,0.));
#58=AXIS2_PLACEMENT_3D('',#57,$,$);
#59=REPRESENTATION_MAP(#4,#208);
#60=MAPPED_ITEM('ball-2',#59,#58);
#70=SHAPE_REPRESENTATION('loose',(#9),#900);
#71=REPRESENTATION_MAP(#4,#70);
#72=CARTESIAN_POINT('',(0.,0.,30.));
#73=DIRECTION('',(1.,0.,0.));
#74=CARTESIAN_TRANSFORMATION_OPERATOR_3D('','',#73,$,#72,1.,$);
#80=MAPPED_ITEM('loose',#71,#74);
";
    let r = read(&file(&data))?;
    assert!(r.report.warnings.is_empty(), "{:?}", r.report.warnings);
    let m = &r.model;
    assert_eq!(m.parts.len(), 2);
    assert_eq!(m.roots, [nurbs::PartId(0)]);
    let inst = m.instances();
    let balls: Vec<_> = inst.iter().filter(|i| i.part == nurbs::PartId(1)).collect();
    assert_eq!(balls.len(), 2, "one part, two placements");
    let origins: Vec<_> = balls.iter().map(|i| i.transform.apply_point(nurbs::Vec3::ZERO)).collect();
    assert!(origins.contains(&nurbs::Vec3::new(10.0, 0.0, 0.0)), "{origins:?}");
    assert!(origins.contains(&nurbs::Vec3::new(0.0, 20.0, 0.0)), "{origins:?}");
    // The product-less representation is inlined into 'asm' with its transform.
    let asm = &m.parts[0];
    assert_eq!(asm.items.len(), 1);
    assert!(matches!(asm.items[0].kind, ShapeKind::Solid(_)));
    assert_eq!(asm.items[0].transform.apply_point(nurbs::Vec3::ZERO), nurbs::Vec3::new(0.0, 0.0, 30.0));
    let faces: usize = inst.iter().map(|i| m.part_stats(i.part).faces).sum();
    assert_eq!(faces, 3);
    Ok(())
}

#[test]
fn colours_overrides_transparency_layers_and_invisibility() -> Result<(), ParseError> {
    let mut data = String::from(SPHERE);
    data += &product(100, "p", "#9");
    data += "#30=STYLED_ITEM('',(#31),#9);
#31=PRESENTATION_STYLE_ASSIGNMENT((#32));
#32=SURFACE_STYLE_USAGE(.BOTH.,#33);
#33=SURFACE_SIDE_STYLE('',(#34,#38));
#34=SURFACE_STYLE_FILL_AREA(#35);
#35=FILL_AREA_STYLE('',(#36));
#36=FILL_AREA_STYLE_COLOUR('',#37);
#37=COLOUR_RGB('steel',0.5,0.6,0.7);
#38=SURFACE_STYLE_RENDERING_WITH_PROPERTIES(.NORMAL_SHADING.,#37,(#39));
#39=SURFACE_STYLE_TRANSPARENT(0.25);
#40=OVER_RIDING_STYLED_ITEM('',(#41),#7,#30);
#41=PRESENTATION_STYLE_ASSIGNMENT((#42,#46));
#42=SURFACE_STYLE_USAGE(.BOTH.,#43);
#43=SURFACE_SIDE_STYLE('',(#44));
#44=SURFACE_STYLE_FILL_AREA(#45);
#45=FILL_AREA_STYLE('',(#47));
#47=FILL_AREA_STYLE_COLOUR('',#48);
#48=DRAUGHTING_PRE_DEFINED_COLOUR('red');
#46=CURVE_STYLE('',#49,POSITIVE_LENGTH_MEASURE(0.1),#50);
#49=DRAUGHTING_PRE_DEFINED_CURVE_FONT('continuous');
#50=COLOUR_RGB('edge',0.,1.,0.);
#60=PRESENTATION_LAYER_ASSIGNMENT('hidden stuff','',(#9));
#61=INVISIBILITY((#60));
#62=MECHANICAL_DESIGN_GEOMETRIC_PRESENTATION_REPRESENTATION('',(#30,#40),#900);
";
    let r = read(&file(&data))?;
    assert!(r.report.warnings.is_empty(), "{:?}", r.report.warnings);
    let m = &r.model;
    assert_eq!(m.colours.len(), 2, "{:?}", m.colours);
    let solid = m.colour(m.topology.solids[0].colour.expect("solid colour"));
    assert_eq!(solid.rgb, [0.5, 0.6, 0.7]);
    assert_eq!(solid.transparency, 0.25);
    let face = m.colour(m.topology.faces[0].colour.expect("face colour overrides"));
    assert_eq!(face.rgb, [1.0, 0.0, 0.0], "the face override, not the curve style's green");
    assert_eq!(m.layers.len(), 1);
    assert!(m.layers[0].invisible);
    assert!(m.parts[0].items[0].invisible);
    Ok(())
}

/// A tessellated solid of a triangle and a strip of two over one coordinate list: its fourth
/// point, the triangle's normals and the strip's.
fn tessellated_tet(fourth: &str, triangle_normals: &str, strip_normals: &str) -> String {
    format!(
        "#900=(GEOMETRIC_REPRESENTATION_CONTEXT(3) GLOBAL_UNIT_ASSIGNED_CONTEXT((#901)) REPRESENTATION_CONTEXT('',''));
#901=(LENGTH_UNIT() NAMED_UNIT(*) SI_UNIT(.MILLI.,.METRE.));
#1=COORDINATES_LIST('',4,((0.,0.,0.),(1.,0.,0.),(0.,1.,0.),{fourth}));
#2=TRIANGULATED_FACE('',#1,3,({triangle_normals}),$,(1,3,2),((1,2,3)));
#3=COMPLEX_TRIANGULATED_FACE('',#1,4,({strip_normals}),$,(),((1,2,4,3)),());
#4=TESSELLATED_SOLID('tet',(#2,#3),$);
"
    ) + &product(100, "tet", "#4").replace("SHAPE_REPRESENTATION('tet'", "TESSELLATED_SHAPE_REPRESENTATION('tet'")
}

#[test]
fn tessellated_shell_is_read_as_triangles() -> Result<(), ParseError> {
    let data = tessellated_tet("(0.,0.,1.)", "(0.,0.,-1.)", "");
    let r = read(&file(&data))?;
    assert!(r.report.warnings.is_empty(), "{:?}", r.report.warnings);
    let mesh = &r.model.topology.meshes[0];
    assert_eq!(mesh.num_faces, 2);
    assert!(mesh.is_solid);
    assert_eq!(mesh.positions.len(), 4, "the shared coordinate list is stored once");
    // One triangle (through pnindex 1,3,2 → points 0,2,1) and a strip of two.
    assert_eq!(mesh.triangles, [[0, 2, 1], [0, 1, 3], [3, 1, 2]]);
    assert_eq!(mesh.face_of_triangle, [0, 1, 1], "each triangle knows its STEP face");
    let st = r.model.part_stats(nurbs::PartId(0));
    assert_eq!((st.faces, st.shells, st.solids), (2, 1, 1));
    Ok(())
}

#[test]
fn tessellated_triangles_follow_their_normals() -> Result<(), ParseError> {
    // The same triangle and strip as above, with normals that say the other side is out: one
    // for the whole face, and one per point for the strip.
    let data = tessellated_tet("(0.,0.,1.)", "(0.,0.,1.)", "(0.,1.,0.),(0.,1.,0.),(0.,1.,0.),(0.,1.,0.)");
    let r = read(&file(&data))?;
    let mesh = &r.model.topology.meshes[0];
    // [0,2,1] faces −z: turned to face +z. The strip's [0,1,3] faces −y: turned to +y; its
    // [3,1,2] faces (1,1,1)/√3, whose y is positive: kept.
    assert_eq!(mesh.triangles, [[0, 1, 2], [0, 3, 1], [3, 1, 2]]);
    Ok(())
}

/// A point at 10³⁰⁰ (a damaged coordinate list): the triangles using it are left out, with a
/// warning naming the face and the list, and the rest is kept.
#[test]
fn tessellated_triangles_at_a_damaged_point_are_left_out() -> Result<(), ParseError> {
    let data = tessellated_tet("(0.,0.,1.E300)", "(0.,0.,-1.)", "");
    let r = read(&file(&data))?;
    let mesh = &r.model.topology.meshes[0];
    assert_eq!(mesh.triangles, [[0, 2, 1]], "the strip's two triangles use the point at 1e300");
    assert!(!mesh.is_solid, "a solid with triangles left out has a hole");
    assert_eq!(r.report.warnings.len(), 1, "{:?}", r.report.warnings);
    let w = r.report.warnings[0].to_string();
    assert!(w.contains("#3") && w.contains("#1") && w.contains("2 triangles left out"), "{w}");
    Ok(())
}

#[test]
fn voids_oriented_shells_and_faceted_breps() -> Result<(), ParseError> {
    let data = format!(
        "{SPHERE}#20=ORIENTED_CLOSED_SHELL('',*,#8,.F.);\n#21=BREP_WITH_VOIDS('hollow',#8,(#20));\n\
         #30=CARTESIAN_POINT('',(0.,0.,0.));\n#31=CARTESIAN_POINT('',(1.,0.,0.));\n#32=CARTESIAN_POINT('',(0.,1.,0.));\n\
         #33=POLY_LOOP('',(#30,#31,#32));\n#34=FACE_OUTER_BOUND('',#33,.T.);\n#35=FACE('',(#34));\n#36=CLOSED_SHELL('',(#35));\n\
         #37=FACETED_BREP('facets',#36);\n{}",
        product(100, "p", "#21,#37")
    );
    let r = read(&file(&data))?;
    assert!(r.report.warnings.is_empty(), "{:?}", r.report.warnings);
    let st = r.model.part_stats(nurbs::PartId(0));
    assert_eq!((st.solids, st.shells, st.faces), (2, 3, 3));
    let faceted = &r.model.topology.faces[1];
    assert!(faceted.surface.is_none());
    assert!(matches!(&faceted.bounds[0].lp, nurbs::Loop::Poly(p) if p.len() == 3));
    Ok(())
}

/// Regression: 41 products each using the next twice describe 2^40 instances. Counting must
/// not enumerate them (the fuzzer's `timeout-instances-dag40`).
#[test]
fn exponential_assembly_is_counted_not_enumerated() -> Result<(), ParseError> {
    let mut data = String::from(SPHERE);
    for i in 0..41u32 {
        data += &product(1000 + 20 * i, &format!("level{i}"), if i == 40 { "#9" } else { "" });
    }
    let mut id = 5000;
    for i in 0..40u32 {
        for k in 0..2 {
            data += &format!(
                "#{id}=NEXT_ASSEMBLY_USAGE_OCCURRENCE('{i}.{k}','','',#{},#{},$);\n",
                1004 + 20 * i,
                1024 + 20 * i
            );
            id += 1;
        }
    }
    let r = read(&file(&data))?;
    let m = &r.model;
    assert_eq!(m.roots.len(), 1);
    let counts = m.instance_counts();
    assert_eq!(counts[40], 1 << 40);
    assert!(m.instances().len() <= nurbs::MAX_INSTANCES);
    assert!(!m.model_bbox().is_empty());
    Ok(())
}
