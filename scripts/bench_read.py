#!/usr/bin/env python3
"""Benchmark reading STEP files: cadto3d's parser against OpenCascade, side by side.

Usage:
    scripts/bench_read.py [STEP ...] [--no-build] [--occt-only] [--json OUT] [--strict]

Default file: target/bench/big.step (generated with scripts/gen_big_step.py if missing).

For each file it reports:
  * size in MB and the number of entity records;
  * cadto3d lex+arena throughput, single thread and all threads (MB/s = bytes/1e6/s), and the
    full model build time (file bytes -> Model, all threads), from
    `target/release/examples/read_speed FILE --json`, which this script first builds with
    `cargo build --release -p step-parser --example read_speed` (honours CARGO_TARGET_DIR);
  * OpenCascade STEPControl_Reader ReadFile time, and ReadFile+TransferRoots time, each in a
    fresh subprocess of the venv's python (${CADTO3D_VENV:-~/.cache/cadto3d/venv});
  * the speed ratio OCCT(ReadFile+TransferRoots) / cadto3d(full model build);
  * peak RSS of one full cadto3d read (`read_speed FILE --memory`, its own process; wait4 rusage
    of that one child) and peak RSS / file size.

and checks the targets: >= 200 MB/s single-threaded lexing, >= 30x faster than OCCT
ReadFile+TransferRoots, peak memory <= 4x the file size (PASS / FAIL / SKIP per line).

Exit code: 0 when everything ran (targets may FAIL; use --strict to make a FAIL exit 1),
2 when a part of the benchmark could not run (e.g. the read_speed binary is missing).
"""

import argparse
import json
import os
import re
import subprocess
import sys
import time

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DEFAULT_VENV = os.path.join(os.path.expanduser("~"), ".cache", "cadto3d", "venv")
DEFAULT_FILE = os.path.join(REPO, "target", "bench", "big.step")
RESULT_MARK = "@@bench_read@@ "
ENTITY_RE = re.compile(rb"^#\d+\s*=", re.MULTILINE)

TARGET_LEX_MBPS = 200.0
TARGET_OCCT_RATIO = 30.0
TARGET_RSS_RATIO = 4.0


# --------------------------------------------------------------------------------------
# OCCT child (runs inside the venv)
# --------------------------------------------------------------------------------------

def occt_child(mode, path):
    """Time ReadFile (mode 'read') or ReadFile + TransferRoots (mode 'transfer')."""
    from OCP.IFSelect import IFSelect_RetDone
    from OCP.STEPControl import STEPControl_Reader

    out = {}
    reader = STEPControl_Reader()
    t0 = time.perf_counter()
    status = reader.ReadFile(path)
    t1 = time.perf_counter()
    out["read_s"] = t1 - t0
    out["read_ok"] = status == IFSelect_RetDone
    if mode == "transfer" and out["read_ok"]:
        roots = reader.TransferRoots()
        shape = reader.OneShape()
        t2 = time.perf_counter()
        out["transfer_s"] = t2 - t1
        out["read_transfer_s"] = t2 - t0
        out["roots"] = roots
        out["shape_null"] = shape is None or shape.IsNull()
    print(RESULT_MARK + json.dumps(out), flush=True)
    return 0


# --------------------------------------------------------------------------------------
# Process helpers
# --------------------------------------------------------------------------------------

