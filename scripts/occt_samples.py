#!/usr/bin/env python3
"""OpenCascade reference samples of every face surface and edge curve of STEP files.

Usage:
    scripts/occt_samples.py FILE_OR_DIR... --out-dir DIR [--per-entity N] [--seed S]
        [--offset-fraction F] [--max-faces N] [--max-edges N] [--timeout S] [--jobs N]
        [--python PY] [--quiet]

For every STEP file (a directory stands for its *.step / *.stp / *.p21 files, not
recursive) this writes DIR/<file name>.jsonl, e.g. DIR/cylinder.step.jsonl, one JSON
object per line, so that Rust tests can check the project's own kernel point by point
against OpenCascade (OCCT, through the OCP bindings of the project venv). Each file is read
in its own subprocess with a timeout, so a crash or a hang on one file does not stop the
run. One summary line per file goes to stderr, and DIR/_summary.json lists them all.
A failed file leaves no .jsonl (an old one is deleted first).

Reading: STEPControl_Reader (ReadFile, TransferRoots, OneShape), default OCCT settings.
OCCT converts every coordinate to millimetres. Nothing is converted to STEP's
parameterisation: all types, parameters and ranges are OCCT's own (Geom_Line is arc
length, the cone's v runs along the generatrix, B-splines may be re-knotted, and so on).

Line 1, the header:
    {"kind":"header", "file", "file_bytes", "file_sha256", "ocp_version", "generator",
     "per_entity", "seed", "offset_fraction", "max_faces", "max_edges",
     "length_unit_in_mm" (= "unit_mm_per_model_unit"): millimetres per length unit of the
         file; multiply STEP coordinates by it to get OCCT's coordinates,
     "length_unit": how it was found (see below), "length_units_all", "mixed_length_units",
     "occt_file_length_units": the unit names OCCT's STEPControl_Reader.FileUnits reports,
     "unit_check": raw OCCT vertex points against CARTESIAN_POINT * length_unit_in_mm,
     "bbox_mm": [xmin,ymin,zmin,xmax,ymax,zmax] of the whole shape (BRepBndLib.Add, so
         slightly loose for B-splines, locations applied), "bbox_diagonal_mm",
     "counts": {...}, "unmapped": {...}, "errors": [...], "sample_layout": {...}}

The length unit: the STEP text is parsed. The representation used is the first
ADVANCED_BREP / MANIFOLD_SURFACE / FACETED_BREP / GEOMETRICALLY_BOUNDED_* /
*_WIREFRAME_SHAPE_REPRESENTATION or TESSELLATED_SHAPE_REPRESENTATION in file order,
else the first *SHAPE_REPRESENTATION; its context's GLOBAL_UNIT_ASSIGNED_CONTEXT LENGTH_UNIT
is resolved: SI_UNIT(prefix, .METRE.) -> prefix * 1000 mm, CONVERSION_BASED_UNIT(name, #m)
-> value of the (LENGTH_)MEASURE_WITH_UNIT #m times its unit, resolved recursively (the
name is not used). "length_units_all" lists the unit of every distinct context that a
representation uses; when they differ, "mixed_length_units" is true and only the chosen
one is in "length_unit_in_mm".

Then one line per face (unique by TShape; an assembly part placed N times is written once):
    {"kind":"face", "entity": <#id of the STEP entity, normally ADVANCED_FACE>,
     "step_type": keyword of that #id in the STEP text, "entity_class": OCCT class of it,
     "map_mode": EntityFromShapeResult mode that found it,
     "occt_type": GeomAbs surface type name, "surface_class": class of the raw Geom_Surface,
     "basis_class": basis surface class (trimmed / offset surfaces only),
     "surface_location_identity": false if the face's TShape carries a surface location,
     "orientation": "FORWARD"|"REVERSED"|... (TopAbs orientation of the first occurrence),
     "tolerance", "u_period"/"v_period" (null if not periodic),
     "uv_bounds": [umin,umax,vmin,vmax] (BRepTools.UVBounds), "draws", "projection_domain",
     "samples": [[u,v, px,py,pz, dux,duy,duz, dvx,dvy,dvz, nx,ny,nz, qx,qy,qz, dist,u*,v*], ...]}
  The RAW surface is sampled (BRep_Tool.Surface with a TopLoc_Location out-parameter that is
  ignored), so coordinates are those of the part's own representation, in mm. (u,v) are
  uniform random in uv_bounds and kept when BRepTopAdaptor_FClass2d says IN (at most
  20*N draws; "draws" says how many were made). P, D1U, D1V come from Geom_Surface.D1; n is
  the normalised D1U x D1V of the raw surface (face orientation NOT applied); q = p + d*n
  with d uniform in [-F, F] * bbox_diagonal_mm; dist, u*, v* are
  GeomAPI_ProjectPointOnSurf(q, surface) LowerDistance / LowerDistanceParameters. n is
  null when D1U x D1V vanishes (poles), and q, dist, u*, v* are null then; dist, u*, v*
  are null when the projection fails. dist is below |d| (and (u*,v*) far from (u,v)) when
  |d| exceeds a local radius of curvature, so that another part of the surface is nearer:
  about 9% of the corpus samples with the default F, none on planes. For a surface with
  infinite natural bounds that is not an elementary surface (plane, cylinder, cone,
  sphere, torus), the projection is restricted to the face's uv box widened by its own
  size on each side; "projection_domain" is then that box, else null (the surface's own
  bounds).

Then one line per edge (unique by TShape, degenerate edges skipped):
    {"kind":"edge", "entity": <#id, normally EDGE_CURVE>, "step_type", "entity_class",
     "map_mode", "occt_type": GeomAbs curve type, "curve_class": raw Geom_Curve class,
     "basis_class" (trimmed / offset curves only), "curve_location_identity", "tolerance",
     "period" (null if not periodic), "range": [first,last] (BRep_Tool.Range),
     "samples": [[t, px,py,pz, dx,dy,dz], ...]}
  from BRep_Tool.Curve (location out-parameter ignored), t uniform random in range, sorted,
  derivative from Geom_Curve.D1.

Random numbers: numpy.random.default_rng(seed + entity id) per entity; for a face first
20*N (u,v) candidates (u column then v column), then N offsets d; for an edge N values t.
A file with more than --max-faces unique faces (or --max-edges edges) is subsampled
uniformly, default_rng(seed) choosing which, and the header says so in "counts".

Entity ids: XSControl_TransferReader.EntityFromShapeResult(shape, mode) on the shape with
its location removed, modes 1, -1, 0, 2 in that order (mode 0 can raise OutOfRange: it
uses a model number as a TransientProcess index; that mode is then skipped). The returned
entity is turned into its #id without Interface_InterfaceModel.Number, which in this OCP
build (7.9.3.1) always returns 0: an argument typed Handle(Standard_Transient) does not
reach C++ as the object's handle (model.Contains(model.Value(i)) is False, and a
TColStd_IndexedMapOfTransient takes two different entities as one key). Instead
model.Value(i) is called for every i and kept alive, so that pybind11 hands back the very
same Python object for the same C++ entity, and i is looked up by object identity. The
#id of entity number i is the i-th "#id=" statement of the DATA section, which is checked
with StepData_StepModel.NextNumberForLabel("#id", i-1) == i (a string argument, so it
works). If that check fails, a full table is built with NextNumberForLabel.
Shapes without an entity are skipped and counted in "unmapped".

The python used for the children is --python, else $CADTO3D_VENV/bin/python, else
~/.cache/cadto3d/venv/bin/python, else this interpreter. Exit code 0 when every file was
processed (even with per-entity errors), 1 when some file failed.
"""

