"""Parameter sweeps of the coupled system on Dask (issue 6): from two cores to a cluster, nothing lost.

A sweep is a list of cases. A case is a dict:

    {"set": {"artery.c0": 200.0, "artery.n_cells": 800},    # cosim --set values (SI)
     "stop": 8.0, "step": 1e-4,                              # simulated time, communication step (s)
     "measure": "mid_stats",                                 # a name (or list of names) in MEASURES
     "fmus": {"circulation": "Circulation0D.fmu", "artery": "Artery1D.fmu"},   # optional
     "record": [...],                                        # optional, cosim --record
     "options": ["--algorithm", "iterative"]}                # optional, more cosim run arguments

Each case runs the coupled system through the `cosim` binary (a separate process) and returns
{measure name: measures}, a small JSON-able dict. Cases run on a `dask.distributed` cluster: a
LocalCluster with one single-threaded worker process a core by default, or an existing cluster
(`--scheduler tcp://HOST:PORT`). The FMUs and the cosim binary are read once on the client and
shipped to every worker (a worker plugin, so a worker that joins or restarts gets them too), which
writes them to a local cache keyed by their content hash; with `--shared-path` the workers use the
client's paths instead (they see the same filesystem).

Results store: one JSON file a case, `<store>/<key>.json`, written atomically (tmp + rename) on the
client as soon as the case finishes. The key hashes the case (with the defaults filled in) and the
content hashes of the FMUs and of the cosim binary, so a rebuilt FMU never reuses old results. A
re-run skips the cases whose file says "ok"; failed cases (a cosim error: a Discard, a refused
parameter; its message is stored) are skipped too unless `--retry-failed`. A worker that dies
mid-case has its case rescheduled on another worker by Dask (distributed.scheduler.allowed-failures
times, then the case is recorded as failed with the KilledWorker message).

Periodic state: `--periodic TOL` (or "options": ["--periodic", "1e-5"] in a case) starts each run from
the periodic steady state (cosim runs beats until the 0D state and the recorded signals repeat to TOL,
then records --stop from there: docs/cosim.md, "The periodic state"); --stop 1.6 then gives two
periodic beats to measure. Off by default (the stored results and keys are unchanged).

CLI (one case a line of a JSON list, or a Cartesian product of --vary values):
  python scripts/sweep.py --vary artery.c0=100,200,500 --set artery.n_cells=100 --stop 1.6 \
      --step 4e-4 --measure mid_stats --store results/sweeps/mine
  python scripts/sweep.py cases.json --scheduler tcp://10.0.0.5:8786 --store /data/sweep1
"""

from __future__ import annotations

import argparse
import contextlib
import hashlib
import importlib.util
import inspect
import itertools
import json
import os
import pathlib
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
import traceback
import uuid

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE / "paper"))


import common

ROOT = common.ROOT
DEFAULT_FMUS = {"circulation": "Circulation0D.fmu", "artery": "Artery1D.fmu"}
DEFAULT_STORE = ROOT / "results" / "sweeps" / "default"
CACHE_ENV = "ARTERY_SWEEP_CACHE"
R_STAR = 0.008


# ---------------------------------------------------------------------------------------------
# Measures: name -> function(run) where run maps CSV column -> numpy array. Each returns a
# JSON-able dict (floats, lists of floats). They run on the worker, next to the CSV.
# ---------------------------------------------------------------------------------------------


def measure_mid_stats(r: dict) -> dict:
    """Mid-length statistics over the last two beats (paper Figs. 3, 4, 6)."""
    b = common.last_beats(r)
    R = b["artery.R_mid"]
    r_hat = 0.5 * (R.max() + R.min())
    return {
        "beat_to_beat_change": common.beat_change(r),
        "lambda2_hat": float(r_hat / R_STAR),
        "A_hat": float((R.max() - r_hat) / R_STAR),
        "R_max_cm": float(R.max() * 100),
        "R_min_cm": float(R.min() * 100),
        "p_max_mmHg": float(b["artery.p_mid"].max() / common.MMHG),
        "p_min_mmHg": float(b["artery.p_mid"].min() / common.MMHG),
        "u_max_cm_s": float(b["artery.u_mid"].max() * 100),
        "S_max_cm": float(b["artery.S_mid"].max() * 100),
        "S_min_cm": float(b["artery.S_mid"].min() * 100),
    }


