#!/usr/bin/env bash
# Builds the FMU cdylibs in release mode and packages target/fmu/<modelIdentifier>.fmu:
#   modelDescription.xml, binaries/linux64/<modelIdentifier>.so (debug info stripped; the build in
#   target/release keeps it), documentation/ (index.html from gen-fmu-docs, the reference result of docs/reference/;
#   scripts/package_fmu.py: normal file modes)
# Usage: scripts/build-fmus.sh [crate ...]   (default: every crate under fmu/)
#   NETWORK1D_FILE=my_network.json scripts/build-fmus.sh network1d   builds Network1D.fmu holding that
#   network (docs/benchmark.md section 3): its modelDescription is generated into target/ (the
#   committed one is the default network's) and it ships without the default's reference result.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"

declare -A IDS=([circulation0d]=Circulation0D [artery1d]=Artery1D [windkessel]=Windkessel [network1d]=Network1D)
crates=("$@")
if [ ${#crates[@]} -eq 0 ]; then
  for d in fmu/*/; do crates+=("$(basename "$d")"); done
fi

args=()
for c in "${crates[@]}"; do args+=(-p "$c"); done
cargo build --release --quiet "${args[@]}"

target=${CARGO_TARGET_DIR:-$root/target}
mkdir -p "$target/fmu"
# documentation/index.html of each FMU, from the variable tables (src/fmi2/doc.rs, src/fmus/docs.rs)
rm -rf "$target/fmu-doc"
cargo run --release --quiet --bin gen-fmu-docs -- "$target/fmu-doc" >/dev/null
for c in "${crates[@]}"; do
  id=${IDS[$c]:-}
  [ -n "$id" ] || { echo "build-fmus: no model identifier known for crate $c" >&2; exit 1; }
  xml="modelDescription/$id.xml"
  custom_network=""
  if [ "$id" = Network1D ] && [ -n "${NETWORK1D_FILE:-}" ]; then
    custom_network=1
    cargo run --release --quiet --bin gen-model-description -- "$target/md-network1d" >/dev/null
    xml="$target/md-network1d/Network1D.xml"
  fi
  so="$target/release/lib$c.so"
  [ -f "$xml" ] || { echo "build-fmus: missing $xml (run: cargo run --bin gen-model-description)" >&2; exit 1; }
  [ -f "$so" ] || { echo "build-fmus: missing $so" >&2; exit 1; }
  doc="$target/fmu-doc/$id"
  # the reference result (committed; scripts/reference_results.py makes it, a test checks it is current)
  for ext in csv png; do
    [ -z "$custom_network" ] || continue
    [ -f "docs/reference/$id.$ext" ] || { echo "build-fmus: missing docs/reference/$id.$ext (run scripts/reference_results.py)" >&2; exit 1; }
    cp "docs/reference/$id.$ext" "$doc/reference.$ext"
  done
  python3 scripts/package_fmu.py "$xml" "$so" "$id" "$doc" "$target/fmu/$id.fmu"
done
