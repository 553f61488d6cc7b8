"""One set of unit conversions: scripts/units.py (the Python side) must equal src/units.rs (the Rust side)
and the factors in the generated model descriptions."""

import re
import xml.etree.ElementTree as ET

import pytest
import units
from fmuutil import ROOT


def rust_constants() -> dict[str, float]:
    text = (ROOT / "src" / "units.rs").read_text()
    return {m[1]: float(m[2]) for m in re.finditer(r"pub const (\w+): f64 = ([0-9.eE+-]+);", text)}


@pytest.mark.parametrize("name", ["MMHG", "ML", "DYN_PER_CM"])
def test_python_equals_rust(name):
    rust = rust_constants()
    assert name in rust, f"src/units.rs has no literal {name}"
    assert getattr(units, name) == rust[name]


def test_no_other_definition_of_mmhg():
    """mmHg is defined in src/units.rs and scripts/units.py only (it used to be 13 places, with two values)."""
    pattern = re.compile(r"133\.322")
    found = []
    for sub in ("src", "tests", "benches", "examples", "scripts", "fmu"):
        for p in (ROOT / sub).rglob("*"):
            if p.suffix in (".rs", ".py") and p.is_file() and pattern.search(p.read_text()):
                found.append(str(p.relative_to(ROOT)))
    assert sorted(found) == ["scripts/units.py", "src/units.rs"]


@pytest.mark.parametrize("fmu", ["Artery1D", "Circulation0D", "Windkessel"])
def test_model_description_mmhg_factor(fmu):
    root = ET.parse(ROOT / "modelDescription" / f"{fmu}.xml").getroot()
    factors = [float(d.get("factor")) for d in root.iter("DisplayUnit") if d.get("name") == "mmHg"]
    assert factors, f"{fmu}: no mmHg display unit"
    for f in factors:
        assert f * units.MMHG == pytest.approx(1.0, rel=1e-12)