def measure_last_beats(r: dict) -> dict:
    """Every recorded column over the last two beats (for plots, the p-u loop, crossing times),
    and the beat-to-beat change of the whole run."""
    b = common.last_beats(r)
    return {"beat_to_beat_change": common.beat_change(r), "series": {k: v.tolist() for k, v in b.items()}}


def measure_last_beat_mid(r: dict) -> dict:
    """Mid-length p, u, R over the last beat (the grid study) and the beat-to-beat change."""
    b = common.last_beats(r, 1)
    keep = ("time", "artery.p_mid", "artery.u_mid", "artery.R_mid")
    return {"beat_to_beat_change": common.beat_change(r), "series": {k: b[k].tolist() for k in keep}}


def measure_final(r: dict) -> dict:
    """The last row of the CSV (cheap; benchmarks and tests)."""
    return {k: float(v[-1]) for k, v in r.items()}


MEASURES = {
    "mid_stats": measure_mid_stats,
    "last_beats": measure_last_beats,
    "last_beat_mid": measure_last_beat_mid,
    "final": measure_final,
}


# ---------------------------------------------------------------------------------------------
# Cases and keys
# ---------------------------------------------------------------------------------------------


def normalize(case: dict) -> dict:
    """The case with every default filled in (so equal runs get equal keys); refuses unknown keys
    and unknown measures at once, on the client."""
    unknown = set(case) - {"set", "stop", "step", "measure", "fmus", "record", "options"}
    if unknown:
        raise ValueError(f"case has unknown keys {sorted(unknown)}: a case has set, stop, step, measure, fmus, record, options")
    options = [str(o) for o in case.get("options", [])]
    if any(
        o in ("--out", "--stop", "--step", "--record", "--set") or o.startswith(("--out=", "--stop=", "--step=", "--record="))
        for o in options
    ):
        raise ValueError(f"case options {options}: --out, --stop, --step, --record and --set are the case's own keys")
    measure = case.get("measure", "mid_stats")
    measures = [measure] if isinstance(measure, str) else list(measure)
    for m in measures:
        if m not in MEASURES:
            raise ValueError(f"unknown measure {m!r}: the registry has {', '.join(MEASURES)}")
    return {
        "set": dict(sorted(case.get("set", {}).items())),
        "stop": float(case.get("stop", 10 * common.T_C)),
        "step": float(case.get("step", 1e-4)),
        "measure": measures,
        "fmus": dict(case.get("fmus", DEFAULT_FMUS)),
        "record": list(case.get("record", common.RECORD)),
        # only when given, so the keys of cases without options are as before
        **({"options": options} if options else {}),
    }


def measure_code_hash(name: str) -> str:
    """Hash of a measure's source and of the helpers measures use (CSV reading, beat cutting), so
    an edited measure does not reuse stored values computed by the old one."""
    parts = [MEASURES[name], common.read_csv, common.last_beats, common.beat_change]
    src = "".join(inspect.getsource(f) for f in parts)
    return hashlib.sha256(src.encode()).hexdigest()[:16]


def case_key(case: dict, hashes: dict) -> str:
    """Content hash of a normalised case, of the bytes it runs (FMUs, cosim) and of its measures' code."""
    used = {name: hashes[name] for name in sorted(set(case["fmus"].values()) | {"cosim"})}
    code = {m: measure_code_hash(m) for m in case["measure"]}
    blob = json.dumps({"case": case, "assets": used, "measure_code": code}, sort_keys=True)
    return hashlib.sha256(blob.encode()).hexdigest()[:24]


