#!/usr/bin/env bash
# The version is stated once (project(VERSION) in CMakeLists.txt) and must agree everywhere it
# shows: `revreplay --version`, every manifest, the CHANGELOG's newest entry, CITATION.cff and,
# when the checked-out commit carries a release tag, that tag (v<version>).
#   version_test.sh <source dir> <revreplay binary> <project version>
set -euo pipefail
src=$1 bin=$2 ver=$3
fail() { echo "FAIL: $*"; exit 1; }
out=$("$bin" --version)
[[ "$out" == "revreplay $ver "* ]] || fail "revreplay --version says '$out', CMake says $ver"
first=$(grep -m1 -E '^## [0-9]' "$src/CHANGELOG.md" | awk '{print $2}')
[ "$first" = "$ver" ] || fail "CHANGELOG.md's newest entry is $first, CMake says $ver"
grep -qE "^version: \"?$ver\"?\$" "$src/CITATION.cff" || fail "CITATION.cff does not say version: $ver"
d=$(mktemp -d); trap 'rm -rf "$d"' EXIT
"$bin" run --out "$d/r" --experiments 1 --trials 1 --integrator euler --body kinematic --quiet >/dev/null 2>&1
grep -q "\"version\": \"$ver\"" "$d/r/manifest.json" || fail "manifest.json does not record version $ver"
rev=$(grep -o '"git_revision": "[^"]*"' "$d/r/manifest.json" | cut -d'"' -f4)
if git -C "$src" rev-parse --git-dir >/dev/null 2>&1; then
  head=$(git -C "$src" rev-parse --short=12 HEAD)
  [[ "$rev" == *"$head"* || "$rev" == "v$ver"* ]] ||
    fail "manifest git_revision '$rev' is not the checked-out commit $head (stale build?)"
  if tag=$(git -C "$src" describe --exact-match --tags --match 'v[0-9]*' HEAD 2>/dev/null); then
    [ "$tag" = "v$ver" ] || fail "HEAD is tagged $tag but the version is $ver"
  fi
fi
echo "PASS: version $ver agrees (binary, manifest $rev, CHANGELOG, CITATION.cff, tag)"
