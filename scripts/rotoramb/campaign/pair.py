"""The rotor and controller FMUs coupled by name, with their FMU states: a fixed-step Jacobi
master like `rotoramb.cosim.cosimulate` (same exchange order: read every output, set the inputs of
the same name, step both FMUs from t_k = k h to t_(k+1)), that can stop at a communication point,
serialize both FMU states, and start again from them in a fresh pair.

    pair = Pair(fmus, step=1e-4)
    pair.initialize(start_values)            # instantiate, set start values, initialize at t = 0
    pair.advance(4000)                       # to t = 0.4 s
    state = pair.serialize()                 # PairState: bytes of both FMUs and the step index
    other = Pair(fmus, step=1e-4); other.restore(state)   # continues bit-identically
"""

from __future__ import annotations

import ctypes
import hashlib
import io
import multiprocessing.util
import os
import shutil
import tempfile
import zipfile
from dataclasses import dataclass
from typing import Iterable, Mapping, Sequence

import numpy as np
from fmpy import read_model_description
from fmpy.fmi2 import FMU2Slave

from ..cosim import set_values

LOG_CATEGORIES = ["logStatusDiscard", "logStatusError"]

@dataclass(frozen=True)
class PairState:
    """Both FMU states at communication point `k` (time k h), as fmi2SerializeFMUstate bytes."""

    k: int
    rotor: bytes
    amb: bytes


class Unpacked:
    """The FMUs this process has unpacked, one folder per key, in a temporary folder of the
    process's own (`rotoramb-fmus-<pid>-...` under the system's temporary directory).

    A key's folder is unpacked once and reused by every pair of the process (a campaign worker
    runs many cases of the same FMUs); `discard` removes it when its FMU will not be used again.
    The whole folder goes when the process exits (also a multiprocessing or Dask worker, whose
    exit skips `atexit`); the folders of processes that died without exiting are swept when the
    next process creates its own."""

    PREFIX = "rotoramb-fmus-"

    def __init__(self) -> None:
        self._root: str | None = None
        self._folders: dict[str, str] = {}

    def folder(self, fmu: str | os.PathLike | bytes, key: str) -> str:
        """The unpacked folder of an FMU given as a path or as its bytes."""
        folder = self._folders.get(key)
        if folder is not None and os.path.isdir(folder):
            return folder
        folder = os.path.join(self.root(), hashlib.sha256(key.encode()).hexdigest()[:20])
        shutil.rmtree(folder, ignore_errors=True)
        source = io.BytesIO(fmu) if isinstance(fmu, bytes) else os.fspath(fmu)
        with zipfile.ZipFile(source) as z:
            z.extractall(folder)
        self._folders[key] = folder
        return folder

    def discard(self, key: str) -> None:
        """Removes the key's folder (a shared library still loaded from it stays usable on POSIX;
        on Windows the folder goes at the process's exit)."""
        folder = self._folders.pop(key, None)
        if folder is not None:
            shutil.rmtree(folder, ignore_errors=True)

    def root(self) -> str:
        if self._root is None or not os.path.isdir(self._root):
            _sweep_dead(tempfile.gettempdir(), self.PREFIX)
            self._root = tempfile.mkdtemp(prefix=f"{self.PREFIX}{os.getpid()}-")
            self._folders.clear()
            multiprocessing.util.Finalize(None, shutil.rmtree, args=(self._root,),
                                          kwargs={"ignore_errors": True}, exitpriority=0)
        return self._root


def _sweep_dead(parent: str, prefix: str) -> None:
    """Removes the folders `<prefix><pid>-*` in `parent` whose process no longer runs."""
    try:
        names = os.listdir(parent)
    except OSError:
        return
    for name in names:
        pid = name[len(prefix):].split("-", 1)[0] if name.startswith(prefix) else ""
        if pid.isdigit() and not _alive(int(pid)):
            shutil.rmtree(os.path.join(parent, name), ignore_errors=True)


def _alive(pid: int) -> bool:
    if pid == os.getpid() or os.name == "nt":  # Windows' os.kill would end the process
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:  # it runs, under another user (or this platform cannot say: keep it)
        return True
    return True


UNPACKED = Unpacked()
"""This process's unpacked FMUs."""


def unpack(fmu: str | os.PathLike | bytes, key: str) -> str:
    """The unpacked folder of an FMU given as a path or as its bytes (see `Unpacked`)."""
    return UNPACKED.folder(fmu, key)


def discard(fmus: Sequence) -> None:
    """Removes the unpacked folders of FMUs (paths or (bytes, key)) this process will not use again."""
    for f in fmus:
        UNPACKED.discard(_source(f)[1])