def file_hash(path: pathlib.Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()[:24]


class Assets:
    """The files a sweep runs: the cosim binary and the FMUs its cases name, with content hashes.
    Names: "cosim", and each case's FMU value (a file name in fmu_dir, or a path)."""

    def __init__(self, names, fmu_dir=common.FMU_DIR, cosim=common.COSIM):
        self.paths = {"cosim": pathlib.Path(cosim)}
        for n in names:
            p = pathlib.Path(n)
            self.paths[n] = p if p.is_absolute() else pathlib.Path(fmu_dir) / p
        for n, p in self.paths.items():
            if not p.is_file():
                hint = "cargo build --release --bin cosim" if n == "cosim" else "bash scripts/build-fmus.sh"
                raise FileNotFoundError(f"sweep: {n}: no such file {p} (build it: {hint})")
        self.hashes = {n: file_hash(p) for n, p in self.paths.items()}

    def manifest(self, shared: bool) -> dict:
        """What a task needs to find the files on its worker: name -> (hash, basename, path or None)."""
        return {n: (self.hashes[n], p.name, str(p.resolve()) if shared else None) for n, p in self.paths.items()}


# ---------------------------------------------------------------------------------------------
# Worker side
# ---------------------------------------------------------------------------------------------


def cache_dir() -> pathlib.Path:
    return pathlib.Path(os.environ.get(CACHE_ENV) or (pathlib.Path(tempfile.gettempdir()) / "artery-sweep-cache"))


def write_cached(digest: str, basename: str, data: bytes) -> pathlib.Path:
    """Writes data to <cache>/<digest>/<basename> once (tmp + rename, so concurrent workers on one
    machine never see a half-written file)."""
    path = cache_dir() / digest / basename
    if path.is_file() and path.stat().st_size == len(data):
        return path
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{basename}.{os.getpid()}.{uuid.uuid4().hex[:8]}.tmp")
    tmp.write_bytes(data)
    os.chmod(tmp, 0o755)
    os.replace(tmp, path)
    return path


try:
    from distributed.diagnostics.plugin import WorkerPlugin
except ImportError:  # serial runs work without dask
    WorkerPlugin = object


class ShipFiles(WorkerPlugin):
    """Carries the bytes of the FMUs and of cosim (none with --shared-path) and this module's code
    to every worker, also to workers that join or are restarted later (the scheduler keeps
    registered plugins); setup writes the files to the worker's cache. Tasks call run() on the
    worker's copy, so each task sends only its case, not the code."""

    def __init__(self, blobs: dict, tag: str = ""):
        self.blobs = blobs  # digest -> (basename, bytes)
        self.name = "artery-sweep-" + hashlib.sha256((tag + "".join(sorted(blobs))).encode()).hexdigest()[:12]

    def setup(self, worker=None):
        for digest, (basename, data) in self.blobs.items():
            write_cached(digest, basename, data)
        self.blobs = {}  # this worker's copy: the files are on disk now (the scheduler keeps its own)

    def run(self, case, manifest, timeout=None):
        return execute_case(case, manifest, timeout)


_verified: dict = {}


def resolve(manifest: dict) -> dict:
    """name -> local path on this worker, with a clear error when a file is missing or differs."""
    out = {}
    for name, (digest, basename, shared) in manifest.items():
        if shared is None:
            p = cache_dir() / digest / basename
            if not p.is_file():
                raise RuntimeError(
                    f"sweep worker {socket.gethostname()}: {basename} (sha256 {digest}) is not in the cache "
                    f"{cache_dir()}: the files were not shipped to this worker (ShipFiles plugin failed? see the worker log)"
                )
        else:
            p = pathlib.Path(shared)
            if not p.is_file():
                raise RuntimeError(f"sweep worker {socket.gethostname()}: --shared-path: {p} does not exist on this worker")
            st = p.stat()
            tag = (str(p), st.st_size, st.st_mtime_ns)
            if _verified.get(tag) is None:
                _verified[tag] = file_hash(p)
            if _verified[tag] != digest:
                raise RuntimeError(
                    f"sweep worker {socket.gethostname()}: --shared-path: {p} differs from the client's file "
                    f"(sha256 {_verified[tag]} here, {digest} on the client)"
                )
        out[name] = p
    return out


def _die_with_parent():  # the cosim child must not outlive a killed worker
    try:
        import ctypes

        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):  # no glibc prctl here: the worker then outlives a killed parent
        pass


