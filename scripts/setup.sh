#!/usr/bin/env bash
# Installs what the build and the tests need on a fresh machine: libclang for bindgen (fmi-sys),
# and a Python virtual environment .venv with fmpy, pytest, numpy, matplotlib, dask (sweeps), pythonfmu and
# ruff; and fmusim, Reference-FMUs' importer (v0.0.39, sources in ../shared/tools/fmusim), built into
# $CARGO_TARGET_DIR/fmusim (default target/fmusim) when absent, with the Debian -dev packages it needs.
#
# bindgen loads libclang through clang-sys, which accepts only files named libclang.so,
# libclang-<version>.so, libclang.so.<version> or libclang-<version>.so.<version>; libclang-cpp*.so (the
# C++ interface that a fresh image ships) is not one of them. scripts/libclang.sh holds that test, so the
# test suite can check it on made-up listings (tests/python/test_setup.py).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
# shellcheck source=scripts/libclang.sh
source scripts/libclang.sh
ensure_libclang

# fmusim: gcc and the Debian -dev packages its build links (installed only when one is missing), then the
# build itself, only when the binary is absent.
fmusim_src=$root/../shared/tools/fmusim
fmusim_bin=${CARGO_TARGET_DIR:-$root/target}/fmusim
if [ ! -x "$fmusim_bin" ]; then
  [ -f "$fmusim_src/build.sh" ] || { echo "setup: $fmusim_src/build.sh is missing (fmusim's sources are in shared/tools/fmusim)" >&2; exit 1; }
  need=()
  for p in gcc libxml2-dev zlib1g-dev libminizip-dev libsundials-dev; do
    dpkg -s "$p" >/dev/null 2>&1 || need+=("$p")
  done
  if [ ${#need[@]} -gt 0 ]; then
    echo "setup: fmusim needs ${need[*]}: installing" >&2
    if [ "$(id -u)" != 0 ]; then
      echo "setup: not root: install ${need[*]} (apt-get install) and run again" >&2
      exit 1
    fi
    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${need[@]}" >/dev/null
  fi
  mkdir -p "$(dirname "$fmusim_bin")"
  bash "$fmusim_src/build.sh" "$fmusim_bin.tmp" >/dev/null && mv "$fmusim_bin.tmp" "$fmusim_bin"
fi
if [ ! -x .venv/bin/python ] || ! .venv/bin/python -c 'import fmpy, pytest, numpy, matplotlib, dask.distributed, tqdm, bokeh, pythonfmu' 2>/dev/null \
  || [ ! -x .venv/bin/ruff ]; then
  python3 -m venv .venv
  .venv/bin/pip install -q --disable-pip-version-check -r requirements.txt
fi
