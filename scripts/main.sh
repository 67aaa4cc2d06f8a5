#!/usr/bin/env bash
# The main job: a small replay-vs-no-replay experiment (8 experiments x 30 trials, kinematic body,
# published 10 ms loop) and its figure. It leads with the replay effect at the same tau_e = 0.04 s,
# eta = 1 (replay against no replay: the ratio of the last-10 means, printed at the end) and keeps
# Fig. 6's best case for no replay (tau_e = 1 s, eta = 0.01) in the figure and summary.csv.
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
/usr/bin/python3 - "$out/stats.json" <<'PY'
import json, sys
t = json.load(open(sys.argv[1]))["tests"]["reference"]
print("replay vs no replay at tau_e = 0.04 s, eta = 1 (8 x 30): last-10 mean ratio %.2f, paired Wilcoxon p = %.3g"
      % (t["ratio_last10"], t["p_last10"]))
PY
echo "figure: $out/figures/main_small_reference.png (with no replay's best case, tau_e = 1 s, eta = 0.01)"
