#!/usr/bin/env bash
# Negative self-check of scripts/check-deps: on a tiny tree with one include that breaks the graph
# (planning/ including perception/) it must fail and name the offending file; on the same tree
# without that include it must pass.
# Usage: tests/scripts/check_deps_test.sh [path/to/check-deps]
set -euo pipefail
check_deps="${1:-$(dirname "$0")/../../scripts/check-deps}"
tree="$(mktemp -d)"
trap 'rm -rf "$tree"' EXIT

mkdir -p "$tree/sim" "$tree/perception" "$tree/planning"
printf '#pragma once\n' > "$tree/sim/types.h"
printf '#pragma once\n#include "sim/types.h"\n' > "$tree/perception/tracker.h"
printf '#include "planning/astar.h"\n#include "sim/types.h"\n' > "$tree/planning/astar.cpp"
printf '#pragma once\n#include "sim/types.h"\n' > "$tree/planning/astar.h"

if ! output="$("$check_deps" --root "$tree" 2>&1)"; then
  echo "FAIL: check-deps rejects a clean tree:"
  echo "$output"
  exit 1
fi

printf '#include "perception/tracker.h"\n' >> "$tree/planning/astar.cpp"
status=0
output="$("$check_deps" --root "$tree" 2>&1)" || status=$?
echo "$output"
if [[ $status -eq 0 ]]; then
  echo "FAIL: check-deps accepted planning/astar.cpp including perception/tracker.h"
  exit 1
fi
if ! grep -q 'planning/astar.cpp:3: #include "perception/tracker.h"' <<<"$output"; then
  echo "FAIL: the message does not name planning/astar.cpp:3 and the include"
  exit 1
fi
echo "PASS: check-deps exits $status and names the file"
