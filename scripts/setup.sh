#!/usr/bin/env bash
# Installs every Debian 12 package fmp needs (idempotent), then configures and builds it.
# Usage: scripts/setup.sh [--build-dir DIR] [--sanitize] [--no-build]
set -euo pipefail
cd "$(dirname "$0")/.."

BUILD_DIR=build
SANITIZE=OFF
BUILD=1
while [[ $# -gt 0 ]]; do
  case "$1" in
    --build-dir) BUILD_DIR="$2"; shift 2 ;;
    --sanitize) SANITIZE=ON; shift ;;
    --no-build) BUILD=0; shift ;;
    -h|--help) sed -n '2,3p' "$0"; exit 0 ;;
    *) echo "setup.sh: unknown argument '$1'" >&2; exit 2 ;;
  esac
done

PACKAGES=(
  build-essential cmake ninja-build pkg-config git
  libeigen3-dev libbullet-dev libbullet-extras-dev libompl-dev coinor-libipopt-dev libcgal-dev libgmp-dev libmpfr-dev
  liburdfdom-dev liburdfdom-headers-dev libtinyxml-dev libconsole-bridge-dev libassimp-dev
  libsqlite3-dev sqlite3 nlohmann-json3-dev libyaml-cpp-dev libcli11-dev libspdlog-dev libfmt-dev
  libboost-filesystem-dev libboost-serialization-dev libboost-system-dev libboost-program-options-dev
  libtorch-dev libopenblas0-pthread zlib1g-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  python3 python3-matplotlib python3-numpy
  python3-pybind11 pybind11-dev python3-pytest python3-torch  # the fmp Python package (python/), its tests and torch policies
  clang libclang-rt-14-dev  # scripts/fuzz.sh: libFuzzer harnesses (fuzz/)
  clang-format  # .ci/run checks the tree against .clang-format
  slurm-wlm munge  # scripts/slurm and its local-cluster test (test.sh --slurm)
  nodejs chromium python3-pil  # fmp view: three.js from npm, its node and headless-browser tests
)

missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [[ ${#missing[@]} -gt 0 ]]; then
  SUDO=""
  [[ $(id -u) -ne 0 ]] && SUDO="sudo"
  echo "setup: installing ${#missing[@]} Debian packages: ${missing[*]}"
  $SUDO apt-get update -q
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
else
  echo "setup: all ${#PACKAGES[@]} Debian packages present"
fi

# Debian's LibTorch on the reference BLAS is ~40x slower: make sure OpenBLAS is the provider.
if command -v update-alternatives >/dev/null; then
  for alt in libblas.so.3-x86_64-linux-gnu liblapack.so.3-x86_64-linux-gnu; do
    best=$(update-alternatives --list "$alt" 2>/dev/null | grep openblas-pthread | head -n1 || true)
    if [[ -n "$best" ]]; then
      ${SUDO:-} update-alternatives --set "$alt" "$best" >/dev/null 2>&1 || true
    fi
  done
fi

# fmp view's page uses three.js, pinned in viewer/package.json and its lockfile. Debian's nodejs
# comes without npm (a NodeSource nodejs brings its own, and conflicts with Debian's npm).
if ! command -v npm >/dev/null; then
  DEBIAN_FRONTEND=noninteractive ${SUDO:-} apt-get install -y -q --no-install-recommends npm
fi
if ! node -e 'const v = p => require("./viewer/" + p); process.exit(v("node_modules/three/package.json").version === v("package.json").dependencies.three ? 0 : 1)' 2>/dev/null; then
  echo "setup: installing three.js for fmp view (npm ci in viewer/)"
  (cd viewer && npm ci --no-audit --no-fund --loglevel=error)
fi

[[ $BUILD -eq 1 ]] || exit 0
echo "setup: configuring $BUILD_DIR (Release, sanitize=$SANITIZE)"
cmake -S . -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=Release -DFMP_SANITIZE="$SANITIZE" >/dev/null
echo "setup: building with $(nproc) jobs"
cmake --build "$BUILD_DIR" -j "$(nproc)"
# The Python package: a .pth file in /usr/bin/python3's site directory puts the build's python/
# folder on sys.path, so `import fmp` works in every new shell (python/README.md).
if [[ -f "$BUILD_DIR/python/fmp/__init__.py" ]]; then
  site_dir=$(/usr/bin/python3 -c 'import site; print(site.getsitepackages()[0])')
  pth="$site_dir/fmp-build.pth"
  ${SUDO:-} mkdir -p "$site_dir"
  echo "$(cd "$BUILD_DIR/python" && pwd)" | ${SUDO:-} tee "$pth" >/dev/null
  echo "setup: /usr/bin/python3 imports fmp from $BUILD_DIR/python ($pth)"
fi
echo "setup: done; the fmp command is $BUILD_DIR/cli/fmp"
