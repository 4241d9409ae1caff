#!/usr/bin/env python3
"""cadto3d's atlases against xatlas on the same meshes, one core each, in the same run.

For every STEP file, one after the other on CPU 0:
1. `cadto3d convert FILE --report` with RAYON_NUM_THREADS=1: the report's UV seconds (the whole
   UV stage: charts, flattening, packing, a long part's split and second unwrap, the report's
   gap measure), its triangles, charts and per-part utilisation (the fraction of [0,1]² the
   charts cover; parts whose unwrap failed are left out);
2. `cadto3d convert FILE --uv off`: the same tessellation without atlases, read back from the
   GLB, each glTF mesh (a part) welded by exact position, the input xatlas is given (two items
   of a part that touch at a vertex are joined there, which ours never are);
3. xatlas (the `xatlas` package of PyPI, https://github.com/jpcy/xatlas) on each of those meshes
   in a child process of its own (xatlas can crash on a mesh: that file is then reported as
   failed, and the others go on), packed onto one 1024² page with at least our gutter between
   charts (`padding` half of ours rounded up, no bilinear border: xatlas dilates both charts of
   a pair), rotations on, at the largest texels per unit that fits one page (see
   `xatlas_worker`; xatlas shrinks a chart wider than the page, so for a part that is one big
   chart the scale found overstates what fits), timed from `add_mesh` to the end of `generate`
   on that run. That run comes after the bisection's runs on the same mesh in a warm process,
   where ours is one conversion.

A part whose charts fit no 1024² page at any scale tried is counted in the `unfit` column, has no
utilisation, and is timed at xatlas's own estimate of the scale. Utilisation is the same measure
for both: the triangles' (u,v) area in the unit square, the mean over parts weighted by
triangles (what `uv_figures` reports). Each side's seconds per 100k triangles are over its own
triangle count (an atlas of cadto3d's may split a long part's triangles for packing, see
`triangles_added`).

The same-run ratio (`ours / xatlas`) is the figure to quote on a shared machine whose speed
moves by a third from one hour to the next: both sides see the same minutes.

Needs `pip install xatlas numpy` in the python that runs it (this script re-runs itself with the
project venv's python, `~/.cache/cadto3d/venv` or CADTO3D_VENV, when that has xatlas and this
one does not). Usage:

    python3 scripts/compare_xatlas.py ../shared/corpus target/fixtures [--padding 4] \
        [--cadto3d target/release/cadto3d] [--timeout 600] [--fit-steps 7] [--json rows.json]
"""

import argparse
import json
import math
import os
import statistics
import struct
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from script_common import collect_files, ensure_modules, read_json  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent


def on_cpu0():
    """Pins the calling process (a child, before exec) to CPU 0."""
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {0})


COMPONENTS = {5120: ("b", 1), 5121: ("B", 1), 5122: ("h", 2), 5123: ("H", 2), 5125: ("I", 4), 5126: ("f", 4)}
WIDTH = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4}


