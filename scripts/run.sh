#!/usr/bin/env bash
# The main job: the coupled system (Circulation0D + Artery1D) with the default parameters, 10 beats
# at the paper's resolution (n = 800, dt = 1e-4 s), through the cosim master. Writes
# results/coupled.csv (SI units) and results/coupled.png (a Fig. 3-style plot of the last two beats).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
bash scripts/setup.sh
bash scripts/build-fmus.sh
cargo build --release --quiet --bin cosim
mkdir -p results
target=${CARGO_TARGET_DIR:-$root/target}
"$target/release/cosim" run --out results/coupled.csv "$@"
.venv/bin/python scripts/plot_coupled.py results/coupled.csv results/coupled.png