class _Unit:
    """One FMU of the pair: description, variables by name, slave."""

    def __init__(self, folder: str, instance: str):
        self.md = read_model_description(os.path.join(folder, "modelDescription.xml"))
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.outputs = {n: v for n, v in self.vars.items() if v.causality == "output"}
        self.inputs = {n: v for n, v in self.vars.items() if v.causality == "input"}
        self.slave = FMU2Slave(guid=self.md.guid, unzipDirectory=folder,
                               modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=instance)
        self.live = False
        self.log: list[str] = []

    def set_values(self, values: Mapping[str, float | bool | int]) -> None:
        set_values(self.slave, self.vars, values)

    def instantiate(self) -> None:
        """fmi2Instantiate with a logger that keeps the FMU's messages in `log`; the categories
        of discarded and failed calls on (they say why a case failed)."""
        self._callbacks = _callbacks(self.log, self.slave.instanceName)
        self.slave.instantiate(visible=False, callbacks=self._callbacks, loggingOn=False)
        self.live = True
        self.slave.setDebugLogging(True, LOG_CATEGORIES)

    def free(self) -> None:
        if self.live:
            self.live = False
            try:
                self.slave.freeInstance()
            except Exception:
                pass


class Pair:
    """The rotor FMU and the controller FMU, every Real output connected to the input of the same
    name. `fmus` = (rotor, amb), each a path or (bytes, key)."""

    def __init__(self, fmus: Sequence, step: float):
        self.units = [_Unit(unpack(*_source(f)), name) for f, name in zip(fmus, ("rotor", "amb"))]
        self.h = float(step)
        self.k = 0
        self.links = self._links()

    # --- setting up --------------------------------------------------------------------------------
    def _links(self) -> list["_Link"]:
        """The connections per (source, destination), sorted by name like cosimulate's."""
        links = []
        for src in self.units:
            for dst in self.units:
                if src is dst:
                    continue
                names = sorted(n for n, v in src.outputs.items() if v.type == "Real" and n in dst.inputs)
                if names:
                    links.append(_Link(src, dst, names))
        return links

    def owners(self, name: str) -> list[_Unit]:
        found = [u for u in self.units if name in u.vars]
        if not found:
            raise KeyError(f"no FMU has the variable {name!r}")
        return found

    def set(self, values: Mapping[str, float | bool | int]) -> None:
        """Sets each value on every FMU that has the name (start values, before initialisation)."""
        for name, value in values.items():
            for u in self.owners(name):
                u.set_values({name: value})

    def inject(self, values: Mapping[str, float | bool | int]) -> None:
        """Sets each value, while stepping, on every FMU where the name is an input or a tunable
        parameter."""
        for name, value in values.items():
            owners = [u for u in self.owners(name)
                      if u.vars[name].causality == "input" or u.vars[name].variability == "tunable"]
            if not owners:
                raise ValueError(f"{name} is a fixed parameter: it can only be set before initialisation")
            for u in owners:
                u.set_values({name: value})

    def initialize(self, start_values: Mapping[str, float | bool | int]) -> None:
        """Instantiates both FMUs, sets the start values, initializes them at t = 0 (two sweeps of
        the connections in initialization mode, as cosimulate does)."""
        for u in self.units:
            u.instantiate()
            u.slave.setupExperiment(startTime=0.0)
        self.set(start_values)
        for u in self.units:
            u.slave.enterInitializationMode()
        for _ in range(2):
            self.exchange()
        for u in self.units:
            u.slave.exitInitializationMode()
        self.k = 0

    # --- stepping -------------------------------------------------------------------------------------
    def exchange(self) -> None:
        for link in self.links:
            link.copy()

    def advance(self, n_steps: int, recorder: "Recorder | None" = None) -> None:
        """n_steps communication steps; `recorder` samples each communication point before its
        step, and the last point."""
        for _ in range(n_steps):
            t = self.k * self.h
            self.exchange()
            if recorder is not None:
                recorder.sample(t)
            for u in self.units:
                u.slave.doStep(currentCommunicationPoint=t, communicationStepSize=self.h)
            self.k += 1
        if recorder is not None:
            self.exchange()
            recorder.sample(self.k * self.h)

    # --- FMU states -----------------------------------------------------------------------------------
    def serialize(self) -> PairState:
        blobs = []
        for u in self.units:
            s = u.slave.getFMUstate()
            blobs.append(u.slave.serializeFMUstate(s))
            u.slave.freeFMUstate(s)
        return PairState(self.k, *blobs)

    def restore(self, state: PairState) -> None:
        """Instantiates both FMUs and sets the deserialized states (model, communication point
        and state-machine state)."""
        for u, blob in zip(self.units, (state.rotor, state.amb)):
            u.instantiate()
            s = u.slave.deSerializeFMUstate(blob)
            u.slave.setFMUstate(s)
            u.slave.freeFMUstate(s)
        self.k = state.k

    def close(self) -> None:
        for u in self.units:
            u.free()

    def messages(self) -> list[str]:
        """The FMUs' log messages so far."""
        return [m for u in self.units for m in u.log]

    def __enter__(self) -> "Pair":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def recorder(self, names: Iterable[str], capacity: int) -> "Recorder":
        return Recorder(self, list(names), capacity)


