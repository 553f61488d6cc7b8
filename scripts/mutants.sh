#!/usr/bin/env bash
# Mutation testing with cargo-mutants (docs/testing.md, "Mutation testing with cargo-mutants").
#
#   bash scripts/mutants.sh [--jobs N] [FILE ...]   every mutant of FILE (default: the four files of
#                                                  issue 12: src/artery/{physics,discrete,numerics}.rs,
#                                                  src/circulation/physics.rs; src/cosim/* files run
#                                                  against the master's FMU-loading tests)
#   bash scripts/mutants.sh --since REV [FILE ...] only the mutants in lines changed since REV
#   MUTANTS_ARGS="--shard 0/8" bash scripts/mutants.sh FILE
#                                                  extra cargo-mutants arguments (--shard, --re, ...)
#   bash scripts/mutants.sh --names LIST [--stage2] FILE
#                                                  only the mutants named in LIST (cargo-mutants'
#                                                  names with LINE:COL, one a line, e.g. a
#                                                  missed.txt; '#' lines skipped); --stage2: run them
#                                                  against the stage-2 tests only
#   bash scripts/mutants.sh --ci                   the CI subset: a fixed core of the numerics, plus
#                                                  the mutants in the lines of each file of
#                                                  tests/mutants/base changed since its last full run
#                                                  (the commit there; at most MUTANTS_CAP, 30, a file),
#                                                  one job, the dependencies' build kept in
#                                                  ~/.cache/artery-cosim-mutants between runs
#
# Each file is tested against the tests that check it (stage1_tests, stage2_tests below: the
# library's unit tests, then the integration tests that hold independent expected values). A missed
# mutant fails the run
# unless tests/mutants/equivalent.txt names it (line and column stripped, as many times as it is
# expected), with the reason. Results: target/mutants/<file>/mutants.out/{caught,missed,unviable}.txt.
#
# The build is the cost: with `--cargo-arg=--lib` (and `--test NAME`) cargo-mutants builds only the
# test targets it runs, 1-3 s a mutant in the `mutants` profile (Cargo.toml), after a baseline build
# of about 70 s. Trailing `-- --lib` filters only the test run: every test target is then built for
# every mutant (24 s).
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)

CARGO_MUTANTS_VERSION=27.1.0
FILES_DEFAULT=(src/artery/physics.rs src/artery/discrete.rs src/artery/numerics.rs src/circulation/physics.rs)
# The core run in CI (one cargo-mutants run, one baseline build): the BDF coefficients of the
# segment's variable-step BDF2 and the 0D valve drives (26 mutants).
CI_CORE_RE='in (bdf_coefficients|valve_drives)$'
CI_CORE_FILES=(src/artery/numerics.rs src/circulation/physics.rs)
MUTANTS_CAP=${MUTANTS_CAP:-30}

