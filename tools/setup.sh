#!/usr/bin/env bash
# Install the Debian packages skinvdb needs to build, test and run — only those missing.
# Idempotent: a second run installs nothing and does not touch the network.
set -euo pipefail

packages=(
  # toolchain
  build-essential cmake ninja-build pkg-config git
  # tests: python3 checks --json output; GNU parallel renders parts on localhost
  python3 parallel
  # libraries (SPEC §2, DEPENDENCIES.md)
  libopenvdb-dev libnanovdb-dev libboost-dev libboost-iostreams-dev
  libembree-dev libopenexr-dev libopenimageio-dev libopenmesh-dev libtbb-dev
  libjansson-dev zlib1g-dev
  # fuzzing (tools/fuzz.sh): clang's libFuzzer runtime
  clang libclang-rt-14-dev
  # memcheck of a small render in the pipeline test
  valgrind
  # Debian bug: the CMake configs of OpenImageIO and Imath name files from these two
  # packages (/usr/bin/iconvert, libPyImath); without them find_package fails.
  openimageio-tools python3-imath
  # grid inspection, used by tests (vdb_print) and handy for users
  libopenvdb-tools libnanovdb-tools
  fonts-dejavu-core  # the face tools/figures.sh labels its sheets with (oiiotool --text)
  # the Blender test (tests/cli/test_blender.sh: tools/blender_import_vdb.py in Debian's 3.4)
  # and the Cycles comparisons; 55 MB to download beside the packages above, 267 MB installed
  blender
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#packages[@]} packages present"
  exit 0
fi

echo "setup: installing ${#missing[@]} packages: ${missing[*]}"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y --no-install-recommends "${missing[@]}"
