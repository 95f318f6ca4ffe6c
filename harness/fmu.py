"""Running FMUs through fmpy: the one place in the harness that talks to FMI.

`Instance` drives one FMU instance by variable names through fmpy's FMU2Slave
(about twice as fast as `simulate_fmu`, and it lets us change inputs and
parameters between steps).  Errors come back as `FmuError` carrying what the
FMU logged, so a refused value reads as the FMU's own sentence.
"""
from __future__ import annotations

import atexit
import shutil
import tempfile
from functools import lru_cache
from pathlib import Path
from typing import Iterable, Optional

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave, defaultCallbacks, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE

ROOT = Path(__file__).resolve().parent.parent
BUILD = ROOT / "build"

STATUS = {0: "ok", 1: "warning", 2: "discard", 3: "error", 4: "fatal", 5: "pending"}


def fmu_path(identifier: str, native: bool = False) -> Path:
    """Where build.py puts an FMU: build/NAME.fmu, or build/native/NAME.fmu."""
    path = (BUILD / "native" if native else BUILD) / f"{identifier}.fmu"
    if not path.exists():
        raise FileNotFoundError(f"{path} does not exist: run `python3 build.py build` first")
    return path


class FmuError(RuntimeError):
    """An FMI call returned fmi2Error or worse; `messages` holds what the FMU logged."""

    def __init__(self, call: str, status: str, messages: list[str]):
        self.call, self.status, self.messages = call, status, messages
        detail = "; ".join(messages) if messages else "(the FMU logged nothing)"
        super().__init__(f"{call} returned fmi2{status.capitalize()}: {detail}")


@lru_cache(maxsize=None)
def _description(path: str):
    return read_model_description(path)


_extracted: dict[str, str] = {}


def _unzipped(path: str) -> str:
    """Extract each FMU once per process (removed at exit)."""
    if path not in _extracted:
        _extracted[path] = extract(path, unzipdir=tempfile.mkdtemp(prefix="adxl_fmu_"))
    return _extracted[path]


@atexit.register
def _cleanup() -> None:
    for d in _extracted.values():
        shutil.rmtree(d, ignore_errors=True)


class SavedState:
    """An FMU state handle and the time it was taken at (None when unknown)."""

    __slots__ = ("handle", "time")

    def __init__(self, handle, time):
        self.handle, self.time = handle, time


