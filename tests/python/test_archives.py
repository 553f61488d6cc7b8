"""The FMU archives as files (issue 15, item 2): normal file modes in the zip, a binary without
debug info, and only the FMI API in its dynamic symbol table."""

import shutil
import stat
import subprocess
import zipfile

import pytest
from fmuutil import fmu_path

FMUS = ["Circulation0D", "Artery1D", "Windkessel", "Network1D"]


@pytest.fixture(params=FMUS)
def model(request):
    return request.param


def binary(model, tmp_path):
    with zipfile.ZipFile(fmu_path(model)) as z:
        so = tmp_path / f"{model}.so"
        so.write_bytes(z.read(f"binaries/linux64/{model}.so"))
    return so


def test_entries_are_regular_files_with_normal_modes(model):
    with zipfile.ZipFile(fmu_path(model)) as z:
        infos = z.infolist()
        names = [i.filename for i in infos]
        assert "modelDescription.xml" in names
        assert "documentation/index.html" in names
        for info in infos:
            mode = info.external_attr >> 16
            assert info.create_system == 3, f"{info.filename}: not stored with Unix attributes"
            assert stat.S_ISREG(mode), f"{info.filename}: not a regular file (mode {mode:o})"
            want = 0o755 if info.filename.startswith("binaries/") else 0o644
            assert stat.S_IMODE(mode) == want, f"{info.filename}: mode {stat.S_IMODE(mode):o}, expected {want:o}"
    if shutil.which("zipinfo"):
        listing = subprocess.run(["zipinfo", fmu_path(model)], capture_output=True, text=True, check=True).stdout
        lines = [ln for ln in listing.splitlines() if ln[:1] in "-?d"]
        assert lines and all(ln.startswith(("-rw-r--r--", "-rwxr-xr-x")) for ln in lines), listing


def test_binary_exports_only_the_fmi2_api(model, tmp_path):
    so = binary(model, tmp_path)
    out = subprocess.run(["nm", "-D", "--defined-only", str(so)], capture_output=True, text=True, check=True).stdout
    names = [ln.split()[-1] for ln in out.splitlines() if ln.strip()]
    assert len(names) >= 44, out  # every fmi2* function, the model-exchange ones included
    others = [n for n in names if not n.startswith("fmi2")]
    assert others == [], f"{model}.so exports symbols outside the FMI API: {others}"


def test_binary_has_no_debug_info(model, tmp_path):
    so = binary(model, tmp_path)
    sections = subprocess.run(["readelf", "-S", "-W", str(so)], capture_output=True, text=True, check=True).stdout
    assert ".debug_info" not in sections
    assert so.stat().st_size < 3_000_000, f"{model}.so is {so.stat().st_size} bytes"
