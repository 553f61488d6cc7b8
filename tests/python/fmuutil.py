"""Small helpers over fmpy's low-level FMI 2.0 API for the tests: one FMU instance with its log
messages captured (through fmpy's logger proxy, which formats "%s" + text as an importer does)."""

import ctypes
import os
import pathlib
from functools import cache

from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)
from fmpy.logging import addLoggerProxy

ROOT = pathlib.Path(__file__).resolve().parents[2]
FMU_DIR = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target")) / "fmu"

_libc = ctypes.CDLL(None)
_libc.calloc.restype = ctypes.c_void_p
_libc.calloc.argtypes = [ctypes.c_size_t, ctypes.c_size_t]
_libc.free.argtypes = [ctypes.c_void_p]


# fmpy's logger proxy (fmpy/logging: addLoggerProxy) keeps ONE global pointer to the Python logger
# last registered, and every proxied FMU instance logs through it. So there is one logger for the
# life of the process (a per-Unit closure freed with its Unit made the next FMU message call freed
# memory and segfault), and it routes each message to its Unit by instance name (unique per Unit).
_ROUTES = {}


def _route(env, instance, status, category, message):
    box = _ROUTES.get(instance.decode(errors="replace"))
    if box is not None:
        box.append((status, category.decode(), message.decode()))


_LOGGER = fmi2CallbackLoggerTYPE(_route)
_COUNT = [0]


def fmu_path(model_identifier):
    path = FMU_DIR / f"{model_identifier}.fmu"
    if not path.exists():
        raise FileNotFoundError(f"{path} is missing: run scripts/build-fmus.sh first")
    return str(path)


@cache
def unzipped(path):
    return extract(path)


@cache
def description(path):
    return read_model_description(path)


class Unit:
    """One instance of an FMU, with its variables by name and its log messages in `messages`."""

    def __init__(self, model_identifier, name="instance", guid=None, logging_on=False):
        self.path = fmu_path(model_identifier)
        self.md = description(self.path)
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.messages = []
        _COUNT[0] += 1
        name = f"{name}#{_COUNT[0]}"
        _ROUTES[name] = self.messages
        cb = fmi2CallbackFunctions()
        cb.logger = _LOGGER
        cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(_libc.calloc)
        cb.freeMemory = fmi2CallbackFreeMemoryTYPE(_libc.free)
        addLoggerProxy(ctypes.byref(cb))
        self._callbacks = cb
        self.slave = FMU2Slave(
            guid=guid or self.md.guid,
            unzipDirectory=unzipped(self.path),
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName=name,
        )
        self.slave.instantiate(callbacks=cb, loggingOn=logging_on)

    def log_text(self):
        return "\n".join(m for _, _, m in self.messages)

    def vr(self, name):
        return self.vars[name].valueReference

    def get(self, *names):
        out = []
        for n in names:
            v = self.vars[n]
            if v.type == "Real":
                out.append(self.slave.getReal([v.valueReference])[0])
            elif v.type == "Boolean":
                out.append(bool(self.slave.getBoolean([v.valueReference])[0]))
            else:
                out.append(self.slave.getInteger([v.valueReference])[0])
        return out if len(out) > 1 else out[0]

    def set(self, **values):
        for n, x in values.items():
            v = self.vars[n]
            if v.type == "Real":
                self.slave.setReal([v.valueReference], [float(x)])
            elif v.type == "Boolean":
                self.slave.setBoolean([v.valueReference], [bool(x)])
            else:
                self.slave.setInteger([v.valueReference], [int(x)])

    def start(self, start_time=0.0, stop_time=None, **values):
        self.slave.setupExperiment(startTime=start_time, stopTime=stop_time)
        self.set(**values)
        self.slave.enterInitializationMode()
        self.slave.exitInitializationMode()
        self.time = start_time

    def step(self, h, n=1):
        for _ in range(n):
            self.slave.doStep(self.time, h)
            self.time += h

    def free(self):
        self.slave.freeInstance()


__all__ = ["FMU_DIR", "ROOT", "FMICallException", "Unit", "description", "fmu_path", "unzipped"]
