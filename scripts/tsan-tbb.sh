#!/usr/bin/env bash
# Builds oneTBB with ThreadSanitizer from Debian's own source package (the same 2021.8 as
# libtbb-dev) into build-tsan-tbb/prefix, and prints the folder of its TBBConfig.cmake.
# Why: Debian's libtbb.so is not instrumented, so TSan cannot see the happens-before edges of its
# scheduler (spawn, steal, wait) and reports every parallel_for body and flow-graph teardown as a
# race. Built once (about 30 s on 2 cores) and reused while the folder exists.
set -euo pipefail
cd "$(dirname "$0")/.."
root="$PWD/build-tsan-tbb"
prefix="$root/prefix"
config="$prefix/lib/cmake/TBB"
if [ -f "$config/TBBConfig.cmake" ]; then echo "$config"; exit 0; fi

sudo=""
if [ "$(id -u)" -ne 0 ]; then sudo="sudo"; fi
# Debian's source packages: a deb-src twin of the system's deb822 sources, once.
if ! apt-get source --print-uris onetbb >/dev/null 2>&1; then
  if [ -f /etc/apt/sources.list.d/debian.sources ]; then  # deb822, as on Debian 12 images
    sed 's/^Types: deb$/Types: deb-src/' /etc/apt/sources.list.d/debian.sources |
      $sudo tee /etc/apt/sources.list.d/plasmaflow-deb-src.sources >/dev/null
  else  # the one-line format
    grep -h '^deb ' /etc/apt/sources.list /etc/apt/sources.list.d/*.list 2>/dev/null | sed 's/^deb /deb-src /' |
      $sudo tee /etc/apt/sources.list.d/plasmaflow-deb-src.list >/dev/null
  fi
  $sudo apt-get update -qq >&2
fi
if ! command -v dpkg-source >/dev/null; then
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends dpkg-dev >/dev/null
fi
rm -rf "$root"
mkdir -p "$root"
(cd "$root" && apt-get source -qq onetbb >/dev/null 2>&1)
source_dir=$(find "$root" -maxdepth 1 -type d -name 'onetbb-*' | head -1)
[ -n "$source_dir" ] || { echo "tsan-tbb: could not get Debian's onetbb source" >&2; exit 1; }
cmake -S "$source_dir" -B "$root/build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DTBB_SANITIZE=thread \
  -DTBB_TEST=OFF -DTBB_EXAMPLES=OFF -DTBBMALLOC_PROXY_BUILD=OFF -DTBB_STRICT=OFF -DCMAKE_INSTALL_PREFIX="$prefix" >/dev/null
cmake --build "$root/build" --parallel "${PLASMAFLOW_JOBS:-$(nproc)}" >/dev/null
cmake --install "$root/build" >/dev/null
echo "$config"
