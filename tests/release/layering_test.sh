#!/usr/bin/env bash
# Layering test (ctest: Layering.IncludesFollowTheRooms). Every quoted `#include "room/..."` in
# src/<room>/ and python/src/ (room `python`) must be allowed by the table in
# docs/architecture.md ("Who may include whom", the rows between the layering-table markers).
# A quoted include without a directory must be the generated version.hpp; a folder of src/
# without a row in the table fails too. Each violation is reported as file:line.
# Before the real scan the checker is run on a small planted tree, so that a checker that
# finds nothing cannot pass.
#   usage: layering_test.sh SOURCE_DIR
set -euo pipefail
src=$1
doc=$src/docs/architecture.md
[ -f "$doc" ] || { echo "FAIL: $doc not found"; exit 1; }

# check DOC ROOT: prints one line per violation; returns 1 if there was any.
check() {
  local doc=$1 root=$2
  declare -A allowed=()
  local in_table=0 line room may n_rooms=0
  while IFS= read -r line; do
    case $line in
      *'<!-- layering table'*) in_table=1; continue ;;
      *'<!-- end of layering table'*) in_table=0; continue ;;
    esac
    [ "$in_table" = 1 ] && [[ $line == '|'* ]] || continue
    room=$(printf '%s\n' "$line" | awk -F'|' '{print $2}' | grep -o '`[a-z_]*`' | tr -d '`' | head -n1 || true)
    [ -n "$room" ] || continue  # the header and separator rows
    may=$(printf '%s\n' "$line" | awk -F'|' '{print $3}' | grep -o '`[a-z_]*`' | tr -d '`' | tr '\n' ' ' || true)
    allowed[$room]=" $may "
    n_rooms=$((n_rooms + 1))
  done <"$doc"
  if [ "$n_rooms" -lt 2 ]; then
    echo "$doc: no layering table found (the rows between <!-- layering table ... --> and <!-- end of layering table -->)"
    return 1
  fi

  local bad=0 scanned=0 f rel from lineno inc to
  while IFS= read -r -d '' f; do
    rel=${f#"$root"/}
    case $rel in
      src/*/*) from=${rel#src/}; from=${from%%/*} ;;
      python/src/*) from=python ;;
      *) continue ;;  # src/version.hpp.in: no room, includes nothing of the project
    esac
    if [ -z "${allowed[$from]+x}" ]; then
      echo "$rel: room '$from' has no row in docs/architecture.md's layering table"
      bad=1
      continue
    fi
    while IFS=: read -r lineno inc; do
      scanned=$((scanned + 1))
      inc=$(printf '%s\n' "$inc" | sed -E 's/^[[:space:]]*#[[:space:]]*include[[:space:]]*"([^"]*)".*/\1/')
      if [[ $inc != */* ]]; then
        if [ "$inc" != version.hpp ]; then
          echo "$rel:$lineno: #include \"$inc\" names no room (only the generated version.hpp may)"
          bad=1
        fi
        continue
      fi
      to=${inc%%/*}
      if [ -z "${allowed[$to]+x}" ]; then
        echo "$rel:$lineno: #include \"$inc\": '$to' is not a room of docs/architecture.md's layering table"
        bad=1
      elif [[ ${allowed[$from]} != *" $to "* ]]; then
        echo "$rel:$lineno: #include \"$inc\": $from may not include $to (docs/architecture.md, who may include whom)"
        bad=1
      fi
    done < <(grep -nE '^[[:space:]]*#[[:space:]]*include[[:space:]]*"' "$f" || true)
  done < <(find "$root/src" "$root/python/src" -type f \( -name '*.hpp' -o -name '*.cpp' -o -name '*.h' -o -name '*.in' \) -print0 2>/dev/null | sort -z)
  if [ "$scanned" = 0 ]; then
    echo "$root: no quoted includes found under src/"
    return 1
  fi
  return "$bad"
}

# The checker on a planted tree: one allowed include, and one the table forbids.
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
mkdir -p "$work/docs" "$work/src/body" "$work/src/model" "$work/src/common" "$work/python/src"
cp "$doc" "$work/docs/architecture.md"
printf '#include "common/errors.hpp"\n#include "model/params.hpp"\n' >"$work/src/body/planted.cpp"
printf '#include "common/errors.hpp"\n' >"$work/src/model/ok.cpp"
: >"$work/src/common/empty.hpp"
: >"$work/python/src/empty.cpp"
if out=$(check "$work/docs/architecture.md" "$work"); then
  echo "FAIL: the checker accepts src/body including model/ (planted); its output: $out"
  exit 1
fi
[[ $out == *"src/body/planted.cpp:2:"* ]] || { echo "FAIL: the planted violation was not named: $out"; exit 1; }
[[ $out != *"planted.cpp:1:"* && $out != *"ok.cpp"* ]] || { echo "FAIL: allowed includes reported: $out"; exit 1; }

# The real tree.
if ! out=$(check "$doc" "$src"); then
  echo "$out"
  echo "FAIL: includes that docs/architecture.md's layering table does not allow (above)"
  exit 1
fi
echo "PASS: every #include \"room/...\" in src/ and python/src/ follows docs/architecture.md"