class _Link:
    """Outputs of `src` to the inputs of the same names in `dst`, through one preallocated
    buffer (fmi2GetReal then fmi2SetReal of the same doubles)."""

    def __init__(self, src: _Unit, dst: _Unit, names: list[str]):
        n = len(names)
        self.get = _Read(src, names, "Real")
        self.dst = dst
        self.in_vrs = (ctypes.c_uint * n)(*(dst.vars[name].valueReference for name in names))

    def copy(self) -> None:
        buf = self.get.read()
        self.dst.slave.fmi2SetReal(self.dst.slave.component, self.in_vrs, len(self.in_vrs), buf)


class _Read:
    """One fmi2GetReal / GetInteger / GetBoolean of fixed value references into a preallocated
    buffer; `view` is the buffer as a NumPy array."""

    _TYPES = {"Real": ("fmi2GetReal", ctypes.c_double), "Integer": ("fmi2GetInteger", ctypes.c_int),
              "Boolean": ("fmi2GetBoolean", ctypes.c_int)}

    def __init__(self, unit: _Unit, names: list[str], typ: str):
        func, ctype = self._TYPES[typ]
        self.unit = unit
        self.func = getattr(unit.slave, func)
        self.vrs = (ctypes.c_uint * len(names))(*(unit.vars[n].valueReference for n in names))
        self.buf = (ctype * len(names))()
        self.view = np.ctypeslib.as_array(self.buf)

    def read(self):
        self.func(self.unit.slave.component, self.vrs, len(self.vrs), self.buf)
        return self.buf


class Recorder:
    """Values of outputs (Real, Integer, Boolean) at communication points, into preallocated
    arrays; a name is read from the FMU that has it as an output, else from the first that has it."""

    def __init__(self, pair: Pair, names: list[str], capacity: int):
        self.names = names
        self.time = np.empty(capacity)
        self.row = 0
        self.reads = []  # (read, its names, samples x names array)
        for unit in pair.units:
            for typ in ("Real", "Integer", "Boolean"):
                mine = [n for n in names if _owner(pair, n) is unit and unit.vars[n].type == typ]
                if mine:
                    self.reads.append((_Read(unit, mine, typ), mine, np.empty((capacity, len(mine)))))

    def sample(self, t: float) -> None:
        self.time[self.row] = t
        for read, _, data in self.reads:
            read.read()
            data[self.row] = read.view
        self.row += 1

    def values(self) -> dict[str, np.ndarray]:
        out = {}
        for _, mine, data in self.reads:
            for j, n in enumerate(mine):
                out[n] = data[:self.row, j].copy()
        return {n: out[n] for n in self.names}


def _callbacks(log: list[str], name: str):
    """fmi2CallbackFunctions whose logger appends "<instance>: <category>: <message>" to `log`
    (FMPy's native proxy that formats the message holds one logger per process, the last one
    registered: the instance name comes from the FMU's call)."""
    from ctypes import byref

    from fmpy import calloc, free
    from fmpy.fmi2 import (fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE, fmi2CallbackFunctions,
                           fmi2CallbackLoggerTYPE)

    def logger(component, instance_name, status, category, message):
        text = message.decode(errors="replace") if message else ""
        cat = category.decode(errors="replace") if category else ""
        who = instance_name.decode(errors="replace") if instance_name else name
        log.append(f"{who}: {cat}: {text}")

    cb = fmi2CallbackFunctions()
    cb.logger = fmi2CallbackLoggerTYPE(logger)
    cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    try:  # formats the variadic message before the Python logger sees it
        from fmpy.logging import addLoggerProxy

        addLoggerProxy(byref(cb))
    except ImportError:
        pass
    return cb


def _owner(pair: Pair, name: str) -> _Unit:
    out = next((u for u in pair.units if name in u.outputs), None)
    return out or pair.owners(name)[0]


def _source(f) -> tuple:
    """(path or bytes, key) of an FMU given as a path or as (bytes, key); a path's key changes
    with the file."""
    if isinstance(f, tuple):
        return f
    st = os.stat(f)
    return (f, f"{os.path.abspath(f)}:{st.st_mtime_ns}:{st.st_size}")
