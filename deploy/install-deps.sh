#!/usr/bin/env bash
# Installs every Debian package nsteer needs to build, test and run. Idempotent and
# non-interactive; uses sudo when not root. Only packages that are missing are installed.
set -euo pipefail

packages=(
  # toolchain
  g++ cmake make pkg-config git
  ninja-build  # build tool, preferred by the Makefile when installed
  mold  # linker, several times faster than GNU ld (used when installed: CMakeLists.txt)
  # DDS: Fast DDS 2.9 and its generator (fastddsgen 2.3 needs a JRE), CLI tools, docs
  libfastrtps-dev libfastcdr-dev fastddsgen fastdds-tools default-jre-headless
  # DDS Security: certificates and signed documents (deploy/security/make-certs.sh, components/dds)
  openssl libssl-dev
  # algorithms
  libeigen3-dev libyaml-cpp-dev
  # images: OpenCV (libopencv-dev ships the CMake config; contrib for the CSRT peer benchmark)
  libopencv-dev libopencv-contrib-dev
  # recording
  libzstd-dev zstd
  # tests and benchmarks
  libgtest-dev libgmock-dev libbenchmark-dev
  # plots for experiments
  gnuplot-nox
  # process and network tools used by tests (ip netns, ps)
  iproute2 procps
  nftables  # the no-multicast network namespaces of tests/distributed
  # operator console: HTTP server, JSON; chromium (and node) for its browser test
  libcpp-httplib-dev nlohmann-json3-dev chromium nodejs
  # Raspberry Pi cross-build (deploy/toolchains/rpi-arm64.cmake) and qemu-user to run it in the
  # multi-host test: the arm64 builds of Fast DDS and yaml-cpp next to the amd64 ones (multiarch)
  crossbuild-essential-arm64 qemu-user libfastrtps-dev:arm64 libyaml-cpp0.7:arm64
)

# The :arm64 packages need the architecture enabled in dpkg (apt-get update follows below).
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
added_arch=0
if ! dpkg --print-foreign-architectures | grep -qx arm64; then
  $SUDO dpkg --add-architecture arm64
  added_arch=1
fi

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ] && [ $added_arch -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
else
  echo "install-deps: installing ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -q
  $SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
fi

# playwright-core from the npm registry, for the console's browser test (tests/console, its
# node_modules is git-ignored). It drives Debian's /usr/bin/chromium: no browser is downloaded.
console_tests="$(cd "$(dirname "$0")/.." && pwd)/tests/console"
if [ ! -f "$console_tests/node_modules/playwright-core/package.json" ]; then
  if command -v npm >/dev/null 2>&1 && (cd "$console_tests" && PLAYWRIGHT_SKIP_BROWSER_DOWNLOAD=1 \
      npm install --no-audit --no-fund --no-package-lock --loglevel=error); then
    echo "install-deps: playwright-core installed in tests/console/node_modules"
  else
    echo "install-deps: playwright-core not installed (no npm?): the console browser test will be skipped"
  fi
fi
