"""JSBSim's `run()` called from compiled code, so that a compiled loop flies a JSBSim plant without returning to
Python each step.

The jsbsim package's FGFDMExec methods are Cython functions: each holds a `PyMethodDef` whose C function takes
(self, args, nargs, kwnames) (METH_FASTCALL | METH_KEYWORDS). That C function is what the interpreter calls for
`fdm.run()`: it runs `FGFDMExec::Run()` inside Cython's C++ exception handler, so an exception JSBSim throws comes
back as a Python exception (a NULL result), never through the compiled frames. `method_table` returns the C
functions of run, suspend_integration and resume_integration, the FGFDMExec object's address and `Py_DecRef`'s, for
`fdm_run` and `fdm_refresh`; the compiled loop stops at a NULL result, the Python exception is still set, and the
driver raises it (`raised`); every SIGNAL_EVERY steps the loop lets the interpreter handle the signals received
meanwhile (`signals_handled`), so that Ctrl-C stops a long run as it does the Python loop. A plant's owned controls
are written the same way, FGPropertyNode's `set_attribute` called around each native write (`OwnedWriter`).

Nothing is taken on trust: each method must be the jsbsim class's own (not a subclass's), its `PyMethodDef` must
lie in readable memory, name that method and have those flags; get_sim_time called the same way must return what
the Python call returns, and set_attribute must set and clear the attribute as the Python call does. Anything else
returns None, and the driver calls run() from Python (the same numbers, one Python call per step).
"""

from __future__ import annotations

import ctypes
import sys

import numpy as np
from llvmlite import ir
from numba import types
from numba.extending import intrinsic

from ..jit import DISABLED, jit
from .native_nodes import node_set, readable, readable_ranges

__all__ = ["method_table", "fdm_run", "fdm_refresh", "signals_handled", "raised", "OwnedWriter", "owned_write", "RUN",
           "SUSPEND", "RESUME", "FDM", "DECREF", "SIGNALS", "SIGNAL_EVERY"]

#: layout of the array method_table returns
RUN, SUSPEND, RESUME, FDM, DECREF, SIGNALS = range(6)
#: layout of OwnedWriter.table
SET_ATTRIBUTE, ON, OFF, OWN_DECREF, OWN_SETTER, HANDLES, NODES = 0, 1, 2, 3, 4, 5, 8
#: plant steps between two looks at the interpreter's pending signals (Ctrl-C) in a compiled loop
SIGNAL_EVERY = 1024
_METHODS = ("run", "suspend_integration", "resume_integration")
_FASTCALL_KEYWORDS = 0x80 | 0x02
_WORD = ctypes.sizeof(ctypes.c_void_p)


class _MethodDef(ctypes.Structure):
    _fields_ = [("ml_name", ctypes.c_char_p), ("ml_meth", ctypes.c_void_p), ("ml_flags", ctypes.c_int),
                ("ml_doc", ctypes.c_void_p)]


_CALL = ctypes.PYFUNCTYPE(ctypes.py_object, ctypes.py_object, ctypes.c_void_p, ctypes.c_ssize_t, ctypes.c_void_p)


#: the verified C function of each of jsbsim's methods used here (None: not verified), found once per process
_FOUND: dict[tuple[str, str], int | None] = {}


def _c_function(obj, name: str, cls: str = "FGFDMExec") -> int | None:
    """The C function of the method `name` of jsbsim's own class `cls` (FGFDMExec, FGPropertyNode) on obj, or None
    where it cannot be verified."""
    try:
        import jsbsim._jsbsim as extension
    except ImportError:
        return None
    own = getattr(extension, cls).__dict__.get(name)
    if own is None or getattr(type(obj), name, None) is not own or name in getattr(obj, "__dict__", {}):
        return None  # not jsbsim's method (a subclass's, an instance's own)
    if (cls, name) not in _FOUND:
        _FOUND[cls, name] = _method_definition(own, name, readable_ranges())
    return _FOUND[cls, name]