def glb_meshes(path):
    """Per glTF mesh, its primitives' triangles welded by exact position: (positions, faces), as
    numpy arrays (float64 n×3, uint32 m×3), scaled to a box diagonal of 1000. Node transforms are
    not applied (a part's atlas is in its own frame)."""
    import numpy as np

    data = Path(path).read_bytes()
    magic, _, _ = struct.unpack_from("<III", data, 0)
    if magic != 0x46546C67:
        raise ValueError(f"{path}: not a GLB")
    off, doc, binary = 12, None, b""
    while off < len(data):
        length, kind = struct.unpack_from("<II", data, off)
        chunk = data[off + 8 : off + 8 + length]
        if kind == 0x4E4F534A:
            doc = json.loads(chunk)
        elif kind == 0x004E4942:
            binary = chunk
        off += 8 + length
    if doc is None:
        raise ValueError(f"{path}: no JSON chunk")

    def accessor(i):
        a = doc["accessors"][i]
        view = doc["bufferViews"][a["bufferView"]]
        fmt, size = COMPONENTS[a["componentType"]]
        width = WIDTH[a["type"]]
        start = view.get("byteOffset", 0) + a.get("byteOffset", 0)
        stride = view.get("byteStride") or size * width
        dtype = np.dtype(fmt).newbyteorder("<")
        arr = np.ndarray((a["count"], width), dtype=dtype, buffer=binary, offset=start, strides=(stride, size))
        return arr.astype(np.float64)

    meshes = []
    for mesh in doc.get("meshes", []):
        pos_all, faces_all, base = [], [], 0
        for prim in mesh.get("primitives", []):
            if prim.get("mode", 4) != 4 or "indices" not in prim:
                continue
            pos = accessor(prim["attributes"]["POSITION"])
            idx = accessor(prim["indices"]).astype(np.int64).reshape(-1, 3)
            pos_all.append(pos)
            faces_all.append(idx + base)
            base += len(pos)
        if not faces_all:
            continue
        pos = np.concatenate(pos_all)
        faces = np.concatenate(faces_all)
        welded, inverse = np.unique(pos, axis=0, return_inverse=True)
        faces = inverse.reshape(-1)[faces]
        keep = (faces[:, 0] != faces[:, 1]) & (faces[:, 1] != faces[:, 2]) & (faces[:, 0] != faces[:, 2])
        # Metres put a small part's triangles under xatlas's float epsilons (it skips them as
        # zero-area: 10 of kcl_ball-bearing's parts came out without charts). Atlases do not
        # depend on the size, so each mesh goes to xatlas at a diagonal of 1000 about its box.
        low, high = welded.min(axis=0), welded.max(axis=0)
        diagonal = float(np.linalg.norm(high - low))
        welded = (welded - 0.5 * (low + high)) * (1000.0 / diagonal if diagonal > 0 else 1.0)
        meshes.append((welded, faces[keep].astype(np.uint32)))
    return meshes


def xatlas_pack(pos, faces, padding, texels_per_unit):
    """One xatlas atlas of the mesh at 1024² pages; returns it and its seconds."""
    import xatlas

    t = time.perf_counter()
    atlas = xatlas.Atlas()
    atlas.add_mesh(pos, faces)
    pack = xatlas.PackOptions()
    pack.resolution = 1024
    # Our padding is the whole gutter between two charts; xatlas dilates every chart by its
    # padding (and by one texel more with `bilinear`) before packing dilated against dilated,
    # so half of ours, without bilinear, leaves the same gutter.
    pack.padding = int(math.ceil(padding / 2.0))
    pack.bilinear = False
    pack.rotate_charts = True
    pack.texels_per_unit = texels_per_unit
    atlas.generate(pack_options=pack)
    return atlas, time.perf_counter() - t


def xatlas_worker(npz, padding, fit_steps, out_json):
    """In a child process: xatlas on every mesh of `npz`, one atlas per mesh; writes its figures.

    xatlas's own estimate of the texels per unit for a 1024² page packs onto an atlas of its own
    size, not onto the page (the bracket: 1021 × 1218 texels). So the atlas measured is the one
    at the largest texels per unit at which the charts still fit one 1024² page, found by
    bisection (`fit_steps` runs, after halving from a tenth of the bound until one fits), and
    its run is the time reported (`seconds`): charts, parametrisation and packing onto a full
    page, as ours. The run at xatlas's own estimate is reported too (`seconds_estimate`). Our
    time includes our own search for the scale; xatlas's does not include the bisection."""
    import numpy as np

    d = np.load(npz)
    rows = []
    for i in range(int(d["count"])):
        pos, faces = d[f"p{i}"].astype(np.float32), d[f"f{i}"]
        atlas, estimate_s = xatlas_pack(pos, faces, padding, 0.0)
        charts = int(atlas.chart_count)
        # 3D area × texels² = 1024² cannot fit (the gutters need room): the upper bound.
        v = pos[faces].astype(np.float64)
        area3d = float(np.linalg.norm(np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0]), axis=1).sum() / 2.0)
        hi = 1024.0 / max(area3d, 1e-30) ** 0.5
        lo, best = hi * 0.1, None
        for _ in range(8):
            trial = xatlas_pack(pos, faces, padding, lo)
            if trial[0].atlas_count == 1:
                best = trial
                break
            hi, lo = lo, lo * 0.5
        for _ in range(fit_steps if best is not None else 0):
            mid = (lo * hi) ** 0.5
            trial = xatlas_pack(pos, faces, padding, mid)
            if trial[0].atlas_count == 1:
                lo, best = mid, trial
            else:
                hi = mid
        utilisation, seconds = None, None
        if best is not None:
            page, seconds = best
            _, idx, uvs = page[0]
            tri = uvs[idx]
            a = tri[:, 1] - tri[:, 0]
            b = tri[:, 2] - tri[:, 0]
            area = float(np.abs(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]).sum() / 2.0)
            # (u,v) come normalised by the atlas's own width and height.
            utilisation = area * page.width * page.height / 1024.0**2
        rows.append({
            "triangles": int(len(faces)),
            "seconds": seconds,
            "seconds_estimate": estimate_s,
            "charts": charts,
            "fits": best is not None,
            "utilisation": utilisation,
        })
    Path(out_json).write_text(json.dumps(rows))


