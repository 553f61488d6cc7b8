"""The documentation inside each FMU (issue 15, item 11): documentation/index.html lists every
variable of the model description with its causality, unit, display unit and start value, says
what the unit models and its limits, and the reference result it ships is current."""

import html.parser
import sys
import zipfile

import pytest
from fmuutil import ROOT, description, fmu_path

FMUS = ["Circulation0D", "Artery1D", "Windkessel", "Network1D"]


@pytest.fixture(params=FMUS)
def model(request):
    return request.param


class Rows(html.parser.HTMLParser):
    """The cells of the table with id "variables", row by row."""

    def __init__(self):
        super().__init__()
        self.rows, self.inside, self.cell = [], False, None

    def handle_starttag(self, tag, attrs):
        if tag == "table" and ("id", "variables") in attrs:
            self.inside = True
        elif self.inside and tag == "tr":
            self.rows.append([])
        elif self.inside and tag == "td":
            self.cell = ""

    def handle_endtag(self, tag):
        if tag == "table":
            self.inside = False
        elif tag == "td" and self.cell is not None:
            self.rows[-1].append(self.cell)
            self.cell = None

    def handle_data(self, data):
        if self.cell is not None:
            self.cell += data


def page(model):
    with zipfile.ZipFile(fmu_path(model)) as z:
        return z.read("documentation/index.html").decode(), set(z.namelist())


def test_the_page_lists_every_variable_of_the_model_description(model):
    text, names = page(model)
    parser = Rows()
    parser.feed(text)
    rows = {r[0]: r for r in parser.rows if r}
    md = description(fmu_path(model))
    for v in md.modelVariables:
        assert v.name in rows, f"{v.name} missing from {model}'s documentation/index.html"
        _, causality, variability, ty, unit, display, start, desc = rows[v.name]
        assert (causality, variability, ty) == (v.causality, v.variability, v.type), v.name
        assert unit == (v.unit or "") and display == (v.displayUnit or ""), v.name
        assert desc == (v.description or ""), v.name
        if v.start is not None:
            assert float(start) == float(v.start) if v.type != "Boolean" else start == v.start, (v.name, start, v.start)
    assert len(rows) == len(md.modelVariables)
    assert "documentation/reference.csv" in names and "documentation/reference.png" in names


def test_the_page_says_what_it_models_and_its_limits(model):
    text, _ = page(model)
    for needed in ("A Multiscale Approach for Modelling Wave Propagation in an Arterial Segment", "fmi2Discard", "state Error"):
        assert needed in text, needed
    if model == "Artery1D":
        assert "L_star = L/1.2" in text and "eta_w = 1e-4 s" in text and "dt_max" in text


def test_the_reference_results_are_current():
    sys.path.insert(0, str(ROOT / "scripts"))
    import reference_results

    reference_results.main(["--check"])  # exits with the out-of-date FMUs named
