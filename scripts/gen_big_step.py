#!/usr/bin/env python3
"""Generate a large STEP file (default about 50 MB, at least 800,000 entities) for benchmarks.

Usage:
    scripts/gen_big_step.py OUT [--target-mb 50] [--min-entities 800000] [--seed 1]

The file is one compound of many distinct solids (not instances): filleted, drilled plates
and drilled flanges whose dimensions, fillet radii and hole patterns vary per part, laid out
on a grid so they do not overlap. A few parts are built and written first to measure bytes
and entities per part; then enough parts are built to reach both targets and written as one
AP214 STEP with OCP's STEPControl_Writer. The FILE_NAME time stamp is pinned, so the same
options give the same bytes. Prints the byte size, the entity count (records `#N=`) and the
time taken.

Needs cadquery; if it is not importable, the script re-runs itself with the project venv's
python (${CADTO3D_VENV:-~/.cache/cadto3d/venv}).
"""

import argparse
import math
import os
import random
import re
import sys
import tempfile
import time

from script_common import ensure_cadquery

FIXED_TIMESTAMP = "2000-01-01T00:00:00"
ENTITY_RE = re.compile(rb"^#\d+\s*=", re.MULTILINE)
CALIBRATION_PARTS = 12
GRID_PITCH = 80.0  # mm between part origins; every part fits in 70 x 70


# --------------------------------------------------------------------------------------
# Parametric parts
# --------------------------------------------------------------------------------------

def make_plate(rng):
    """Filleted rectangular plate with a grid of through holes."""
    import cadquery as cq

    length = rng.uniform(35.0, 65.0)
    width = rng.uniform(22.0, 45.0)
    height = rng.uniform(6.0, 18.0)
    r_vert = rng.uniform(1.5, min(length, width) / 6.0)
    r_top = rng.uniform(0.4, min(1.6, height / 5.0))
    nx, ny = rng.randint(2, 4), rng.randint(1, 3)
    dia = rng.uniform(2.5, min(length / (nx + 1), width / (ny + 1)) * 0.6)
    sx = (length - 2 * r_vert - dia) * 0.75 / max(nx - 1, 1)
    sy = (width - 2 * r_vert - dia) * 0.75 / max(ny - 1, 1)
    return (cq.Workplane("XY").box(length, width, height)
            .edges("|Z").fillet(r_vert)
            .faces(">Z").edges().fillet(r_top)
            .faces(">Z").workplane().rarray(sx, sy, nx, ny).hole(dia)
            .val())


def make_flange(rng):
    """Revolved flange with a bore, a chamfered, filleted hub and a bolt circle."""
    import cadquery as cq

    r_out = rng.uniform(20.0, 34.0)
    r_hub = rng.uniform(r_out * 0.45, r_out * 0.6)
    r_bore = rng.uniform(r_hub * 0.4, r_hub * 0.7)
    t_flange = rng.uniform(4.0, 9.0)
    h_hub = rng.uniform(t_flange + 5.0, t_flange + 20.0)
    n_bolts = rng.randint(3, 8)
    d_bolt = rng.uniform(2.0, min(6.0, (r_out - r_hub) * 0.5))
    r_bolt = (r_out + r_hub) / 2.0
    r_fil = rng.uniform(0.8, 2.0)
    chamfer = rng.uniform(0.5, 1.5)
    # Half profile in XZ (x = radius), revolved about Z; the hub fillet is an arc.
    cx, cz = r_hub + r_fil, t_flange + r_fil
    mid = (cx - r_fil * math.sqrt(0.5), cz - r_fil * math.sqrt(0.5))
    body = (cq.Workplane("XZ")
            .moveTo(r_bore, 0).lineTo(r_out, 0).lineTo(r_out, t_flange)
            .lineTo(cx, t_flange).threePointArc(mid, (r_hub, cz))
            .lineTo(r_hub, h_hub - chamfer).lineTo(r_hub - chamfer, h_hub)
            .lineTo(r_bore, h_hub).close()
            .revolve(360, (0, 0, 0), (0, 1, 0)))
    pts = [(r_bolt * math.cos(2 * math.pi * k / n_bolts),
            r_bolt * math.sin(2 * math.pi * k / n_bolts)) for k in range(n_bolts)]
    return (body.faces("<Z").workplane(origin=(0, 0, 0)).pushPoints(pts).hole(d_bolt)
            .val())


def make_part(seed, index):
    """Part number `index`: deterministic for (seed, index), distinct from its neighbours."""
    rng = random.Random(seed * 1_000_003 + index)
    part = make_flange(rng) if index % 3 == 2 else make_plate(rng)
    col, row = index % 32, index // 32
    return part.translate((col * GRID_PITCH, row * GRID_PITCH, 0.0))


def build_parts(seed, start, count, progress):
    parts = []
    t0 = time.perf_counter()
    for i in range(start, start + count):
        parts.append(make_part(seed, i))
        if progress and (i - start + 1) % 100 == 0:
            print(f"  built {i - start + 1}/{count} parts ({time.perf_counter() - t0:.1f} s)",
                  file=sys.stderr, flush=True)
    return parts


