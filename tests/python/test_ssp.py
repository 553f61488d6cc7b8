"""`cosim run --write-ssp FILE` writes the system a run used as an SSP 1.0 archive; fmpy's SSP reader
(fmpy.ssp.ssd.read_ssd, which validates SystemStructure.ssd against the SSP 1.0 schema) must load it and
find the components, their FMUs, connectors, connections and parameter values."""

import subprocess
import zipfile
from xml.etree import ElementTree

from fmpy import read_model_description
from fmpy.ssp.ssd import read_ssd
from fmuutil import FMU_DIR
from test_cosim import cosim_binary


def test_fmpy_reads_the_ssp_cosim_wrote(tmp_path):
    ssp = tmp_path / "system.ssp"
    args = [cosim_binary(), "run", f"circulation={FMU_DIR / 'Windkessel.fmu'}", f"artery={FMU_DIR / 'Artery1D.fmu'}"]
    args += [
        "--set",
        "artery.n_cells=40",
        "--set",
        "circulation.R_c=1.2e7",
        "--stop",
        "0.01",
        "--write-ssp",
        str(ssp),
        "--out",
        str(tmp_path / "o.csv"),
    ]
    r = subprocess.run(args, check=False, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr

    ssd = read_ssd(str(ssp))  # validates against the SSP 1.0 schema
    elements = {e.name: e for e in ssd.system.elements}
    assert {n: e.source for n, e in elements.items()} == {"circulation": "resources/Windkessel.fmu", "artery": "resources/Artery1D.fmu"}
    with zipfile.ZipFile(ssp) as z:
        for e in elements.values():
            z.extract(e.source, tmp_path / "unpacked")
    connections = {(c.startElement, c.startConnector, c.endElement, c.endConnector) for c in ssd.system.connections}
    assert connections == {
        ("circulation", "p_u", "artery", "p_u"),
        ("circulation", "Q_d", "artery", "Q_d"),
        ("artery", "Q_u", "circulation", "Q_u"),
        ("artery", "p_d", "circulation", "p_d"),
    }
    # every input and output of each FMU is a connector of the same kind (fmpy) and type (its ssc:
    # element, which fmpy does not read)
    with zipfile.ZipFile(ssp) as z:
        root = ElementTree.fromstring(z.read("SystemStructure.ssd"))
    ns = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription"}
    for name, e in elements.items():
        md = read_model_description(str(tmp_path / "unpacked" / e.source))
        expected = {(v.name, v.causality) for v in md.modelVariables if v.causality in ("input", "output")}
        assert {(c.name, c.kind) for c in e.connectors} == expected, name
        types = {
            c.get("name"): c[0].tag.split("}")[1]
            for c in root.findall(f".//ssd:Component[@name='{name}']/ssd:Connectors/ssd:Connector", ns)
        }
        assert types == {v.name: v.type for v in md.modelVariables if v.causality in ("input", "output")}, name
    values = {
        (n, p.name, p.type, p.value) for n, e in elements.items() for b in e.parameterBindings for p in b.parameterValues[0].parameters
    }
    assert values == {("artery", "n_cells", "Integer", "40"), ("circulation", "R_c", "Real", "12000000.0")}
