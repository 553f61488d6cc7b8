#!/usr/bin/env bash
# Installs what the build and the tests need on a fresh machine: libclang for bindgen (fmi-sys),
# and a Python virtual environment .venv with fmpy, pytest, numpy, matplotlib, dask (sweeps), pythonfmu and
# ruff. (fmusim, which only the tests use, is scripts/setup-fmusim.sh, called by scripts/test.sh.)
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

if [ ! -x .venv/bin/python ] || ! .venv/bin/python -c 'import fmpy, pytest, numpy, scipy, matplotlib, dask.distributed, tqdm, bokeh, pythonfmu' 2>/dev/null \
  || [ ! -x .venv/bin/ruff ]; then
  python3 -m venv .venv
  .venv/bin/pip install -q --disable-pip-version-check -r requirements.txt
fi
