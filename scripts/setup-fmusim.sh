#!/usr/bin/env bash
# fmusim, Reference-FMUs' importer (v0.0.39, sources in ../shared/tools/fmusim beside this repository),
# for the tests (tests/python/test_fmusim.py): built into $CARGO_TARGET_DIR/fmusim (default
# target/fmusim) when absent or when a library it links is missing, with the Debian -dev packages it
# needs (installed only when one is missing).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
fmusim_src=$root/../shared/tools/fmusim
fmusim_bin=${CARGO_TARGET_DIR:-$root/target}/fmusim
# rebuilt also when a library it links is gone (its -dev packages removed since it was built)
if [ ! -x "$fmusim_bin" ] || ldd "$fmusim_bin" 2>/dev/null | grep -q "not found"; then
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
