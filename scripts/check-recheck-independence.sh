#!/usr/bin/env bash
# Checks that the re-check of a certificate (`lyapac certify --check`, certify/certify_check.h)
# shares no code with the prover (docs/design.md "The re-check's lemma"):
#   1. the re-check's sources and, transitively, every header of this repository they include
#      name no prover file: nothing under certify/ except certify/certify_check.h and
#      certify/check_*.h (so neither certify/certify.h, certify/branch_and_bound.h nor
#      certify/interval*.h), and not lyapunov/bisection.h (the run-time copy of the bisection
#      rule: the re-check has its own);
#   2. with BUILD_DIR, no lyapac symbol the re-check's object files reference (nm, undefined) is
#      defined by the prover's object files.
# Usage: scripts/check-recheck-independence.sh [BUILD_DIR]. Exits 1 listing what is shared.
set -euo pipefail
cd "$(dirname "$0")/.."
sources=(certify/certify_check.cc certify/check_boxes.cc certify/check_bounds.cc
  certify/check_decrease.cc certify/check_kinematics.cc)
status=0

# 1. Transitive includes within the repository (include paths are relative to its root).
declare -A seen=()
queue=("${sources[@]}")
while [ ${#queue[@]} -gt 0 ]; do
  f="${queue[0]}"
  queue=("${queue[@]:1}")
  [ -n "${seen[$f]:-}" ] && continue
  seen[$f]=1
  while IFS= read -r inc; do
    [ -f "$inc" ] && queue+=("$inc")
  done < <(sed -n 's/^#include "\([^"]*\)".*/\1/p' "$f")
done
for f in "${!seen[@]}"; do
  case "$f" in
    certify/certify_check.h | certify/certify_check.cc | certify/check_*) ;;
    certify/* | lyapunov/bisection.h)
      echo "recheck-independence: the re-check includes the prover's $f" >&2
      status=1
      ;;
  esac
done

# 2. Symbols, when the objects are there.
if [ $# -ge 1 ]; then
  obj="$1/certify/CMakeFiles/lyapac_certify.dir/certify"
  [ -d "$obj" ] || obj="$1/certify/CMakeFiles/lyapac_certify.dir"
  prover=(certify.cc.o certify_run.cc.o certify_conclude.cc.o certify_problem.cc.o
    branch_and_bound.cc.o interval.cc.o interval_kinematics.cc.o region_check.cc.o)
  defined=$(cd "$obj" && nm -C --defined-only "${prover[@]}" | awk '$2 ~ /[TWDBRV]/' |
    cut -c20- | grep '^lyapac::' | sort -u)
  used=$(for s in "${sources[@]}"; do nm -C --undefined-only "$obj/$(basename "$s").o"; done |
    sed 's/^ *U //' | grep '^lyapac::' | sort -u)
  shared=$(comm -12 <(echo "$defined") <(echo "$used"))
  if [ -n "$shared" ]; then
    echo "recheck-independence: the re-check calls the prover's" >&2
    echo "$shared" >&2
    status=1
  else
    echo "recheck-independence: $(echo "$used" | wc -l) lyapac symbols referenced, none of the" \
      "prover's $(echo "$defined" | wc -l)"
  fi
fi
[ $status -eq 0 ] && echo "recheck-independence: ${#seen[@]} files included, no prover file"
exit $status
