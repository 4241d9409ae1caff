#!/usr/bin/env bash
# Fills fuzz/corpus/read/ with the small STEP files (< 200 KB) of the shared corpus plus
# examples/bracket.step. The corpus is gitignored: never commit it.
# Usage (from anywhere): bash fuzz/seed.sh [SHARED_CORPUS_DIR]
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/.." && pwd)"
src="${1:-$root/../shared/corpus}"
out="$here/corpus/read"
mkdir -p "$out"
n=0
if [ -d "$src" ]; then
    while IFS= read -r -d '' f; do
        cp -f "$f" "$out/"
        chmod u+w "$out/$(basename "$f")"
        n=$((n + 1))
    done < <(find "$src" -maxdepth 1 -type f \( -iname '*.step' -o -iname '*.stp' \) -size -200k -print0)
else
    echo "seed.sh: no shared corpus at $src; seeding from examples/ only" >&2
fi
if [ -f "$root/examples/bracket.step" ]; then
    cp -f "$root/examples/bracket.step" "$out/"
    chmod u+w "$out/bracket.step"
    n=$((n + 1))
fi
echo "seed.sh: $n files in $out"
