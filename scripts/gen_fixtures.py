#!/usr/bin/env python3
"""Generate the STEP test fixtures for cadto3d with CadQuery / OpenCascade.

Usage:
    scripts/gen_fixtures.py OUTDIR [--force] [--only NAME ...] [--list]

Writes into OUTDIR (millimetres unless said otherwise):

    box_holes_fillets.step     box with filleted edges and four through holes
    cylinder.step              plain cylinder
    rod.step                   rod 400 times longer than thick (needle triangles end to end)
    cone.step                  cone with apex (a pole)
    sphere.step                full sphere
    torus.step                 torus
    loft_bspline.step          loft circle -> periodic spline -> rectangle (B-spline faces)
    revolved_holes.step        revolved flanged sleeve with radial holes
    cylinder_cross_holes.step  cylinder with two perpendicular, intersecting cross holes
    assembly_colours.step      assembly: two coloured parts, one used twice (3 instances)
    inches.step                plate with a hole, written with length unit INCH

and OUTDIR/fixtures.json (file name, description, size in bytes).

A file is regenerated when it is missing, when this script is newer than it, or always with
--force. The FILE_NAME timestamp in each header is pinned so that re-running gives the same
bytes, with one exception: OCCT's XCAF writer may order the STYLED_ITEMs of
assembly_colours.step differently from one process to the next (same content, other #ids),
so tests must not depend on its entity ids.

Needs cadquery; if it is not importable, the script re-runs itself with the project venv's
python (${CADTO3D_VENV:-~/.cache/cadto3d/venv}).
"""

import argparse
import json
import math
import os
import re
import sys
import time

from script_common import ensure_cadquery

FIXED_TIMESTAMP = "2000-01-01T00:00:00"


# --------------------------------------------------------------------------------------
# Writers
# --------------------------------------------------------------------------------------

def pin_header_timestamp(path):
    """Replace the FILE_NAME time stamp by a fixed one so the output is reproducible."""
    with open(path, "rb") as fh:
        data = fh.read()
    new, n = re.subn(rb"(FILE_NAME\s*\(\s*'(?:[^']|'')*'\s*,\s*')[^']*(')",
                     lambda m: m.group(1) + FIXED_TIMESTAMP.encode() + m.group(2),
                     data, count=1)
    if n and new != data:
        with open(path, "wb") as fh:
            fh.write(new)


def write_shape_step(shape, path, unit="MM"):
    """Write one cadquery Shape as AP214 STEP. `unit` is the length unit written to the file
    (the model itself is always in mm). Uses OCP's STEPControl_Writer directly."""
    from OCP.IFSelect import IFSelect_RetDone
    from OCP.Interface import Interface_Static
    from OCP.STEPControl import STEPControl_AsIs, STEPControl_Writer

    writer = STEPControl_Writer()
    # The statics must be set after the writer exists (OCCT 7.8+ snapshots them then).
    Interface_Static.SetCVal_s("write.step.schema", "AP214IS")
    Interface_Static.SetCVal_s("xstep.cascade.unit", "MM")
    Interface_Static.SetCVal_s("write.step.unit", unit)
    Interface_Static.SetIVal_s("write.surfacecurve.mode", 1)
    if writer.Transfer(shape.wrapped, STEPControl_AsIs) != IFSelect_RetDone:
        raise RuntimeError(f"STEP transfer failed for {path}")
    if writer.Write(path) != IFSelect_RetDone:
        raise RuntimeError(f"STEP write failed for {path}")
    # Reset the unit so later writers in this process are not affected.
    Interface_Static.SetCVal_s("write.step.unit", "MM")


def write_assembly_step(assy, path):
    from cadquery.occ_impl.exporters.assembly import exportAssembly

    if not exportAssembly(assy, path):
        raise RuntimeError(f"assembly export failed for {path}")


# --------------------------------------------------------------------------------------
# Parts
# --------------------------------------------------------------------------------------

def make_box_holes_fillets():
    import cadquery as cq

    return (cq.Workplane("XY").box(40, 30, 15)
            .edges("|Z").fillet(4)
            .faces(">Z").edges().fillet(1.5)
            .faces(">Z").workplane().rarray(24, 14, 2, 2).hole(5)
            .val())


def make_cylinder():
    import cadquery as cq

    return cq.Solid.makeCylinder(10, 30)


