#!/usr/bin/env bash
# smokevis set-up: installs the Debian 12 packages the project needs (apt-get update only when one is
# missing), configures and builds into build/ (binaries in build/bin/), then optionally runs:
#   ./setup.sh            install + build
#   ./setup.sh demo [STUDY.json]  ... then the main job on the bundled default scene (or STUDY)
#   ./setup.sh test       ... then the test suite (ctest)
# Idempotent: a second run only rebuilds what changed.
set -euo pipefail
cd "$(dirname "$0")"
ROOT=$(pwd)
PACKAGES=(cmake g++ make pkg-config
  libembree-dev libopenvdb-dev libboost-iostreams-dev
  libgrpc++-dev protobuf-compiler-grpc libprotobuf-dev protobuf-compiler
  libopenexr-dev libpng-dev libspdlog-dev libtbb-dev
  libgtest-dev libbenchmark-dev nlohmann-json3-dev libcli11-dev libtinyobjloader-dev libsqlite3-dev libssl-dev
  openssl)  # openssl: the command line makes the TLS test's certificate

missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}"
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO=sudo
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

JOBS=${JOBS:-$(nproc)}
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build -j "$JOBS"

case "${1:-}" in
  demo)
    shift
    exec "$ROOT/scripts/demo.sh" "$@" ;;
  test)
    shift
    cd build
    exec ctest --output-on-failure -j "$JOBS" "$@" ;;
  "") ;;
  *) echo "usage: ./setup.sh [demo|test]" >&2; exit 2 ;;
esac