import argparse
import concurrent.futures
import hashlib
import json
import math
import os
import re
import subprocess
import sys
import time

from script_common import DEFAULT_VENV, STEP_SUFFIXES, collect_files, find_python  # noqa: E402,F401

RESULT_MARK = "@@occt_samples@@ "
GENERATOR = "scripts/occt_samples.py"
MAX_ERRORS_KEPT = 20

SAMPLE_LAYOUT = {
    "face": ["u", "v", "px", "py", "pz", "dux", "duy", "duz", "dvx", "dvy", "dvz",
             "nx", "ny", "nz", "qx", "qy", "qz", "dist", "u*", "v*"],
    "edge": ["t", "px", "py", "pz", "dx", "dy", "dz"],
}


# --------------------------------------------------------------------------------------
# STEP text: statements, labels, a small parameter parser, length unit
# --------------------------------------------------------------------------------------

_SCAN_RE = re.compile(r"'(?:[^']|'')*'|/\*.*?\*/|;", re.S)
_STMT_RE = re.compile(r"\s*#(\d+)\s*=\s*(.*\S)\s*\Z", re.S)
_KEYWORD_RE = re.compile(r"\s*([A-Za-z_][A-Za-z0-9_]*)")


def split_statements(text):
    """Yield the statements of a STEP file (without ';'), comments removed."""
    pos = 0
    parts = []
    for m in _SCAN_RE.finditer(text):
        tok = m.group(0)
        if tok == ";":
            parts.append(text[pos:m.start()])
            yield "".join(parts)
            parts = []
        elif tok.startswith("/*"):
            parts.append(text[pos:m.start()])
            parts.append(" ")
        else:  # string: keep it
            parts.append(text[pos:m.end()])
        pos = m.end()


class StepText:
    """The DATA section of a STEP file: labels in file order and raw bodies."""

    def __init__(self, path):
        with open(path, "rb") as fh:
            raw = fh.read()
        self.sha256 = hashlib.sha256(raw).hexdigest()
        self.nbytes = len(raw)
        text = raw.decode("latin-1")
        self.labels = []  # in file order
        self.bodies = {}  # label -> body text
        in_data = False
        for stmt in split_statements(text):
            s = stmt.strip()
            if not in_data:
                if re.match(r"DATA\b", s):
                    in_data = True
                continue
            if s == "ENDSEC":
                in_data = False
                continue
            m = _STMT_RE.match(stmt)
            if m:
                label = int(m.group(1))
                self.labels.append(label)
                self.bodies[label] = m.group(2)
        self._parsed = {}

    def keyword(self, label):
        """Keyword of a simple instance, or 'A+B+...' of a complex one (None if absent)."""
        body = self.bodies.get(label)
        if body is None:
            return None
        if body.lstrip().startswith("("):
            return "+".join(name for name, _ in self.parts(label))
        m = _KEYWORD_RE.match(body)
        return m.group(1).upper() if m else None

    def parts(self, label):
        """[(KEYWORD, params)] of an instance (one item unless complex)."""
        if label not in self._parsed:
            body = self.bodies.get(label)
            self._parsed[label] = parse_instance(body) if body is not None else []
        return self._parsed[label]

    def part(self, label, name):
        for n, params in self.parts(label):
            if n == name:
                return params
        return None


_TOKEN_RE = re.compile(r"""\s*(?:
    (?P<str>'(?:[^']|'')*')
  | (?P<ref>\#\d+)
  | (?P<enum>\.[A-Za-z0-9_]*\.)
  | (?P<num>[+-]?(?:\d+\.?\d*(?:[Ee][+-]?\d+)?|\.\d+(?:[Ee][+-]?\d+)?))
  | (?P<kw>[A-Za-z_][A-Za-z0-9_]*)
  | (?P<punct>[(),$*])
  | (?P<other>"[^"]*"|\S)
)""", re.X)


class Ref(int):
    """An entity reference #n."""


class Enum(str):
    """An enumeration value .X. (without the dots)."""