def _method_definition(own, name: str, ranges: list[tuple[int, int]]) -> int | None:
    """The C function in the PyMethodDef of the Cython function `own`, if it names `name` with those flags."""
    if type(own).__name__ != "cython_function_or_method":
        return None
    definition = ctypes.c_void_p.from_address(id(own) + 2 * _WORD).value  # PyCFunctionObject.m_ml, after the head
    if not (definition and readable(definition, ranges) and readable(definition + ctypes.sizeof(_MethodDef) - _WORD,
                                                                     ranges)):
        return None
    method = _MethodDef.from_address(definition)
    if method.ml_name != name.encode() or method.ml_flags != _FASTCALL_KEYWORDS or not method.ml_meth:
        return None
    return method.ml_meth


def method_table(fdm) -> np.ndarray | None:
    """[run, suspend_integration, resume_integration, fdm, Py_DecRef, PyErr_CheckSignals] (int64 addresses) for
    this FGFDMExec, or None where calling them from compiled code cannot be verified here. The fdm must stay alive
    while they are used."""
    if DISABLED or sys.implementation.name != "cpython" or _WORD != 8 or not sys.platform.startswith("linux"):
        return None
    functions = [_c_function(fdm, name) for name in (*_METHODS, "get_sim_time")]
    if any(f is None for f in functions):
        return None
    try:
        same = _CALL(functions[-1])(fdm, None, 0, None) == fdm.get_sim_time()  # the calling convention, checked
    except Exception:  # noqa: BLE001 - any failure of the check: not verified
        return None
    if not same:
        return None
    api = ctypes.pythonapi
    decref, signals = (ctypes.cast(f, ctypes.c_void_p).value for f in (api.Py_DecRef, api.PyErr_CheckSignals))
    return np.array([*functions[:3], id(fdm), decref, signals], dtype=np.int64)


def raised(error: SystemError) -> BaseException:
    """The exception a natively called method raised: the compiled call returns with it set, and the interpreter
    gives it as the cause of a SystemError."""
    return error.__cause__ if error.__cause__ is not None else error


@intrinsic
def _fastcall(typingctx, function, obj, vector, count):
    """PyObject* function(obj, vector, count, NULL): a METH_FASTCALL | METH_KEYWORDS method with `count` positional
    arguments at address `vector` (0 and 0: none), as an address (0: it raised)."""
    def codegen(context, builder, signature, args):
        pointer = ir.IntType(8).as_pointer()
        kind = ir.FunctionType(pointer, [pointer, pointer, ir.IntType(64), pointer])
        result = builder.call(builder.inttoptr(args[0], kind.as_pointer()),
                              [builder.inttoptr(args[1], pointer), builder.inttoptr(args[2], pointer), args[3],
                               ir.Constant(pointer, None)])
        return builder.ptrtoint(result, ir.IntType(64))
    return types.int64(types.int64, types.int64, types.int64, types.int64), codegen


@intrinsic
def _decref(typingctx, function, obj):
    """Py_DecRef(obj), called at address `function`."""
    def codegen(context, builder, signature, args):
        pointer = ir.IntType(8).as_pointer()
        kind = ir.FunctionType(ir.VoidType(), [pointer])
        builder.call(builder.inttoptr(args[0], kind.as_pointer()), [builder.inttoptr(args[1], pointer)])
        return context.get_dummy_value()
    return types.none(types.int64, types.int64), codegen


