#!/usr/bin/env bash
# Mutants that no Rust test can see but a pytest does: the master's Integer and Boolean exchange is
# exercised only by tests/python/test_pythonfmu.py (PyCounter, PyReceiver: FMUs built with
# pythonfmu, which needs the test venv), which cargo-mutants does not run. Each mutant of FILE whose
# name matches REGEX is applied to a scratch copy of the tracked files, the `cosim` binary rebuilt
# (the `mutants` profile, 10-20 s), and the pytest run: the mutant is caught when the pytest fails.
#
#   bash scripts/mutants_pytest.sh FILE REGEX PYTEST_ARGS...
#   e.g. bash scripts/mutants_pytest.sh src/cosim/master.rs 'in Master::get_outputs' \
#            tests/python/test_pythonfmu.py -k integer_and_boolean
#
# Needs the venv of scripts/test.sh (.venv, with fmpy and pythonfmu) and the packaged FMUs
# (target/fmu). Prints CAUGHT or MISSED for each mutant; exits 1 if one is missed. The names of the
# caught ones go into tests/mutants/equivalent.txt's section of mutants caught outside cargo-mutants.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
[ $# -ge 3 ] || { sed -n '2,14p' "$0"; exit 2; }
file=$1 re=$2
shift 2
py=$root/.venv/bin/python
[ -x "$py" ] || { echo "mutants_pytest: no $py (run bash scripts/test.sh once, which makes the venv)" >&2; exit 2; }
[ -d target/fmu ] || bash scripts/build-fmus.sh

tree=$(mktemp -d)
trap 'rm -rf "$tree"' EXIT
git ls-files -z | xargs -0 tar -cf - | tar -xf - -C "$tree"
[ -d "$root/../shared" ] && ln -s "$(cd "$root/../shared" && pwd)" "$(dirname "$tree")/shared" 2>/dev/null || true
mkdir -p "$tree/target/release"
cp -r target/fmu "$tree/target/fmu"

cargo mutants -d "$tree" -f "$file" --re "$re" --list --json --diff >"$tree/mutants.json"
n=$(python3 -c "import json,sys; print(len(json.load(open(sys.argv[1]))))" "$tree/mutants.json")
echo "== $n mutants of $file matching '$re'"
build() { (cd "$tree" && cargo build --profile mutants --quiet --bin cosim) && cp "$tree/target/mutants/cosim" "$tree/target/release/cosim"; }
build
# the unmutated tree passes
(cd "$tree" && "$py" -m pytest -q -x "$@" >/dev/null) || { echo "mutants_pytest: the pytest fails without a mutant" >&2; exit 1; }
missed=0
for i in $(seq 0 $((n - 1))); do
    name=$(python3 -c "import json,sys; print(json.load(open(sys.argv[1]))[int(sys.argv[2])]['name'])" "$tree/mutants.json" "$i")
    python3 -c "import json,sys; sys.stdout.write(json.load(open(sys.argv[1]))[int(sys.argv[2])]['diff'])" "$tree/mutants.json" "$i" >"$tree/m.diff"
    patch -s -p0 -d "$tree" "$file" <"$tree/m.diff"
    if ! build 2>/dev/null; then
        echo "UNVIABLE $name"
    elif (cd "$tree" && "$py" -m pytest -q -x "$@" >/dev/null 2>&1); then
        echo "MISSED   $name"
        missed=1
    else
        echo "CAUGHT   $name"
    fi
    patch -s -R -p0 -d "$tree" "$file" <"$tree/m.diff"
done
exit $missed