def execute_case(case: dict, manifest: dict, timeout: float | None = None) -> dict:
    """Runs one normalised case with cosim and computes its measures. Never raises for a cosim
    failure, a cosim run longer than timeout seconds (killed) or a failing measure: returns
    {"status": "failed", "error": message} instead."""
    t0 = time.time()
    meta = {"host": socket.gethostname(), "pid": os.getpid()}
    paths = resolve(manifest)
    work = pathlib.Path(tempfile.mkdtemp(prefix="sweep-case-", dir=os.environ.get("TMPDIR")))
    try:
        out = work / "run.csv"
        cmd = [str(paths["cosim"]), "run", "-q"] + [f"{inst}={paths[f]}" for inst, f in case["fmus"].items()]
        for k, v in case["set"].items():
            cmd += ["--set", f"{k}={v!r}" if isinstance(v, float) else f"{k}={v}"]
        cmd += ["--stop", repr(case["stop"]), "--step", repr(case["step"]), "--record", ",".join(case["record"])]
        cmd += case.get("options", [])
        cmd += ["--out", str(out)]
        try:
            proc = subprocess.run(cmd, check=False, capture_output=True, text=True, cwd=work, preexec_fn=_die_with_parent, timeout=timeout)
        except subprocess.TimeoutExpired:
            msg = f"cosim did not finish within the case timeout of {timeout:g} s wall (killed)"
            return {"status": "failed", "error": msg, "returncode": None, "meta": meta}
        meta["cosim_wall_s"] = round(time.time() - t0, 4)
        if proc.returncode != 0:
            msg = proc.stderr.strip() or f"cosim exited with status {proc.returncode} and no message"
            return {"status": "failed", "error": msg, "returncode": proc.returncode, "meta": meta}
        run = common.read_csv(out)
        measures = {}
        for m in case["measure"]:
            try:
                measures[m] = MEASURES[m](run)
            except Exception:  # noqa: BLE001 -- a measure is the user's code: whatever it raises is the case's recorded failure
                return {"status": "failed", "error": f"measure {m} failed:\n{traceback.format_exc()}", "meta": meta}
        meta["wall_s"] = round(time.time() - t0, 4)
        return {"status": "ok", "measures": measures, "meta": meta}
    finally:
        shutil.rmtree(work, ignore_errors=True)


# ---------------------------------------------------------------------------------------------
# Results store
# ---------------------------------------------------------------------------------------------


class Store:
    """One JSON file a case: <dir>/<key>.json = {key, case, status, measures | error, meta}."""

    def __init__(self, path):
        self.dir = pathlib.Path(path)
        self.dir.mkdir(parents=True, exist_ok=True)

    def path(self, key):
        return self.dir / f"{key}.json"

    def get(self, key):
        p = self.path(key)
        if not p.exists():
            return None
        try:
            return json.loads(p.read_text())
        except json.JSONDecodeError as e:  # cannot happen with tmp + rename, unless edited by hand
            raise RuntimeError(f"sweep: results store file {p} is not valid JSON ({e}); remove it to re-run the case")

    def put(self, key, record):
        p = self.path(key)
        tmp = p.with_name(f".{key}.{os.getpid()}.tmp")
        with open(tmp, "w") as f:
            json.dump(record, f)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, p)

    def records(self):
        return [json.loads(p.read_text()) for p in sorted(self.dir.glob("*.json"))]


# ---------------------------------------------------------------------------------------------
# Client side
# ---------------------------------------------------------------------------------------------


class SweepError(RuntimeError):
    pass


class Sweep:
    """Result of run_sweep: records (aligned with the input cases) and counts."""

    def __init__(self, records, counts, store):
        self.records = records
        self.counts = counts
        self.store = store

    def measures(self, strict=True):
        """The measures of every case, in input order; raises (with every failure's message) when a
        case failed and strict is set, else None in its place."""
        bad = [(i, r) for i, r in enumerate(self.records) if r["status"] != "ok"]
        if bad and strict:
            lines = [f"case {i} ({r['key']}): {r['case']['set']}: {r['error']}" for i, r in bad]
            raise SweepError(f"{len(bad)} of {len(self.records)} cases failed (records in {self.store.dir}):\n" + "\n".join(lines))
        return [r.get("measures") for r in self.records]


def bokeh_available():
    return importlib.util.find_spec("bokeh") is not None


def start_local_cluster(n_workers=None, dashboard=True):
    """A LocalCluster with one single-threaded worker process a core. Returns (cluster, client).
    The code reaches its workers by value, as on a remote cluster (no PYTHONPATH needed)."""
    from dask import config
    from distributed import Client, LocalCluster

    n_workers = n_workers or os.cpu_count() or 1
    # cases wait on the scheduler until a worker is free: a killed worker holds only the case it runs
    config.set({"distributed.scheduler.worker-saturation": 1.0})
    dash = ":8787" if (dashboard and bokeh_available()) else None
    cluster = LocalCluster(n_workers=n_workers, threads_per_worker=1, processes=True, dashboard_address=dash, silence_logs=40)
    client = Client(cluster)
    return cluster, client


