#!/usr/bin/env bash
# Installs the built legslam into a temporary prefix and builds a separate project against it with
# find_package(legslam); the consumer must run and print "off 0".
set -euo pipefail
build_dir="$1"
source_dir="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
cmake --install "$build_dir" --prefix "$tmp/prefix" > /dev/null
cmake -S "$source_dir/consumer" -B "$tmp/build" -DCMAKE_PREFIX_PATH="$tmp/prefix" -DCMAKE_BUILD_TYPE=Release > /dev/null
cmake --build "$tmp/build" -j 2 > /dev/null
out="$("$tmp/build/consumer")"
[ "$out" = "off 0" ] || { echo "consumer printed '$out', expected 'off 0'"; exit 1; }
echo "find_package(legslam) consumer built and ran"
