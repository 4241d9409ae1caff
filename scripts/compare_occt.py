#!/usr/bin/env python3
"""cadto3d against OpenCascade on a folder of STEP files, both judged by `occt_ref check`.

For every file: `cadto3d convert` at the chord and angle given, `occt_ref mesh` (OpenCascade 7.9
BRepMesh) at the same nominal linear and angular deflection, then `occt_ref check` on both
outputs. Prints one row per file and a summary: triangles, max and mean deviation from the exact
B-rep (as a multiple of the chord), watertightness (exact weld and manifold3d), flipped
triangles, area and volume error, and time (mesh, and the whole conversion against OCCT's read
plus mesh), with the ratios. Our mesh time is the report's prepare + edges + faces + weld; the
preparation (surfaces' domains, edges' ranges and start feet) was left out before stop 23, when
it held little, so mesh-time ratios from before then are not comparable.

Both meshes are judged with the same `--boundary-tests` cap on the judge's classifications near
face edges.

`--equal-deviation` re-meshes with OpenCascade at a deflection scaled so that its measured max
deviation matches ours (two secant steps), and compares triangle counts there (acceptance 4 of
the convert issue).

The tools come from ../shared/tools (run its `setup` once; `source ~/.cache/cadto3d-tools/env.sh`
puts them on PATH). Usage:

    python3 scripts/compare_occt.py ../shared/corpus target/fixtures --chord-mm 0.05 --angle 20 \
        [--equal-deviation] [--jobs 2] [--boundary-tests N] [--out target/compare] [--json summary.json]
"""

import argparse
import concurrent.futures
import json
import math
import os
import shutil
import statistics
import subprocess
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from script_common import collect_files, read_json  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent


def run(cmd, timeout):
    t = time.perf_counter()
    try:
        p = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
        return p.returncode, time.perf_counter() - t, p.stderr[-2000:]
    except subprocess.TimeoutExpired:
        return -9, time.perf_counter() - t, "timeout"


def judge(occt_ref, mesh, step, out_json, args):
    rc, _, err = run([occt_ref, "check", str(mesh), "--step", str(step), "--json", str(out_json),
                      "--max-boundary-tests", str(args.boundary_tests)], args.timeout)
    d = read_json(out_json)
    if d is None:
        return {"error": f"check failed ({rc}): {err.strip()[-200:]}"}
    w = d.get("watertight", {})
    dev = d.get("deviation", {}).get("mesh_to_brep", {})
    q = d.get("quality", {})
    return {
        "max": dev.get("max"),
        "mean": dev.get("mean"),
        "watertight": w.get("exact_weld", {}).get("watertight"),
        "manifold3d": w.get("manifold3d", {}).get("manifold"),
        "nonmanifold": w.get("exact_weld", {}).get("nonmanifold_edges"),
        "flipped": q.get("flipped_triangles"),
        "area_err": d.get("area", {}).get("rel_error"),
        "volume_err": d.get("volume", {}).get("rel_error"),
        # OpenCascade's own reading of the solid inside out (a negative B-rep volume) while the
        # mesh encloses a positive one: the judge's reference normals point inward, and its flip
        # count is against them (occt_nist_ftc_08's tessellated solid: 3363 of its 3370
        # triangles "flipped", OpenCascade's own mesh of it at volume -386 942 mm³, ours +386 942)
        "reference_inverted": (d.get("volume", {}).get("exact") or 0) < 0 < (d.get("volume", {}).get("mesh") or 0),
    }


def occt_mesh(occt_ref, step, deflection, angle_rad, out_glb, out_json, timeout):
    rc, wall, err = run(
        [occt_ref, "mesh", str(step), "--linear-deflection", repr(deflection), "--angular-deflection",
         repr(angle_rad), "--out", str(out_glb), "--json", str(out_json)], timeout)
    d = read_json(out_json)
    if d is None or not d.get("ok", True):
        return None
    return d