class OwnedWriter:
    """Native writes of controls a plant owns (plants.jsbsim_plant.OwnedControls): per channel, the Cython
    `set_attribute(WRITE, True)`, the value through the node's native setter, `set_attribute(WRITE, False)`, as
    the plant's `_own` does. `table` is [set_attribute, its (WRITE, True) and (WRITE, False) argument vectors,
    Py_DecRef, the node setter, 3 handles, 3 nodes]; the argument vectors and the handles are kept alive here."""

    def __init__(self, owned, nodes: np.ndarray, set_attribute: int) -> None:
        self._keep = (owned.attribute, owned.nodes)
        self._on = np.array([id(owned.attribute), id(True)], dtype=np.int64)
        self._off = np.array([id(owned.attribute), id(False)], dtype=np.int64)
        decref = ctypes.cast(ctypes.pythonapi.Py_DecRef, ctypes.c_void_p).value
        self.table = np.array([set_attribute, self._on.ctypes.data, self._off.ctypes.data, decref, nodes[1],
                               *(id(n) for n in owned.nodes), *nodes[2:5]], dtype=np.int64)
        #: trim, scale, low, high per channel, then the last u written
        self.mapping = np.array([*owned.trim, *owned.scale, *owned.low, *owned.high, np.nan, np.nan, np.nan])

    @classmethod
    def verified(cls, owned, node_table) -> "OwnedWriter | None":
        """A writer for these owned controls (their native node table: [getter, setter, 3 nodes]), if set_attribute
        is jsbsim's own on every handle and a native call sets and clears the attribute as the Python call does;
        else None. The attribute is left as it was."""
        if node_table is None or DISABLED or len(owned.nodes) != 3:
            return None
        functions = {_c_function(n, "set_attribute", "FGPropertyNode") for n in owned.nodes}
        if None in functions or len(functions) != 1:
            return None
        writer = cls(owned, node_table, functions.pop())
        first, was = owned.nodes[0], owned.nodes[0].get_attribute(owned.attribute)
        try:
            for state, vector in ((True, ON), (False, OFF), (was, ON if was else OFF)):
                if not _set_attribute(writer.table, 0, vector) or first.get_attribute(owned.attribute) != state:
                    return None
        except SystemError:
            return None
        return writer


@jit
def _call(function, obj, vector, count, decref):
    """The method's C function on obj with `count` arguments at `vector`; its result released (Py_DecRef at
    `decref`); False where it raised (the exception left set)."""
    result = _fastcall(function, obj, vector, count)
    if result == 0:
        return False
    _decref(decref, result)
    return True


@jit
def _set_attribute(table, channel, which):
    """handle[channel].set_attribute(WRITE, True if which == ON else False); False where it raised."""
    return _call(table[SET_ATTRIBUTE], table[HANDLES + channel], table[which], 2, table[OWN_DECREF])


@jit
def owned_write(table, mapping, u):
    """The plant's apply_controls for law controls u (rad): per channel value = trim + scale u clipped to
    [low, high] (as Python's min(max(...))), written with the node's WRITE attribute set for the write only; the
    last u written kept in mapping[12:15]. False where a call raised."""
    for i in range(3):
        value = mapping[i] + mapping[3 + i] * u[i]
        if mapping[6 + i] > value:
            value = mapping[6 + i]
        if mapping[9 + i] < value:
            value = mapping[9 + i]
        if not _set_attribute(table, i, ON):
            return False
        node_set(table[OWN_SETTER], table[NODES + i], value)
        if not _set_attribute(table, i, OFF):
            return False
        mapping[12 + i] = u[i]
    return True


@intrinsic
def _call_int(typingctx, function):
    """int function(void), called at address `function`."""
    def codegen(context, builder, signature, args):
        kind = ir.FunctionType(ir.IntType(32), [])
        return builder.sext(builder.call(builder.inttoptr(args[0], kind.as_pointer()), []), ir.IntType(64))
    return types.int64(types.int64), codegen


@jit
def _method(calls, which):
    """Method `which` of the table, without arguments, on its fdm; False where it raised (the exception left set)."""
    return _call(calls[which], calls[FDM], 0, 0, calls[DECREF])


@jit
def fdm_run(calls):
    """fdm.run(); False where it raised."""
    return _method(calls, RUN)


@jit
def fdm_refresh(calls):
    """plants.jsbsim_plant.refresh_derivatives: suspend_integration, run, resume_integration; False where one
    raised."""
    return _method(calls, SUSPEND) and _method(calls, RUN) and _method(calls, RESUME)


@jit
def signals_handled(calls):
    """PyErr_CheckSignals: the interpreter's handlers of the signals received meanwhile run (Ctrl-C raises
    KeyboardInterrupt); False where one raised (the exception left set)."""
    return _call_int(calls[SIGNALS]) == 0