def make_rod():
    import cadquery as cq

    return cq.Solid.makeCylinder(3, 1200)


def make_cone():
    import cadquery as cq

    return cq.Solid.makeCone(10, 0, 20)


def make_sphere():
    import cadquery as cq

    # Full sphere: latitude -90..90 (Solid.makeSphere's default is a hemisphere).
    return cq.Solid.makeSphere(10, angleDegrees1=-90, angleDegrees2=90, angleDegrees3=360)


def make_torus():
    import cadquery as cq

    return cq.Solid.makeTorus(20, 5)


def make_loft_bspline():
    import cadquery as cq

    v = cq.Vector
    circle = cq.Wire.makeCircle(10, v(0, 0, 0), v(0, 0, 1))
    spline = cq.Wire.assembleEdges([cq.Edge.makeSpline(
        [v(8, 0, 25), v(0, 12, 25), v(-9, 3, 25), v(-6, -8, 25), v(5, -9, 25)], periodic=True)])
    rect = cq.Wire.makePolygon(
        [v(-7, -5, 45), v(7, -5, 45), v(7, 5, 45), v(-7, 5, 45)], close=True)
    return cq.Solid.makeLoft([circle, spline, rect], True)


def make_revolved_holes():
    import cadquery as cq

    # Half profile in the XZ plane (x = radius), revolved about Z: a flanged sleeve with a
    # conical transition.
    profile = [(8, 0), (22, 0), (22, 5), (13, 5), (11, 10), (11, 32), (8, 32)]
    body = (cq.Workplane("XZ").polyline(profile).close()
            .revolve(360, (0, 0, 0), (0, 1, 0)).val())
    holes = []
    # Radial holes through the sleeve wall, at two heights and several angles.
    for z, r, angles in ((20.0, 2.0, (0, 90)), (27.0, 1.5, (45,))):
        for a in angles:
            d = cq.Vector(math.cos(math.radians(a)), math.sin(math.radians(a)), 0)
            holes.append(cq.Solid.makeCylinder(r, 60, cq.Vector(0, 0, z) - d * 30, d))
    # Axial holes through the flange.
    for a in range(0, 360, 60):
        c = cq.Vector(17.5 * math.cos(math.radians(a)), 17.5 * math.sin(math.radians(a)), -1)
        holes.append(cq.Solid.makeCylinder(1.6, 8, c, cq.Vector(0, 0, 1)))
    return body.cut(*holes).clean()


def make_cylinder_cross_holes():
    import cadquery as cq

    body = cq.Solid.makeCylinder(10, 40)
    # Two perpendicular holes through the axis at the same height (they intersect each
    # other), of different radii so the intersection curves are not singular.
    hx = cq.Solid.makeCylinder(3, 30, cq.Vector(-15, 0, 20), cq.Vector(1, 0, 0))
    hy = cq.Solid.makeCylinder(2.5, 30, cq.Vector(0, -15, 20), cq.Vector(0, 1, 0))
    return body.cut(hx, hy).clean()


def make_assembly_colours():
    import cadquery as cq

    plate = (cq.Workplane("XY").box(60, 30, 5)
             .faces(">Z").workplane().pushPoints([(-20, 0), (20, 0)]).hole(6)
             .val())
    pin = (cq.Workplane("XY").circle(2.9).extrude(15)
           .faces(">Z").edges().chamfer(0.5)
           .val())
    assy = cq.Assembly(name="pinned_plate")
    assy.add(plate, name="plate", color=cq.Color(0.80, 0.35, 0.10, 1.0))
    # The same Shape object added twice => one product, two NEXT_ASSEMBLY_USAGE_OCCURRENCEs.
    for i, x in enumerate((-20.0, 20.0)):
        assy.add(pin, name=f"pin_{i + 1}", color=cq.Color(0.20, 0.50, 0.85, 1.0),
                 loc=cq.Location(cq.Vector(x, 0, -5)))
    return assy