def one(step, args, occt_ref, cadto3d):
    name = step.name
    out = Path(args.out) / step.stem
    out.mkdir(parents=True, exist_ok=True)
    row = {"file": name}
    ours_glb, ours_rep = out / "cadto3d.glb", out / "cadto3d.report.json"
    rc, wall, err = run([cadto3d, "convert", str(step), "-o", str(ours_glb), "--chord", f"{args.chord_mm}mm",
                         "--angle", str(args.angle), "--report", str(ours_rep), "--progress", "off"], args.timeout)
    rep = read_json(ours_rep)
    row["ours_rc"] = rc
    if rep is None:
        row["error"] = f"cadto3d failed ({rc}): {err.strip()[-300:]}"
        return row
    t = rep["timings"]
    row["ours"] = {
        "triangles": rep["triangles_placed"],
        "faces": rep["faces"],
        "faces_meshed": rep["faces_meshed"],
        # The preparation (surfaces' domains, edges' ranges and start feet) is meshing work
        # done once per model; OpenCascade's BRepMesh time holds all of its own.
        "mesh_s": t.get("prepare_s", 0.0) + t["edges_s"] + t["faces_s"] + t["weld_s"],
        "total_s": wall,
    }
    row["ours"].update(judge(occt_ref, ours_glb, step, out / "cadto3d.check.json", args))
    # OpenCascade works in millimetres after its unit conversion.
    angle = math.radians(args.angle)
    d = occt_mesh(occt_ref, step, args.chord_mm, angle, out / "occt.glb", out / "occt.json", args.timeout)
    if d is None:
        row["occt_error"] = "occt_ref mesh failed"
        return row
    row["occt"] = {
        "triangles": d.get("triangles"),
        "mesh_s": d.get("mesh_s_parallel", d.get("mesh_s")),
        "total_s": (d.get("read_s") or 0) + (d.get("mesh_s_parallel", d.get("mesh_s")) or 0),
        "deflection": args.chord_mm,
    }
    row["occt"].update(judge(occt_ref, out / "occt.glb", step, out / "occt.check.json", args))
    if args.equal_deviation and row["ours"].get("max") and row["occt"].get("max"):
        # Secant on log(deflection) → log(max deviation), aiming at our max deviation.
        target = row["ours"]["max"]
        pts = [(args.chord_mm, row["occt"]["max"], row["occt"]["triangles"])]
        defl = args.chord_mm * target / max(row["occt"]["max"], 1e-12)
        for k in range(2):
            d2 = occt_mesh(occt_ref, step, defl, angle, out / f"occt_eq{k}.glb", out / f"occt_eq{k}.json", args.timeout)
            if d2 is None:
                break
            j = judge(occt_ref, out / f"occt_eq{k}.glb", step, out / f"occt_eq{k}.check.json", args)
            if not j.get("max"):
                break
            pts.append((defl, j["max"], d2.get("triangles")))
            (d0, m0, _), (d1, m1, _) = pts[-2], pts[-1]
            if abs(math.log(m1 / target)) < 0.05 or m1 == m0:
                break
            slope = (math.log(m1) - math.log(m0)) / (math.log(d1) - math.log(d0)) if d1 != d0 else 1.0
            slope = slope if slope > 0.2 else 1.0
            defl = d1 * math.exp(math.log(target / m1) / slope)
        best = min(pts, key=lambda p: abs(math.log(p[1] / target)))
        row["occt_equal"] = {"deflection": best[0], "max": best[1], "triangles": best[2]}
    return row


def fmt(x, spec):
    return format(x, spec) if isinstance(x, (int, float)) and x is not None else "-"


def yn(x):
    return {True: "yes", False: "NO"}.get(x, "-")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("inputs", nargs="+")
    ap.add_argument("--chord-mm", type=float, default=0.05)
    ap.add_argument("--angle", type=float, default=20.0, help="degrees")
    ap.add_argument("--equal-deviation", action="store_true")
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--timeout", type=float, default=900)
    ap.add_argument("--boundary-tests", type=int, default=200000,
                    help="occt_ref check's cap on trimmed-face classifications near edges (its own default, "
                         "20000, leaves points near edges unverified on files with many faces: a vertex of "
                         "assembly_parts measured 0.1 mm off there, 0.048 with 2 000 000)")
    ap.add_argument("--out", default=str(ROOT / "target" / "compare"))
    ap.add_argument("--json", help="write all rows and the summary here")
    ap.add_argument("--cadto3d", default=str(ROOT / "target" / "release" / "cadto3d"))
    args = ap.parse_args()
    occt_ref = shutil.which("occt_ref")
    if not occt_ref:
        sys.exit("occt_ref not on PATH: run ../shared/tools/setup and source ~/.cache/cadto3d-tools/env.sh")
    if not os.path.exists(args.cadto3d):
        sys.exit(f"{args.cadto3d} missing: cargo build --release -p cadto3d")
    files = [Path(f) for f in collect_files(args.inputs)]
    rows = []
    with concurrent.futures.ThreadPoolExecutor(max_workers=max(1, args.jobs)) as ex:
        for row in ex.map(lambda f: one(f, args, occt_ref, args.cadto3d), files):
            rows.append(row)
            print_row(row, args.chord_mm)
            sys.stdout.flush()
    summary = summarize(rows, args.chord_mm)
    print()
    for k, v in summary.items():
        print(f"{k}: {v}")
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"chord_mm": args.chord_mm, "angle_deg": args.angle, "rows": rows, "summary": summary}, f,
                      indent=1)


