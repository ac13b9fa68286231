#!/usr/bin/env bash
# `evbsort map --scenario case_a` written to a temporary folder, then read back by PyYAML and Pillow
# (tests/tools/check_map_yaml.py), from another working directory.
#   tests/tools/map_yaml_test.sh path/to/evbsort [scenario]   (default scenario: case_a)
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
evbsort="${1:?usage: map_yaml_test.sh path/to/evbsort [scenario]}"
scenario="${2:-case_a}"

# Debian's python3 has python3-yaml and python3-pil; a python3 earlier on PATH (pyenv, venv) may not.
python=""
for candidate in python3 /usr/bin/python3; do
  if command -v "$candidate" >/dev/null && "$candidate" -c 'import yaml, PIL' 2>/dev/null; then
    python="$candidate"
    break
  fi
done
if [[ -z $python ]]; then
  echo "map_yaml_test: no python3 with yaml and PIL (Debian: python3-yaml python3-pil)" >&2
  exit 1
fi

tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
mkdir "$tmp/maps" "$tmp/elsewhere"
summary="$("$evbsort" map --scenario "$scenario" --out "$tmp/maps/map.yaml")"
echo "evbsort: $summary"
scenario_json="$root/assets/scenarios/$scenario.json"
[[ -f $scenario ]] && scenario_json="$scenario"
cd "$tmp/elsewhere"  # the image must be found beside the YAML, not in the working directory
"$python" "$root/tests/tools/check_map_yaml.py" "$tmp/maps/map.yaml" --summary "$summary" \
  --scenario "$scenario_json"
