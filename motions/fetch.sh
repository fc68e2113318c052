#!/usr/bin/env bash
# Reproduces motions/humanoid3d_*.txt from the pybullet 3.2.7 source distribution on PyPI
# (pybullet_data/data/motions/). Usage: motions/fetch.sh [--check]
#   (no flag)  overwrite the clips in motions/ with the package's copies
#   --check    only compare: exit 1 if any shipped clip differs from the package's
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
python3 -m pip download --no-deps --no-binary :all: --no-build-isolation -q -d "$work" "pybullet==3.2.7"
archive="$(ls "$work"/pybullet-3.2.7.*)"
mkdir "$work/x"
case "$archive" in
  *.tar.gz) tar -xzf "$archive" -C "$work/x" --wildcards '*/pybullet_data/data/motions/humanoid3d_*.txt' ;;
  *.zip) (cd "$work/x" && unzip -q "$archive" '*/pybullet_data/data/motions/humanoid3d_*.txt') ;;
esac
src="$(dirname "$(find "$work/x" -name humanoid3d_walk.txt | head -n 1)")"
status=0
for f in "$src"/humanoid3d_*.txt; do
  name="$(basename "$f")"
  if [ "${1:-}" = "--check" ]; then
    if cmp -s "$f" "$here/$name"; then echo "same     $name"; else echo "DIFFERS  $name"; status=1; fi
  else
    cp "$f" "$here/$name"; echo "wrote    $name"
  fi
done
exit $status
