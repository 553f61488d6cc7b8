#!/usr/bin/env bash
# Installs what the build and the tests need on a fresh machine: libclang for bindgen (fmi-sys),
# and a Python virtual environment .venv with fmpy, pytest, numpy, matplotlib and dask (sweeps).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
if ! ldconfig -p 2>/dev/null | grep -q 'libclang.*\.so'; then
  if [ "$(id -u)" = 0 ]; then
    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq libclang-dev >/dev/null
  else
    echo "setup: libclang is missing and this is not root: install libclang-dev (bindgen needs it)" >&2
    exit 1
  fi
fi
if [ ! -x .venv/bin/python ] || ! .venv/bin/python -c 'import fmpy, pytest, numpy, matplotlib, dask.distributed, tqdm, bokeh' 2>/dev/null; then
  python3 -m venv .venv
  .venv/bin/pip install -q --disable-pip-version-check -r requirements.txt
fi
