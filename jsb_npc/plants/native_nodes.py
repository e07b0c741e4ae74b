"""Native access to JSBSim property nodes, so that compiled code reads and writes them without a Python call each.

The jsbsim package's extension module exports the C++ methods `SGPropertyNode::getDoubleValue() const` and
`SGPropertyNode::setDoubleValue(double)`, and each Python `FGPropertyNode` handle is a Cython object holding one
`SGSharedPtr<SGPropertyNode>` (a raw pointer) after its object header. `node_addresses` returns the two methods'
addresses and the nodes' C++ addresses for the compiled kernel (`sim.steps`), which calls them with the node as
`this` (the Itanium C++ ABI). Nothing is taken on trust: the word of the handle that holds the pointer is found once
per process as the one that points into readable memory at an object whose virtual table is `SGPropertyNode`'s;
every node's address must point at that virtual table, and each node read natively must give the Python read's
value. Anything else (another platform or jsbsim build, another object layout) returns None, and the
caller reads through the Python handles (the same numbers, one Python call per property).

The handles must stay alive while the addresses are used (the plant keeps them); JSBSim's own `run()` is still
called from Python, where the exceptions it may throw become Python errors.
"""

from __future__ import annotations

import ctypes
import math
import sys
from typing import Sequence

import numpy as np
from llvmlite import ir
from numba import types
from numba.extending import intrinsic

from ..jit import DISABLED, jit

__all__ = ["node_addresses", "read_nodes", "node_get", "node_set", "readable_ranges", "readable", "GETTER", "SETTER",
           "FIRST_NODE"]

#: layout of the array node_addresses returns: the getter's address, the setter's, then one address per node
GETTER, SETTER, FIRST_NODE = 0, 1, 2
_SYMBOLS = ("_ZNK14SGPropertyNode14getDoubleValueEv", "_ZN14SGPropertyNode14setDoubleValueEd",
            "_ZTV14SGPropertyNode")
_WORD = ctypes.sizeof(ctypes.c_void_p)
_methods: tuple[int, int, int] | None = None
_looked_up = False


def _library_methods() -> tuple[int, int, int] | None:
    """(getter, setter, SGPropertyNode's vtable address) from jsbsim's extension module, or None."""
    global _methods, _looked_up
    if not _looked_up:
        _looked_up = True
        try:
            import jsbsim._jsbsim as extension

            library = ctypes.CDLL(extension.__file__)  # the module Python loaded: the same handle
            _methods = tuple(ctypes.cast(getattr(library, s), ctypes.c_void_p).value for s in _SYMBOLS)
        except (ImportError, OSError, AttributeError, TypeError):
            _methods = None
    return _methods


def readable_ranges() -> list[tuple[int, int]]:
    """The readable mappings of this process (Linux), [] where /proc/self/maps is not there."""
    ranges = []
    try:
        with open("/proc/self/maps") as maps:
            for line in maps:
                span, perms = line.split()[:2]
                if perms[0] == "r":
                    lo, hi = span.split("-")
                    ranges.append((int(lo, 16), int(hi, 16)))
    except (OSError, ValueError):
        return []
    return ranges


def readable(address: int, ranges: list[tuple[int, int]]) -> bool:
    return address > 0 and address % _WORD == 0 and any(lo <= address and address + _WORD <= hi for lo, hi in ranges)


def _find_offset(handle, vptr: int) -> int | None:
    """The offset in a Python FGPropertyNode handle of its SGPropertyNode*: the one word that points into readable
    memory at an object whose virtual table is SGPropertyNode's."""
    ranges = readable_ranges()
    base, size = id(handle), type(handle).__basicsize__
    for offset in range(2 * _WORD, size - _WORD + 1, _WORD):  # after the reference count and the type
        word = ctypes.c_void_p.from_address(base + offset).value
        if word and readable(word, ranges) and ctypes.c_void_p.from_address(word).value == vptr:
            return offset
    return None


_offset: int | None = None
_handle_type: type | None = None


def _node_address(handle, vptr: int) -> int | None:
    """The SGPropertyNode* inside a handle (the layout found once per process on the first handle), if the handle is
    of that first handle's type and the object there has SGPropertyNode's virtual table."""
    global _offset, _handle_type
    if _handle_type is None:
        _offset, _handle_type = _find_offset(handle, vptr), type(handle)
    if _offset is None or type(handle) is not _handle_type:
        return None  # no verified layout, or not a property handle (None for a missing property, ...)
    word = ctypes.c_void_p.from_address(id(handle) + _offset).value
    return word if word and ctypes.c_void_p.from_address(word).value == vptr else None


def node_addresses(handles: Sequence) -> np.ndarray | None:
    """[getter, setter, node addresses...] (int64) for these JSBSim property handles, or None where native access
    cannot be verified here (the caller then reads and writes through the handles)."""
    methods = _library_methods()
    if DISABLED or methods is None or not sys.platform.startswith("linux") or _WORD != 8:
        return None
    getter, setter, vtable = methods
    vptr = vtable + 2 * _WORD  # Itanium ABI: past offset-to-top and the type info
    addresses = [_node_address(h, vptr) for h in handles]
    if any(a is None for a in addresses):
        return None
    table = np.array([getter, setter, *addresses], dtype=np.int64)
    values = np.empty(len(addresses))
    read_nodes(table, values)
    python = [h.get_double_value() for h in handles]
    if any(not (v == p or (math.isnan(v) and math.isnan(p))) for v, p in zip(values, python)):
        return None
    return table


@intrinsic
def node_get(typingctx, method, node):
    """double SGPropertyNode::getDoubleValue() const, called at address `method` on the node at address `node`."""
    def codegen(context, builder, signature, args):
        pointer = ir.IntType(8).as_pointer()
        function = builder.inttoptr(args[0], ir.FunctionType(ir.DoubleType(), [pointer]).as_pointer())
        return builder.call(function, [builder.inttoptr(args[1], pointer)])
    return types.float64(types.int64, types.int64), codegen


@intrinsic
def node_set(typingctx, method, node, value):
    """bool SGPropertyNode::setDoubleValue(double) at address `method` on the node at address `node`."""
    def codegen(context, builder, signature, args):
        pointer = ir.IntType(8).as_pointer()
        function = builder.inttoptr(args[0], ir.FunctionType(ir.IntType(8), [pointer, ir.DoubleType()]).as_pointer())
        builder.call(function, [builder.inttoptr(args[1], pointer), args[2]])
        return context.get_dummy_value()
    return types.none(types.int64, types.int64, types.float64), codegen


@jit
def read_nodes(nodes, out):
    """out[i] = the value of node i of the table (plants.native_nodes layout: getter, setter, nodes...)."""
    for i in range(out.shape[0]):
        out[i] = node_get(nodes[GETTER], nodes[FIRST_NODE + i])
