#!/usr/bin/env bash
# Lists the longest functions of the libraries and the CLI (universal-ctags' start and end
# lines, so a function's length counts its signature, body and closing brace).
# Usage: scripts/function-lengths.sh [--max N] [--top K] [DIR...]
# With --max N, exits 1 when any function is longer than N lines (the ctest check uses 80).
set -euo pipefail
cd "$(dirname "$0")/.."
max=""
top=10
dirs=()
while [ $# -gt 0 ]; do
  case "$1" in
    --max) max="$2"; shift 2 ;;
    --top) top="$2"; shift 2 ;;
    *) dirs+=("$1"); shift ;;
  esac
done
if [ ${#dirs[@]} -eq 0 ]; then
  dirs=(common ur ur_io ur_sim controller lyapunov certify robot scenarios solvers verify reports testing
        cli kdl_reference python)
fi
existing=()
for d in "${dirs[@]}"; do [ -d "$d" ] && existing+=("$d"); done
if ! command -v ctags >/dev/null || ! ctags --version 2>/dev/null | grep -q 'Universal Ctags'; then
  echo "function-lengths: universal-ctags not found (Debian package 'universal-ctags')" >&2
  exit 2
fi
table=$(find "${existing[@]}" \( -name '*.cc' -o -name '*.h' \) -print0 | sort -z |
  xargs -0 ctags --languages=C++ --c++-kinds=f --fields=+ne -o - |
  awk -F'\t' '{
    line = ""; end = ""; scope = "";
    for (i = 4; i <= NF; i++) {
      if ($i ~ /^line:/) line = substr($i, 6);
      else if ($i ~ /^end:/) end = substr($i, 5);
      else if ($i ~ /^(class|struct|namespace):/) { scope = $i; sub(/^[a-z]+:/, "", scope); }
    }
    if (line != "" && end != "") {
      name = $1; if (scope != "" && scope !~ /__anon/) { n = split(scope, p, "::"); name = p[n] "::" $1 }
      printf "%d\t%s:%d\t%s\n", end - line + 1, $2, line, name
    }
  }' | sort -k1,1nr -k2,2)
# awk stops printing after $top lines but reads its whole input: `echo | head` would end the
# writer with SIGPIPE once the table outgrows the pipe buffer, and pipefail would fail the script.
awk -F'\t' -v top="$top" 'NR <= top { printf "%5d  %-45s %s\n", $1, $2, $3 }' <<<"$table"
if [ -n "$max" ]; then
  over=$(echo "$table" | awk -F'\t' -v m="$max" '$1 > m' | wc -l)
  if [ "$over" -gt 0 ]; then
    echo "function-lengths: $over function(s) longer than $max lines:" >&2
    echo "$table" | awk -F'\t' -v m="$max" '$1 > m { printf "  %d  %s  %s\n", $1, $2, $3 }' >&2
    exit 1
  fi
  echo "function-lengths: no function longer than $max lines"
fi