class Typed:
    def __init__(self, name, value):
        self.name, self.value = name, value


def _tokens(body):
    for m in _TOKEN_RE.finditer(body):
        kind = m.lastgroup
        yield kind, m.group(kind)


def parse_instance(body):
    toks = list(_tokens(body))
    pos = 0

    def value():
        nonlocal pos
        kind, tok = toks[pos]
        pos += 1
        if kind == "str":
            return tok[1:-1].replace("''", "'")
        if kind == "ref":
            return Ref(int(tok[1:]))
        if kind == "enum":
            return Enum(tok[1:-1].upper())
        if kind == "num":
            return float(tok)
        if kind == "kw":  # typed parameter NAME(value)
            args = plist()
            return Typed(tok.upper(), args[0] if len(args) == 1 else args)
        if tok == "(":
            pos -= 1
            return plist()
        if tok in ("$", "*"):
            return None
        return tok

    def plist():
        nonlocal pos
        out = []
        kind, tok = toks[pos]
        if tok != "(":
            raise ValueError("expected (")
        pos += 1
        if toks[pos][1] == ")":
            pos += 1
            return out
        while True:
            out.append(value())
            kind, tok = toks[pos]
            pos += 1
            if tok == ")":
                return out
            if tok != ",":
                raise ValueError(f"expected , or ) got {tok!r}")

    try:
        if toks and toks[0][1] == "(":  # complex instance
            pos = 1
            parts = []
            while toks[pos][1] != ")":
                kind, name = toks[pos]
                pos += 1
                parts.append((name.upper(), plist()))
            return parts
        kind, name = toks[0]
        pos = 1
        return [(name.upper(), plist())]
    except (IndexError, ValueError):
        return []


SI_PREFIX = {
    None: 1.0, "EXA": 1e18, "PETA": 1e15, "TERA": 1e12, "GIGA": 1e9, "MEGA": 1e6,
    "KILO": 1e3, "HECTO": 1e2, "DECA": 1e1, "DECI": 1e-1, "CENTI": 1e-2, "MILLI": 1e-3,
    "MICRO": 1e-6, "NANO": 1e-9, "PICO": 1e-12, "FEMTO": 1e-15, "ATTO": 1e-18,
}

GEOMETRY_REPRESENTATIONS = (
    "ADVANCED_BREP_SHAPE_REPRESENTATION", "MANIFOLD_SURFACE_SHAPE_REPRESENTATION",
    "FACETED_BREP_SHAPE_REPRESENTATION", "GEOMETRICALLY_BOUNDED_SURFACE_SHAPE_REPRESENTATION",
    "GEOMETRICALLY_BOUNDED_WIREFRAME_SHAPE_REPRESENTATION",
    "EDGE_BASED_WIREFRAME_SHAPE_REPRESENTATION", "SHELL_BASED_WIREFRAME_SHAPE_REPRESENTATION",
    "TESSELLATED_SHAPE_REPRESENTATION",
)


def resolve_length_unit(st, label, depth=0):
    """mm per unit of the named-unit entity #label, and a description."""
    if depth > 8:
        raise ValueError("unit reference loop")
    names = [n for n, _ in st.parts(label)]
    si = st.part(label, "SI_UNIT")
    if si is not None and len(si) >= 2:
        prefix, name = si[0], si[1]
        if name != "METRE":
            raise ValueError(f"#{label}: SI_UNIT {name} is not a length")
        if prefix not in SI_PREFIX:
            raise ValueError(f"#{label}: unknown SI prefix {prefix}")
        return SI_PREFIX[prefix] * 1000.0, f"SI_UNIT({prefix or '$'},METRE)"
    cbu = st.part(label, "CONVERSION_BASED_UNIT")
    if cbu is not None and len(cbu) >= 2 and isinstance(cbu[1], Ref):
        mlabel = cbu[1]
        mparams = None
        for n in ("LENGTH_MEASURE_WITH_UNIT", "MEASURE_WITH_UNIT"):
            p = st.part(mlabel, n)
            if p is not None and len(p) >= 2:
                mparams = p
                break
        if mparams is None:
            raise ValueError(f"#{mlabel}: no MEASURE_WITH_UNIT")
        v = mparams[0].value if isinstance(mparams[0], Typed) else mparams[0]
        base, bdesc = resolve_length_unit(st, mparams[1], depth + 1)
        return float(v) * base, f"CONVERSION_BASED_UNIT('{cbu[0]}') = {float(v)!r} x {bdesc}"
    raise ValueError(f"#{label}: not a length unit ({'+'.join(names)})")


def context_length_unit(st, ctx):
    params = st.part(ctx, "GLOBAL_UNIT_ASSIGNED_CONTEXT")
    if params is None or not params or not isinstance(params[0], list):
        raise ValueError(f"#{ctx}: no GLOBAL_UNIT_ASSIGNED_CONTEXT")
    for u in params[0]:
        if isinstance(u, Ref) and "LENGTH_UNIT" in [n for n, _ in st.parts(u)]:
            mm, desc = resolve_length_unit(st, u)
            return mm, desc, int(u)
    raise ValueError(f"#{ctx}: no LENGTH_UNIT")


