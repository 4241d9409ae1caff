#!/usr/bin/env python3
"""Where the judge's flipped triangles are: `occt_ref check`'s flip rule, reproduced, per face.

`occt_ref check` counts a triangle as flipped when its flat normal points against the normal of
every triangle of the judge's own fine OpenCascade tessellation near its centroid (within the
centroid's distance plus the mesh's deviation plus the reference tolerance). This script applies
the same rule to a GLB and prints the count, then the reference faces holding the most flipped
triangles: surface type, flipped of all triangles there, their area, how far their centroids lie
from the reference, the dot products, and one centroid (the judge's frame: the STEP's, in mm).

    python3 scripts/judge_flips.py MESH.glb FILE.step [--deviation D] [--top N]

`--deviation` is the mesh's max deviation from the B-rep in model units (the judge's
`mesh_to_brep.max`; the chord is a fair stand-in). It needs the judge's Python (numpy, OCP):
`~/.cache/cadto3d-tools/venv/bin/python` after `../shared/tools/setup`. A face with no surface
("nosurf") is a tessellated one, where OpenCascade's reading decides the reference normals (it
reads `occt_nist_ftc_08`'s tessellated solid inside out).
"""

import argparse
import collections
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("mesh")
    ap.add_argument("step")
    ap.add_argument("--deviation", type=float, default=0.5, help="mesh's max deviation, model units")
    ap.add_argument("--top", type=int, default=25, help="faces to list")
    ap.add_argument("--tools", default=os.path.join(HERE, "..", "..", "shared", "tools"),
                    help="folder holding occt_ref.py")
    args = ap.parse_args()
    sys.path.insert(0, args.tools)
    import numpy as np
    import occt_ref as o

    V, F, _uv, _info = o.load_mesh(args.mesh)
    shape = o.read_step(args.step, "caf")["shape"]
    props = o.exact_props(shape)
    bb = np.array(props["bbox"]).reshape(2, 3)
    diag = float(np.linalg.norm(bb[1] - bb[0]))
    V = o.apply_transform(V, o.choose_transform(V, props["bbox"], None, None))
    ref = o.BrepRef(shape, 1e-4 * diag, 0.2)
    tol_valid = 3.0 * ref.deflection + 1e-7 * diag
    a, b, c, cr, area2 = o.tri_geometry(V, F)
    good = area2 > 0
    cen = ((a + b + c) / 3)[good]
    nt = (cr / np.maximum(area2, 1e-300)[:, None])[good]
    dist, piece, _bary, _ = ref.index.query(cen)
    reach = min(args.deviation, 3 * tol_valid)
    qq, tt, _dd = ref.index.query_within(cen, dist + reach + tol_valid, group=ref.pfot)
    dots = np.full(len(cen), -np.inf)
    np.maximum.at(dots, qq, np.einsum("ij,ij->i", nt[qq], ref.ptri_n[tt]))
    dots = np.where(np.isfinite(dots), dots, np.einsum("ij,ij->i", nt, ref.ptri_n[piece]))
    flipped = dots < 0
    print(f"flipped {int(flipped.sum())} of {len(cen)} triangles with area; {int((~good).sum())} without")
    face = ref.pfot[piece]
    areas = 0.5 * area2[good]

    def kind(fi):
        try:
            return o.FaceSurf(ref.faces[fi]).typename
        except Exception:
            return "nosurf"

    for fi, n in collections.Counter(face[flipped].tolist()).most_common(args.top):
        m = flipped & (face == fi)
        every = face == fi
        print(f"face {fi:5d} {kind(fi):14s} flipped {n:5d} of {int(every.sum()):6d}, "
              f"area {areas[m].sum():.4g} of {areas[every].sum():.4g}; distance max {dist[m].max():.3g}; "
              f"dot min {dots[m].min():.3f} median {np.median(dots[m]):.3f}; e.g. centroid {cen[m][0]}")


if __name__ == "__main__":
    main()
