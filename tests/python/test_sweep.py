"""The sweep runner (scripts/sweep.py) on a 2-worker Dask LocalCluster: results identical to a serial
run and to a direct cosim run, the figure scripts identical through Dask and --serial, the results
store (one JSON a case, skip on re-run), failures recorded with cosim's message, FMUs shipped by
content hash or read from a shared path, and a worker killed mid-case (its case retried elsewhere,
every case present with the serial results). Small cases: a few cells, two beats at most."""

import json
import os
import pathlib
import signal
import subprocess
import sys
import time

import pytest
from fmuutil import FMU_DIR, ROOT

sys.path.insert(0, str(ROOT / "scripts"))
sys.path.insert(0, str(ROOT / "scripts" / "paper"))

import common
import sweep

DYN = 1e-3


R3 = 130655939.66670002  # Circulation0D's peripheral resistance (Pa.s/m3)


def small_cases(c0s=(100.0, 200.0, 1000.0), n=40, beats=2, step=4e-4, measure=("mid_stats", "final")):
    """c0 varied with the 0D side's R3, so the cases differ whatever the Artery1D model does."""
    return [
        {
            "set": {"artery.c0": c0, "artery.n_cells": n, "artery.dt_max": step, "circulation.R3": R3 * (1 + 0.1 * i)},
            "stop": beats * common.T_C,
            "step": step,
            "measure": list(measure),
        }
        for i, c0 in enumerate(c0s)
    ]


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    return tmp_path_factory.mktemp("worker-cache")


@pytest.fixture(scope="module")
def client(cache):
    if not (FMU_DIR / "Artery1D.fmu").exists() or not common.COSIM.exists():
        pytest.fail("target/fmu/*.fmu or target/release/cosim missing: run scripts/build-fmus.sh and cargo build --release --bin cosim")
    old = os.environ.get(sweep.CACHE_ENV)
    os.environ[sweep.CACHE_ENV] = str(cache)  # the worker processes inherit it
    cluster, client = sweep.start_local_cluster(2, dashboard=False)
    try:
        client.wait_for_workers(2, timeout=60)
        yield client
    finally:
        client.close()
        cluster.close()
        if old is None:
            os.environ.pop(sweep.CACHE_ENV, None)
        else:
            os.environ[sweep.CACHE_ENV] = old


def strip(records):
    """What must be identical between runs: the case, the status, the measures or the error, as
    canonical JSON (exact float reprs; NaN equal to NaN)."""
    return [json.dumps({k: r.get(k) for k in ("key", "case", "status", "measures", "error")}, sort_keys=True) for r in records]


def same(a, b):
    return json.dumps(a, sort_keys=True) == json.dumps(b, sort_keys=True)


def test_dask_equals_serial_and_direct_cosim(client, tmp_path, cache):
    cases = small_cases()
    ser = sweep.run_sweep(cases, tmp_path / "serial", serial=True, progress=False)
    dsk = sweep.run_sweep(cases, tmp_path / "dask", client=client, progress=False)
    assert ser.counts == dsk.counts == {"total": 3, "skipped_ok": 0, "skipped_failed": 0, "ran": 3, "ok": 3, "failed": 0}
    assert strip(dsk.records) == strip(ser.records)
    # workers ran in other processes than this one, from their cache
    assert {r["meta"]["pid"] for r in dsk.records}.isdisjoint({os.getpid()})
    # the measures are those of the old path: cosim run directly on target/fmu, CSV read here
    for case, m in zip(cases, dsk.measures()):
        direct = common.run_case({k: case[k] for k in ("set", "stop", "step")}, out_dir=tmp_path / "direct")
        assert same(m["mid_stats"], sweep.measure_mid_stats(direct))
        assert same(m["final"], sweep.measure_final(direct))
    # different c0, different results (the comparison is not vacuous)
    assert len({json.dumps(m["final"], sort_keys=True) for m in dsk.measures()}) == 3
    # one JSON a case, named by the key, holding what the sweep returned
    files = sorted(p.name for p in (tmp_path / "dask").glob("*.json"))
    assert files == sorted(f"{r['key']}.json" for r in dsk.records)
    assert json.loads((tmp_path / "dask" / files[0]).read_text())["status"] == "ok"
    # the shipped files sit in the workers' cache under their content hash, byte for byte
    assets = sweep.Assets(["Circulation0D.fmu", "Artery1D.fmu"])
    for name in ("Artery1D.fmu", "cosim"):
        cached = cache / assets.hashes[name] / assets.paths[name].name
        assert cached.read_bytes() == assets.paths[name].read_bytes()


