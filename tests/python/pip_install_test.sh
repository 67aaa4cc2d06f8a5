#!/usr/bin/env bash
# `pip install .` and `pip wheel .` offline in a fresh venv (ctest Python.PipInstallInAVenv):
# Debian's python3 -m venv --system-site-packages, pip with --no-index --no-build-isolation
# (Debian's setuptools and wheel), the wheel built from the CMake tree BUILD_DIR (brought up to
# date, not rebuilt). Then, from another directory and without PYTHONPATH: the installed package
# imports from the venv, has its version, stubs and py.typed, and runs one small `run`; the wheel
# installs into a second venv and runs too. The source tree is left as it was.
#   usage: pip_install_test.sh SOURCE_DIR BUILD_DIR
set -euo pipefail
src=$(cd "$1" && pwd) build=$(cd "$2" && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
unset PYTHONPATH
export REVREPLAY_BUILD_DIR=$build PIP_NO_INDEX=1 PIP_DISABLE_PIP_VERSION_CHECK=1 PIP_NO_CACHE_DIR=1
# The source tree's state: changed files and untracked or ignored paths too (what pip could leave:
# egg-info, build/, dist/ are ignored); not __pycache__, which other tests running at the same
# time (ctest -j) may write there.
tree_state() { git -C "$src" status --porcelain --ignored 2>/dev/null | grep -v '__pycache__/$' || true; }
before=$(tree_state)

/usr/bin/python3 -m venv --system-site-packages "$work/venv"
"$work/venv/bin/pip" install --quiet --no-build-isolation --no-index "$src"
"$work/venv/bin/pip" wheel --quiet --no-build-isolation --no-index --no-deps -w "$work/wheels" "$src"
wheel=$(ls "$work"/wheels/revreplay-*.whl)
case $wheel in *-cp3*-linux_*.whl) ;; *) echo "FAIL: the wheel is not tagged for this platform: $wheel"; exit 1 ;; esac

check='
import os, sys
import revreplay
where = os.path.dirname(revreplay.__file__)
assert where.startswith(sys.prefix), (where, sys.prefix)
for f in ("py.typed", "_core.pyi"):
    assert os.path.isfile(os.path.join(where, f)), f
assert revreplay.__version__ == revreplay._core.__version__, revreplay.__version__
df = revreplay.run(experiments=1, trials=2, body="kinematic", integrator="euler", threads=1)
assert len(df) == 2 and df.attrs["version"] == revreplay.__version__
print("installed revreplay", revreplay.__version__, "in", where)
'
(cd "$work" && "$work/venv/bin/python" -c "$check")
/usr/bin/python3 -m venv --system-site-packages "$work/venv2"
"$work/venv2/bin/pip" install --quiet --no-index "$wheel"
(cd "$work" && "$work/venv2/bin/python" -c "$check")

after=$(tree_state)
if [ "$before" != "$after" ]; then
  echo "FAIL: pip changed the source tree:"; diff <(echo "$before") <(echo "$after") || true; exit 1
fi
echo "pip install, pip wheel: ok"
