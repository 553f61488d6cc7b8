#!/usr/bin/env bash
# The whole test suite: the FMU archives first (the Rust integration tests of the cosim master and
# the fmpy tests load them from target/fmu), then the Rust unit and integration tests (release
# builds for the numerics), then the fmpy tests of the FMUs. Exits non-zero when any test fails.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
bash scripts/setup.sh
echo "== build FMUs =="
# Every FMU crate that exports one (a crate still without export_fmi2!, like a placeholder, is left out).
crates=()
for d in fmu/*/; do
  if grep -q 'export_fmi2!' "$d/src/lib.rs" 2>/dev/null; then crates+=("$(basename "$d")"); fi
done
bash scripts/build-fmus.sh "${crates[@]}"
echo "== cargo test (release) =="
cargo test --release --workspace
echo "== pytest (fmpy) =="
.venv/bin/python -m pytest -q tests/python