def test_shared_path_equals_shipped(client, tmp_path):
    cases = small_cases(c0s=(300.0, 3000.0))
    shipped = sweep.run_sweep(cases, tmp_path / "a", client=client, progress=False)
    shared = sweep.run_sweep(cases, tmp_path / "b", client=client, shared_path=True, progress=False)
    assert strip(shared.records) == strip(shipped.records)
    assert shared.counts["ok"] == 2


def test_rerun_skips_finished_cases(client, tmp_path):
    cases = small_cases(c0s=(150.0, 250.0, 350.0, 450.0), measure=("final",))
    first = sweep.run_sweep(cases, tmp_path, client=client, progress=False)
    assert first.counts["ran"] == 4
    mtimes = {p: p.stat().st_mtime_ns for p in tmp_path.glob("*.json")}
    again = sweep.run_sweep(cases, tmp_path, client=client, progress=False)
    assert again.counts == {"total": 4, "skipped_ok": 4, "skipped_failed": 0, "ran": 0, "ok": 0, "failed": 0}
    assert {p: p.stat().st_mtime_ns for p in tmp_path.glob("*.json")} == mtimes
    assert strip(again.records) == strip(first.records)
    # one case lost from the store: only it runs again, with the same result
    gone = tmp_path / f"{first.records[2]['key']}.json"
    gone.unlink()
    third = sweep.run_sweep(cases, tmp_path, client=client, progress=False)
    assert (third.counts["skipped_ok"], third.counts["ran"]) == (3, 1)
    assert strip(third.records) == strip(first.records)
    # a changed case is a new key
    changed = sweep.run_sweep(small_cases(c0s=(150.0,), n=9, measure=("final",)), tmp_path, client=client, progress=False)
    assert changed.counts["ran"] == 1


def direct_cosim(case):
    """cosim's exit status and stderr for a case, run directly on target/fmu."""
    c = sweep.normalize(case)
    args = [str(common.COSIM), "run", "-q"] + [f"{i}={FMU_DIR / f}" for i, f in c["fmus"].items()]
    args += [a for k, v in c["set"].items() for a in ("--set", f"{k}={v!r}" if isinstance(v, float) else f"{k}={v}")]
    args += ["--stop", repr(c["stop"]), "--step", repr(c["step"]), "--record", ",".join(c["record"]), "--out", os.devnull]
    r = subprocess.run(args, check=False, capture_output=True, text=True)
    return r.returncode, r.stderr.strip()


