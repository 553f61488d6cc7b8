#!/usr/bin/env bash
# The whole test suite: Rust unit and integration tests (release builds for the numerics), the FMU
# archives, then the fmpy tests of the FMUs. Exits non-zero when any test fails.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
bash scripts/setup.sh
echo "== cargo test (release) =="
cargo test --release --workspace
echo "== build FMUs =="
bash scripts/build-fmus.sh
echo "== pytest (fmpy) =="
.venv/bin/python -m pytest -q tests/python