def find_length_unit(st):
    """Header fields about the file's length unit."""
    reps = []  # (label, keyword, context)
    for label in st.labels:
        body = st.bodies[label]
        if "SHAPE_REPRESENTATION" not in body[:200].upper() and not body.lstrip().startswith("("):
            continue
        kw = st.keyword(label) or ""
        names = kw.split("+")
        rep_names = [n for n in names if n.endswith("SHAPE_REPRESENTATION")]
        if not rep_names:
            continue
        params = st.part(label, "REPRESENTATION") or st.part(label, rep_names[0])
        if not params or not isinstance(params[-1], Ref):
            continue
        reps.append((label, "+".join(rep_names), int(params[-1])))
    info = {"length_unit_in_mm": None, "unit_mm_per_model_unit": None, "length_unit": None,
            "length_units_all": [], "mixed_length_units": False}
    if not reps:
        info["length_unit"] = {"error": "no *SHAPE_REPRESENTATION with a context"}
        return info
    chosen = next((r for r in reps if any(g in r[1].split("+") for g in GEOMETRY_REPRESENTATIONS)),
                  reps[0])
    seen = {}
    for label, kw, ctx in reps:
        if ctx in seen:
            continue
        try:
            mm, desc, ulabel = context_length_unit(st, ctx)
            seen[ctx] = {"context": ctx, "unit_entity": ulabel, "mm": mm, "unit": desc,
                         "first_representation": label}
        except ValueError as exc:
            seen[ctx] = {"context": ctx, "error": str(exc), "first_representation": label}
    info["length_units_all"] = list(seen.values())
    values = {round(v["mm"], 12) for v in seen.values() if "mm" in v}
    info["mixed_length_units"] = len(values) > 1
    c = seen[chosen[2]]
    info["length_unit"] = dict(
        c, representation=chosen[0], representation_type=chosen[1],
        method="STEP text: first geometry-bearing *SHAPE_REPRESENTATION in file order "
               "(else the first one), its context's GLOBAL_UNIT_ASSIGNED_CONTEXT LENGTH_UNIT")
    if "mm" in c:
        info["length_unit_in_mm"] = c["mm"]
        info["unit_mm_per_model_unit"] = c["mm"]
    return info


# --------------------------------------------------------------------------------------
# Child side: runs inside the venv, imports OCP
# --------------------------------------------------------------------------------------

def _f(x):
    x = float(x)
    return x if math.isfinite(x) else None


def _enum_name(e, prefix):
    name = getattr(e, "name", str(e)).split(".")[-1]
    return name[len(prefix):] if name.startswith(prefix) else name


class EntityMapper:
    """TopoDS shape -> STEP #id, see the module docstring."""

    def __init__(self, reader, st):
        self.st = st
        self.tr = reader.WS().TransferReader()
        self.model = reader.StepModel()
        n = self.model.NbEntities()
        self._keep = [self.model.Value(i) for i in range(1, n + 1)]
        self._index = {id(o): i + 1 for i, o in enumerate(self._keep) if o is not None}
        self._full = None
        self.label_checks = {"guess_ok": 0, "guess_failed": 0}

    def label_of_index(self, i):
        labels = self.st.labels
        if i <= len(labels):
            cand = labels[i - 1]
            if self.model.NextNumberForLabel(f"#{cand}", i - 1, True) == i:
                self.label_checks["guess_ok"] += 1
                return cand
        self.label_checks["guess_failed"] += 1
        if self._full is None:
            self._full = {}
            for lab in labels:
                k = self.model.NextNumberForLabel(f"#{lab}", 0, True)
                if k > 0:
                    self._full.setdefault(k, lab)
        return self._full.get(i)

    def entity_of(self, shape):
        """(label, entity_class, mode) or (None, reason, None)."""
        failures = []
        for mode in (1, -1, 0, 2):
            try:
                ent = self.tr.EntityFromShapeResult(shape, mode)
            except Exception as exc:  # noqa: BLE001  (mode 0 can raise OutOfRange)
                failures.append(f"mode {mode}: {type(exc).__name__}")
                continue
            if ent is None:
                continue
            i = self._index.get(id(ent))
            if i is None:
                return None, "entity not found in model", mode
            label = self.label_of_index(i)
            if label is None:
                return None, "no #id for model entity", mode
            return label, ent.DynamicType().Name(), mode
        why = "EntityFromShapeResult null for modes 1,-1,0,2"
        if failures:
            why += " (" + ", ".join(failures) + ")"
        return None, why, None


def ocp_version():
    import OCP

    return getattr(OCP, "__version__", "unknown")


def unique_subshapes(shape, kind):
    """Sub-shapes of a kind, unique by TShape (location removed), first orientation kept."""
    from OCP.TopExp import TopExp
    from OCP.TopLoc import TopLoc_Location
    from OCP.TopTools import TopTools_IndexedMapOfShape

    m = TopTools_IndexedMapOfShape()
    TopExp.MapShapes_s(shape, kind, m)
    u = TopTools_IndexedMapOfShape()
    ident = TopLoc_Location()
    out = []
    for i in range(1, m.Extent() + 1):
        s = m.FindKey(i).Located(ident)
        if u.Add(s) == len(out) + 1:
            out.append(s)
    return out


def subsample(items, cap, seed):
    import numpy as np

    if cap is None or cap <= 0 or len(items) <= cap:
        return items
    idx = np.sort(np.random.default_rng(seed).choice(len(items), cap, replace=False))
    return [items[int(i)] for i in idx]


ELEMENTARY = ("GeomAbs_Plane", "GeomAbs_Cylinder", "GeomAbs_Cone", "GeomAbs_Sphere",
              "GeomAbs_Torus")


