"""The Boileau et al. 2015 benchmark (issue 11): scripts/benchmark/boileau.py against the published
3D and FVM curves of the CCA and the error tables, grid convergence, the periodic state of every
case, the single pulse's crests (Eq. 15), and the Artery1D FMU in the benchmark's setting through
fmpy against the network runner."""

import json
import math
import pathlib
import subprocess
import sys

import numpy as np
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "scripts" / "benchmark"))
import boileau

BENCH = pathlib.Path(boileau.BENCH)
FMU = ROOT / "target" / "fmu" / "Artery1D.fmu"


def run_case(case, out, *extra):
    subprocess.run(
        [sys.executable, str(ROOT / "scripts" / "benchmark" / "boileau.py"), case, "--out", str(out), "--no-plot", *extra],
        check=True,
        capture_output=True,
        text=True,
    )
    return json.loads((out / "summary.json").read_text())


@pytest.fixture(scope="module")
def cca(tmp_path_factory):
    return run_case("cca", tmp_path_factory.mktemp("cca"))


@pytest.mark.parametrize("case", ["cca", "uta", "aortic_bifurcation"])
def test_the_inflow_formula_is_the_supplements_table(case):
    spec, period = boileau.parse_fourier(BENCH / case / "inflow_formula.txt")
    f = spec["fourier"]
    d = np.genfromtxt(BENCH / case / "inflow_Q_m3s.csv", delimiter=",", names=True)
    w = 2 * np.pi * d["time_s"] / period
    q = f["scale"] * (f["mean"] + sum(a * np.sin(k * w + p) for k, a, p in f["harmonics"]))
    assert np.max(np.abs(q - d["value"])) < 1e-8 * np.max(np.abs(d["value"]))


def test_cca_against_3d_within_the_six_codes_and_against_fvm(cca):
    e3, ef = cca["errors_percent"]["3D"], cca["errors_percent"]["FVM"]
    # the six codes' largest RMS errors against 3D (Table IV): P 0.28, Q 0.39, dr 1.07 per cent
    assert e3["P"]["RMS"] <= 0.28
    assert e3["Q"]["RMS"] <= 0.39
    assert e3["dr"]["RMS"] <= 1.07
    # and the published FVM code's curves: the numerics agree with a published solver
    assert ef["P"]["RMS"] <= 0.1
    assert ef["Q"]["RMS"] <= 0.3
    # not a trivially small error either: 1D against 3D differs (the codes' smallest RMS P is 0.20)
    assert e3["P"]["RMS"] > 0.15
    assert cca["periodic"] and cca["estimated_distance_to_periodic"] <= 1e-5


def test_cca_errors_converge_in_n_and_dt(cca, tmp_path):
    """Halving n and dt from the default grid (n = 32, dt = 0.5 ms) moves each of the 16 error
    measures against 3D (RMS, MAX, SYS, DIAS of P, Q, dr, dP) by less than 0.02 percentage points."""
    fine = run_case("cca", tmp_path, "--refine", "2")
    e1, e2 = cca["errors_percent"]["3D"], fine["errors_percent"]["3D"]
    for k in ("P", "Q", "dr", "dP"):
        for m in ("RMS", "MAX", "SYS", "DIAS"):
            a, b = e1[k][m], e2[k][m]
            assert abs(a - b) < 0.02, f"{k} {m}: {a:.4f} -> {b:.4f} per cent with n and dt halved"


def test_the_committed_network_files_are_the_scripts(tmp_path):
    """scripts/benchmark/networks/*.json (read by benches/network.rs) are what boileau.py builds."""
    for case in ("cca", "uta", "aortic_bifurcation"):
        spec, _, _ = boileau.build(case, 1.0, None, 1.0)
        committed = json.loads((ROOT / "scripts" / "benchmark" / "networks" / f"{case}.json").read_text())
        assert committed == spec, case