def dashboard_note(client, dashboard_requested=True):
    if not bokeh_available():
        return "Dask dashboard: unavailable (bokeh is not installed here: pip install bokeh)"
    link = client.dashboard_link if client.scheduler_info().get("services", {}).get("dashboard") else None
    if link:
        return f"Dask dashboard: {link}"
    return "Dask dashboard: off" + (" (started without one)" if not dashboard_requested else " (the scheduler runs none)")


def _register_by_value():
    """Remote workers may not have scripts/ on their path: send this module, common and units by value."""
    try:
        import cloudpickle

        for mod in (sys.modules.get(__name__), common, common.units):
            if mod is not None and mod.__name__ != "__main__":
                cloudpickle.register_pickle_by_value(mod)
    except Exception as e:  # noqa: BLE001 -- optional speed-up; the warning says what the workers need instead
        print(
            f"sweep: warning: could not register modules for pickling by value ({e}); workers need scripts/ on PYTHONPATH", file=sys.stderr
        )


def run_sweep(
    cases,
    store=DEFAULT_STORE,
    client=None,
    serial=False,
    retry_failed=False,
    shared_path=False,
    fmu_dir=common.FMU_DIR,
    cosim=common.COSIM,
    progress=True,
    desc="sweep",
    on_record=None,
    timeout=None,
):
    """Runs the cases not already in the store (serially here, or on client's cluster) and returns a
    Sweep with one record a case. A case's record is written to the store as soon as it finishes.
    timeout: wall seconds a cosim run may take before it is killed and the case recorded as failed."""
    store = store if isinstance(store, Store) else Store(store)
    norm = [normalize(c) for c in cases]
    assets = Assets(sorted({f for c in norm for f in c["fmus"].values()}), fmu_dir, cosim)
    keys = [case_key(c, assets.hashes) for c in norm]
    counts = {"total": len(norm), "skipped_ok": 0, "skipped_failed": 0, "ran": 0, "ok": 0, "failed": 0}
    todo = {}  # key -> case (identical cases run once)
    for k, c in zip(keys, norm):
        rec = store.get(k)
        if rec is not None and (rec["status"] == "ok" or not retry_failed):
            counts["skipped_ok" if rec["status"] == "ok" else "skipped_failed"] += 1
        elif k not in todo:
            todo[k] = c

    bar = None
    if progress and todo:
        from tqdm import tqdm

        cols = shutil.get_terminal_size((100, 20)).columns  # a terminal that reports 0 columns gets 100
        # on a terminal the bar redraws in place; in a log file it writes a line every 30 s at most
        interval = 0.1 if sys.stderr.isatty() else 30.0
        bar = tqdm(total=len(todo), desc=desc, unit="case", file=sys.stderr, ncols=min(cols, 140), mininterval=interval)

    def finish(k, result):
        rec = {"key": k, "case": todo[k], **result}
        store.put(k, rec)
        counts["ran"] += 1
        counts["ok" if rec["status"] == "ok" else "failed"] += 1
        if on_record:
            on_record(rec)
        if bar:
            bar.update(1)

    def postfix(running):
        if bar:
            bar.set_postfix_str(f"running {running}, failed {counts['failed']}, skipped {counts['skipped_ok'] + counts['skipped_failed']}")

    try:
        if todo and (serial or client is None):
            manifest = assets.manifest(shared=True)
            for k, c in todo.items():
                postfix(1)
                finish(k, execute_case(c, manifest, timeout))
            postfix(0)
        elif todo:
            _dask_loop(client, todo, assets, shared_path, finish, postfix, timeout)
    finally:
        if bar:
            bar.close()
    records = [store.get(k) for k in keys]
    missing = [k for k, r in zip(keys, records) if r is None]
    if missing:  # would be a bug: every case is either skipped (in the store) or run and stored
        raise SweepError(f"sweep: {len(missing)} cases have no record in {store.dir}: {missing[:5]}")
    return Sweep(records, counts, store)


