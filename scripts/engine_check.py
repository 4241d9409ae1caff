#!/usr/bin/env python3
"""Converts STEP files to GLB with cadto3d and loads every GLB in the real clients: the Khronos
validator (`gltf-validate`), Blender 3.4 headless (`blender-import --strict`) and assimp
(`assimp-check --strict`), from ../shared/tools (`setup --clients`). Prints one row per file and
a summary; writes the rows as JSON with --json.

    python3 scripts/engine_check.py ../shared/corpus target/fixtures [--jobs 2] [--out DIR]
        [--cadto3d target/release/cadto3d] [--json rows.json] [-- EXTRA CONVERT ARGS]

A tool that is not on PATH is reported as "-" in its columns (source
~/.cache/cadto3d-tools/env.sh first). Exit 1 when any file failed a check that ran.
"""
import argparse
import concurrent.futures
import json
import os
import re
import shutil
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from script_common import collect_files  # noqa: E402


def client_env():
    """The environment for the tools, without a version manager's interpreter first on PATH:
    pyenv's shim puts its own python3 there, and Blender's glTF importer then misses the system
    numpy that blender-import points it at."""
    env = dict(os.environ)
    env["PATH"] = os.pathsep.join(d for d in env.get("PATH", "").split(os.pathsep) if "/.pyenv/versions/" not in d)
    return env


def run(cmd, timeout):
    try:
        p = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, env=client_env())
        return p.returncode, p.stdout, p.stderr
    except subprocess.TimeoutExpired:
        return None, "", f"timed out after {timeout} s"


def read_json(path):
    try:
        with open(path) as f:
            return json.load(f)
    except (OSError, ValueError):
        return None


def check(step, args, extra):
    name = os.path.splitext(os.path.basename(step))[0]
    glb = os.path.join(args.out, name + ".glb")
    row = {"file": os.path.basename(step)}
    code, _, err = run([args.cadto3d, "convert", step, "-o", glb] + extra, args.timeout)
    row["convert_exit"] = code
    # 0: written; 3: written with faces that failed (each named in a warning); else fatal.
    if code not in (0, 3) or not os.path.isfile(glb):
        row["error"] = (err.strip().splitlines() or ["no output"])[-1]
        return row
    m = re.search(r"(\d+) triangles", err)
    row["triangles"] = int(m.group(1)) if m else None
    # A file without faces (a wireframe) gives a scene without meshes: Blender must still
    # import it, but not --strict (which asks for a triangle mesh), and assimp refuses any
    # scene without meshes, so it is not asked.
    row["empty"] = row["triangles"] == 0
    if shutil.which("gltf-validate"):
        code, out, err = run(["gltf-validate", glb], args.timeout)
        try:
            issues = json.loads(out)["issues"]
            row["validator"] = [issues["numErrors"], issues["numWarnings"]]
        except (ValueError, KeyError):
            row["validator"] = None
    if shutil.which("blender-import"):
        rep = os.path.join(args.out, name + ".blender.json")
        strict = [] if row["empty"] else ["--strict"]
        code, _, err = run(["blender-import", glb, "--json", rep] + strict, args.timeout)
        r = read_json(rep) or {}
        row["blender"] = {
            "ok": code == 0,
            "objects": r.get("object_count"),
            "meshes": r.get("mesh_count"),
            "triangles": r.get("total_triangles"),
            "materials": r.get("material_count"),
            "uvs": r.get("all_meshes_have_uvs"),
            "warnings": len(r.get("warnings") or []),
        }
        if code != 0:
            row["blender"]["error"] = (err.strip().splitlines() or [""])[-1]
    if shutil.which("assimp-check") and not row["empty"]:
        rep = os.path.join(args.out, name + ".assimp.json")
        code, _, err = run(["assimp-check", glb, "--strict", "--json", rep], args.timeout)
        r = read_json(rep) or {}
        row["assimp"] = {
            "ok": code == 0,
            "meshes": r.get("meshes"),
            "faces": r.get("faces"),
            "warnings": len(r.get("log_warnings") or []),
            "errors": len(r.get("log_errors") or []),
        }
        if code != 0:
            row["assimp"]["error"] = (err.strip().splitlines() or [""])[-1]
    return row


def failed(row):
    if "error" in row:
        return True
    v = row.get("validator", [0, 0])
    if v is None or v != [0, 0]:
        return True
    return any(not row[k]["ok"] for k in ("blender", "assimp") if k in row)


def main():
    argv = sys.argv[1:]
    extra = []
    if "--" in argv:
        i = argv.index("--")
        argv, extra = argv[:i], argv[i + 1 :]
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("inputs", nargs="+", help="STEP files or folders of them")
    ap.add_argument("--cadto3d", default=os.path.join("target", "release", "cadto3d"))
    ap.add_argument("--out", default=os.path.join("target", "engine_check"))
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--timeout", type=float, default=300.0, help="seconds per tool run")
    ap.add_argument("--json", help="write the rows here")
    args = ap.parse_args(argv)
    os.makedirs(args.out, exist_ok=True)
    files = collect_files(args.inputs)
    missing = [t for t in ("gltf-validate", "blender-import", "assimp-check") if not shutil.which(t)]
    if missing:
        print(f"not on PATH (shown as -): {', '.join(missing)}", file=sys.stderr)
    with concurrent.futures.ThreadPoolExecutor(max_workers=max(1, args.jobs)) as ex:
        rows = list(ex.map(lambda f: check(f, args, extra), files))
    fmt = "{:<48} {:>9} {:>18} {:>28} {:>14}"
    print(fmt.format("file", "validator", "blender", "objects/meshes/mats/UVs", "assimp"))
    for r in rows:
        if "error" in r:
            print(f"{r['file']:<48} convert failed: {r['error']}")
            continue
        v = r.get("validator")
        vs = "-" if "validator" not in r else ("?" if v is None else f"{v[0]}/{v[1]}")
        b = r.get("blender")
        bs = "-" if b is None else ("ok" if b["ok"] else "FAIL " + b.get("error", "")[:12])
        bd = "-" if b is None else f"{b['objects']}/{b['meshes']}/{b['materials']}/{'yes' if b['uvs'] else 'no'}"
        a = r.get("assimp")
        as_ = "-" if a is None else ("ok" if a["ok"] else "FAIL") + f" w{a['warnings']} e{a['errors']}"
        if r.get("empty"):
            as_ = "(no meshes)"
        print(fmt.format(r["file"][:48], vs, bs, bd, as_))
    bad = [r["file"] for r in rows if failed(r)]
    print(f"\n{len(rows)} files: {len(rows) - len(bad)} pass every check that ran, {len(bad)} do not")
    for f in bad:
        print(f"  {f}")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(rows, f, indent=1)
    sys.exit(1 if bad else 0)


if __name__ == "__main__":
    main()