def test_cca_waveforms_on_the_reference_time_base(cca, tmp_path):
    out = tmp_path / "c"
    run_case("cca", out)
    d = np.genfromtxt(out / "mid.csv", delimiter=",", names=True)
    assert list(d.dtype.names) == ["t_ref", "P", "Q", "dr", "dP"]
    assert len(d) == 1100 and d["t_ref"][0] == 0.0 and abs(d["t_ref"][-1] - 1.099) < 1e-9
    # the mean flow of the last period is the inflow's (6.5 ml/s): mass through the vessel
    assert abs(np.mean(d["Q"]) / 6.5e-6 - 1) < 2e-3


def test_the_uta_and_the_bifurcation_become_periodic(tmp_path):
    uta = run_case("uta", tmp_path / "uta")
    assert uta["periodic"] and uta["estimated_distance_to_periodic"] <= 1e-5
    d = np.genfromtxt(tmp_path / "uta" / "mid.csv", delimiter=",", names=True)
    assert len(d) == 955
    bif = run_case("aortic_bifurcation", tmp_path / "bif")
    assert bif["periodic"] and bif["estimated_distance_to_periodic"] <= 1e-5
    assert bif["max_junction_mass_defect"] <= 1e-19
    assert bif["max_junction_pressure_defect"] < 1e-3
    for site in ("aorta_mid", "junction", "iliac_mid"):
        s = np.genfromtxt(tmp_path / "bif" / f"{site}.csv", delimiter=",", names=True)
        assert list(s.dtype.names) == ["t_ref", "P", "Q", "dr"]
        assert len(s) == 1100
    # the mean flow into each iliac is half the aorta's (symmetric daughters)
    a = np.genfromtxt(tmp_path / "bif" / "aorta_mid.csv", delimiter=",", names=True)
    i = np.genfromtxt(tmp_path / "bif" / "iliac_mid.csv", delimiter=",", names=True)
    assert abs(np.mean(i["Q"]) / (0.5 * np.mean(a["Q"])) - 1) < 2e-3


def test_single_pulse_crests(tmp_path):
    s = run_case("single_pulse", tmp_path)
    assert s["crest_change_inviscid_percent"] <= 0.9
    assert s["crest_ratio_error_percent"] <= 1.0
    crest = np.genfromtxt(tmp_path / "crest.csv", delimiter=",", names=True)
    # the crest moves at c0 = 6.17 m/s
    speed = np.polyfit(crest["t"], crest["x_crest"], 1)[0]
    assert abs(speed / 6.17 - 1) < 0.01