HEADER = False


def flips(judged):
    """The judge's flipped count, marked `!` where its reference is inside out."""
    return fmt(judged.get("flipped"), "d") + ("!" if judged.get("reference_inverted") else "")


def print_row(r, chord):
    global HEADER
    if not HEADER:
        print(f"{'file':44} {'tris':>8} {'occt':>8} {'max/c':>6} {'occt':>6} {'mean/c':>6} {'wt':>3} {'m3d':>3} "
              f"{'occt wt':>7} {'flip':>5} {'area%':>7} {'vol%':>7} {'mesh s':>7} {'occt s':>7} {'ratio':>6} "
              f"{'faces':>9} {'eq tris':>8}")
        HEADER = True
    o, c = r.get("ours", {}), r.get("occt", {})
    if "error" in r:
        print(f"{r['file'][:44]:44} ERROR {r['error']}")
        return
    ratio = o["mesh_s"] / c["mesh_s"] if c.get("mesh_s") else None
    pct = lambda x: fmt(100 * x, "+.3f") if isinstance(x, (int, float)) else "-"  # noqa: E731
    eq = r.get("occt_equal", {}).get("triangles")
    print(f"{r['file'][:44]:44} {o['triangles']:>8} {fmt(c.get('triangles'), 'd'):>8} "
          f"{fmt((o.get('max') or 0) / chord, '.3f'):>6} {fmt((c.get('max') or 0) / chord, '.3f'):>6} "
          f"{fmt((o.get('mean') or 0) / chord, '.3f'):>6} {yn(o.get('watertight')):>3} {yn(o.get('manifold3d')):>3} "
          f"{yn(c.get('watertight')):>7} {flips(o):>5} {pct(o.get('area_err')):>7} "
          f"{pct(o.get('volume_err')):>7} {fmt(o['mesh_s'], '.3f'):>7} {fmt(c.get('mesh_s'), '.3f'):>7} "
          f"{fmt(ratio, '.2f'):>6} {o['faces_meshed']:>4}/{o['faces']:<4} {fmt(eq, 'd'):>8}")


def summarize(rows, chord):
    ok = [r for r in rows if "ours" in r and "occt" in r]
    med = lambda xs: statistics.median(xs) if xs else None  # noqa: E731
    s = {
        "files": len(rows),
        "compared": len(ok),
        "faces meshed": f"{sum(r['ours']['faces_meshed'] for r in rows if 'ours' in r)}"
                        f"/{sum(r['ours']['faces'] for r in rows if 'ours' in r)}",
        "files with max deviation <= chord (ours)": sum(1 for r in ok if (r["ours"].get("max") or 0) <= chord * 1.0),
        "files with max deviation <= chord (occt)": sum(1 for r in ok if (r["occt"].get("max") or 0) <= chord * 1.0),
        "worst max deviation / chord (ours)": max(((r["ours"].get("max") or 0) / chord for r in ok), default=None),
        "not watertight (ours, exact weld)": [r["file"] for r in ok if r["ours"].get("watertight") is False],
        "flipped triangles (ours)": sum(r["ours"].get("flipped") or 0 for r in ok
                                        if not r["ours"].get("reference_inverted")),
        "files whose judge reference is inside out (flips marked !, not summed)":
            [r["file"] for r in ok if r["ours"].get("reference_inverted")],
        "median triangles ours/occt at equal nominal": med([r["ours"]["triangles"] / r["occt"]["triangles"]
                                                            for r in ok if r["occt"].get("triangles")]),
        "median mesh time ours/occt parallel": med([r["ours"]["mesh_s"] / r["occt"]["mesh_s"]
                                                    for r in ok if r["occt"].get("mesh_s")]),
        "total convert s (ours)": sum(r["ours"]["total_s"] for r in ok),
        "total read+mesh s (occt)": sum(r["occt"]["total_s"] for r in ok),
    }
    eq = [r for r in ok if r.get("occt_equal", {}).get("triangles")]
    if eq:
        s["median triangles ours/occt at equal measured deviation"] = med(
            [r["ours"]["triangles"] / r["occt_equal"]["triangles"] for r in eq])
    return s


if __name__ == "__main__":
    main()
