#!/usr/bin/env bash
# Installs the build tree to a temporary prefix, then configures, builds and runs the consumer
# project against it (find_package(lyapac)), the way a downstream user's build would.
# Usage: run_consumer.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
build="$1" src="$2"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cmake --install "$build" --prefix "$tmp/prefix" > "$tmp/install.log"
echo "run_consumer: installed $(find "$tmp/prefix" -type f | wc -l) files to a temporary prefix"
# Only the public API is installed: no test helpers, no detail/ headers.
if find "$tmp/prefix/include" -path '*/detail/*' -o -path '*/tests/*' | grep .; then
  echo "run_consumer: internal headers installed (above)"; exit 1
fi
cmake -S "$src/tests/install/consumer" -B "$tmp/build" -G Ninja -DCMAKE_BUILD_TYPE= -DCMAKE_CXX_FLAGS=-O1 \
  -DCMAKE_PREFIX_PATH="$tmp/prefix" -DLYAPAC_HEADER_ROOT="$tmp/prefix/include/lyapac" \
  -DCMAKE_CXX_COMPILER="${CXX:-c++}"
cmake --build "$tmp/build" -j "${LYAPAC_TEST_BUILD_JOBS:-2}"
"$tmp/build/consumer"