def run(cmd, timeout, env=None):
    try:
        p = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, env=env, preexec_fn=on_cpu0)
        return p.returncode, p.stderr[-500:]
    except subprocess.TimeoutExpired:
        return -9, "timeout"


def weighted(pairs):
    w = sum(n for n, _ in pairs)
    return sum(n * u for n, u in pairs) / w if w else float("nan")


def compare(step, args, work):
    """One file's row; `work` is a folder of its own (nothing of another file can be read back)."""
    stem = Path(step).name
    env = dict(os.environ, RAYON_NUM_THREADS="1")
    report, atlas_glb, plain_glb = work / f"{stem}.json", work / f"{stem}.uv.glb", work / f"{stem}.off.glb"
    rc, err = run([args.cadto3d, "convert", step, "-o", str(atlas_glb), "--report", str(report),
                   "--uv-padding", str(args.padding), "--progress", "off"], args.timeout, env)
    r = read_json(report)
    if r is None:
        return {"file": stem, "error": f"cadto3d convert failed ({rc}): {err.strip()[-200:]}"}
    parts = [p for p in r.get("parts", []) if p.get("uv") and p.get("triangles") and p["uv"].get("error") is None]
    ours = {
        "triangles": r.get("triangles"),
        "seconds": r.get("timings", {}).get("uv_s"),
        "charts": sum(p["uv"]["charts"] for p in parts),
        "utilisation": weighted([(p["triangles"], p["uv"]["utilisation"]) for p in parts]),
    }
    rc, err = run([args.cadto3d, "convert", step, "-o", str(plain_glb), "--uv", "off", "--progress", "off"],
                  args.timeout, env)
    if rc not in (0, 3) or not plain_glb.exists():
        return {"file": stem, "ours": ours, "error": f"cadto3d --uv off failed ({rc}): {err.strip()[-200:]}"}
    import numpy as np

    meshes = glb_meshes(plain_glb)
    npz = work / f"{stem}.npz"
    arrays = {"count": np.array(len(meshes))}
    for i, (p, f) in enumerate(meshes):
        arrays[f"p{i}"], arrays[f"f{i}"] = p, f
    np.savez(npz, **arrays)
    out = work / f"{stem}.xatlas.json"
    rc, err = run([sys.executable, os.path.abspath(__file__), "--worker", str(npz), str(args.padding),
                   str(args.fit_steps), str(out)],
                  args.timeout)
    rows = read_json(out)
    if rc != 0 or rows is None:
        return {"file": stem, "ours": ours, "error": f"xatlas failed ({rc}): {err.strip()[-200:]}"}
    paged = [x for x in rows if x["utilisation"] is not None]
    theirs = {
        "triangles": sum(x["triangles"] for x in rows),
        # A part that fits no page is timed at xatlas's own estimate.
        "seconds": sum(x["seconds"] if x["fits"] else x["seconds_estimate"] for x in rows),
        "seconds_estimate": sum(x["seconds_estimate"] for x in rows),
        "charts": sum(x["charts"] for x in rows),
        "unfit": sum(not x["fits"] for x in rows),
        "utilisation": weighted([(x["triangles"], x["utilisation"]) for x in paged]),
    }
    return {"file": stem, "ours": ours, "xatlas": theirs}