def make_assembly_parts():
    """A rack of 60 distinct parts in 6 sub-assemblies (rows), plus one bolt placed 6 times:
    plates with holes and fillets, bushings with chamfers and stepped shafts, sized per index so
    that no two are alike."""
    import cadquery as cq

    def part(k):
        kind = k % 3
        a = 1.0 + 0.05 * k
        if kind == 0:
            holes = 1 + k % 4
            w = (cq.Workplane("XY").box(20 * a, 12 * a, 3 + k % 3)
                 .edges("|Z").fillet(1 + 0.05 * k))
            return (w.faces(">Z").workplane()
                    .rarray(12 * a / holes, 1, holes, 1).hole(1.5 + 0.1 * (k % 5)).val())
        if kind == 1:
            return (cq.Workplane("XY").circle(5 * a).circle(2 + 0.1 * (k % 7)).extrude(8 + k % 5)
                    .faces(">Z").edges().chamfer(0.5).val())
        return (cq.Workplane("XY").circle(3 * a).extrude(6)
                .faces(">Z").workplane().circle(2 * a).extrude(6 + k % 4)
                .faces(">Z").edges().fillet(0.5).val())

    bolt = (cq.Workplane("XY").polygon(6, 8).extrude(3)
            .faces(">Z").workplane().circle(2).extrude(12).val())
    rack = cq.Assembly(name="rack")
    for row in range(6):
        sub = cq.Assembly(name=f"row_{row}")
        for i in range(10):
            k = row * 10 + i
            sub.add(part(k), name=f"part_{k:02d}", loc=cq.Location(cq.Vector(i * 40.0, 0, 0)),
                    color=cq.Color(0.2 + 0.6 * (k % 2), 0.4, 0.8 - 0.5 * (k % 3) / 2, 1.0))
        rack.add(sub, name=f"row_{row}", loc=cq.Location(cq.Vector(0, row * 40.0, 0)))
        rack.add(bolt, name=f"bolt_{row}", loc=cq.Location(cq.Vector(-30.0, row * 40.0, 0)))
    return rack


def check_assembly_parts(path):
    with open(path, "rb") as fh:
        data = fh.read()
    n = data.count(b"NEXT_ASSEMBLY_USAGE_OCCURRENCE")
    if n < 72:
        raise RuntimeError(f"{path}: expected at least 72 NEXT_ASSEMBLY_USAGE_OCCURRENCE, found {n}")


def make_inches():
    import cadquery as cq

    # 2 x 1 x 0.5 inch plate with a 1/4 inch hole, modelled in mm.
    return (cq.Workplane("XY").box(50.8, 25.4, 12.7)
            .faces(">Z").workplane().hole(6.35)
            .val())


def check_inches(path):
    with open(path, "rb") as fh:
        data = fh.read()
    if b"CONVERSION_BASED_UNIT" not in data or b"INCH" not in data:
        raise RuntimeError(f"{path}: expected CONVERSION_BASED_UNIT('INCH', ...) in the file")


def check_assembly(path):
    with open(path, "rb") as fh:
        data = fh.read()
    n = data.count(b"NEXT_ASSEMBLY_USAGE_OCCURRENCE")
    if n < 3:
        raise RuntimeError(f"{path}: expected 3 NEXT_ASSEMBLY_USAGE_OCCURRENCE, found {n}")
    if b"COLOUR_RGB" not in data:
        raise RuntimeError(f"{path}: expected COLOUR_RGB entities")


# (file name, description, builder, kind, post-check)
FIXTURES = [
    ("box_holes_fillets.step", "40x30x15 mm box, vertical edges filleted R4, top edges R1.5, "
     "four 5 mm through holes", make_box_holes_fillets, "shape", None),
    ("cylinder.step", "cylinder R10 x 30 mm", make_cylinder, "shape", None),
    ("rod.step", "rod R3 x 1200 mm: its cylinder meshes in needles from end to end",
     make_rod, "shape", None),
    ("cone.step", "cone R10 x 20 mm with apex (pole)", make_cone, "shape", None),
    ("sphere.step", "full sphere R10 mm (poles, seam)", make_sphere, "shape", None),
    ("torus.step", "torus R20 r5 mm (doubly periodic)", make_torus, "shape", None),
    ("loft_bspline.step", "loft circle R10 -> periodic spline -> 14x10 rectangle, "
     "B-spline side faces", make_loft_bspline, "shape", None),
    ("revolved_holes.step", "revolved flanged sleeve (cylinders, cone, planes) with radial "
     "holes through the wall and six axial flange holes", make_revolved_holes, "shape", None),
    ("cylinder_cross_holes.step", "cylinder R10 x 40 mm with intersecting perpendicular cross "
     "holes R3 (X) and R2.5 (Y) at mid height", make_cylinder_cross_holes, "shape", None),
    ("assembly_colours.step", "assembly: orange plate + blue pin used twice (3 instances, "
     "NEXT_ASSEMBLY_USAGE_OCCURRENCE, COLOUR_RGB)", make_assembly_colours, "assembly",
     check_assembly),
    ("assembly_parts.step", "rack: 60 distinct parts (plates, bushings, shafts) in 6 "
     "sub-assemblies plus one bolt placed 6 times", make_assembly_parts, "assembly",
     check_assembly_parts),
    ("inches.step", "2x1x0.5 inch plate with a 1/4 inch hole, length unit INCH "
     "(CONVERSION_BASED_UNIT)", make_inches, "inch", check_inches),
]