def _dask_loop(client, todo, assets, shared_path, finish, postfix, timeout):
    _register_by_value()  # the plugin's class travels by value: workers need no copy of scripts/
    blobs = {} if shared_path else {assets.hashes[n]: (p.name, p.read_bytes()) for n, p in assets.paths.items()}
    code_tag = hashlib.sha256(pathlib.Path(__file__).read_bytes() + pathlib.Path(common.__file__).read_bytes()).hexdigest()
    plugin = ShipFiles(blobs, tag=code_tag)
    client.register_plugin(plugin, name=plugin.name)
    manifest = assets.manifest(shared=shared_path)
    nonce = uuid.uuid4().hex[:8]
    name = plugin.name

    def task(case, manifest, timeout):  # local, free of module globals: pickled by value, < 1 kB
        from distributed import get_worker

        w = get_worker()
        if name not in w.plugins:
            raise RuntimeError(f"worker {w.address} has no plugin {name} (registration failed? see the worker log)")
        return w.plugins[name].run(case, manifest, timeout)

    try:
        _collect(client, todo, manifest, timeout, nonce, task, finish, postfix)
    finally:  # the scheduler need not keep the files' bytes after the sweep; the workers' caches keep the files
        try:
            client.unregister_worker_plugin(name)
        except Exception as e:  # noqa: BLE001 -- clean-up after the sweep: reported, never fatal
            print(f"sweep: warning: could not unregister the worker plugin {name}: {e}", file=sys.stderr)


def _collect(client, todo, manifest, timeout, nonce, task, finish, postfix):
    """Keeps as many cases in the cluster as it has worker threads (at least one, so a cluster that
    is still starting its workers gets work): a worker never holds a queued case besides the one it
    runs, so a worker that dies costs only that case a retry, and "running" is exact."""
    from distributed import wait
    from distributed.scheduler import KilledWorker

    queue = list(todo.items())
    inflight = {}  # future -> key
    last = asked = 0.0
    capacity = 1
    try:
        while queue or inflight:
            if time.time() - asked > 1.0:  # workers come and go: ask the scheduler once a second
                asked = time.time()
                try:
                    capacity = max(1, sum(client.nthreads().values()))
                except Exception:  # noqa: BLE001, S110 -- the scheduler is busy or a worker left: keep the last capacity
                    pass
            while queue and len(inflight) < capacity:
                k, c = queue.pop(0)
                inflight[client.submit(task, c, manifest, timeout, key=f"case-{k}-{nonce}", pure=False)] = k
            try:
                done, _ = wait(list(inflight), timeout=0.5, return_when="FIRST_COMPLETED")
            except TimeoutError:  # nothing finished in 0.5 s: refresh the progress bar
                done = set()
            for f in done:
                k = inflight.pop(f)
                try:
                    result = f.result()
                except KilledWorker as e:  # the case took allowed-failures workers down with it
                    result = {"status": "failed", "error": f"KilledWorker: {e}", "meta": {}}
                except Exception as e:  # not the case's fault (environment, missing files): stop, store nothing
                    raise SweepError(f"sweep: case {k} ({todo[k]['set']}) could not run on the cluster: {type(e).__name__}: {e}") from e
                finish(k, result)
                f.release()
            now = time.time()
            if done or now - last > 0.5:
                last = now
                postfix(len(inflight))
    finally:
        for f in inflight:
            f.cancel()
    postfix(0)


# ---------------------------------------------------------------------------------------------
# CLI
# ---------------------------------------------------------------------------------------------


def parse_value(s):
    for t in (int, float):
        try:
            return t(s)
        except ValueError:
            pass
    return s


def cases_from_args(a):
    cases = []
    if a.cases:
        data = json.loads(pathlib.Path(a.cases).read_text())
        cases = data["cases"] if isinstance(data, dict) else data
    base = {k: parse_value(v) for k, v in (s.split("=", 1) for s in a.set)}
    vary = [(k, [parse_value(x) for x in v.split(",")]) for k, v in (s.split("=", 1) for s in a.vary)]
    if vary or not cases:
        names = [k for k, _ in vary]
        for combo in itertools.product(*[vals for _, vals in vary]):
            cases.append({"set": {**base, **dict(zip(names, combo))}})
    out = []
    for c in cases:
        c = dict(c)
        c.setdefault("set", {})
        c["set"] = {**base, **c["set"]} if a.cases else c["set"]
        for k in ("stop", "step"):
            if getattr(a, k) is not None:
                c.setdefault(k, getattr(a, k))
        if a.measure:
            c.setdefault("measure", a.measure.split(","))
        if a.record:
            c.setdefault("record", a.record.split(","))
        if a.periodic is not None:
            opts = [str(o) for o in c.get("options", [])]
            if not any(o == "--periodic" or o.startswith("--periodic=") for o in opts):
                c["options"] = opts + ["--periodic", repr(a.periodic)]
        out.append(c)
    return out


