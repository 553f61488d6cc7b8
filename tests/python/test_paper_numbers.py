"""The paper's numbers that scripts/paper produce, on a small grid, asserted against the paper within
the tolerances docs/results.md states for them (its summary table gives the drops as 46 % and 94 %
against the paper's 45 % and 95 %: one percentage point; the linear speed 2.461 against 2.46 m/s).
Fig. 4 runs serially (no Dask) at n = 40, a 4e-4 s step, 3 beats: 6 cosim runs, about 2 s."""

import itertools
import pathlib
import sys

import pytest
from fmuutil import FMU_DIR, ROOT

sys.path.insert(0, str(ROOT / "scripts" / "paper"))

import common
import experiments


@pytest.fixture(scope="module")
def fig4(tmp_path_factory):
    if not (FMU_DIR / "Artery1D.fmu").exists() or not common.COSIM.exists():
        pytest.fail("target/fmu/*.fmu or target/release/cosim missing: run scripts/build-fmus.sh and cargo build --release --bin cosim")
    tmp = pathlib.Path(tmp_path_factory.mktemp("paper"))
    cfg = experiments.Config(True, tmp / "out", serial=True, store=tmp / "store", progress=False)
    cfg.n, cfg.beats = 40, 3
    return experiments.fig4(cfg)


def test_fig4_drops_of_stretch_and_amplitude_are_the_papers(fig4):
    # measured (n = 40): 45.6 % and 94.3 %; docs/results.md (n = 800, 10 beats): 46 % and 94 %
    print(f"lambda2 drop {fig4['lambda2_drop']:.4f}, A drop {fig4['A_drop']:.4f}")
    assert fig4["lambda2_drop"] == pytest.approx(0.45, abs=0.01)
    assert fig4["A_drop"] == pytest.approx(0.95, abs=0.01)
    # the end points of docs/results.md: lambda2 1.876 -> 1.019, A 0.0668 -> 0.0039
    lam, amp = fig4["lambda2_hat"], fig4["A_hat"]
    assert lam[0] == pytest.approx(1.876, rel=5e-3) and lam[-1] == pytest.approx(1.019, rel=5e-3)
    assert amp[0] == pytest.approx(0.0668, rel=0.05) and amp[-1] == pytest.approx(0.0039, rel=0.05)
    # both fall with c0 (the amplitude after its peak near c0 = 1.8e5 dyn/cm, docs/results.md)
    assert all(a > b for a, b in itertools.pairwise(lam))
    assert all(a > b for a, b in itertools.pairwise(amp[1:]))


def test_linear_speed_is_the_papers():
    # the scripts' gamma (3.11) and the long-wave speed about the Laplace state at p = 0 (both
    # Python; the Rust one against them: test_linearisation.py)
    from linearisation import prestressed_wave_speed

    assert common.gamma_linear(200.0) == pytest.approx(2.46, abs=0.005)
    assert prestressed_wave_speed(0.0, 200.0) == pytest.approx(common.gamma_linear(200.0), rel=1e-9)
