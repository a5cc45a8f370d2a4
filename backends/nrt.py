"""Array views without reference counts, for the hot loops of compiled kernels.

numba counts references to an array's memory with atomic increments and decrements (``NRT_incref``,
``NRT_decref``: a ``lock`` instruction each) wherever an array value is copied: a per-world view
``robots[b]``, an array passed to an inlined helper, a scratch array rebound in a loop. Its pruning pass
removes the pairs it can prove redundant within simple control flow, not across the loops and branches
of a contact solver: measured with ``perf`` on compiled episodes of experiment 2 (numba2d, 64 worlds),
the two functions took 9 % of all samples, 7 % in the physics step alone, spread over 116 sites.

:func:`borrow` returns a view of an array whose memory-info pointer is null, so that every reference count
numba emits on it (and on the arrays it is copied into) is a call that tests a null pointer and returns:
no atomic operation. The view does not keep the memory alive: it is valid only while the array it was
made from is, which holds for a kernel's arguments and for the scratch arrays it allocates itself, for
the duration of the call. Never return a borrowed view or store it in a container that outlives the call.
The numbers a kernel computes do not change.
"""

from __future__ import annotations

from numba.core import cgutils, config, types
from numba.extending import intrinsic


def borrow_py(arr):
    """``borrow`` as plain Python (``NUMBA_DISABLE_JIT=1``, where an intrinsic cannot run): ``arr``."""
    return arr


@intrinsic
def borrow_jit(typingctx, arr):
    """``borrow(a)``: a view of ``a`` (same type, data, shape and strides) with a null memory-info and
    parent pointer: numba's reference counts on it cost no atomic operation (module docstring)."""
    if not isinstance(arr, types.Array):
        return None

    def codegen(context, builder, signature, args):
        src = context.make_array(arr)(context, builder, value=args[0])
        out = context.make_array(arr)(context, builder)
        for name in ("nitems", "itemsize", "data", "shape", "strides"):
            setattr(out, name, getattr(src, name))
        out.meminfo = cgutils.get_null_value(out.meminfo.type)
        out.parent = cgutils.get_null_value(out.parent.type)
        return out._getvalue()

    return arr(arr), codegen


#: the view maker the kernels call: the intrinsic, or the identity when numba is off
borrow = borrow_py if config.DISABLE_JIT else borrow_jit

__all__ = ["borrow", "borrow_jit", "borrow_py"]