def test_failures_recorded_with_cosim_message_and_sweep_goes_on(client, tmp_path):
    good = small_cases(c0s=(200.0,), measure=("final",))[0]
    refused = {**good, "set": {**good["set"], "artery.n_cells": 2}}
    wk = {"circulation": "Windkessel.fmu", "artery": "Artery1D.fmu"}
    discard = {
        "set": {"circulation.p_d_max": 11000.0, "artery.n_cells": 40},
        "stop": 0.8,
        "step": 1e-4,
        "fmus": wk,
        "record": ["artery.p_mid"],
        "measure": "final",
        # held inputs: the extrapolated loop through the Windkessel's algebraic Q_d stops with the
        # coupling-error message before p_d reaches p_d_max (tests/coupling.rs)
        "options": ["--no-extrapolation"],
    }
    negative_c0 = {**good, "set": {**good["set"], "artery.c0": -1.0}}  # refused by the real Artery1D
    cases = [refused, good, discard, negative_c0]
    s = sweep.run_sweep(cases, tmp_path, client=client, progress=False)
    rec = s.records
    assert rec[1]["status"] == "ok"
    assert rec[0]["status"] == "failed"
    assert "invalid parameter n_cells: must be at least 4, is 2" in rec[0]["error"]
    assert rec[2]["status"] == "failed"
    assert "fmi2Discard" in rec[2]["error"] and "above the plausibility limit p_d_max" in rec[2]["error"]
    # the stored error is cosim's own message (same binary and arguments run directly, on target/fmu)
    code, msg = direct_cosim(refused)
    assert code == 1 and rec[0]["error"] == msg
    # c0 = -1: the real Artery1D (the fixture requires target/fmu) refuses it, and the store says what
    # cosim says
    code, msg = direct_cosim(negative_c0)
    assert code == 1 and "invalid parameter c0: must be > 0, is -1 N/m" in msg
    assert rec[3]["status"] == "failed" and rec[3]["error"] == msg
    n_failed = 3
    assert s.counts["failed"] == n_failed and s.counts["ok"] == 4 - n_failed
    # the message is in the store file, as written
    stored = json.loads((tmp_path / f"{rec[0]['key']}.json").read_text())
    assert stored["status"] == "failed" and "must be at least 4" in stored["error"]
    with pytest.raises(sweep.SweepError, match="must be at least 4"):
        s.measures()
    # a re-run skips failed cases unless asked
    again = sweep.run_sweep(cases, tmp_path, client=client, progress=False)
    assert (again.counts["skipped_failed"], again.counts["skipped_ok"], again.counts["ran"]) == (n_failed, 4 - n_failed, 0)
    retry = sweep.run_sweep(cases, tmp_path, client=client, retry_failed=True, progress=False)
    assert (retry.counts["ran"], retry.counts["failed"], retry.counts["skipped_ok"]) == (n_failed, n_failed, 4 - n_failed)


def test_case_timeout_recorded_as_failed(client, tmp_path):
    slow = {"set": {"artery.n_cells": 200}, "stop": 400.0, "step": 1e-4, "measure": "final", "record": ["artery.p_mid"]}
    quick = small_cases(c0s=(200.0,), measure=("final",))[0]
    t0 = time.time()
    s = sweep.run_sweep([slow, quick], tmp_path, client=client, progress=False, timeout=1.0)
    assert time.time() - t0 < 15
    assert [r["status"] for r in s.records] == ["failed", "ok"]
    assert s.records[0]["error"] == "cosim did not finish within the case timeout of 1 s wall (killed)"


def test_experiment_figures_identical_through_dask_and_serial(client, tmp_path):
    sys.path.insert(0, str(ROOT / "scripts" / "paper"))
    import experiments

    out = {}
    for mode in ("serial", "dask"):
        cfg = experiments.Config(
            True,
            tmp_path / mode,
            client=None if mode == "serial" else client,
            serial=mode == "serial",
            store=tmp_path / f"store-{mode}",
            progress=False,
        )
        cfg.n, cfg.beats = 40, 2
        out[mode] = {
            "fig4": experiments.fig4(cfg),
            "fig6": experiments.fig6(cfg, experiments.STENT_REMEDY),
            "grid": experiments.grid(cfg),
            "fig3": experiments.fig3(cfg),
            "fig5": experiments.fig5(cfg),
            "fig7": experiments.fig7(cfg, experiments.STENT_REMEDY),
        }
    assert json.dumps(out["dask"], sort_keys=True) == json.dumps(out["serial"], sort_keys=True)
    assert len(out["dask"]["fig4"]["lambda2_hat"]) == 5 and len(out["dask"]["grid"]["cases"]) == 6
    for name in ("fig3", "fig4", "fig5", "fig6", "fig7", "grid"):
        assert (tmp_path / "dask" / f"{name}.png").exists()


