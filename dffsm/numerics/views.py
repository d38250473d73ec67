"""Shaped views of contiguous buffers inside compiled code, at the cost of a slice.

A compiled step reads its arrays with the shapes of the mathematics
(``tick.M[i, j]``) while the loops keep everything in flat buffers, and the
flat kernels it calls take vectors. numba's ``reshape`` and ``ravel`` go
through a helper that checks the sizes and costs ~15 ns a call, a dozen a tick;
:func:`view` builds the same array struct directly (~1 ns, like a slice), and
:func:`flat` is the vector of a contiguous array. Both are for compiled code
only (``numba.extending.intrinsic``); in Python, ``reshape`` is as cheap.
"""

from __future__ import annotations

from typing import Any

from numba.core import cgutils, types
from numba.core.imputils import impl_ret_borrowed
from numba.extending import intrinsic
from numba.np.arrayobj import make_array, populate_array

from .._jit import njit

__all__ = ["flat", "view"]


@intrinsic
def _view(typingctx: Any, arr: Any, shape: Any) -> Any:
    """``arr`` (C-contiguous) seen with another ``shape`` of the same size, unchecked.

    The caller guarantees that ``prod(shape) == arr.size``: the loops' own
    buffers are laid out so; there is no check, which is the point.

    Args:
        typingctx: numba's typing context (the intrinsic's first argument).
        arr: A C-contiguous array.
        shape: A tuple of ints.

    Returns:
        The view (C-contiguous), sharing ``arr``'s memory.
    """
    if not (
        isinstance(arr, types.Array)
        and arr.layout == "C"
        and isinstance(shape, types.UniTuple)
        and isinstance(shape.dtype, types.Integer)
    ):
        return None
    ndim = shape.count
    result = arr.copy(ndim=ndim, layout="C")
    signature = result(arr, shape)

    def codegen(context: Any, builder: Any, sig: Any, args: Any) -> Any:
        array_type = sig.args[0]
        source = make_array(array_type)(context, builder, args[0])
        out = make_array(result)(context, builder)
        dims = [
            context.cast(builder, d, shape.dtype, types.intp)
            for d in cgutils.unpack_tuple(builder, args[1], ndim)
        ]
        strides: list[Any] = []
        step = source.itemsize
        for d in reversed(dims):
            strides.insert(0, step)
            step = builder.mul(step, d)
        populate_array(
            out,
            data=source.data,
            shape=cgutils.pack_array(builder, dims),
            strides=cgutils.pack_array(builder, strides),
            itemsize=source.itemsize,
            meminfo=source.meminfo,
            parent=source.parent,
        )
        return impl_ret_borrowed(context, builder, result, out._getvalue())

    return signature, codegen


#: ``view(arr, shape)``: ``arr`` (C-contiguous) seen with another shape of the same size
#: (compiled code only; see :func:`_view`).
view: Any = _view


@njit(inline="always")
def flat(arr: Any) -> Any:
    """A C-contiguous array as a vector (``arr.ravel()`` without its cost)."""
    return view(arr, (arr.size,))