def is_up_to_date(path, script_mtime):
    return os.path.isfile(path) and os.path.getmtime(path) >= script_mtime


def build_fixture(outdir, name, builder, kind, check):
    path = os.path.join(outdir, name)
    tmp = path + ".tmp"
    obj = builder()
    if kind == "assembly":
        write_assembly_step(obj, tmp)
    else:
        if hasattr(obj, "isValid") and not obj.isValid():
            raise RuntimeError(f"{name}: generated shape is not valid")
        write_shape_step(obj, tmp, unit="INCH" if kind == "inch" else "MM")
    pin_header_timestamp(tmp)
    if check:
        check(tmp)
    os.replace(tmp, path)
    return path


def write_manifest(outdir):
    import cadquery as cq

    files = []
    for name, desc, _builder, _kind, _check in FIXTURES:
        path = os.path.join(outdir, name)
        if os.path.isfile(path):
            files.append({"file": name, "description": desc, "bytes": os.path.getsize(path)})
    manifest = {"generator": "scripts/gen_fixtures.py", "cadquery": cq.__version__,
                "files": files}
    tmp = os.path.join(outdir, "fixtures.json.tmp")
    with open(tmp, "w") as fh:
        json.dump(manifest, fh, indent=2)
        fh.write("\n")
    os.replace(tmp, os.path.join(outdir, "fixtures.json"))


def parse_args(argv):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("outdir", nargs="?", help="output directory (created if missing)")
    p.add_argument("--force", action="store_true", help="regenerate every file")
    p.add_argument("--only", nargs="+", metavar="NAME", help="generate only these files")
    p.add_argument("--list", action="store_true", help="list the fixtures and exit")
    args = p.parse_args(argv)
    if not args.list and not args.outdir:
        p.error("OUTDIR is required")
    return args


def main(argv=None):
    args = parse_args(sys.argv[1:] if argv is None else argv)
    if args.list:
        for name, desc, *_ in FIXTURES:
            print(f"{name}\t{desc}")
        return 0
    ensure_cadquery(__file__)
    os.makedirs(args.outdir, exist_ok=True)
    script_mtime = os.path.getmtime(os.path.abspath(__file__))
    wanted = set(args.only or [n for n, *_ in FIXTURES])
    unknown = wanted - {n for n, *_ in FIXTURES}
    if unknown:
        sys.exit(f"error: unknown fixture(s): {', '.join(sorted(unknown))}")
    t_all = time.perf_counter()
    built = 0
    failures = 0
    manifest_path = os.path.join(args.outdir, "fixtures.json")
    for name, _desc, builder, kind, check in FIXTURES:
        if name not in wanted:
            continue
        path = os.path.join(args.outdir, name)
        if not args.force and is_up_to_date(path, script_mtime):
            continue
        t0 = time.perf_counter()
        try:
            build_fixture(args.outdir, name, builder, kind, check)
        except Exception as exc:  # report every failing fixture, not just the first
            failures += 1
            print(f"FAILED {name}: {exc}", file=sys.stderr)
            continue
        built += 1
        print(f"wrote {path} ({os.path.getsize(path)} bytes, {time.perf_counter() - t0:.2f} s)")
    if built or not is_up_to_date(manifest_path, script_mtime):
        write_manifest(args.outdir)
    print(f"fixtures: {built} generated, {len(wanted) - built - failures} up to date, "
          f"{failures} failed ({time.perf_counter() - t_all:.1f} s) in {args.outdir}")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