def test_cli_counts_and_exit_status(tmp_path):
    args = [sys.executable, str(ROOT / "scripts" / "sweep.py"), "--serial", "--store", str(tmp_path), "--vary", "artery.n_cells=2,40"]
    args += ["--stop", "0.4", "--step", "4e-4", "--measure", "final"]
    r = subprocess.run(args, check=False, capture_output=True, text=True)
    assert r.returncode == 1, r.stderr  # one case failed
    assert json.loads(r.stdout.splitlines()[0]) == {"total": 2, "skipped_ok": 0, "skipped_failed": 0, "ran": 2, "ok": 1, "failed": 1}
    assert "FAILED" in r.stderr and "must be at least 4, is 2" in r.stderr
    r = subprocess.run(args, check=False, capture_output=True, text=True)
    assert json.loads(r.stdout.splitlines()[0])["skipped_ok"] == 1 and json.loads(r.stdout.splitlines()[0])["skipped_failed"] == 1


def test_killed_worker_case_retried_elsewhere(client, tmp_path):
    """SIGKILL a worker process while it runs a case: the case runs again in another worker process
    (the nanny restarts the dead one, which gets the FMUs again from the plugin); every case ends
    with the serial run's results."""
    cases = [
        {
            "set": {"artery.c0": c0, "artery.n_cells": 200},
            "stop": 4.0,
            "step": 1e-4,
            "measure": "final",
            "record": ["artery.p_mid", "artery.R_mid"],
        }
        for c0 in (110.0, 220.0, 330.0, 440.0, 550.0, 660.0)
    ]
    killed = {}

    def executing(dask_worker):
        return [str(ts.key) for ts in dask_worker.state.executing]

    def kill_one(_record):
        if killed:
            return
        deadline = time.time() + 10
        while time.time() < deadline:
            pids = client.run(os.getpid)
            for addr, keys in client.run(executing).items():
                if keys:
                    os.kill(pids[addr], signal.SIGKILL)
                    killed.update(pid=pids[addr], key=keys[0].split("-")[1], addr=addr)
                    return
            time.sleep(0.02)

    t0 = time.time()
    dsk = sweep.run_sweep(cases, tmp_path / "dask", client=client, progress=False, on_record=kill_one)
    wall = time.time() - t0
    assert killed, "no worker was running a case to kill"
    assert dsk.counts == {"total": 6, "skipped_ok": 0, "skipped_failed": 0, "ran": 6, "ok": 6, "failed": 0}
    assert len(list((tmp_path / "dask").glob("*.json"))) == 6
    by_key = {r["key"]: r for r in dsk.records}
    assert by_key[killed["key"]]["status"] == "ok"
    assert by_key[killed["key"]]["meta"]["pid"] != killed["pid"], "the killed worker's case was not run again"
    ser = sweep.run_sweep(cases, tmp_path / "serial", serial=True, progress=False)
    assert strip(dsk.records) == strip(ser.records)
    print(
        f"\nkill test: killed worker pid {killed['pid']} during case {killed['key']}; 6/6 cases ok, identical to serial; sweep wall {wall:.1f} s"
    )