def run_measured(cmd, timeout, cwd=None):
    """Run cmd, return (returncode, stdout, stderr, peak_rss_bytes, wall_s).

    The peak RSS comes from wait4() on this very child, so earlier children (cargo, rustc)
    do not leak into it the way RUSAGE_CHILDREN would."""
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, cwd=cwd)
    try:
        stdout, stderr = communicate_no_wait(proc, timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
        os.wait4(proc.pid, 0)
        proc.returncode = -9
        raise
    _pid, status, usage = os.wait4(proc.pid, 0)
    proc.returncode = os.waitstatus_to_exitcode(status)
    wall = time.perf_counter() - t0
    # ru_maxrss is in KiB on Linux.
    return (proc.returncode, stdout.decode(errors="replace"), stderr.decode(errors="replace"),
            usage.ru_maxrss * 1024, wall)


def communicate_no_wait(proc, timeout):
    """Read both pipes to EOF without reaping the child (so wait4 can get its rusage)."""
    import selectors

    sel = selectors.DefaultSelector()
    bufs = {proc.stdout: [], proc.stderr: []}
    for f in bufs:
        sel.register(f, selectors.EVENT_READ)
    deadline = time.monotonic() + timeout
    while sel.get_map():
        left = deadline - time.monotonic()
        if left <= 0:
            raise subprocess.TimeoutExpired(proc.args, timeout)
        for key, _ in sel.select(timeout=min(left, 1.0)):
            chunk = os.read(key.fileobj.fileno(), 1 << 16)
            if chunk:
                bufs[key.fileobj].append(chunk)
            else:
                sel.unregister(key.fileobj)
                key.fileobj.close()
    return b"".join(bufs[proc.stdout]), b"".join(bufs[proc.stderr])


def last_lines(text, n=5):
    lines = [ln for ln in text.strip().splitlines() if ln.strip()]
    return "\n    ".join(lines[-n:]) if lines else "(no output)"


def find_venv_python(explicit):
    if explicit:
        return explicit
    venv = os.environ.get("CADTO3D_VENV", DEFAULT_VENV)
    py = os.path.join(venv, "bin", "python")
    return py if os.path.isfile(py) else sys.executable


def cargo_target_dir():
    target = os.environ.get("CARGO_TARGET_DIR")
    if not target:
        return os.path.join(REPO, "target")
    # cargo resolves a relative CARGO_TARGET_DIR against its working directory (REPO here).
    return target if os.path.isabs(target) else os.path.join(REPO, target)


def read_speed_binary():
    return os.path.join(cargo_target_dir(), "release", "examples", "read_speed")


# --------------------------------------------------------------------------------------
# The two sides
# --------------------------------------------------------------------------------------

def build_read_speed():
    """Build the Rust example; return an error message or None."""
    cmd = ["cargo", "build", "--release", "-p", "step-parser", "--example", "read_speed"]
    print("$ " + " ".join(cmd), file=sys.stderr, flush=True)
    try:
        proc = subprocess.run(cmd, cwd=REPO)
    except FileNotFoundError:
        return "cargo is not on PATH; cannot build the read_speed example"
    if proc.returncode != 0:
        return f"`{' '.join(cmd)}` failed with exit code {proc.returncode}"
    return None


def run_cadto3d(path, timeout):
    binary = read_speed_binary()
    if not os.path.isfile(binary):
        return {"error": f"cadto3d read_speed binary not found at {binary} (build it with "
                         "`cargo build --release -p step-parser --example read_speed`)"}
    try:
        rc, out, err, rss, wall = run_measured([binary, path, "--json", "--repeat", "5"], timeout)
    except subprocess.TimeoutExpired:
        return {"error": f"read_speed timed out after {timeout} s"}
    if rc != 0:
        return {"error": f"read_speed exited with {rc}:\n    {last_lines(err)}"}
    try:
        data = json.loads(out.strip().splitlines()[-1])
    except (ValueError, IndexError):
        return {"error": f"read_speed printed no JSON object:\n    {last_lines(out)}"}
    missing = [k for k in ("bytes", "entities", "lex_single_s", "lex_parallel_s", "model_s",
                           "threads") if k not in data]
    if missing:
        return {"error": f"read_speed JSON lacks keys: {', '.join(missing)}"}
    data["wall_s"] = wall
    # Peak memory of one full read, in a process of its own (the timing run repeats reads).
    try:
        rc, _, err, rss, _ = run_measured([binary, path, "--json", "--memory"], timeout)
    except subprocess.TimeoutExpired:
        return {"error": f"read_speed --memory timed out after {timeout} s"}
    if rc != 0:
        return {"error": f"read_speed --memory exited with {rc}:\n    {last_lines(err)}"}
    data["peak_rss"] = rss
    return data


def run_occt(python, mode, path, timeout):
    cmd = [python, os.path.abspath(__file__), "--occt-child", mode, path]
    try:
        rc, out, err, rss, wall = run_measured(cmd, timeout)
    except subprocess.TimeoutExpired:
        return {"error": f"OCCT {mode} timed out after {timeout} s"}
    for line in reversed(out.splitlines()):
        if line.startswith(RESULT_MARK):
            data = json.loads(line[len(RESULT_MARK):])
            data["peak_rss"] = rss
            if not data.get("read_ok"):
                data["error"] = "OCCT ReadFile did not return IFSelect_RetDone"
            return data
    return {"error": f"OCCT {mode} child failed (exit {rc}):\n    {last_lines(err)}"}


def count_entities(path):
    with open(path, "rb") as fh:
        return len(ENTITY_RE.findall(fh.read()))


# --------------------------------------------------------------------------------------
# Report
# --------------------------------------------------------------------------------------

def mbps(nbytes, seconds):
    return nbytes / 1e6 / seconds if seconds and seconds > 0 else None


def summarise(path, cad, occt_read, occt_full):
    size = os.path.getsize(path)
    s = {"file": path, "bytes": size}
    s["entities"] = cad.get("entities") if "error" not in cad else count_entities(path)
    if "error" not in cad:
        s["threads"] = cad["threads"]
        s["lex_single_s"] = cad["lex_single_s"]
        s["lex_parallel_s"] = cad["lex_parallel_s"]
        s["model_s"] = cad["model_s"]
        s["lex_single_mbps"] = mbps(cad["bytes"], cad["lex_single_s"])
        s["lex_parallel_mbps"] = mbps(cad["bytes"], cad["lex_parallel_s"])
        s["model_mbps"] = mbps(cad["bytes"], cad["model_s"])
        s["cadto3d_peak_rss"] = cad["peak_rss"]
        s["rss_ratio"] = cad["peak_rss"] / size
    if "error" not in occt_read:
        s["occt_read_s"] = occt_read["read_s"]
    if "error" not in occt_full:
        s["occt_read_transfer_s"] = occt_full["read_transfer_s"]
        s["occt_transfer_s"] = occt_full["transfer_s"]
        s["occt_peak_rss"] = occt_full["peak_rss"]
    if "model_s" in s and "occt_read_transfer_s" in s and s["model_s"] > 0:
        s["occt_ratio"] = s["occt_read_transfer_s"] / s["model_s"]
    s["errors"] = [r["error"] for r in (cad, occt_read, occt_full) if "error" in r]
    return s


def fmt(value, spec, suffix=""):
    return "n/a" if value is None else f"{value:{spec}}{suffix}"


def print_table(summaries):
    rows = [
        ("size", lambda s: f"{s['bytes'] / 1e6:.{1 if s['bytes'] >= 1e7 else 3}f} MB"),
        ("entities", lambda s: fmt(s.get("entities"), ",")),
        ("cadto3d lex+arena, 1 thread",
         lambda s: fmt(s.get("lex_single_mbps"), ".0f", " MB/s")),
        ("cadto3d lex+arena, all threads",
         lambda s: fmt(s.get("lex_parallel_mbps"), ".0f", " MB/s")
         + (f" ({s['threads']} thr)" if "threads" in s else "")),
        ("cadto3d full model build", lambda s: fmt(s.get("model_s"), ".3f", " s")),
        ("OCCT ReadFile", lambda s: fmt(s.get("occt_read_s"), ".2f", " s")),
        ("OCCT ReadFile+TransferRoots", lambda s: fmt(s.get("occt_read_transfer_s"), ".2f", " s")),
        ("OCCT(Read+Transfer) / cadto3d model", lambda s: fmt(s.get("occt_ratio"), ".1f", "x")),
        ("cadto3d peak RSS", lambda s: fmt(s.get("cadto3d_peak_rss", 0) / 1e6 or None, ".0f",
                                          " MB")),
        ("cadto3d peak RSS / file size", lambda s: fmt(s.get("rss_ratio"), ".2f", "x")),
        ("OCCT peak RSS (Read+Transfer)", lambda s: fmt(s.get("occt_peak_rss", 0) / 1e6 or None,
                                                        ".0f", " MB")),
    ]
    header = ["", *[os.path.basename(s["file"]) for s in summaries]]
    table = [header] + [[name, *[f(s) for s in summaries]] for name, f in rows]
    widths = [max(len(r[i]) for r in table) for i in range(len(header))]
    for r in table:
        print("  ".join(c.ljust(widths[0]) if i == 0 else c.rjust(widths[i])
                        for i, c in enumerate(r)))


def check_targets(s):
    """List of (verdict, text) for one file."""
    out = []
    v = s.get("lex_single_mbps")
    out.append(("SKIP" if v is None else "PASS" if v >= TARGET_LEX_MBPS else "FAIL",
                f"lex+arena single-threaded >= {TARGET_LEX_MBPS:.0f} MB/s: "
                + fmt(v, ".0f", " MB/s")))
    v = s.get("occt_ratio")
    out.append(("SKIP" if v is None else "PASS" if v >= TARGET_OCCT_RATIO else "FAIL",
                f">= {TARGET_OCCT_RATIO:.0f}x faster than OCCT ReadFile+TransferRoots: "
                + fmt(v, ".1f", "x")))
    v = s.get("rss_ratio")
    out.append(("SKIP" if v is None else "PASS" if v <= TARGET_RSS_RATIO else "FAIL",
                f"peak RSS <= {TARGET_RSS_RATIO:.0f}x file size: " + fmt(v, ".2f", "x")))
    return out


# --------------------------------------------------------------------------------------

def parse_args(argv):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("files", nargs="*", metavar="STEP", help=f"default: {DEFAULT_FILE}")
    p.add_argument("--no-build", action="store_true", help="do not run cargo build first")
    p.add_argument("--occt-only", action="store_true", help="skip the cadto3d side")
    p.add_argument("--cadto3d-only", action="store_true", help="skip the OCCT side")
    p.add_argument("--python", help="python with OCP (default: the project venv's)")
    p.add_argument("--timeout", type=float, default=1800.0, help="seconds per run (1800)")
    p.add_argument("--json", help="also write the results as JSON here")
    p.add_argument("--strict", action="store_true", help="exit 1 if any target FAILs")
    return p.parse_args(argv)


def ensure_default_file():
    if os.path.isfile(DEFAULT_FILE):
        return
    print(f"{DEFAULT_FILE} is missing; generating it (a few minutes)...", file=sys.stderr)
    gen = os.path.join(REPO, "scripts", "gen_big_step.py")
    subprocess.run([sys.executable, gen, DEFAULT_FILE], check=True)


def main(argv):
    if len(argv) == 3 and argv[0] == "--occt-child":
        return occt_child(argv[1], argv[2])
    args = parse_args(argv)
    if not args.files:
        ensure_default_file()
    files = [os.path.abspath(f) for f in (args.files or [DEFAULT_FILE])]
    for f in files:
        if not os.path.isfile(f):
            raise SystemExit(f"error: no such file: {f}")

    errors = []
    have_cadto3d = not args.occt_only
    if have_cadto3d and not args.no_build:
        err = build_read_speed()
        if err:
            errors.append(err)
            have_cadto3d = False
    if have_cadto3d and not os.path.isfile(read_speed_binary()):
        errors.append(f"cadto3d read_speed binary not found at {read_speed_binary()}")
        have_cadto3d = False
    python = find_venv_python(args.python)

    summaries = []
    for f in files:
        print(f"benchmarking {f} ...", file=sys.stderr, flush=True)
        skipped = {"error": "skipped"}
        cad = run_cadto3d(f, args.timeout) if have_cadto3d else skipped
        occt_read = skipped if args.cadto3d_only else run_occt(python, "read", f, args.timeout)
        occt_full = (skipped if args.cadto3d_only
                     else run_occt(python, "transfer", f, args.timeout))
        s = summarise(f, cad, occt_read, occt_full)
        errors += [f"{os.path.basename(f)}: {e}" for e in s["errors"] if e != "skipped"]
        summaries.append(s)

    print()
    print_table(summaries)
    any_fail = False
    for s in summaries:
        print(f"\ntargets for {os.path.basename(s['file'])}:")
        for verdict, text in check_targets(s):
            any_fail |= verdict == "FAIL"
            print(f"  {verdict}  {text}")
    for e in dict.fromkeys(errors):
        print(f"\nerror: {e}", file=sys.stderr)
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(summaries, fh, indent=2)
            fh.write("\n")
    if errors:
        return 2
    return 1 if (args.strict and any_fail) else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