def sample_face(face, label, args, diag, errors):
    import numpy as np
    from OCP.BRep import BRep_Tool
    from OCP.BRepTools import BRepTools
    from OCP.BRepTopAdaptor import BRepTopAdaptor_FClass2d
    from OCP.GeomAdaptor import GeomAdaptor_Surface
    from OCP.GeomAPI import GeomAPI_ProjectPointOnSurf
    from OCP.Precision import Precision
    from OCP.TopAbs import TopAbs_IN
    from OCP.TopLoc import TopLoc_Location
    from OCP.gp import gp_Pnt, gp_Pnt2d, gp_Vec

    loc = TopLoc_Location()
    surf = BRep_Tool.Surface_s(face, loc)  # raw surface; loc is NOT applied
    if surf is None:
        return None
    rec = {"kind": "face", "entity": label}
    cls = surf.DynamicType().Name()
    basis = None
    if hasattr(surf, "BasisSurface"):
        try:
            basis = surf.BasisSurface().DynamicType().Name()
        except Exception:  # noqa: BLE001
            basis = None
    occt_type = "GeomAbs_" + _enum_name(GeomAdaptor_Surface(surf).GetType(), "GeomAbs_")
    umin, umax, vmin, vmax = BRepTools.UVBounds_s(face)
    rec.update(
        occt_type=occt_type, surface_class=cls, basis_class=basis,
        surface_location_identity=loc.IsIdentity(),
        orientation=_enum_name(face.Orientation(), "TopAbs_"),
        tolerance=_f(BRep_Tool.Tolerance_s(face)),
        u_period=_f(surf.UPeriod()) if surf.IsUPeriodic() else None,
        v_period=_f(surf.VPeriod()) if surf.IsVPeriodic() else None,
        uv_bounds=[_f(umin), _f(umax), _f(vmin), _f(vmax)],
    )
    n = args.per_entity
    rng = np.random.default_rng(args.seed + label)
    cand = np.column_stack([rng.uniform(umin, umax, 20 * n), rng.uniform(vmin, vmax, 20 * n)])
    offsets = rng.uniform(-args.offset_fraction, args.offset_fraction, n) * diag

    # projection domain: the surface's own bounds unless infinite and not elementary
    su0, su1, sv0, sv1 = surf.Bounds()
    infinite = max(abs(su0), abs(su1), abs(sv0), abs(sv1)) > 1e50
    domain = None
    if infinite and occt_type not in ELEMENTARY:
        du_, dv_ = max(umax - umin, 1e-9), max(vmax - vmin, 1e-9)
        domain = [max(su0, umin - du_), min(su1, umax + du_),
                  max(sv0, vmin - dv_), min(sv1, vmax + dv_)]
    rec["projection_domain"] = domain

    clf = BRepTopAdaptor_FClass2d(face, Precision.PConfusion_s())
    samples = []
    draws = 0
    P, DU, DV = gp_Pnt(), gp_Vec(), gp_Vec()
    for u, v in cand:
        if len(samples) >= n:
            break
        draws += 1
        u, v = float(u), float(v)
        if clf.Perform(gp_Pnt2d(u, v)) != TopAbs_IN:
            continue
        try:
            surf.D1(u, v, P, DU, DV)
        except Exception as exc:  # noqa: BLE001
            errors.append(f"face #{label} D1({u},{v}): {exc}")
            continue
        p = (P.X(), P.Y(), P.Z())
        du = (DU.X(), DU.Y(), DU.Z())
        dv = (DV.X(), DV.Y(), DV.Z())
        cr = DU.Crossed(DV)
        mag = cr.Magnitude()
        row = [u, v, *p, *du, *dv]
        if mag > 1e-14 * max(DU.Magnitude() * DV.Magnitude(), 1e-300) and mag > 1e-300:
            nrm = (cr.X() / mag, cr.Y() / mag, cr.Z() / mag)
            d = float(offsets[len(samples)])
            q = gp_Pnt(p[0] + d * nrm[0], p[1] + d * nrm[1], p[2] + d * nrm[2])
            proj = None
            try:
                if domain is None:
                    pr = GeomAPI_ProjectPointOnSurf(q, surf)
                else:
                    pr = GeomAPI_ProjectPointOnSurf(q, surf, *domain)
                if pr.IsDone() and pr.NbPoints() > 0:
                    pu, pv = pr.LowerDistanceParameters()
                    proj = [pr.LowerDistance(), pu, pv]
            except Exception as exc:  # noqa: BLE001
                errors.append(f"face #{label} projection: {exc}")
            row += [*nrm, q.X(), q.Y(), q.Z()] + (proj if proj else [None, None, None])
        else:
            row += [None] * 9
        samples.append([None if x is None else _f(x) for x in row])
    rec["draws"] = draws
    rec["samples"] = samples
    return rec


def sample_edge(edge, label, args, errors):
    import numpy as np
    from OCP.BRep import BRep_Tool
    from OCP.GeomAdaptor import GeomAdaptor_Curve
    from OCP.TopLoc import TopLoc_Location
    from OCP.gp import gp_Pnt, gp_Vec

    loc = TopLoc_Location()
    curve = BRep_Tool.Curve_s(edge, loc, 0.0, 0.0)  # raw curve; loc is NOT applied
    if curve is None:
        return None
    first, last = BRep_Tool.Range_s(edge)
    cls = curve.DynamicType().Name()
    basis = None
    if hasattr(curve, "BasisCurve"):
        try:
            basis = curve.BasisCurve().DynamicType().Name()
        except Exception:  # noqa: BLE001
            basis = None
    rec = {
        "kind": "edge", "entity": label,
        "occt_type": "GeomAbs_" + _enum_name(GeomAdaptor_Curve(curve).GetType(), "GeomAbs_"),
        "curve_class": cls, "basis_class": basis,
        "curve_location_identity": loc.IsIdentity(),
        "tolerance": _f(BRep_Tool.Tolerance_s(edge)),
        "period": _f(curve.Period()) if curve.IsPeriodic() else None,
        "range": [_f(first), _f(last)],
    }
    rng = np.random.default_rng(args.seed + label)
    ts = np.sort(rng.uniform(first, last, args.per_entity))
    P, V = gp_Pnt(), gp_Vec()
    samples = []
    for t in ts:
        t = float(t)
        try:
            curve.D1(t, P, V)
        except Exception as exc:  # noqa: BLE001
            errors.append(f"edge #{label} D1({t}): {exc}")
            continue
        samples.append([_f(x) for x in (t, P.X(), P.Y(), P.Z(), V.X(), V.Y(), V.Z())])
    rec["samples"] = samples
    return rec


