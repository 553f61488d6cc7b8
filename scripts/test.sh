#!/usr/bin/env bash
# The whole test suite: the lint and format baseline (cargo fmt, clippy with warnings as errors, ruff),
# the FMU archives (the Rust integration tests of the cosim master and the fmpy tests load them from
# target/fmu), then the Rust unit and integration tests (release builds for the numerics), then the
# fmpy tests of the FMUs. Exits non-zero when any check or test fails.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
bash scripts/setup.sh
bash scripts/setup-fmusim.sh
echo "== lint: cargo fmt --check, cargo clippy -D warnings, ruff =="
cargo fmt --all --check
cargo clippy --release --quiet --workspace --all-targets -- -D warnings
# the FMU crates' own build of the library (without the master feature) lints clean too
cargo clippy --release --quiet --no-default-features -p artery-cosim -p artery1d -p circulation0d -p windkessel -p network1d -- -D warnings
.venv/bin/ruff check scripts tests/python
.venv/bin/ruff format --check scripts tests/python
echo "== build FMUs =="
bash scripts/build-fmus.sh
echo "== cargo test (release) =="
cargo test --release --workspace
echo "== pytest (fmpy) =="
.venv/bin/python -m pytest -q tests/python
