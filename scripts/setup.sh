#!/usr/bin/env bash
# Installs what the build and the tests need on a fresh machine: libclang for bindgen (fmi-sys),
# and a Python virtual environment .venv with fmpy, pytest, numpy, matplotlib, dask (sweeps) and ruff.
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
if ! libclang_candidates | libclang_loadable; then
  if [ "$(id -u)" = 0 ]; then
    echo "setup: no libclang that bindgen can load (libclang.so*, libclang-*.so*): installing libclang-dev" >&2
    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq libclang-dev >/dev/null
    libclang_candidates | libclang_loadable || {
      echo "setup: libclang-dev is installed but bindgen still finds no libclang" >&2
      exit 1
    }
  else
    echo "setup: bindgen needs libclang (libclang.so*) and this is not root: install libclang-dev" >&2
    exit 1
  fi
fi
if [ ! -x .venv/bin/python ] || ! .venv/bin/python -c 'import fmpy, pytest, numpy, matplotlib, dask.distributed, tqdm, bokeh' 2>/dev/null \
  || [ ! -x .venv/bin/ruff ]; then
  python3 -m venv .venv
  .venv/bin/pip install -q --disable-pip-version-check -r requirements.txt
fi