def unit_check(shape, mapper, st, unit_mm, limit=20):
    """Compare raw OCCT vertex points with CARTESIAN_POINT * unit for a few vertices."""
    from OCP.BRep import BRep_Tool
    from OCP.TopAbs import TopAbs_VERTEX
    from OCP.TopoDS import TopoDS

    out = {"vertices_checked": 0, "max_abs_err_mm": None, "max_rel_err": None,
           "examples": []}
    if unit_mm is None:
        return out
    errs, rels = [], []
    for v in unique_subshapes(shape, TopAbs_VERTEX):
        if out["vertices_checked"] >= limit:
            break
        label, _cls, _mode = mapper.entity_of(v)
        if label is None:
            continue
        params = st.part(label, "VERTEX_POINT")
        if not params or not isinstance(params[-1], Ref):
            continue
        cp = st.part(params[-1], "CARTESIAN_POINT")
        if not cp or not isinstance(cp[-1], list) or len(cp[-1]) != 3:
            continue
        xyz = [float(c) * unit_mm for c in cp[-1]]
        p = BRep_Tool.Pnt_s(TopoDS.Vertex_s(v))
        occ = [p.X(), p.Y(), p.Z()]
        err = math.dist(xyz, occ)
        scale = max(1.0, math.hypot(*xyz))
        errs.append(err)
        rels.append(err / scale)
        out["vertices_checked"] += 1
        if len(out["examples"]) < 2:
            out["examples"].append({"vertex_point": label, "cartesian_point": int(params[-1]),
                                    "step_xyz": [float(c) for c in cp[-1]], "occt_xyz_mm": occ})
    if errs:
        out["max_abs_err_mm"] = max(errs)
        out["max_rel_err"] = max(rels)
    return out


def describe_face(face):
    """Short description of an unmapped face: its GeomAbs surface type."""
    from OCP.BRep import BRep_Tool
    from OCP.GeomAdaptor import GeomAdaptor_Surface

    surf = BRep_Tool.Surface_s(face)
    if surf is None:
        return "face:no_surface"
    return "face:GeomAbs_" + _enum_name(GeomAdaptor_Surface(surf).GetType(), "GeomAbs_")


def edge_face_table(faces):
    """(map of edges keyed without location, list of [face, ...] per index)."""
    from OCP.TopAbs import TopAbs_EDGE
    from OCP.TopExp import TopExp_Explorer
    from OCP.TopLoc import TopLoc_Location
    from OCP.TopTools import TopTools_IndexedMapOfShape

    keys = TopTools_IndexedMapOfShape()
    owners = []
    ident = TopLoc_Location()
    for f in faces:
        ex = TopExp_Explorer(f, TopAbs_EDGE)
        while ex.More():
            e = ex.Current()
            i = keys.Add(e.Located(ident))
            if i > len(owners):
                owners.append([])
            if not owners[i - 1] or not owners[i - 1][-1][0].IsSame(f):
                owners[i - 1].append((f, e))
            ex.Next()
    return keys, owners


def describe_edge(edge, table):
    """Short description of an unmapped edge: curve type, seam or not, number of faces."""
    from OCP.BRep import BRep_Tool
    from OCP.GeomAdaptor import GeomAdaptor_Curve
    from OCP.TopoDS import TopoDS

    curve = BRep_Tool.Curve_s(edge, 0.0, 0.0)
    kind = "no_3d_curve" if curve is None else \
        "GeomAbs_" + _enum_name(GeomAdaptor_Curve(curve).GetType(), "GeomAbs_")
    keys, owners = table
    idx = keys.FindIndex(edge)
    pairs = owners[idx - 1] if idx else []
    seam = any(BRep_Tool.IsClosed_s(TopoDS.Edge_s(e), TopoDS.Face_s(f)) for f, e in pairs)
    return f"edge:{kind}:{'seam' if seam else 'not_seam'}:faces={len(pairs)}"


