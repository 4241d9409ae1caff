"""Helpers shared by the scripts in this folder: where the project venv is, re-running a script
under it, and collecting STEP files from arguments. Import it from a script in scripts/ (the
script's own folder is on sys.path)."""
import json
import os
import sys

DEFAULT_VENV = os.path.join(os.path.expanduser("~"), ".cache", "cadto3d", "venv")
STEP_SUFFIXES = (".step", ".stp", ".p21")


def venv_python():
    """The venv's python (CADTO3D_VENV, else ~/.cache/cadto3d/venv); it may not exist."""
    venv = os.environ.get("CADTO3D_VENV", DEFAULT_VENV)
    return venv, os.path.join(venv, "bin", "python")


def ensure_modules(script, modules, hint):
    """Import `modules`, or re-exec `script` with the venv's python if this one lacks them; exits
    with `hint` when neither has them."""
    try:
        for m in modules:
            __import__(m)
        return
    except ImportError:
        pass
    venv, py = venv_python()
    in_venv = os.path.realpath(sys.prefix) == os.path.realpath(venv)
    if os.path.isfile(py) and not in_venv:
        os.execv(py, [py, os.path.abspath(script)] + sys.argv[1:])
    sys.exit(f"error: {', '.join(modules)} not importable here nor with {py}: {hint}")


def ensure_cadquery(script):
    """Import cadquery, or re-exec `script` with the venv's python if that has it."""
    ensure_modules(script, ["cadquery"], "run scripts/test once to make the venv")


def find_python(explicit):
    """`explicit` if given, else the venv's python if it exists, else this interpreter."""
    if explicit:
        return explicit
    _, py = venv_python()
    return py if os.path.isfile(py) else sys.executable


def read_json(path):
    """The JSON in `path`, or None when it is missing or not JSON (a tool that failed)."""
    try:
        with open(path) as f:
            return json.load(f)
    except (OSError, ValueError):
        return None


def collect_files(inputs):
    """STEP files named directly or found (sorted) in the folders named."""
    files = []
    for item in inputs:
        if os.path.isdir(item):
            names = sorted(n for n in os.listdir(item) if n.lower().endswith(STEP_SUFFIXES))
            files.extend(os.path.join(item, n) for n in names)
        elif os.path.isfile(item):
            files.append(item)
        else:
            raise SystemExit(f"error: no such file or directory: {item}")
    return files
