#!/usr/bin/env python3
"""Converts STEP files to GLB with cadto3d and loads every GLB in the real clients: the Khronos
validator (`gltf-validate`, from ../shared/tools/setup), Blender 3.4 headless
(`blender-import --strict`) and assimp (`assimp-check --strict`), both from `setup --clients`.
Prints one row per file and a summary; writes the rows as JSON with --json. Extra convert
arguments must keep one output file (not --lod-files).

    python3 scripts/engine_check.py ../shared/corpus target/fixtures [--jobs 2] [--out DIR]
        [--cadto3d target/release/cadto3d] [--json rows.json] [-- EXTRA CONVERT ARGS]

A tool that is not on PATH is reported as "-" in its columns (source
~/.cache/cadto3d-tools/env.sh first). A file written with faces that failed to mesh (convert's
exit 3) is marked and counted apart. Exit 1 when any file failed a check that ran.
"""
import argparse
import concurrent.futures
import json
import os
import shutil
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from script_common import collect_files, read_json  # noqa: E402


def client_env():
    """The environment for the tools, without a pyenv version's bin folder on PATH: a script run
    through pyenv's shim has that folder first, its python3 then shadows the system one inside
    blender-import, and Blender's glTF importer misses the system numpy."""
    env = dict(os.environ)
    env["PATH"] = os.pathsep.join(d for d in env.get("PATH", "").split(os.pathsep) if "/.pyenv/versions/" not in d)
    return env


CLIENT_ENV = client_env()


def run(cmd, timeout):
    try:
        p = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, env=CLIENT_ENV)
        return p.returncode, p.stdout, p.stderr
    except subprocess.TimeoutExpired:
        return None, "", f"timed out after {timeout} s"
    except OSError as e:
        return None, "", f"cannot run {cmd[0]}: {e}"


def fresh(path):
    """`path`, with any report an earlier run left there removed."""
    if os.path.exists(path):
        os.remove(path)
    return path


def check(step, args, extra):
    name = os.path.splitext(os.path.basename(step))[0]
    glb = os.path.join(args.out, name + ".glb")
    row = {"file": os.path.basename(step)}
    report = fresh(os.path.join(args.out, name + ".report.json"))
    if os.path.exists(glb):
        os.remove(glb)
    code, _, err = run([args.cadto3d, "convert", step, "-o", glb, "--report", report] + extra, args.timeout)
    row["convert_exit"] = code
    # 0: written; 3: written with faces that failed (each named in a warning); else fatal.
    if code not in (0, 3) or not os.path.isfile(glb):
        row["error"] = (err.strip().splitlines() or ["no output"])[-1]
        return row
    r = read_json(report) or {}
    row["faces"], row["triangles"] = r.get("faces"), r.get("triangles")
    # A file without faces (a wireframe) gives a scene without meshes: Blender must still
    # import it, but not --strict (which asks for a triangle mesh), and assimp refuses any
    # scene without meshes, so it is not asked.
    row["empty"] = row["faces"] == 0
    if shutil.which("gltf-validate"):
        code, out, err = run(["gltf-validate", glb], args.timeout)
        try:
            issues = json.loads(out)["issues"]
            row["validator"] = [issues["numErrors"], issues["numWarnings"]]
        except (ValueError, KeyError):
            row["validator"] = None
    if shutil.which("blender-import"):
        rep = fresh(os.path.join(args.out, name + ".blender.json"))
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
        rep = fresh(os.path.join(args.out, name + ".assimp.json"))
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
    stems = [os.path.splitext(os.path.basename(f))[0] for f in files]
    twice = sorted({n for n in stems if stems.count(n) > 1})
    if twice:
        sys.exit(f"error: the same file name in two folders would share one output: {', '.join(twice)}")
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
        uvs = {True: "yes", False: "no"}.get(b["uvs"], "?") if b else "?"
        bd = "-" if b is None else f"{b['objects']}/{b['meshes']}/{b['materials']}/{uvs}"
        a = r.get("assimp")
        as_ = "-" if a is None else ("ok" if a["ok"] else "FAIL") + f" w{a['warnings']} e{a['errors']}"
        if r.get("empty"):
            as_ = "(no meshes)"
        name = r["file"][:44] + (" (3)" if r["convert_exit"] == 3 else "")
        print(fmt.format(name, vs, bs, bd, as_))
    bad = [r["file"] for r in rows if failed(r)]
    partial = [r["file"] for r in rows if r.get("convert_exit") == 3]
    print(f"\n{len(rows)} files: {len(rows) - len(bad)} pass every check that ran, {len(bad)} do not")
    if partial:
        print(f"{len(partial)} written with faces that failed to mesh (3): {', '.join(partial)}")
    for f in bad:
        print(f"  {f}")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(rows, f, indent=1)
    sys.exit(1 if bad else 0)


if __name__ == "__main__":
    main()