def test_existing_cluster_via_scheduler_option(tmp_path):
    """`--scheduler`: a `dask scheduler` and a `dask worker` started in another folder, without
    scripts/ on their path and with their own cache; the CLI ships the code and the FMUs to them."""
    dask = pathlib.Path(sys.executable).parent / "dask"
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    env[sweep.CACHE_ENV] = str(tmp_path / "remote-cache")
    sched_file = tmp_path / "scheduler.json"  # a free port chosen by the scheduler, found here
    procs = []
    with open(tmp_path / "dask.log", "w") as log:
        try:
            procs.append(
                subprocess.Popen(
                    [str(dask), "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard", "--scheduler-file", str(sched_file)],
                    cwd=tmp_path,
                    env=env,
                    stdout=log,
                    stderr=log,
                )
            )
            procs.append(
                subprocess.Popen(
                    [str(dask), "worker", "--scheduler-file", str(sched_file), "--nthreads", "1", "--nworkers", "1", "--no-dashboard"],
                    cwd=tmp_path,
                    env=env,
                    stdout=log,
                    stderr=log,
                )
            )
            from distributed import Client

            deadline = time.time() + 30
            while not sched_file.exists() and time.time() < deadline:
                time.sleep(0.1)
            with Client(scheduler_file=str(sched_file), timeout=30) as c:
                c.wait_for_workers(1, timeout=30)
                address = c.scheduler.address
            args = [sys.executable, str(ROOT / "scripts" / "sweep.py"), "--scheduler", address, "--store", str(tmp_path / "store")]
            args += ["--vary", "artery.n_cells=2,40", "--stop", "0.4", "--step", "4e-4", "--measure", "final"]
            r = subprocess.run(args, check=False, capture_output=True, text=True, cwd=tmp_path, timeout=120)
            assert r.stdout, r.stderr
            assert json.loads(r.stdout.splitlines()[0]) == {
                "total": 2,
                "skipped_ok": 0,
                "skipped_failed": 0,
                "ran": 2,
                "ok": 1,
                "failed": 1,
            }, r.stderr
            assert f"{address}, 1 workers" in r.stderr
            assert "must be at least 4, is 2" in r.stderr
            assert len(list((tmp_path / "remote-cache").glob("*/Artery1D.fmu"))) == 1
            # the same cases serially: the same records
            ser = sweep.run_sweep(
                sweep.cases_from_args(
                    sweep.build_parser().parse_args(
                        ["--vary", "artery.n_cells=2,40", "--stop", "0.4", "--step", "4e-4", "--measure", "final"]
                    )
                ),
                tmp_path / "serial",
                serial=True,
                progress=False,
            )
            remote = [json.loads((tmp_path / "store" / f"{rec['key']}.json").read_text()) for rec in ser.records]
            assert strip(remote) == strip(ser.records)
        finally:
            t_stop = time.time()
            for p in reversed(procs):
                p.terminate()
            for p in procs:
                p.wait(timeout=30)
            print(f"\nscheduler/worker stopped in {time.time() - t_stop:.1f} s")


def test_dashboard_note_without_bokeh(monkeypatch):
    monkeypatch.setattr(sweep, "bokeh_available", lambda: False)
    assert sweep.dashboard_note(None) == "Dask dashboard: unavailable (bokeh is not installed here: pip install bokeh)"


def test_worker_refuses_missing_or_different_files(tmp_path, monkeypatch):
    """A worker whose cache lacks a shipped file, or whose shared path holds another file than the
    client's, says so instead of running something else."""
    monkeypatch.setenv(sweep.CACHE_ENV, str(tmp_path / "empty-cache"))
    case = sweep.normalize(small_cases(c0s=(200.0,), measure=("final",))[0])
    assets = sweep.Assets(["Circulation0D.fmu", "Artery1D.fmu"])
    with pytest.raises(RuntimeError, match="is not in the cache .*empty-cache.*not shipped"):
        sweep.execute_case(case, assets.manifest(shared=False))
    manifest = assets.manifest(shared=True)
    other = tmp_path / "Artery1D.fmu"
    other.write_bytes(b"not the client's FMU")
    digest, base, _ = manifest["Artery1D.fmu"]
    manifest["Artery1D.fmu"] = (digest, base, str(other))
    with pytest.raises(RuntimeError, match=f"differs from the client's file .*{digest} on the client"):
        sweep.execute_case(case, manifest)