# --------------------------------------------------------------------------------------
# Writing and measuring
# --------------------------------------------------------------------------------------

def write_compound(parts, path):
    import cadquery as cq
    from OCP.IFSelect import IFSelect_RetDone
    from OCP.Interface import Interface_Static
    from OCP.STEPControl import STEPControl_AsIs, STEPControl_Writer

    compound = cq.Compound.makeCompound(parts)
    writer = STEPControl_Writer()
    Interface_Static.SetCVal_s("write.step.schema", "AP214IS")
    Interface_Static.SetCVal_s("xstep.cascade.unit", "MM")
    Interface_Static.SetCVal_s("write.step.unit", "MM")
    if writer.Transfer(compound.wrapped, STEPControl_AsIs) != IFSelect_RetDone:
        raise RuntimeError("STEP transfer failed")
    if writer.Write(path) != IFSelect_RetDone:
        raise RuntimeError(f"STEP write failed: {path}")


def pin_timestamp_and_count(path):
    """Pin the FILE_NAME time stamp; return (bytes, entities)."""
    with open(path, "rb") as fh:
        data = fh.read()
    head_end = data.find(b"ENDSEC;")
    head = data[:head_end] if head_end > 0 else b""
    new_head = re.sub(rb"(FILE_NAME\s*\(\s*'(?:[^']|'')*'\s*,\s*')[^']*(')",
                      lambda m: m.group(1) + FIXED_TIMESTAMP.encode() + m.group(2),
                      head, count=1)
    if new_head != head:
        data = new_head + data[head_end:]
        with open(path, "wb") as fh:
            fh.write(data)
    return len(data), len(ENTITY_RE.findall(data))


def mean_id_digits(n):
    """Mean number of decimal digits of the integers 1..n."""
    total, lo, d = 0, 1, 1
    while lo <= n:
        hi = min(n, lo * 10 - 1)
        total += (hi - lo + 1) * d
        lo, d = lo * 10, d + 1
    return total / max(n, 1)


def calibrate(seed):
    """Write a small sample; return (bytes per part, entities per part, '#' per entity)."""
    parts = build_parts(seed, 0, CALIBRATION_PARTS, progress=False)
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "calibration.step")
        write_compound(parts, path)
        size, entities = pin_timestamp_and_count(path)
        with open(path, "rb") as fh:
            hashes = fh.read().count(b"#")
    return size / CALIBRATION_PARTS, entities / CALIBRATION_PARTS, hashes / entities


def parts_for_targets(seed, target_bytes, min_entities):
    """Smallest part count whose predicted file meets both targets. Entity ids (and the
    references to them) get longer as the file grows, so the per-part size measured on the
    small sample is corrected for the mean number of digits of `#id`s."""
    bytes_pp, ents_pp, hashes_pe = calibrate(seed)
    calib_digits = mean_id_digits(round(ents_pp * CALIBRATION_PARTS))

    def predicted_bytes(n):
        ents = n * ents_pp
        return n * bytes_pp + ents * hashes_pe * (mean_id_digits(round(ents)) - calib_digits)

    n = max(1, math.ceil(min_entities / ents_pp * 1.02))
    while predicted_bytes(n) < target_bytes:
        n += 1
    print(f"calibration: {bytes_pp / 1e3:.1f} kB, {ents_pp:.0f} entities per part "
          f"-> {n} parts, predicted {predicted_bytes(n) / 1e6:.1f} MB", file=sys.stderr)
    return n


def parse_args(argv):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("out", help="output STEP file")
    p.add_argument("--target-mb", type=float, default=50.0, help="target size in MB (1e6 B)")
    p.add_argument("--min-entities", type=int, default=800_000,
                   help="at least this many entity records")
    p.add_argument("--seed", type=int, default=1, help="variation seed")
    p.add_argument("--parts", type=int, help="number of parts (overrides the targets)")
    return p.parse_args(argv)


def main(argv=None):
    args = parse_args(sys.argv[1:] if argv is None else argv)
    ensure_cadquery(__file__)
    t_start = time.perf_counter()
    if args.parts:
        n_parts = args.parts
    else:
        n_parts = parts_for_targets(args.seed, args.target_mb * 1e6, args.min_entities)
    t0 = time.perf_counter()
    parts = build_parts(args.seed, 0, n_parts, progress=True)
    t_build = time.perf_counter() - t0
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    tmp = args.out + ".tmp"
    t0 = time.perf_counter()
    write_compound(parts, tmp)
    t_write = time.perf_counter() - t0
    size, entities = pin_timestamp_and_count(tmp)
    os.replace(tmp, args.out)
    total = time.perf_counter() - t_start
    print(f"wrote {args.out}: {size} bytes ({size / 1e6:.1f} MB), {entities} entities, "
          f"{n_parts} solids; build {t_build:.1f} s, write {t_write:.1f} s, total {total:.1f} s")
    if entities < args.min_entities:
        print(f"warning: only {entities} entities (< {args.min_entities})", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