class Instance:
    """One FMU instance in step mode, addressed by variable names.

    `start` values are set before initialisation ends (parameters and inputs
    alike); afterwards `set` changes inputs and tunable parameters.
    """

    def __init__(
        self,
        path: Path | str,
        name: str = "instance",
        start: Optional[dict] = None,
        logging: bool = False,
        start_time: float = 0.0,
    ) -> None:
        path = str(Path(path).resolve())
        self.path = path
        self.md = _description(path)
        self.variables = {v.name: v for v in self.md.modelVariables}
        self.messages: list[str] = []
        self.time = start_time
        self._slave = FMU2Slave(
            guid=self.md.guid,
            unzipDirectory=_unzipped(path),
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName=name,
        )
        self._callbacks = fmi2CallbackFunctions()
        self._callbacks.logger = fmi2CallbackLoggerTYPE(self._log)
        self._callbacks.allocateMemory = defaultCallbacks.allocateMemory  # libc calloc/free
        self._callbacks.freeMemory = defaultCallbacks.freeMemory
        self._open = False
        self._call("fmi2Instantiate", self._slave.instantiate, callbacks=self._callbacks, loggingOn=logging)
        self._open = True
        self._call("fmi2SetupExperiment", self._slave.setupExperiment, startTime=start_time)
        self._call("fmi2EnterInitializationMode", self._slave.enterInitializationMode)
        if start:
            self.set(**start)
        self._call("fmi2ExitInitializationMode", self._slave.exitInitializationMode)

    # -- logging and errors ---------------------------------------------------
    def _log(self, env, instance, status, category, message) -> None:
        text = message.decode("utf-8", "replace") if message else ""
        self.messages.append(text)

    def _call(self, what: str, fn, *args, **kwargs):
        before = len(self.messages)
        try:
            return fn(*args, **kwargs)
        except Exception as e:
            status = getattr(e, "status", None)
            raise FmuError(what, STATUS.get(status, "error"), self.messages[before:] or [str(e)]) from None

    # -- values ---------------------------------------------------------------
    def vr(self, name: str) -> int:
        try:
            return self.variables[name].valueReference
        except KeyError:
            raise KeyError(f"{Path(self.path).name} has no variable {name!r}") from None

    def set(self, **values) -> None:
        """Set variables by name; each type through its own FMI call."""
        groups: dict[str, tuple[list, list]] = {}
        for name, value in values.items():
            vr = self.vr(name)
            kind = self.variables[name].type
            groups.setdefault(kind, ([], []))
            groups[kind][0].append(vr)
            groups[kind][1].append(value)
        for kind, (vrs, vals) in groups.items():
            if kind == "Real":
                self._call("fmi2SetReal", self._slave.setReal, vrs, [float(v) for v in vals])
            elif kind == "Integer":
                self._call("fmi2SetInteger", self._slave.setInteger, vrs, [int(v) for v in vals])
            elif kind == "Boolean":
                self._call("fmi2SetBoolean", self._slave.setBoolean, vrs, [bool(v) for v in vals])
            else:
                raise TypeError(f"variables of type {kind} are not supported here")

    def get(self, *names: str) -> list:
        """Values by name, in the order asked."""
        out = [None] * len(names)
        groups: dict[str, list[tuple[int, int]]] = {}
        for i, name in enumerate(names):
            groups.setdefault(self.variables[name].type if name in self.variables else "?", []).append((i, self.vr(name)))
        for kind, items in groups.items():
            vrs = [vr for _, vr in items]
            fn = {"Real": self._slave.getReal, "Integer": self._slave.getInteger, "Boolean": self._slave.getBoolean}[kind]
            for (i, _), value in zip(items, self._call(f"fmi2Get{kind}", fn, vrs)):
                out[i] = value
        return out

    def getter(self, names: Iterable[str]):
        """A fast reader of Real variables (for loops)."""
        vrs = [self.vr(n) for n in names]
        fn = self._slave.getReal
        return lambda: fn(vrs)

    def setter(self, names: Iterable[str]):
        """A fast writer of Real variables (for loops)."""
        vrs = [self.vr(n) for n in names]
        fn = self._slave.setReal
        return lambda values: fn(vrs, values)

    def step(self, h: float) -> None:
        self._call("fmi2DoStep", self._slave.doStep, self.time, h)
        self.time += h

    # -- state ----------------------------------------------------------------
    def get_state(self) -> "SavedState":
        """The FMU state (fmi2GetFMUstate) with the communication point it was taken at."""
        return SavedState(self._call("fmi2GetFMUstate", self._slave.getFMUstate), self.time)

    def set_state(self, state: "SavedState") -> None:
        """Restore a state; the next step starts at the time it was taken (if known)."""
        self._call("fmi2SetFMUstate", self._slave.setFMUstate, state.handle)
        if state.time is not None:
            self.time = state.time

    def free_state(self, state: "SavedState") -> None:
        self._call("fmi2FreeFMUstate", self._slave.freeFMUstate, state.handle)

    def serialize(self, state: "SavedState") -> bytes:
        return bytes(self._call("fmi2SerializeFMUstate", self._slave.serializeFMUstate, state.handle))

    def deserialize(self, data: bytes) -> "SavedState":
        """A state from bytes; it does not carry a time, so the instance's clock stays."""
        return SavedState(self._call("fmi2DeSerializeFMUstate", self._slave.deSerializeFMUstate, bytes(data)), None)

    def c_function(self, name: str):
        """(ctypes function, component) of one FMI call, for a caller that times the FMU's own cost:
        fmpy's wrapper (status check, call logging) adds about a microsecond a call.  The function
        takes the component first, as in C: `fn(component, ...)`; its status is not checked."""
        return self._slave._functions[name], self._slave.component  # fmpy keeps its ctypes functions here

    @property
    def raw(self) -> FMU2Slave:
        """fmpy's FMU2Slave, for calls this class does not wrap."""
        return self._slave

    def close(self) -> None:
        if self._open:
            self._open = False
            try:
                self._slave.terminate()
            except Exception:
                pass  # an instance in the error state cannot terminate; free it all the same
            self._slave.freeInstance()

    def __enter__(self) -> "Instance":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
