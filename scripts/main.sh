#!/usr/bin/env bash
# The main job: a small replay-vs-no-replay experiment (Fig. 6's best cases, 8 experiments x 30
# trials, kinematic body, published 10 ms loop) and its figure.
#   From the source tree: sets up and builds first; output in out/main/.
#   From an installed copy (PREFIX/share/revreplay/scripts/main.sh): uses PREFIX/bin/revreplay;
#   output in ./out/main (or $OUT).
# Output: trials, summary.csv, stats.json, figures/main_small_reference.png.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
if [ -f "$here/CMakeLists.txt" ]; then
  cd "$here"
  scripts/setup.sh
  B=build/revreplay
else
  B="$here/../../bin/revreplay"
fi
out=${OUT:-out/main}
"$B" sweep --config "$here/experiments/main_small.ini" --out "$out" --force
/usr/bin/python3 "$here/experiments/figures.py" "$out"
echo "figure: $out/figures/main_small_reference.png"