def per_100k(side):
    return side["seconds"] / side["triangles"] * 1e5 if side.get("triangles") and side.get("seconds") is not None else float("nan")


def main():
    if len(sys.argv) > 1 and sys.argv[1] == "--worker":
        xatlas_worker(sys.argv[2], float(sys.argv[3]), int(sys.argv[4]), sys.argv[5])
        return
    ensure_modules(__file__, ["numpy", "xatlas"], "pip install xatlas numpy")
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("inputs", nargs="+", help="STEP files or folders of them")
    ap.add_argument("--padding", type=float, default=4.0, help="gutter between charts, texels at 1024² (default 4)")
    ap.add_argument("--cadto3d", default=str(ROOT / "target" / "release" / "cadto3d"))
    ap.add_argument("--timeout", type=float, default=600.0, help="seconds per run of either tool")
    ap.add_argument("--fit-steps", type=int, default=7,
                    help="bisection steps per part for the scale that fills one 1024² page, after halving from a "
                         "tenth of the bound until one fits (default 7)")
    ap.add_argument("--json", help="write the rows here")
    args = ap.parse_args()
    if not os.path.isfile(args.cadto3d):
        sys.exit(f"error: no cadto3d binary at {args.cadto3d} (cargo build --release -p cadto3d)")
    files = collect_files(args.inputs)
    head = f"{'file':<44} {'tris':>7} {'ours_s':>7} {'xat_s':>7} {'ours/100k':>9} {'xat/100k':>9} {'ratio':>6} " \
           f"{'util':>6} {'xutil':>6} {'charts':>6} {'xcharts':>7} {'unfit':>5}"
    print(head)
    rows = []
    with tempfile.TemporaryDirectory(prefix="cadto3d-xatlas-") as tmp:
        for k, step in enumerate(files):
            work = Path(tmp) / str(k)
            work.mkdir()
            try:
                row = compare(step, args, work)
            except Exception as e:  # a GLB or report this script cannot read: that file fails
                row = {"file": Path(step).name, "error": f"{type(e).__name__}: {e}"}
            rows.append(row)
            o, x = row.get("ours"), row.get("xatlas")
            if not o or not x:
                print(f"{row['file']:<44} {row.get('error', '')}")
                continue
            if not o["triangles"] or not x["triangles"]:
                print(f"{row['file']:<44} no triangles")
                continue
            a, b = per_100k(o), per_100k(x)
            print(f"{row['file']:<44} {o['triangles']:>7} {o['seconds']:>7.3f} {x['seconds']:>7.3f} {a:>9.3f} {b:>9.3f} "
                  f"{a / b:>6.3f} {o['utilisation']:>6.3f} {x['utilisation']:>6.3f} {o['charts']:>6} {x['charts']:>7} "
                  f"{x['unfit']:>5}", flush=True)
    both = [r for r in rows if r.get("ours") and r.get("xatlas") and r["ours"]["triangles"] and r["xatlas"]["triangles"]]
    if both:
        def total(side, key="seconds"):
            return sum(r[side][key] for r in both) / sum(r[side]["triangles"] for r in both) * 1e5

        ratios = [per_100k(r["ours"]) / per_100k(r["xatlas"]) for r in both]
        print(f"\n{len(both)} of {len(rows)} files with triangles and both atlases")
        print(f"seconds per 100k triangles, all files together: ours {total('ours'):.3f}, xatlas {total('xatlas'):.3f}, "
              f"ratio {total('ours') / total('xatlas'):.3f}")
        print(f"per-file ratio ours/xatlas: median {statistics.median(ratios):.3f}, max {max(ratios):.3f}")
        print(f"xatlas at its own estimate of the scale (an atlas of its own size): "
              f"{total('xatlas', 'seconds_estimate'):.3f} s per 100k")
        for key in ("utilisation", "charts"):
            ours = [r["ours"][key] for r in both if r["ours"][key] == r["ours"][key]]
            theirs = [r["xatlas"][key] for r in both if r["xatlas"][key] == r["xatlas"][key]]
            if ours and theirs:
                print(f"{key}: median ours {statistics.median(ours):.3f}, xatlas {statistics.median(theirs):.3f}")
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