def analyse_file(path, out_path, args):
    from collections import Counter

    from OCP.Bnd import Bnd_Box
    from OCP.BRep import BRep_Tool
    from OCP.BRepBndLib import BRepBndLib
    from OCP.IFSelect import IFSelect_RetDone
    from OCP.STEPControl import STEPControl_Reader
    from OCP.TColStd import TColStd_SequenceOfAsciiString
    from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE
    from OCP.TopoDS import TopoDS

    t0 = time.perf_counter()
    st = StepText(path)
    reader = STEPControl_Reader()
    try:
        status = reader.ReadFile(path)
    except Exception as exc:  # noqa: BLE001
        return {"status": "read_failed", "error": f"ReadFile raised {exc!r}"}
    if status != IFSelect_RetDone:
        return {"status": "read_failed", "error": f"ReadFile returned {status}"}
    try:
        roots = reader.TransferRoots()
    except Exception as exc:  # noqa: BLE001
        return {"status": "transfer_failed", "error": f"TransferRoots raised {exc!r}"}
    shape = reader.OneShape()
    if roots == 0 or shape is None or shape.IsNull():
        return {"status": "no_shape", "error": f"TransferRoots gave {roots}, OneShape null"}
    t_read = time.perf_counter() - t0

    header = {"kind": "header", "file": os.path.basename(path), "file_bytes": st.nbytes,
              "file_sha256": st.sha256, "ocp_version": ocp_version(), "generator": GENERATOR,
              "per_entity": args.per_entity, "seed": args.seed,
              "offset_fraction": args.offset_fraction,
              "max_faces": args.max_faces, "max_edges": args.max_edges}
    header.update(find_length_unit(st))
    names = [TColStd_SequenceOfAsciiString() for _ in range(3)]
    try:
        reader.FileUnits(*names)
        header["occt_file_length_units"] = [names[0].Value(i).ToCString()
                                            for i in range(1, names[0].Length() + 1)]
    except Exception as exc:  # noqa: BLE001
        header["occt_file_length_units"] = f"error: {exc}"

    box = Bnd_Box()
    BRepBndLib.Add_s(shape, box, False)
    if box.IsVoid():
        diag, bbox = 0.0, None
    else:
        bbox = list(box.Get())
        diag = math.sqrt(box.SquareExtent())
    header["bbox_mm"] = [_f(x) for x in bbox] if bbox else None
    header["bbox_diagonal_mm"] = _f(diag)

    mapper = EntityMapper(reader, st)
    errors = []
    unmapped = {"faces": 0, "edges": 0, "reasons": Counter(), "kinds": Counter()}
    counts = Counter()
    records = []
    seen_labels = Counter()

    faces = all_faces = unique_subshapes(shape, TopAbs_FACE)
    counts["faces_unique"] = len(faces)
    faces = subsample(faces, args.max_faces, args.seed)
    counts["faces_considered"] = len(faces)
    for f in faces:
        face = TopoDS.Face_s(f)
        label, cls, mode = mapper.entity_of(face)
        if label is None:
            unmapped["faces"] += 1
            unmapped["reasons"][cls] += 1
            unmapped["kinds"][describe_face(face)] += 1
            continue
        try:
            rec = sample_face(face, label, args, diag, errors)
        except Exception as exc:  # noqa: BLE001
            errors.append(f"face #{label}: {exc!r}")
            counts["faces_failed"] += 1
            continue
        if rec is None:
            counts["faces_without_surface"] += 1
            continue
        rec = {"kind": "face", "entity": label, "step_type": st.keyword(label),
               "entity_class": cls, "map_mode": mode, **rec}
        seen_labels[("face", label)] += 1
        records.append(rec)
        counts["faces_written"] += 1
        counts["face_samples"] += len(rec["samples"])
        if len(rec["samples"]) < args.per_entity:
            counts["faces_short_of_samples"] += 1

    edges = unique_subshapes(shape, TopAbs_EDGE)
    edge_faces = edge_face_table(all_faces)
    counts["edges_unique"] = len(edges)
    edges = [e for e in edges if not BRep_Tool.Degenerated_s(TopoDS.Edge_s(e))]
    counts["edges_degenerate"] = counts["edges_unique"] - len(edges)
    edges = subsample(edges, args.max_edges, args.seed)
    counts["edges_considered"] = len(edges)
    for e in edges:
        edge = TopoDS.Edge_s(e)
        label, cls, mode = mapper.entity_of(edge)
        if label is None:
            unmapped["edges"] += 1
            unmapped["reasons"][cls] += 1
            unmapped["kinds"][describe_edge(edge, edge_faces)] += 1
            continue
        try:
            rec = sample_edge(edge, label, args, errors)
        except Exception as exc:  # noqa: BLE001
            errors.append(f"edge #{label}: {exc!r}")
            counts["edges_failed"] += 1
            continue
        if rec is None:
            counts["edges_without_3d_curve"] += 1
            continue
        rec = {"kind": "edge", "entity": label, "step_type": st.keyword(label),
               "entity_class": cls, "map_mode": mode, **rec}
        seen_labels[("edge", label)] += 1
        records.append(rec)
        counts["edges_written"] += 1
        counts["edge_samples"] += len(rec["samples"])

    counts["duplicate_entity_records"] = sum(n - 1 for n in seen_labels.values() if n > 1)
    header["unit_check"] = unit_check(shape, mapper, st, header["length_unit_in_mm"])
    header["label_checks"] = mapper.label_checks
    header["counts"] = dict(counts)
    header["faces_subsampled"] = counts["faces_considered"] < counts["faces_unique"]
    header["edges_subsampled"] = counts["edges_considered"] < (
        counts["edges_unique"] - counts["edges_degenerate"])
    unmapped["reasons"] = dict(unmapped["reasons"])
    unmapped["kinds"] = dict(unmapped["kinds"])
    header["unmapped"] = unmapped
    header["errors_total"] = len(errors)
    header["errors"] = errors[:MAX_ERRORS_KEPT]
    header["sample_layout"] = SAMPLE_LAYOUT
    header["read_seconds"] = round(t_read, 3)
    header["seconds"] = round(time.perf_counter() - t0, 3)

    tmp = out_path + ".tmp"
    with open(tmp, "w") as fh:
        fh.write(json.dumps(header, separators=(",", ":")) + "\n")
        for rec in records:
            fh.write(json.dumps(rec, separators=(",", ":")) + "\n")
    os.replace(tmp, out_path)
    return {
        "status": "ok", "faces": counts["faces_written"], "edges": counts["edges_written"],
        "samples": counts["face_samples"] + counts["edge_samples"],
        "unmapped_faces": unmapped["faces"], "unmapped_edges": unmapped["edges"],
        "faces_unique": counts["faces_unique"], "edges_unique": counts["edges_unique"],
        "subsampled": header["faces_subsampled"] or header["edges_subsampled"],
        "errors": len(errors), "length_unit_in_mm": header["length_unit_in_mm"],
        "seconds": header["seconds"],
    }


def child_main(argv):
    p = argparse.ArgumentParser()
    p.add_argument("path")
    p.add_argument("out_path")
    p.add_argument("--per-entity", type=int, required=True)
    p.add_argument("--seed", type=int, required=True)
    p.add_argument("--offset-fraction", type=float, required=True)
    p.add_argument("--max-faces", type=int, required=True)
    p.add_argument("--max-edges", type=int, required=True)
    args = p.parse_args(argv)
    try:
        result = analyse_file(args.path, args.out_path, args)
    except Exception as exc:  # noqa: BLE001
        import traceback

        result = {"status": "internal_error", "error": repr(exc),
                  "traceback": traceback.format_exc()[-2000:]}
    sys.stdout.flush()
    # OCCT prints its own messages on stdout; the marker makes our line unambiguous.
    print(RESULT_MARK + json.dumps(result), flush=True)
    return 0