def test_case_that_keeps_killing_workers_is_recorded_as_failed(tmp_path):
    """With allowed-failures 0, one worker death is enough: the case is stored as failed with the
    KilledWorker message, and the other cases still finish."""
    import dask

    with dask.config.set({"distributed.scheduler.allowed-failures": 0}):
        cluster, client = sweep.start_local_cluster(2, dashboard=False)
    try:
        client.wait_for_workers(2, timeout=60)
        slow = {"set": {"artery.n_cells": 200}, "stop": 40.0, "step": 1e-4, "measure": "final", "record": ["artery.p_mid"]}
        quick = small_cases(c0s=(200.0, 300.0), measure=("final",))
        slow_key = sweep.case_key(sweep.normalize(slow), sweep.Assets(["Circulation0D.fmu", "Artery1D.fmu"]).hashes)
        killed = {}

        def kill_slow(_record):
            deadline = time.time() + 10
            while not killed and time.time() < deadline:
                pids = client.run(os.getpid)
                for addr, keys in client.run(lambda dask_worker: [str(ts.key) for ts in dask_worker.state.executing]).items():
                    if any(k.startswith(f"case-{slow_key}-") for k in keys):
                        os.kill(pids[addr], signal.SIGKILL)
                        killed["pid"] = pids[addr]
                        return
                time.sleep(0.05)

        s = sweep.run_sweep([slow] + quick, tmp_path, client=client, progress=False, on_record=kill_slow)
        assert killed
        assert [r["status"] for r in s.records] == ["failed", "ok", "ok"]
        assert s.records[0]["error"].startswith("KilledWorker:")
        assert json.loads((tmp_path / f"{s.records[0]['key']}.json").read_text())["status"] == "failed"
    finally:
        client.close()
        cluster.close()


def test_key_changes_with_fmu_bytes_and_measure_code(monkeypatch):
    case = sweep.normalize(small_cases(c0s=(200.0,), measure=("mid_stats",))[0])
    hashes = sweep.Assets(["Circulation0D.fmu", "Artery1D.fmu"]).hashes
    k = sweep.case_key(case, hashes)
    assert sweep.case_key(case, dict(hashes)) == k
    assert sweep.case_key(case, {**hashes, "Artery1D.fmu": "0" * 24}) != k  # a rebuilt FMU
    assert sweep.case_key(case, {**hashes, "cosim": "0" * 24}) != k
    monkeypatch.setitem(sweep.MEASURES, "mid_stats", lambda r: {})  # an edited measure
    assert sweep.case_key(case, hashes) != k


def test_periodic_option_starts_each_case_from_the_periodic_state(tmp_path):
    a = sweep.build_parser().parse_args(["--set", "artery.n_cells=40", "--stop", "1.6", "--periodic", "1e-4", "--measure", "final"])
    cases = sweep.cases_from_args(a)
    assert cases[0]["options"] == ["--periodic", "0.0001"]
    # without it the cases (and their store keys) are as before
    plain = sweep.cases_from_args(sweep.build_parser().parse_args(["--set", "artery.n_cells=40", "--stop", "1.6", "--measure", "final"]))
    assert "options" not in sweep.normalize(plain[0])
    s = sweep.run_sweep(cases, tmp_path, client=None, serial=True, progress=False)
    assert s.records[0]["status"] == "ok", s.records[0].get("error")


def test_experiments_take_the_setting_of_cosim_accuracy(tmp_path):
    """experiments.py --accuracy TOL: every case at the grid, step and periodic search that
    `cosim run --accuracy TOL` picks (`cosim accuracy TOL`), not the paper's resolution."""
    import experiments

    cfg = experiments.Config(False, tmp_path, serial=True, store=tmp_path / "store", accuracy=1e-3)
    assert (cfg.n, cfg.step, cfg.beats) == (50, 8e-4, 2)
    assert cfg.periodic == pytest.approx(1e-3 / 3)
    case = cfg.case()
    assert case["set"]["artery.n_cells"] == 50 and case["step"] == 8e-4
    assert case["options"][-2:] == ["--periodic", repr(cfg.periodic)]
    with pytest.raises(subprocess.CalledProcessError):
        experiments.Config(False, tmp_path, serial=True, accuracy=1e-7)  # below what was measured
