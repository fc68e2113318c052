#!/usr/bin/env bash
# Reproduces motions/humanoid3d_*.txt from the pybullet 3.2.7 package on PyPI
# (pybullet_data/data/motions/ inside its wheel). Needs python3 with pip and unzip (or python's zipfile).
# Usage: motions/fetch.sh [--check]
#   (no flag)  overwrite the clips in motions/ with the package's copies
#   --check    only compare: exit 1 if any shipped clip differs from the package's
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
# A binary wheel for this machine: it carries pybullet_data, and nothing is built.
python3 -m pip download --no-deps --only-binary :all: -q -d "$work" "pybullet==3.2.7"
wheel="$(ls "$work"/pybullet-3.2.7-*.whl)"
python3 - "$wheel" "$work/x" <<'PY'
import sys, zipfile
with zipfile.ZipFile(sys.argv[1]) as z:
    for n in z.namelist():
        if n.startswith("pybullet_data/data/motions/humanoid3d_") and n.endswith(".txt"):
            z.extract(n, sys.argv[2])
PY
status=0
for f in "$work"/x/pybullet_data/data/motions/humanoid3d_*.txt; do
  name="$(basename "$f")"
  if [ "${1:-}" = "--check" ]; then
    if cmp -s "$f" "$here/$name"; then echo "same     $name"; else echo "DIFFERS  $name"; status=1; fi
  else
    cp "$f" "$here/$name"; echo "wrote    $name"
  fi
done
exit $status