def build_parser():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("cases", nargs="?", help='JSON file: a list of cases (or {"cases": [...]})')
    ap.add_argument(
        "--vary", action="append", default=[], metavar="NAME.var=v1,v2,...", help="a swept value (repeatable: Cartesian product)"
    )
    ap.add_argument("--set", action="append", default=[], metavar="NAME.var=value", help="a value every case gets")
    ap.add_argument("--stop", type=float, help="simulated time, s (default 8 = 10 beats)")
    ap.add_argument("--step", type=float, help="communication step, s (default 1e-4)")
    ap.add_argument("--record", help="recorded variables, NAME.var,... (default: the paper scripts' common.RECORD)")
    ap.add_argument("--measure", help=f"measure(s), comma-separated: {', '.join(MEASURES)} (default mid_stats)")
    ap.add_argument(
        "--periodic",
        type=float,
        metavar="TOL",
        help="start every run from the periodic state to TOL (cosim run --periodic; the case's options)",
    )
    ap.add_argument("--store", default=str(DEFAULT_STORE), help="results store folder (default %(default)s)")
    ap.add_argument("--scheduler", help="address of an existing Dask scheduler, tcp://HOST:PORT")
    ap.add_argument("--workers", type=int, default=None, help="LocalCluster workers (default: one a core)")
    ap.add_argument("--serial", action="store_true", help="run the cases one after the other here, no Dask")
    ap.add_argument("--retry-failed", action="store_true", help="run again the cases recorded as failed")
    ap.add_argument(
        "--shared-path",
        action="store_true",
        help="workers read the FMUs and cosim from the client's paths (shared filesystem) instead of receiving them",
    )
    ap.add_argument("--fmu-dir", default=str(common.FMU_DIR))
    ap.add_argument("--cosim", default=str(common.COSIM))
    ap.add_argument(
        "--case-timeout",
        type=float,
        default=None,
        metavar="SECONDS",
        help="kill a cosim run after this wall time and record its case as failed (default: no limit)",
    )
    ap.add_argument("--no-dashboard", action="store_true")
    return ap


def main(argv=None):
    a = build_parser().parse_args(argv)
    cases = cases_from_args(a)
    with sweep_client(a.serial, a.scheduler, a.workers, dashboard=not a.no_dashboard) as client:
        s = run_sweep(cases, a.store, client, a.serial, a.retry_failed, a.shared_path, a.fmu_dir, a.cosim, timeout=a.case_timeout)
    print(json.dumps(s.counts))
    for r in s.records:
        if r["status"] != "ok":
            print(f"FAILED {r['key']} {json.dumps(r['case']['set'])}: {r['error']}", file=sys.stderr)
    print(f"results store: {s.store.dir} ({len(s.records)} cases of this sweep)")
    return 1 if any(r["status"] != "ok" for r in s.records) else 0


@contextlib.contextmanager
def sweep_client(serial=False, scheduler=None, workers=None, dashboard=True):
    """None for a serial run; a Client on --scheduler; else a fresh LocalCluster (closed at the end).
    Prints where the work goes and the dashboard address."""
    if serial:
        print("sweep: serial (no Dask)", file=sys.stderr)
        yield None
        return
    from distributed import Client

    if scheduler:
        client = Client(scheduler)
        cluster = None
    else:
        cluster, client = start_local_cluster(workers, dashboard)
    try:
        nw = len(client.scheduler_info()["workers"])
        where = scheduler or "LocalCluster"
        print(f"sweep: {where}, {nw} workers; {dashboard_note(client, dashboard)}", file=sys.stderr)
        yield client
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


if __name__ == "__main__":
    # run through the module named `sweep`, so the task functions pickle by that name (not __main__)
    import sweep as _sweep

    sys.exit(_sweep.main())
