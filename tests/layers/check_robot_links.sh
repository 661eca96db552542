#!/usr/bin/env bash
# The real-time loop links no NLP or ODE solver: neither the shared libraries an executable that
# links only lyapac::robot needs (ldd), nor its symbols (nm), nor the probe's transitive CMake
# link closure (written at configure time) name Ipopt, Ceres, NLopt or SUNDIALS.
# Usage: check_robot_links.sh PROBE_EXECUTABLE CLOSURE_FILE
set -euo pipefail
probe="$1" closure="$2"
[ -x "$probe" ] || { echo "check_robot_links: no probe executable at $probe"; exit 1; }
[ -s "$closure" ] || { echo "check_robot_links: empty closure file $closure"; exit 1; }
libs=$(ldd "$probe") || { echo "check_robot_links: ldd failed on $probe"; exit 1; }
syms=$(nm -C "$probe") || { echo "check_robot_links: nm failed on $probe"; exit 1; }
[ -n "$syms" ] || { echo "check_robot_links: no symbols in $probe"; exit 1; }
"$probe" >/dev/null || { echo "check_robot_links: the probe did not run"; exit 1; }
re='ipopt|ceres|nlopt|sundials|cvode|coinmumps|dmumps'
bad=0
if echo "$libs" | grep -iE "$re"; then echo "check_robot_links: the probe needs the libraries above"; bad=1; fi
if echo "$syms" | grep -E ' (Ipopt::|ceres::|nlopt_|nlopt::|CVode|N_V|SUNDlsMat|SUNLinSol)' | head; then
  echo "check_robot_links: the probe holds solver symbols (above)"; bad=1
fi
if grep -iE "$re" "$closure"; then echo "check_robot_links: the probe's link closure names the above"; bad=1; fi
[ "$bad" -eq 0 ] || exit 1
echo "check_robot_links: lyapac::robot links $(tr '\n' ' ' < "$closure")— no NLP or ODE solver"
