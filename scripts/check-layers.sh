#!/usr/bin/env bash
# The layer rule of docs/design.md ("Architecture"), checked: every #include "DIR/..." of a file in folder F, and every
# lyapac::DIR that F's CMakeLists.txt links, must name F itself or a folder F may depend on.
# The table below is the rule; README.md's Layout table shows the same order. Exit 1 on the first
# listing of violations, 0 when there are none. Run by ctest as conventions.layers.
set -euo pipefail
cd "$(dirname "$0")/.."

# folder: the folders it may include and link (besides itself). Lowest layer first.
declare -A allowed=(
  [common]=""
  [ur]="common"
  [ur_io]="ur common"
  [ur_sim]="ur_io ur common"
  [controller]="ur common"
  [lyapunov]="controller ur common"
  [robot]="lyapunov controller ur_io ur common"
  [scenarios]="lyapunov controller ur common"
  [solvers]="controller ur common"
  [certify]="lyapunov controller ur common"
  [verify]="lyapunov solvers controller ur common"
  [reports]="certify verify robot lyapunov solvers scenarios controller ur_io ur common"
  [testing]="verify lyapunov solvers scenarios controller ur common"
  [kdl_reference]="ur common"
  [cli]="reports certify verify robot ur_sim lyapunov solvers scenarios controller ur_io ur common"
  [python]="cli reports certify verify robot ur_sim lyapunov solvers scenarios controller ur_io ur common"
  [bench]="bench kdl_reference reports certify verify robot ur_sim lyapunov solvers scenarios controller ur_io ur common"
)
layers="${!allowed[*]}"
# The real-time loop and everything it links must not reach an NLP or ODE solver.
forbidden_for_robot_re='Ipopt|IPOPT|Ceres|ceres|NLopt|nlopt|SUNDIALS|sundials|cvode'

bad=0
report() { echo "check-layers: $*"; bad=1; }

is_layer() { [[ " $layers " == *" $1 "* ]]; }

for f in "${!allowed[@]}"; do
  [ -d "$f" ] || continue
  ok=" $f ${allowed[$f]} "
  # Includes.
  while IFS=: read -r file line inc; do
    dir="${inc%%/*}"
    is_layer "$dir" || [ "$dir" = tests ] || continue
    if [[ "$ok" != *" $dir "* ]]; then
      report "$file:$line includes \"$inc\": $f may not depend on $dir (allowed: ${allowed[$f]:-nothing})"
    fi
  done < <(grep -rnoE --include='*.h' --include='*.cc' '^[[:space:]]*#[[:space:]]*include[[:space:]]+"[a-z_0-9]+/[^"]+"' "$f" |
             sed -E 's/^([^:]+):([0-9]+):.*"([^"]+)"/\1:\2:\3/')
  # CMake links (lyapac::X and lyapac_X).
  if [ -f "$f/CMakeLists.txt" ]; then
    while IFS=: read -r line dep; do
      [ "$dep" = "$f" ] && continue
      is_layer "$dep" || continue
      if [[ "$ok" != *" $dep "* ]]; then
        report "$f/CMakeLists.txt:$line links lyapac::$dep: $f may not depend on $dep"
      fi
    done < <(grep -noE 'lyapac(::|_)[a-z_0-9]+' "$f/CMakeLists.txt" | sed -E 's/^([0-9]+):lyapac(::|_)/\1:/')
  fi
done

# No lower layer may name a solver library in its CMake links.
for f in ur ur_io ur_sim controller lyapunov robot; do
  [ -f "$f/CMakeLists.txt" ] || continue
  if grep -nE "target_link_libraries" -A3 "$f/CMakeLists.txt" | grep -E "$forbidden_for_robot_re" >/dev/null; then
    report "$f/CMakeLists.txt links a solver library ($forbidden_for_robot_re)"
  fi
done

# Test helpers are not library code: no library, CLI or benchmark includes tests/.
if grep -rnE --include='*.h' --include='*.cc' '#[[:space:]]*include[[:space:]]+"tests/' \
     ${layers//bench/} bench 2>/dev/null; then
  report "the lines above include a test helper from outside tests/"
fi

if [ "$bad" -ne 0 ]; then exit 1; fi
echo "check-layers: every include and link follows the layer order"
