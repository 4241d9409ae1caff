#!/usr/bin/env python3
"""Write the small example part shipped with cadto3d: an L bracket with holes and fillets.

Usage:
    scripts/gen_example.py OUT.step [--thickness MM]

The committed examples/bracket.step was made with `scripts/gen_example.py examples/bracket.step`.
The part is an L-shaped angle bracket in millimetres: a base plate with two counterbored
mounting holes, an upright flange with two holes, a triangular gusset, and fillets
on the bend and the outer corners. The FILE_NAME time stamp is pinned so re-running gives the
same bytes. Needs cadquery; if it is not importable, the script re-runs itself with the
project venv's python (${CADTO3D_VENV:-~/.cache/cadto3d/venv}).
"""

import argparse
import os
import re
import sys

from script_common import ensure_cadquery

FIXED_TIMESTAMP = "2000-01-01T00:00:00"
MAX_BYTES = 100_000


def make_bracket(thickness):
    import cadquery as cq

    t = thickness
    width, base_len, height = 40.0, 50.0, 40.0
    # L profile in XZ, extruded along Y.
    body = (cq.Workplane("XZ")
            .polyline([(0, 0), (base_len, 0), (base_len, t), (t, t), (t, height), (0, height)])
            .close()
            .extrude(-width))
    # Inner bend fillet (the edge at x=t, z=t runs along Y), outer bend a larger radius.
    body = body.edges("|Y").edges(cq.selectors.NearestToPointSelector((t, width / 2, t))).fillet(4)
    body = body.edges("|Y").edges(cq.selectors.NearestToPointSelector((0, width / 2, 0))).fillet(4 + t)
    # Gusset in the middle.
    gusset = (cq.Workplane("XZ", origin=(0, width / 2 + t / 2, 0))
              .polyline([(t, t), (t + 22, t), (t, t + 22)]).close()
              .extrude(t))
    body = body.union(gusset)
    # Round the free corners of the base and the flange.
    body = body.edges("|Z").edges(">X").fillet(6)
    body = body.edges("|X").edges(">Z").fillet(6)
    # Base: two counterbored holes.
    body = (body.faces("<Z").workplane(centerOption="CenterOfBoundBox")
            .pushPoints([(8, 11), (8, -11)])
            .cboreHole(5.5, 9.5, 1.5))
    # Flange: two through holes.
    body = (body.faces("<X").workplane(centerOption="CenterOfBoundBox")
            .pushPoints([(-11, 5), (11, 5)]).hole(4.5))
    return body.val()


def write_step(shape, path):
    from OCP.IFSelect import IFSelect_RetDone
    from OCP.Interface import Interface_Static
    from OCP.STEPControl import STEPControl_AsIs, STEPControl_Writer

    writer = STEPControl_Writer()
    Interface_Static.SetCVal_s("write.step.schema", "AP214IS")
    Interface_Static.SetCVal_s("xstep.cascade.unit", "MM")
    Interface_Static.SetCVal_s("write.step.unit", "MM")
    if writer.Transfer(shape.wrapped, STEPControl_AsIs) != IFSelect_RetDone:
        raise RuntimeError("STEP transfer failed")
    tmp = path + ".tmp"
    if writer.Write(tmp) != IFSelect_RetDone:
        raise RuntimeError("STEP write failed")
    with open(tmp, "rb") as fh:
        data = fh.read()
    data = re.sub(rb"(FILE_NAME\s*\(\s*'(?:[^']|'')*'\s*,\s*')[^']*(')",
                  lambda m: m.group(1) + FIXED_TIMESTAMP.encode() + m.group(2), data, count=1)
    with open(tmp, "wb") as fh:
        fh.write(data)
    os.replace(tmp, path)


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("out", help="output STEP file")
    p.add_argument("--thickness", type=float, default=5.0, help="plate thickness in mm")
    args = p.parse_args()
    ensure_cadquery(__file__)
    shape = make_bracket(args.thickness)
    if not shape.isValid():
        sys.exit("error: the generated bracket is not a valid solid")
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    write_step(shape, args.out)
    size = os.path.getsize(args.out)
    print(f"wrote {args.out}: {size} bytes, {len(shape.Faces())} faces, "
          f"volume {shape.Volume():.1f} mm^3")
    if size > MAX_BYTES:
        print(f"warning: {args.out} is larger than {MAX_BYTES} bytes", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