# --------------------------------------------------------------------------------------
# Parent side: plain python, no OCP needed
# --------------------------------------------------------------------------------------

def run_child(python, path, out_path, args):
    cmd = [python, os.path.abspath(__file__), "--child", path, out_path,
           "--per-entity", str(args.per_entity), "--seed", str(args.seed),
           "--offset-fraction", repr(args.offset_fraction),
           "--max-faces", str(args.max_faces), "--max-edges", str(args.max_edges)]
    t0 = time.perf_counter()
    try:
        proc = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                              timeout=args.timeout, text=True, errors="replace")
    except subprocess.TimeoutExpired:
        res = {"status": "timeout", "error": f"no result within {args.timeout} s"}
    else:
        res = None
        for line in reversed(proc.stdout.splitlines()):
            if line.startswith(RESULT_MARK):
                res = json.loads(line[len(RESULT_MARK):])
                break
        if res is None:
            tail = (proc.stderr.strip().splitlines() or ["(no stderr)"])[-1]
            res = {"status": "crashed", "error": f"exit code {proc.returncode}: {tail}"}
    res["wall_seconds"] = round(time.perf_counter() - t0, 3)
    if res["status"] != "ok":
        for p in (out_path, out_path + ".tmp"):
            if os.path.exists(p):
                os.remove(p)
    return res


def summary_line(path, r):
    name = os.path.basename(path)
    if r["status"] != "ok":
        return f"{r['status']:>15}  {name}  {r['wall_seconds']:.1f}s  {r.get('error', '')}"
    extra = ""
    if r["unmapped_faces"] or r["unmapped_edges"]:
        extra += f" unmapped={r['unmapped_faces']}f/{r['unmapped_edges']}e"
    if r["subsampled"]:
        extra += f" subsampled(of {r['faces_unique']}f/{r['edges_unique']}e)"
    return (f"{'ok':>15}  {name}  faces={r['faces']} edges={r['edges']} "
            f"samples={r['samples']} {r['wall_seconds']:.1f}s errors={r['errors']}{extra}")


def parse_args(argv):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("inputs", nargs="+", metavar="FILE_OR_DIR")
    p.add_argument("--out-dir", required=True, help="where the .jsonl files go")
    p.add_argument("--per-entity", type=int, default=8, help="samples per face / edge (8)")
    p.add_argument("--seed", type=int, default=0, help="random seed (0)")
    p.add_argument("--offset-fraction", type=float, default=0.01,
                   help="offset of the projection test points, times the bbox diagonal (0.01)")
    p.add_argument("--max-faces", type=int, default=2000,
                   help="unique faces sampled per file at most, uniform subsample (2000; 0: all)")
    p.add_argument("--max-edges", type=int, default=4000,
                   help="unique edges sampled per file at most (4000; 0: all)")
    p.add_argument("--timeout", type=float, default=300.0, help="seconds per file (300)")
    p.add_argument("--jobs", "-j", type=int, default=1, help="files in parallel (1)")
    p.add_argument("--python", help="python with OCP (default: the project venv's)")
    p.add_argument("--quiet", "-q", action="store_true", help="per-file lines on stderr only for failed files")
    args = p.parse_args(argv)
    if args.per_entity < 1:
        p.error("--per-entity must be at least 1")
    return args


def main(argv):
    if argv and argv[0] == "--child":
        return child_main(argv[1:])
    args = parse_args(argv)
    files = collect_files(args.inputs)
    if not files:
        raise SystemExit("error: no STEP files found")
    names = [os.path.basename(f) for f in files]
    dups = sorted({n for n in names if names.count(n) > 1})
    if dups:
        raise SystemExit(f"error: several inputs share a file name: {', '.join(dups)}")
    os.makedirs(args.out_dir, exist_ok=True)
    python = find_python(args.python)

    t0 = time.perf_counter()
    results = {}
    with concurrent.futures.ThreadPoolExecutor(max_workers=max(1, args.jobs)) as pool:
        futs = {pool.submit(run_child, python, f,
                            os.path.join(args.out_dir, os.path.basename(f) + ".jsonl"),
                            args): f for f in files}
        for fut in concurrent.futures.as_completed(futs):
            path = futs[fut]
            results[path] = fut.result()
            if not args.quiet or results[path]["status"] != "ok":
                print(summary_line(path, results[path]), file=sys.stderr, flush=True)
    total = time.perf_counter() - t0

    summary = {"generator": GENERATOR, "total_seconds": round(total, 3),
               "settings": {k: getattr(args, k) for k in (
                   "per_entity", "seed", "offset_fraction", "max_faces", "max_edges",
                   "timeout", "jobs")},
               "files": [dict(file=os.path.basename(f), **results[f]) for f in files]}
    # merge with an existing summary so that runs over several inputs accumulate
    spath = os.path.join(args.out_dir, "_summary.json")
    if os.path.exists(spath):
        try:
            with open(spath) as fh:
                old = json.load(fh)
            mine = {e["file"] for e in summary["files"]}
            summary["files"] = [e for e in old.get("files", []) if e["file"] not in mine] + \
                summary["files"]
        except (OSError, ValueError, KeyError):
            pass
    with open(spath + ".tmp", "w") as fh:
        json.dump(summary, fh, indent=1)
    os.replace(spath + ".tmp", spath)

    ok = sum(1 for r in results.values() if r["status"] == "ok")
    if not args.quiet:
        print(f"{ok}/{len(files)} files ok in {total:.1f} s", file=sys.stderr)
    return 0 if ok == len(files) else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
