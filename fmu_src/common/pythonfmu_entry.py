"""What the entry script of a pythonfmu FMU (written by build.py) runs, at every fmi2Instantiate.

pythonfmu 0.7.0 looks for the slave class anew at each instantiation (its C++ `findClass`):
it compiles the entry script and runs it with the module's dict as globals and a fresh dict
as locals, scans the classes left in those locals, and then takes the class of that name from
the module.  Doing so it leaks, per instantiation, the compiled code, one list and two strings
for every base class of every class the script defines, and one string it put in `sys.path`;
and it releases a reference to the module's dict it never took.  With a class statement in the
script (a new class at every run, about 2 kB each) 1000 instantiations grew a process by 4.4 MB.

So the script defines no class at all: it calls `adopt`, which binds the one slave class in
the module's dict under its name and under the empty name.  The locals then hold no class, the
scan finds no name, and pythonfmu takes the class bound to "" (what it looks up when it found
none), so nothing per class is leaked.  `adopt` also takes back the reference pythonfmu
releases, and drops the copies of the resources directory it puts at the front of `sys.path`.
tests/test_pythonfmu_leak.py measures the result on the process's resident memory.
"""
from __future__ import annotations

import ctypes
import importlib
import sys


def adopt(namespace: dict, module: str, name: str) -> None:
    """Make `module`.`name` the slave class of the entry script whose globals are `namespace`."""
    # pythonfmu runs Py_DECREF on the borrowed PyModule_GetDict once per run: one reference back
    ctypes.pythonapi.Py_IncRef(ctypes.py_object(namespace))
    path = sys.path[0]  # pythonfmu inserted the resources directory (again) before running us
    if sys.path.count(path) > 1:
        # the copy it just inserted goes, with the reference it never released (its
        # PyUnicode_FromString); the first copy stays where it is
        ctypes.pythonapi.Py_DecRef(ctypes.py_object(sys.path.pop(0)))
    if name not in namespace:
        cls = getattr(importlib.import_module(module), name)
        namespace[name] = cls  # for pythonfmu's builder (it reads the module's members)
        namespace[""] = cls  # for pythonfmu's loader (see above)
