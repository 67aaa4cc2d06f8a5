#!/usr/bin/env bash
# Install test (ctest: Install.FromACopyWithTheSourceRemoved). Copies the source tree, builds it
# with REVREPLAY_NATIVE=ON (-march=native), installs it to a prefix and deletes the copy and its
# build; then, from a directory with nothing of revreplay in it, runs every command from the
# installed copy, the Python module (equal to the CLI), the main job (the installed
# scripts/main.sh), and a CMake project that links
# revreplay::core; and checks that the native build's results are byte-identical to those of
# the portable build under test (BUILD_BIN).
#   usage: install_test.sh SOURCE_DIR BUILD_BIN
set -euo pipefail
src=$1 portable=$2
here=$(cd "$(dirname "$0")" && pwd)
work=$(mktemp -d /tmp/revreplay_install_XXXXXX)
trap 'rm -rf "$work"' EXIT
say() { echo "install_test: $*" >&2; }

say "copying the source tree"
mkdir -p "$work/src"
# (Only files that exist: a file moved or deleted in the working tree but not yet committed is
# still in git's index.)
(cd "$src" && git ls-files -z -co --exclude-standard 2>/dev/null || find . -type f -not -path './build*' -not -path './.git/*' -print0) |
  (cd "$src" && while IFS= read -r -d '' f; do if [ -e "$f" ] || [ -L "$f" ]; then printf '%s\0' "$f"; fi; done |
     xargs -0 cp --parents -t "$work/src")
say "building (native) and installing to $work/prefix"
cmake -S "$work/src" -B "$work/build" -DCMAKE_BUILD_TYPE=Release -DREVREPLAY_NATIVE=ON -DBUILD_TESTING=OFF \
  -DREVREPLAY_BENCH=OFF >/dev/null
cmake --build "$work/build" -j "$(nproc)" >/dev/null
cmake --install "$work/build" --prefix "$work/prefix" >/dev/null
rm -rf "$work/src" "$work/build"
P=$work/prefix B=$P/bin/revreplay D=$P/share/revreplay
mkdir -p "$work/run" && cd "$work/run"

say "every command from the installed copy"
"$B" --version
"$B" params --ini --preset paper >/dev/null
"$B" run --experiments 3 --trials 4 --body kinematic --integrator euler --seed 4 --quiet --out native_run
"$portable" run --experiments 3 --trials 4 --body kinematic --integrator euler --seed 4 --quiet --out portable_run
"$B" run --experiments 2 --trials 2 --seed 4 --quiet --set trial.timeout=40 --out native_ode
"$portable" run --experiments 2 --trials 2 --seed 4 --quiet --set trial.timeout=40 --out portable_ode
traj=$D/validation/trajectories/winding_two_goals.csv
"$B" trace --trajectory "$traj" --out native_trace >/dev/null 2>&1
"$portable" trace --trajectory "$traj" --out portable_trace >/dev/null 2>&1
"$B" trace --trajectory "$traj" --preset "$D/models/paper.ini" --integrator euler --out native_paper >/dev/null 2>&1
"$B" accuracy --out acc --dts 0.01,0.005 --rtols 1e-4,1e-6 --reference-rtol 1e-8 --quiet   # default trajectory from share/
grep -q "share/revreplay/validation/trajectories/winding_two_goals.csv" acc/manifest.json
"$B" replay-analysis --out ra --runs 0 --lengths 0.6 --tau-es 1 --psi-maxes 4 --inhibition off >/dev/null 2>&1
cat > s.ini <<INI
[sweep]
experiments = 2
trials = 2
[set]
body.model = kinematic
numerics.integrator = euler
[grid]
replay.enabled = true, false
INI
"$B" sweep --config s.ini --shard 1/2 --out sh1 --quiet
"$B" sweep --config s.ini --shard 2/2 --out sh2 --quiet
"$B" merge --config s.ini --out merged sh1 sh2 2>/dev/null
"$B" rerun --manifest native_run/manifest.json --out rerun 2>/dev/null
cmp native_run/trials.csv rerun/trials.csv

say "native and portable builds give the same bytes"
cmp native_run/trials.csv portable_run/trials.csv
cmp native_ode/trials.csv portable_ode/trials.csv
for f in rates.csv currents.csv psi.csv stp_d.csv stp_f.csv action.csv weights_final.csv elig_final.csv events.csv; do
  cmp "native_trace/$f" "portable_trace/$f"
done

say "the Python module from the installed copy"
pyd=$(ls -d "$P"/lib/python3.*/dist-packages)
PYTHONPATH=$pyd /usr/bin/python3 - "$work/run/native_run/trials.csv" "$P" <<'PY'
import sys, pandas as pd, revreplay
assert revreplay.__file__.startswith(sys.argv[2]), revreplay.__file__
df = revreplay.run(experiments=3, trials=4, body="kinematic", integrator="euler", seed=4)
ref = pd.read_csv(sys.argv[1], float_precision="round_trip").astype(df.dtypes.to_dict())
pd.testing.assert_frame_equal(df, ref, check_exact=True)
print("python module from", revreplay.__file__, "==", sys.argv[1])
PY

say "the main job from the installed copy"
OUT=$work/run/main bash "$D/scripts/main.sh" >/dev/null 2>&1
test -s "$work/run/main/figures/main_small_reference.png"
test -s "$work/run/main/summary.csv"

say "a CMake project linking revreplay::core"
cp -r "$here/consumer" "$work/consumer"
# It asks for the installed binary's own major.minor: the package must be compatible with it.
ver=$("$P/bin/revreplay" --version | awk '{print $2}' | cut -d. -f1,2)
cmake -S "$work/consumer" -B "$work/consumer/build" -DCMAKE_PREFIX_PATH="$P" -DREVREPLAY_WANTED="$ver" >/dev/null
cmake --build "$work/consumer/build" >/dev/null
"$work/consumer/build/consumer"
say "passed"
