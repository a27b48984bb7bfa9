"""Views of a contiguous float array at an offset: the layout's blocks, made cheaply.

:func:`view` is what the layout's generated code (:mod:`cartesian_lq._compiled.layout`)
cuts every block with. In Python it is numpy's flat slice and reshape. Compiled, it
writes the view's header (data pointer, shape, C strides) directly: numba's own
``array[a:b].reshape(shape)`` clamps the slice's bounds and calls a C helper to check
the reshape (``numba_attempt_nocopy_reshape``), about 240 lines of IR and a call per
block, for views whose offsets and sizes are known to fit. The kernel checks its arrays'
sizes against the layout once, before it cuts them (``servo_step``), so no view
checks its bounds.
"""

from __future__ import annotations

import math

import numpy as np
from numba.core import cgutils, types
from numba.core.imputils import impl_ret_borrowed, lower_builtin
from numba.extending import type_callable
from numba.np.arrayobj import make_array, populate_array

__all__ = ["view"]


def view(array: np.ndarray, start: int, shape: tuple[int, ...]) -> np.ndarray:
    """The C-contiguous view of ``shape`` on the flat entries of ``array`` from ``start``.

    Args:
        array: a C-contiguous array (of any dimension: its entries in memory order).
        start: the first entry of the view (a flat index).
        shape: the view's shape; ``start + prod(shape)`` must not exceed ``array.size``
            (checked in Python, not in compiled code: the caller checks the sizes).
    """
    return array.reshape(-1)[start : start + math.prod(shape)].reshape(shape)


@type_callable(view)
def _type_view(context):
    def typer(array, start, shape):
        if (
            isinstance(array, types.Array)
            and array.layout == "C"
            and isinstance(start, types.Integer)
            and isinstance(shape, types.BaseTuple)
            and all(isinstance(d, types.Integer) for d in shape.types)
        ):
            return array.copy(ndim=len(shape.types), layout="C")
        return None

    return typer


@lower_builtin(view, types.Array, types.Integer, types.BaseTuple)  # type: ignore[attr-defined]
def _lower_view(context, builder, signature, args):
    """The compiled :func:`view`: a new array header on the array's data, no checks."""
    source_type, start_type, shape_type = signature.args
    source = make_array(source_type)(context, builder, args[0])
    out = make_array(signature.return_type)(context, builder)
    offset = context.cast(builder, args[1], start_type, types.intp)
    dims = [
        context.cast(builder, d, t, types.intp)
        for d, t in zip(
            cgutils.unpack_tuple(builder, args[2], len(shape_type.types)),
            shape_type.types,
            strict=True,
        )
    ]
    strides = []
    stride = source.itemsize
    for d in reversed(dims):  # C order: the last dimension is contiguous
        strides.append(stride)
        stride = builder.mul(stride, d)
    populate_array(
        out,
        data=builder.gep(source.data, [offset]),
        shape=dims,
        strides=strides[::-1],
        itemsize=source.itemsize,
        meminfo=source.meminfo,
        parent=source.parent,
    )
    return impl_ret_borrowed(context, builder, signature.return_type, out._getvalue())