@pytest.mark.skipif(not FMU.exists(), reason="run scripts/build-fmus.sh first")
def test_the_fmu_in_the_benchmark_setting_is_the_network_runner(tmp_path):
    """Artery1D.fmu with wall_law = 1, inlet = 1 and outlet = 1, stepped by fmpy with Q_in(t + h)
    set before each step, reproduces the network runner's CCA (one vessel) to the solver tolerance."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    spec, period, _ = boileau.build("cca", 1.0, None, 1.0)
    v = spec["vessels"][0]
    out = tmp_path / "net"
    data, _ = boileau.run_network(spec, out, ["--periods", "1"])
    md = read_model_description(str(FMU))
    vr = {x.name: x.valueReference for x in md.modelVariables}
    unzip = extract(str(FMU))
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzip, modelIdentifier="Artery1D", instanceName="a")
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.setInteger([vr["wall_law"], vr["inlet"], vr["outlet"], vr["n_cells"]], [1, 1, 1, v["n_cells"]])
    w = v["windkessel"]
    names = ["E", "h", "r_d", "P_dia", "zeta", "alpha", "L", "L_star", "rho", "mu", "dt_max", "R1", "C", "R2", "p_out", "p_u", "Q_in"]
    vals = [v["E"], v["h"], v["r_d"], spec["p_dia"], spec["zeta"], 1.0, v["L"], v["L"], spec["rho"], spec["mu"], spec["dt"]]
    vals += [w["R1"], w["C"], w["R2"], w["p_out"], spec["p_dia"], 0.0]
    fmu.setReal([vr[n] for n in names], vals)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    f = spec["inflow"]["fourier"]

    def q(t):
        return f["scale"] * (f["mean"] + sum(a * math.sin(k * 2 * math.pi * t / period + p) for k, a, p in f["harmonics"]))

    h = spec["dt"]
    steps = round(period / h)
    p_mid = []
    for k in range(steps):
        fmu.setReal([vr["Q_in"]], [q((k + 1) * h)])
        fmu.doStep(currentCommunicationPoint=k * h, communicationStepSize=h)
        p_mid.append(fmu.getReal([vr["p_mid"], vr["Q_u"], vr["Q_out"], vr["p_0"]]))
    fmu.terminate()
    fmu.freeInstance()
    got = np.array(p_mid)
    col = f"{v['name']}.P_mid"
    ref = data[col][1:]
    assert np.max(np.abs(got[:, 0] - ref)) < 1e-6 * np.max(np.abs(ref))
    assert np.max(np.abs(got[:, 1] - data[f"{v['name']}.Q_in"][1:])) < 1e-9 * 1e-5
    assert np.max(np.abs(got[:, 2] - data[f"{v['name']}.Q_out"][1:])) < 1e-9 * 1e-5
    assert np.max(np.abs(got[:, 3] - data[f"{v['name']}.P_in"][1:])) < 1e-6 * 1e4


@pytest.mark.skipif(not FMU.exists(), reason="run scripts/build-fmus.sh first")
def test_bad_wall_law_values_are_refused_through_fmi(tmp_path):
    from fmpy import extract, read_model_description
    from fmpy.fmi1 import FMICallException
    from fmpy.fmi2 import FMU2Slave

    md = read_model_description(str(FMU))
    vr = {x.name: x.valueReference for x in md.modelVariables}
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(FMU)), modelIdentifier="Artery1D", instanceName="b")
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.setInteger([vr["wall_law"]], [7])
    with pytest.raises(FMICallException):
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
    fmu.freeInstance()


NETWORK_FMU = ROOT / "target" / "fmu" / "Network1D.fmu"


@pytest.mark.skipif(not NETWORK_FMU.exists(), reason="run scripts/build-fmus.sh first")
def test_the_network_fmu_is_the_network_runner(tmp_path):
    """Network1D.fmu (the aortic bifurcation compiled in) through fmpy's simulate_fmu reproduces the
    network runner on the same file to round-off, names its variables after the vessels, takes a
    changed vessel parameter and refuses a communication step that is not a whole number of dt."""
    from fmpy import simulate_fmu

    spec = json.loads((ROOT / "scripts" / "benchmark" / "networks" / "aortic_bifurcation.json").read_text())
    data, _ = boileau.run_network(spec, tmp_path / "net", ["--stop", "0.5", "--every", "2"])
    names = ["aorta.P_mid", "aorta.Q_out", "iliac_1.Q_in", "iliac_2.P_mid", "iliac_1.r_mid"]
    r = simulate_fmu(str(NETWORK_FMU), stop_time=0.5, output_interval=1e-3, output=names)
    assert len(r) == len(data)
    for n in names:
        scale = np.max(np.abs(data[n]))
        assert np.max(np.abs(r[n] - data[n])) <= 1e-12 * scale, n
    # the junction: the aorta's outflow is the two iliacs' inflows
    assert np.max(np.abs(r["aorta.Q_out"] - 2 * r["iliac_1.Q_in"])) <= 1e-12 * np.max(np.abs(r["aorta.Q_out"]))
    stiff = simulate_fmu(str(NETWORK_FMU), stop_time=0.5, output_interval=1e-3, output=["aorta.P_mid"], start_values={"iliac_1.E": 1.4e6})
    assert np.max(np.abs(stiff["aorta.P_mid"] - r["aorta.P_mid"])) > 10.0  # Pa: a stiffer daughter reflects more
    with pytest.raises(Exception, match="fmi2DoStep failed"):
        simulate_fmu(str(NETWORK_FMU), stop_time=0.01, output_interval=7e-4, output=["aorta.P_mid"])