# Two stages a file: every mutant against the fast tests (stage 1), then the survivors against the
# integration tests that hold independent expected values (stage 2, cargo-mutants --iterate), where a
# mutant costs about 20 s (ten test binaries rebuilt and run) instead of 2.
stage1_tests() {
    case "$1" in
        src/artery/physics.rs) echo "--lib --test artery_physics" ;;
        # the stability analysis has its unit tests in the library (src/artery/stability_tests.rs);
        # artery_stability (11 s a mutant) is its stage 2
        # the stepper (mod.rs) has its unit tests in the library (src/artery/stepper_tests.rs)
        src/artery/discrete.rs | src/artery/numerics.rs | src/artery/newton.rs | src/artery/equilibrium.rs | src/artery/mod.rs | src/artery/stability.rs) echo "--lib" ;;
        src/artery/*) echo "--lib --test artery_numerics --test artery_error_control --test artery_physics" ;;
        src/circulation/physics.rs) echo "--lib" ;;
        src/circulation/*) echo "--lib --test circulation_api" ;;
        src/cosim/*) echo "--lib --test cosim_errors --test coupling" ;;
        *) echo "--lib" ;;
    esac
}
stage2_tests() {
    case "$1" in
        src/artery/discrete.rs | src/artery/numerics.rs | src/artery/physics.rs)
            echo "--lib --test tube_law --test artery_numerics --test artery_physics --test artery_stability --test artery_wall_viscosity --test artery_experiments --test substeps --test artery_error_control --test artery_coupled_outlet" ;;
        src/artery/stability.rs) echo "--lib --test artery_stability" ;;
        # the rest of the segment (stepper, parameters, equilibrium, Newton): also the in-process
        # FMUs (fmu_derivatives, coupled_periodic) and the parameters' documented ranges
        src/artery/*)
            echo "--lib --test tube_law --test artery_numerics --test artery_physics --test artery_stability --test artery_wall_viscosity --test artery_experiments --test substeps --test artery_error_control --test artery_coupled_outlet --test fmu_derivatives --test coupled_periodic --test model_description" ;;
        src/circulation/physics.rs) echo "--lib --test circulation_api" ;;
        # the 0D model's stepper and parameters: also the tests that run it in-process
        src/circulation/*) echo "--lib --test circulation_api --test substeps --test fmu_derivatives --test coupled_periodic --test model_description" ;;
        src/cosim/*) echo "--lib --test cosim_errors --test coupling --test cosim_run --test periodic_state --test accuracy --test fmu_derivatives" ;;
        *) echo "" ;;
    esac
}

jobs=1
since=""
ci=0
names=""
stages="1 2"
files=()
while [ $# -gt 0 ]; do
    case "$1" in
        --jobs) jobs=$2; shift 2 ;;
        --names) names=$2; shift 2 ;;
        --stage2) stages=2; shift ;;
        --since) since=$2; shift 2 ;;
        --ci) ci=1; shift ;;
        -h|--help) sed -n '2,32p' "$0"; exit 0 ;;
        -*) echo "mutants.sh: unknown option $1" >&2; exit 2 ;;
        *) files+=("$1"); shift ;;
    esac
done
[ ${#files[@]} -gt 0 ] || files=("${FILES_DEFAULT[@]}")

if ! cargo mutants --version 2>/dev/null | grep -q "$CARGO_MUTANTS_VERSION"; then
    echo "== installing cargo-mutants $CARGO_MUTANTS_VERSION (about 2 min)"
    cargo install cargo-mutants --locked --version "$CARGO_MUTANTS_VERSION"
fi

# cargo-mutants builds in scratch copies under TMPDIR; the integration tests read the benchmark data
# at CARGO_MANIFEST_DIR/../shared, so the scratch copies get a `shared` beside them.
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT
[ -d "$root/../shared" ] && ln -s "$(cd "$root/../shared" && pwd)" "$scratch/shared"
export TMPDIR=$scratch

# The master's tests load the packaged FMUs from target/fmu, which cargo-mutants does not copy (it
# skips target/ and what .gitignore names). For src/cosim files the run starts from a copy of the
# tracked files with target/fmu (built here first; the FMU binaries do not contain the master) and
# copies that target/ too.
src_tree=$root
needs_fmus() { case " $* " in *" src/cosim/"*) return 0 ;; *) return 1 ;; esac; }
prepare_fmu_tree() {
    [ "$src_tree" = "$root" ] || return 0
    # built from the tree as it is (the master reads the FMUs' states, whose format must be its own)
    bash scripts/build-fmus.sh
    src_tree=$scratch/tree
    mkdir -p "$src_tree/target"
    git ls-files -z | xargs -0 tar -cf - | tar -xf - -C "$src_tree"
    cp -r target/fmu "$src_tree/target/fmu"
}

status=0
cargs() { # cargs STAGE "FILE...": the --cargo-arg list that selects the stage's tests of the files
    local stage=$1 tests="" f a
    for f in $2; do
        # `--test NAME` kept as one item (joined by '='), so that the union keeps every pair
        for a in $("stage${stage}_tests" "$f" | sed 's/--test /--test=/g'); do
            case " $tests " in *" $a "*) ;; *) tests="$tests $a" ;; esac
        done
    done
    # cargo-mutants takes each word as its own --cargo-arg (used to build and to run the tests)
    for a in $tests; do
        case "$a" in
            --test=*) printf '%s\n' "--cargo-arg=--test" "--cargo-arg=${a#--test=}" ;;
            *) printf '%s\n' "--cargo-arg=$a" ;;
        esac
    done
}

count() { if [ -f "$1" ]; then wc -l <"$1"; else echo 0; fi; }

run() { # run NAME "FILE..." [cargo-mutants args...]: both stages, then the survivors judged
    local name=$1 files=$2
    shift 2
    local out=$root/target/mutants/$name f
    rm -rf "$out"
    mkdir -p "$out"
    local fargs=()
    for f in $files; do fargs+=(-f "$f"); done
    local t0=$SECONDS stage rc caught=0 unviable=0 timeouts=0
    for stage in $stages; do
        mapfile -t targs < <(cargs "$stage" "$files")
        [ ${#targs[@]} -gt 0 ] || break
        local extra=()
        if [ "$stage" = 2 ] && [ "$stages" != 2 ]; then
            [ -s "$out/mutants.out/missed.txt" ] || break
            extra=(--iterate)
            # --iterate skips what caught.txt and unviable.txt list: stage 1's timeouts (caught,
            # a step loop that never ends) go there too, or stage 2 runs each again (3 min each)
            if [ -s "$out/mutants.out/timeout.txt" ]; then cat "$out/mutants.out/timeout.txt" >>"$out/mutants.out/caught.txt"; fi
        fi
        local shown="$*"
        [ ${#shown} -le 300 ] || shown="${shown:0:300}..."
        echo "== $name, stage $stage: cargo mutants ${fargs[*]} $shown ${targs[*]}"
        rc=0
        local tree=$root copy=(--gitignore true)
        if needs_fmus "$files"; then
            prepare_fmu_tree
            # the tree holds the tracked files only, and its target/ the FMUs only
            tree=$src_tree copy=(--copy-target true)
        fi
        cargo mutants -d "$tree" "${fargs[@]}" "${copy[@]}" --profile mutants -j "$jobs" --output "$out" \
            "${targs[@]}" "${extra[@]}" "$@" ${MUTANTS_ARGS:-} || rc=$?
        # 0: all caught; 2: some missed (judged below); 3: some timed out (a hang: caught, listed);
        # anything else (4: the unmutated tests fail) is a failure of the run itself
        if [ $rc -ne 0 ] && [ $rc -ne 2 ] && [ $rc -ne 3 ]; then
            echo "== $name: cargo-mutants exited $rc (4: the unmutated tests fail)" >&2
            status=1
            return
        fi
        local mo=$out/mutants.out
        caught=$((caught + $(count "$mo/caught.txt")))
        unviable=$((unviable + $(count "$mo/unviable.txt")))
        timeouts=$((timeouts + $(count "$mo/timeout.txt")))
        if [ -s "$mo/timeout.txt" ]; then sed 's/^/   timed out (counted as caught): /' "$mo/timeout.txt"; fi
        echo "== $name, stage $stage: $(count "$mo/caught.txt") caught, $(count "$mo/timeout.txt") timed out, $(count "$mo/missed.txt") missed, $(count "$mo/unviable.txt") unviable"
    done
    local mo=$out/mutants.out
    echo "== $name: $caught caught, $timeouts timed out, $unviable unviable, $(count "$mo/missed.txt") missed, $((SECONDS - t0)) s"
    python3 scripts/mutants_check.py "$mo/missed.txt" tests/mutants/equivalent.txt || status=1
}

slug() { echo "$1" | sed 's|^src/||; s|\.rs$||; s|/|_|g'; }

# run_since REV FILE...: the mutants in the lines of each FILE changed since REV
run_since() {
    local since=$1 f diff n extra
    shift
    git rev-parse --verify --quiet "$since^{commit}" >/dev/null || { echo "mutants.sh: $since is not a commit here" >&2; exit 2; }
    for f in "$@"; do
        diff=$scratch/$(slug "$f").diff
        git diff "$since" -- "$f" >"$diff"
        if [ ! -s "$diff" ]; then
            echo "== $f: unchanged since $since"
            continue
        fi
        n=$(cargo mutants -f "$f" --in-diff "$diff" --list 2>/dev/null | wc -l)
        extra=()
        if [ $ci -eq 1 ] && [ "$n" -gt "$MUTANTS_CAP" ]; then
            # a round-robin shard of about MUTANTS_CAP mutants; the whole set is scripts/mutants.sh --since
            k=$(((n + MUTANTS_CAP - 1) / MUTANTS_CAP))
            echo "== $f: $n mutants in lines changed since $since; CI runs 1 in $k"
            extra=(--shard "0/$k" --sharding round-robin)
        fi
        if [ "$n" -gt 0 ]; then
            run "since-$(slug "$f")" "$f" --in-diff "$diff" "${extra[@]}"
        else
            echo "== $f: changed since $since, no mutants in the changed lines (tests or comments)"
        fi
    done
}

if [ $ci -eq 1 ]; then
    # one job and a target directory kept between CI runs: the dependencies are built once
    jobs=1
    export CARGO_TARGET_DIR=${MUTANTS_TARGET_DIR:-$HOME/.cache/artery-cosim-mutants}
    run ci-core "${CI_CORE_FILES[*]}" --re "$CI_CORE_RE"
    # tests/mutants/base: lines "REV FILE...", the commit of each file's last full run
    while read -r rev rest; do
        case "$rev" in '' | '#'*) continue ;; esac
        read -ra base_files <<<"$rest"
        run_since "$rev" "${base_files[@]}"
    done <tests/mutants/base
elif [ -n "$names" ]; then
    [ -f "$names" ] || { echo "mutants.sh: no list $names" >&2; exit 2; }
    # the names as anchored regexes, each escaped, 200 names a --re (cargo-mutants ORs them; one
    # argument may not exceed 128 KiB)
    mapfile -t rxs < <(python3 -c '
import re, sys
names = [l.strip() for l in open(sys.argv[1]) if l.strip() and not l.startswith("#")]
for i in range(0, len(names), 200):
    print("--re=^(" + "|".join(re.escape(x) for x in names[i:i + 200]) + ")$")' "$names")
    echo "== $(grep -cv '^#' "$names") names from $names, ${#rxs[@]} --re"
    for f in "${files[@]}"; do run "names-$(slug "$f")" "$f" "${rxs[@]}"; done
elif [ -n "$since" ]; then
    run_since "$since" "${files[@]}"
else
    for f in "${files[@]}"; do run "$(slug "$f")" "$f"; done
fi
exit $status
