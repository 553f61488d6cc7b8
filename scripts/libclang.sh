# shellcheck shell=bash
# What bindgen (through clang-sys) can load, as shell functions; sourced by scripts/setup.sh and run by
# tests/python/test_setup.py on made-up listings.
#
# clang-sys accepts only files named libclang.so, libclang-<version>.so, libclang.so.<version> or
# libclang-<version>.so.<version>. libclang-cpp.so.14, the C++ interface a fresh image of this kind
# ships, is not one of them (a looser test matched it and skipped the install).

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

# Reads file names (or paths) on stdin; succeeds when one is a libclang clang-sys accepts.
# (grep reads the whole listing, without -q: under `set -o pipefail` an early exit would kill the
# writer with SIGPIPE and fail the pipeline even when a match was found.)
libclang_loadable() {
  sed 's#.*/##' | grep -E '^libclang(-[0-9][0-9.]*)?\.so(\.[0-9][0-9.]*)?$' >/dev/null
}

# The default installer: Debian's libclang-dev (as root).
libclang_apt_install() {
  if [ "$(id -u)" != 0 ]; then
    echo "setup: bindgen needs libclang (libclang.so*) and this is not root: install libclang-dev" >&2
    return 1
  fi
  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq libclang-dev >/dev/null
}

# Installs libclang when bindgen would find none ($LIBCLANG_INSTALLER names the installer, default
# libclang_apt_install), then checks again.
ensure_libclang() {
  if libclang_candidates | libclang_loadable; then
    return 0
  fi
  echo "setup: no libclang that bindgen can load (libclang.so*, libclang-*.so*): installing libclang-dev" >&2
  "${LIBCLANG_INSTALLER:-libclang_apt_install}" || return 1
  if ! libclang_candidates | libclang_loadable; then
    echo "setup: libclang-dev is installed but bindgen still finds no libclang" >&2
    return 1
  fi
}
