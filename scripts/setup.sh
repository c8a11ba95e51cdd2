#!/usr/bin/env bash
# scripts/setup.sh: installs the Debian and npm packages kinetag needs, only those missing.
# Safe to run again; needs root (or sudo) only when something is missing.
set -euo pipefail

packages=(
  gcc g++ cmake ninja-build pkg-config # toolchain
  clang libclang-rt-14-dev             # tests/: the libFuzzer harnesses (clang's libFuzzer and sanitizers)
  libjansson-dev                       # core/: JSON configuration
  libceres-dev libeigen3-dev           # solver/: the Ceres backend
  liborocos-kdl-dev                    # bench/: Orocos KDL, the peer of bench_ik_chain
  libopencv-dev                        # capture/*_cv.cc: image reading (core, imgcodecs, imgproc)
  libapriltag-dev                      # capture/detect.c: the AprilTag 3 detector
  libtinygltf-dev nlohmann-json3-dev libstb-dev # datasets/gltf_write.cc: glTF export
  chromium                             # tests/cli/test_report.c: opens the HTML report headless (SwiftShader WebGL)
  valgrind                             # tests/: the "valgrind" ctest label
  ffmpeg                               # tests/capture: remuxes test video with dropped and repeated frames (VFR)
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
# node and npm run the glTF-Validator and install three.js for the report; images that bring their own node keep it.
if ! command -v node >/dev/null || ! command -v npm >/dev/null; then
  missing+=(nodejs npm)
fi

if ((${#missing[@]} > 0)); then
  echo "setup: installing ${missing[*]}"
  sudo=""
  if [ "$(id -u)" -ne 0 ]; then sudo="sudo"; fi
  $sudo apt-get update -q
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -q --no-install-recommends "${missing[@]}"
else
  echo "setup: all packages present"
fi

# The Khronos glTF-Validator (npm gltf-validator, pinned in package-lock.json) for
# tests/datasets/test_character.c, installed into its own folder.
validator_dir="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)/tests/gltf_validator"
if [ ! -f "$validator_dir/node_modules/gltf-validator/package.json" ]; then
  echo "setup: installing the glTF-Validator into $validator_dir"
  (cd "$validator_dir" && npm ci --no-audit --no-fund)
else
  echo "setup: glTF-Validator present"
fi

# three.js (npm three, pinned in package-lock.json) for the HTML report's 3D viewer
# (cli/report_viewer.c copies it into every report), installed into its own folder.
assets_dir="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)/cli/report_assets"
if [ ! -f "$assets_dir/node_modules/three/package.json" ]; then
  echo "setup: installing three.js into $assets_dir"
  (cd "$assets_dir" && npm ci --no-audit --no-fund)
else
  echo "setup: three.js present"
fi
