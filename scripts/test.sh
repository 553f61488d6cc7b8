#!/usr/bin/env bash
# The whole test suite: the FMU archives first (the Rust integration tests of the cosim master and
# the fmpy tests load them from target/fmu), then the Rust unit and integration tests (release
# builds for the numerics), then the fmpy tests of the FMUs. Exits non-zero when any test fails.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
bash scripts/setup.sh
echo "== build FMUs =="
bash scripts/build-fmus.sh
echo "== cargo test (release) =="
cargo test --release --workspace
echo "== pytest (fmpy) =="
.venv/bin/python -m pytest -q tests/python
