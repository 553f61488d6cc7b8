"""scripts/libclang.sh decides whether setup installs libclang-dev. It must accept exactly the file names
that bindgen's clang-sys loads, and a fresh image's listing (libclang-cpp only) must lead to the install."""

import subprocess

import pytest
from fmuutil import ROOT

LIB = ROOT / "scripts" / "libclang.sh"


def run(script: str) -> subprocess.CompletedProcess:
    """Runs `script` in bash with scripts/libclang.sh sourced, under the options setup.sh uses."""
    return subprocess.run(
        ["bash", "-c", f"set -euo pipefail; source {LIB}; {script}"], check=False, capture_output=True, text=True, timeout=30
    )


@pytest.mark.parametrize(
    ("name", "loadable"),
    [
        ("libclang.so", True),
        ("libclang.so.1", True),
        ("libclang-14.so", True),
        ("libclang-14.so.1", True),
        ("libclang-14.so.14.0.6", True),
        ("/usr/lib/llvm-14/lib/libclang.so.1", True),
        ("libclang-cpp.so.14", False),  # the C++ interface a fresh image ships: not what bindgen loads
        ("libclang-cpp.so", False),
        ("libclangBasic.a", False),
        ("libclang.a", False),
        ("libclang-14.0.6.so.bak", False),
    ],
)
def test_loadable_names(name, loadable):
    r = run(f"printf '%s\\n' {name!r} | libclang_loadable")
    assert (r.returncode == 0) == loadable, (name, r.stderr)


def fake_machine(listing: list[str], after_install: list[str]) -> subprocess.CompletedProcess:
    """ensure_libclang on a machine whose libraries are `listing`, with an installer that records its call
    and leaves `after_install` behind."""
    before = "\\n".join(listing)
    after = "\\n".join(after_install)
    return run(
        f"libclang_candidates() {{ printf '{before}\\n'; }}; "
        f"fake_install() {{ echo INSTALLED; libclang_candidates() {{ printf '{after}\\n'; }}; }}; "
        "LIBCLANG_INSTALLER=fake_install ensure_libclang"
    )


def test_fresh_image_listing_leads_to_the_install():
    r = fake_machine(["libc.so.6", "libclang-cpp.so.14", "libLLVM-14.so.1"], ["libclang-cpp.so.14", "libclang-14.so.1"])
    assert r.returncode == 0, r.stderr
    assert "INSTALLED" in r.stdout
    assert "installing libclang-dev" in r.stderr


def test_loadable_libclang_skips_the_install():
    r = fake_machine(["libclang-cpp.so.14", "libclang.so.1"], [])
    assert r.returncode == 0, r.stderr
    assert "INSTALLED" not in r.stdout


def test_install_that_leaves_no_loadable_libclang_fails_naming_it():
    r = fake_machine(["libclang-cpp.so.14"], ["libclang-cpp.so.14"])
    assert r.returncode != 0
    assert "INSTALLED" in r.stdout
    assert "still finds no libclang" in r.stderr


def test_this_machine_has_what_bindgen_loads():
    """After setup (scripts/test.sh runs it first) the real listing passes the same test."""
    r = run("libclang_candidates | libclang_loadable")
    assert r.returncode == 0, r.stderr
