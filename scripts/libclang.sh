# shellcheck shell=bash
# What bindgen (through clang-sys) can load, as shell functions; sourced by scripts/setup.sh and run by
# tests/python/test_setup.py on made-up listings.

# The library file names to look at: those in the dynamic linker's cache and those in the directories
# clang-sys searches ($LIBCLANG_PATH, `llvm-config --libdir`, the usual lib directories), one a line.
libclang_candidates() {
  ldconfig -p 2>/dev/null | awk '{print $1}'
  local d dirs=()
  [ -n "${LIBCLANG_PATH:-}" ] && dirs+=("$LIBCLANG_PATH")
  command -v llvm-config >/dev/null 2>&1 && dirs+=("$(llvm-config --libdir 2>/dev/null)")
  dirs+=(/usr/lib /usr/lib64 /usr/local/lib /usr/lib/x86_64-linux-gnu /lib/x86_64-linux-gnu)
  for d in "${dirs[@]}"; do
    [ -d "$d" ] && ls -1 "$d" 2>/dev/null
  done
  return 0
}

# Reads file names (or paths) on stdin; succeeds when one is a libclang clang-sys accepts:
# libclang.so, libclang-14.so, libclang.so.1, libclang-14.so.1 (and so on), but not libclang-cpp.so.14.
# (grep reads the whole listing, without -q: under `set -o pipefail` an early exit would kill the
# writer with SIGPIPE and fail the pipeline even when a match was found.)
libclang_loadable() {
  sed 's#.*/##' | grep -E '^libclang(-[0-9][0-9.]*)?\.so(\.[0-9][0-9.]*)?$' >/dev/null
}
