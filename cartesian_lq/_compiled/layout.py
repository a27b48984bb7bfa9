r"""The servo kernel's memory, declared once: every block's name and shape.

The kernel (:func:`cartesian_lq._compiled.servo.servo_step`) takes its configuration,
the reference samples and all its scratch space in one float work array, and writes
every output into one float block. Both are cut into named blocks here, and only here:
each block's shape is written as a function of the sizes (:data:`SIZES`), and one
function, :func:`extent`, turns a block's position in its group and the sizes into its
start and shape. The kernel calls it (compiled and inlined: numba freezes the groups,
module globals, as constants and LLVM folds the sums), the Python glue
(:mod:`cartesian_lq.controller.compiled_step`) calls the same function uncompiled
(:func:`blocks`, :func:`views`), so that the views the glue writes and the ones the
kernel reads cannot differ.

A shape is a tuple of dimensions, each an integer, a sum of sizes with integer factors
(``"2*nx + 8"``), or a group (its total number of rows). A group is a sequence of
blocks laid out one after the other:

* :data:`FLOATS`, the float configuration at the head of the work array (``cfg_f``);
* :data:`PACKED`, the work array: the float configuration, the extra frames, the
  reference samples, then the scratch space;
* :data:`ROWS_X` and :data:`ROWS_V`, the rows of the two scratch matrices ``WX`` (nx
  columns) and ``WV`` (nv columns): matrices with the same number of columns are row
  blocks of one 2-D view (a row slice costs far less than a reshape in numba);
* :data:`OUTPUT`, a step's output block.

The integer configuration ``cfg_i`` is the ``I_*`` offsets below. Changing a block is
changing this file only; ``tests/test_kernels_layout.py`` checks that the blocks of
every group tile it exactly and that the kernel fits the arrays the glue allocates.
"""

from __future__ import annotations

import math
import re
from collections import namedtuple
from typing import NamedTuple

import numpy as np
from numba import njit

from .dense import _WITHOUT_RUNTIME, compiled
from .views import view

__all__ = [  # the one list of the layout's names
    "EXTRA_JOINT",
    "EXTRA_RELATIVE",
    "FLOATS",
    "I_ACCELERATION",
    "I_BARRIER",
    "I_COMPONENTS",
    "I_EXTRA",
    "I_FRAMES",
    "I_FRICTION",
    "I_ITERATIONS",
    "I_KIND",
    "I_M",
    "I_MOVING",
    "I_NV",
    "I_P",
    "I_PREFERRED",
    "I_PREVIEW",
    "I_SAMPLES",
    "I_STATIONARY",
    "I_SWEEP_COSTATE",
    "I_TERMINAL",
    "I_ZOH",
    "KIND_PLANAR",
    "KIND_POSE",
    "KIND_POSITION",
    "OUTPUT",
    "PACKED",
    "ROWS_V",
    "ROWS_X",
    "SIZES",
    "Group",
    "blocks",
    "float_views",
    "output_views",
    "packed_views",
    "rows_v_views",
    "rows_x_views",
    "size_vector",
    "sizes_of",
    "total",
    "views",
]

# ------------------------------------------------------------ integer configuration
I_M, I_P, I_NV, I_KIND, I_ZOH, I_MOVING, I_STATIONARY, I_ITERATIONS, I_PREVIEW = range(9)
I_COMPONENTS = 9  # 3 slots: task components for "position"/"planar"
I_FRAMES = 12  # number of extra frames (relative-position extras)
I_SAMPLES = 13  # reference samples per step (1, or N + 1 for preview)
I_PREFERRED = 14  # the chart policy's preferred chart (0 Z-Y-Z, 1 roll-pitch-yaw)
I_TERMINAL = 15  # preview with the stationary terminal cost (warm passes at the window's end)
I_FRICTION = 16  # joint friction V + C_a: the velocity response of the sample is exact
I_SWEEP_COSTATE = 17  # the costate-only preview (warm passes at the window's end, h swept)
I_ACCELERATION = 18  # accelerating model: 0 off, else 1 + 2 reference + 4 drift + 8 second
# order + 16 the reference's acceleration from the next sample
I_BARRIER = 19  # the range barrier on the extra coordinates' reference (cartesian_lq.redundancy)
I_EXTRA = 20  # 4 ints per extra row: kind (0 relative position, 1 joint), a, b, axis
KIND_POSE, KIND_POSITION, KIND_PLANAR = 0, 1, 2
EXTRA_RELATIVE, EXTRA_JOINT = 0, 1

# ------------------------------------------------------------------------- sizes
SIZES = ("m", "p", "nv", "nx", "frames", "samples", "p_lin", "nx_terminal")
"""The sizes the shapes are written in: dim(x1A), task coordinates, joints, m + nv, extra
frames, reference samples, rows of a reference position (3 for a pose, else p), and nx
with the stationary terminal cost (else 0). :func:`size_vector` reads them from cfg_i."""

_DIMENSION = len(SIZES) + 1  # a constant term, then one factor per size
_TERM = re.compile(r"^(-?)\s*(?:(\d+)\s*\*\s*)?([a-z_][a-z_0-9]*)$")


def _form(dimension: object) -> tuple[int, ...]:
    """A dimension as integer factors of (1, *SIZES): ``"2*nx + 8"`` is (8, 0, 0, 0, 2, ...)."""
    factors = [0] * _DIMENSION
    if isinstance(dimension, Group):
        if not any(dimension.size):
            raise ValueError(f"the group {dimension.names} has no linear size")
        return dimension.size
    if isinstance(dimension, int):
        factors[0] = dimension
        return tuple(factors)
    for term in str(dimension).replace("-", "+-").split("+"):
        term = term.strip()
        if not term:
            continue
        if re.fullmatch(r"-?\d+", term):
            factors[0] += int(term)
            continue
        match = _TERM.match(term)
        if match is None or match.group(3) not in SIZES:
            raise ValueError(f"cannot read the dimension {dimension!r} (term {term!r})")
        sign, factor, name = match.groups()
        factors[1 + SIZES.index(name)] += (-1 if sign else 1) * (int(factor) if factor else 1)
    return tuple(factors)


class Group(NamedTuple):
    """Blocks laid out one after the other (a module global: numba freezes it).

    Attributes:
        names: the block names, in order.
        ndims: the number of dimensions of each block, as declared.
        forms: per block three dimensions (padded with 1), each as factors of
            (1, *SIZES).
        at: the block positions by name (``group.at.X`` is X's position).
        size: the group's number of floats (rows for row blocks) as factors of
            (1, *SIZES) where it is linear in the sizes (at most one dimension of a
            block varies), else zeros.
    """

    names: tuple[str, ...]
    ndims: tuple[int, ...]
    forms: tuple[tuple[tuple[int, ...], ...], ...]
    at: tuple[int, ...]
    size: tuple[int, ...]


def _group(name: str, *specs: tuple[object, ...]) -> Group:
    """A :class:`Group` of blocks (name, *shape), one to three dimensions each."""
    names = tuple(str(spec[0]) for spec in specs)
    if any(not 2 <= len(spec) <= 4 for spec in specs) or len(set(names)) != len(names):
        raise ValueError(f"the group {name} needs unique names and 1 to 3 dimensions")
    one = _form(1)
    forms = tuple(tuple(_form(d) for d in spec[1:]) + (one,) * (4 - len(spec)) for spec in specs)
    size = [0] * _DIMENSION
    for form in forms:
        varying = [d for d in form if any(d[1:])]
        if len(varying) > 1:
            size = [0] * _DIMENSION
            break
        constant = math.prod(d[0] for d in form if not any(d[1:]))
        factors = varying[0] if varying else one
        size = [a + constant * b for a, b in zip(size, factors, strict=True)]
    at = namedtuple(name, names)(*range(len(names)))
    return Group(names, tuple(len(spec) - 1 for spec in specs), forms, at, tuple(size))


# ------------------------------------------------------------------------ groups
FLOATS = _group(
    "Floats",
    ("dt", 1),  # sample time [s]
    ("x1_weight", "m"),  # diagonal of Q11 and Q̃ (eq. 15, 17)
    ("Q22", "p"),  # task velocity weight
    ("W", "nv"),  # joint velocity weight
    ("P", "nv"),  # input weight (diagonal)
    ("gain", "nv"),  # B_a
    ("friction", "nv"),  # V + C_a [N m s/rad]
    ("limit", "nv"),  # command limits
    ("rotor", "nv"),  # J_a
    ("extra_reference", "m - p"),  # references of the extra coordinates
    ("rotation_world_to_base", 3, 3),
    ("base_translation", 3),
    ("chart_row", 3),  # row 2 of the world -> base rotation (e_z if the base is world)
    ("chart_policy", 2),  # switch_below, return_above of charts.ChartPolicy
    ("decay", 1),  # the accelerating model's λ (the acceleration's persistence per sample)
    ("barrier", 3, "nv"),  # the range barrier: lower, upper limits (±inf: none), width d0
)
"""The float configuration ``cfg_f`` (written once by the glue, read every step)."""

ROWS_X = _group(
    "RowsX",
    ("R_b", "nx"),  # R ping-pong buffer
    ("A", "nx"),  # dense costate matrix; with a terminal cost the second sweep buffer
    ("K", "nv"),
    ("L", "nv"),  # spare: L is built in X
    ("X", "nv"),  # C⁻¹ Γ'ᵀ R Φ
    ("h_b", 1),  # h ping-pong buffer
    ("z", 1),  # the error [x1A − r1, v]
    ("Phiz", 1),  # Φ z + c
    ("w", 1),  # h + R c (the passes), h + R Φz (the control)
    ("b", 1),  # right side of the stationary costate
    ("zero", 1),
    ("h_c", 1),  # second h buffer of the sweep after a terminal cost
    ("spare", 1),
    ("g_b", 1),  # the accelerating model: g ping-pong buffer,
    ("ds", 1),  # growth of s per sample along the horizon,
    ("dc", 1),  # and of c
    ("s", "samples"),  # s of every sample
    ("c", "samples"),  # c of every sample
)
"""Rows of the scratch matrix WX, nx columns each."""

ROWS_V = _group(
    "RowsV",
    ("AV", "nx"),  # (RΦ)[:, m:]
    ("S", "nv"),  # S' = P' + Γ'ᵀRΓ'
    ("C", "nv"),  # its Cholesky factor
    ("Y", "nv"),
    ("Ma", "nv"),  # M + J_a
    ("Pp", "nv"),  # P'
    ("Qv", "nv"),  # Qbar's velocity block
    ("Jd", "m"),  # J_A dt
    ("G1", "m"),
    ("T", "m"),
    ("Jlin", 3),  # the frame's Jacobian in the base frame, linear rows
    ("Jang", 3),  # and angular rows
    ("g", 1),
    ("y", 1),
    ("h2", 1),
    ("N", "nv"),  # B⁻¹ = diag(1/b) N under friction
    ("F_cholesky", "nv"),  # the friction model's work blocks (nv, nv) each
    ("F_Y", "nv"),
    ("F_phi2", "nv"),
    ("F_phi1", "nv"),
    ("F_exp", "nv"),
    ("F_T", "nv"),
    ("F_U", "nv"),
)
"""Rows of the scratch matrix WV, nv columns each."""

PACKED = _group(
    "Packed",
    ("cfg_f", FLOATS),  # the float configuration
    ("H_extra", "frames", 4, 4),  # world placements of the extra frames (written per step)
    ("J_extra", "frames", 6, "nv"),  # their LOCAL_WORLD_ALIGNED Jacobians
    ("ref_position", "samples", "p_lin"),  # reference samples: positions,
    ("ref_rotation", "samples", 3, 3),  # rotations (zero without orientation),
    ("ref_velocity", "samples", "p"),  # velocities
    ("WX", ROWS_X, "nx"),
    ("WV", ROWS_V, "nv"),
    ("r2", "samples", "p"),  # reference velocities in chart coordinates
    ("W3", 2, 3, 3),  # the frame's rotation in the base frame, the inverse rate map E
    ("x1", "m"),  # coordinates x1A
    ("position", 3),  # the frame's position in the base frame
    ("angles", 3),
    ("reference_angles", 3),
    ("barrier_square", 2, "m", "m"),  # the range barrier's scratch: J_A J_Aᵀ and its factor,
    ("barrier_extra", 2, "m - p", "m - p"),  # NᵀN and its factor,
    ("barrier_Nt", "m - p", "nv"),  # Nᵀ,
    ("barrier_vectors", 4, "nx"),  # ∇Φ and three vectors
)
"""The work array of :func:`~cartesian_lq._compiled.servo.servo_step`."""

OUTPUT = _group(
    "Output",
    ("u_a", "nv"),  # the saturated command
    ("u", "nv"),  # the correction
    ("error", "m"),  # x1A − r1
    ("saturated", "nv"),  # 1.0 where clipped
    ("J_A", "m", "nv"),
    ("R_sweep", "nx_terminal", "nx"),  # with a terminal cost: the R the control used
    ("R", "nx", "nx"),  # the new R (the warm start of the next step)
    ("h", "nx"),  # the new h
    ("g", "nx"),  # the accelerating model: the costate's slope along the horizon,
    ("r2", "p"),  # the sample's r2 in chart coordinates (the next step's previous r2),
    ("r2_before", "p"),  # the r2 of the sample before it (the next step's second-last),
    ("J_before", "p", "nv"),  # and that sample's task rows of J_A,
    ("valid", 2),  # 1 + chart of this sample (r2, J_A) and of the one before (0: none)
)
"""A step's output block (the caller's: the command, the diagnostics, the next state)."""


# ---------------------------------------------------------------- one evaluation
def _expression(form: tuple[int, ...]) -> str:
    """Python source of a dimension: ``8 + 2 * nx``."""
    terms = [str(form[0])] if form[0] or not any(form[1:]) else []
    terms += [f"{f} * {name}" for f, name in zip(form[1:], SIZES, strict=True) if f]
    return " + ".join(terms) or "0"


def _generate(group: Group, kind: str):
    """The straight-line evaluation of ``group``: its views, or its (start, shape)s.

    ``kind`` "views": a function (array, sizes) -> the views of every block, in order
    (a flat group of a 1-D array; a group of row blocks (one dimension each) of a 2-D
    matrix, a block declared with one row being that row, 1-D). ``kind`` "extents":
    (sizes) -> ((start, d0, d1, d2) of every block, total). numba compiles the views
    into the kernel (inlined: a few integer operations per block), the glue calls the
    same functions uncompiled; generated here, at import, from the declaration alone.
    """
    row_group = any(group.size) and all(n == 1 for n in group.ndims) and group is not FLOATS
    lines = [f"    _, {', '.join(SIZES)} = sizes", "    o0 = 0"]
    if kind == "views" and row_group:
        lines.append("    columns = array.shape[1]")
    out = []
    for index, form in enumerate(group.forms):
        dims = [_expression(d) for d in form]
        lines.append(f"    d{index} = ({dims[0]}, {dims[1]}, {dims[2]})")
        lines.append(f"    o{index + 1} = o{index} + d{index}[0] * d{index}[1] * d{index}[2]")
        if kind == "extents":
            out.append(f"(o{index}, d{index}[0], d{index}[1], d{index}[2])")
        elif row_group:  # a row (1-D) or rows of the matrix
            one_row = form[0] == _form(1) and group.ndims[index] == 1
            shape = "(columns,)" if one_row else f"(d{index}[0], columns)"
            out.append(f"view(array, o{index} * columns, {shape})")
        else:
            shape = ", ".join(f"d{index}[{k}]" for k in range(group.ndims[index]))
            out.append(f"view(array, o{index}, ({shape},))")
    total = f"o{len(group.forms)}"
    if kind == "extents":
        lines.append(f"    return ({', '.join(out)},), {total}")
        header = "def extents(sizes):"
    else:
        lines.append(f"    return ({', '.join(out)},)")
        header = "def views(array, sizes):"
    source = "\n".join([header, *lines]) + "\n"
    namespace: dict[str, object] = {"view": view}
    exec(compile(source, f"<layout of {type(group.at).__name__}: {kind}>", "exec"), namespace)
    function = namespace["views" if kind == "views" else "extents"]
    function.__doc__ = f"{kind} of the group {type(group.at).__name__} (generated)."
    # only ever inlined into the kernel (which is cached); itself without a source file
    return njit(inline="always", cache=False, **_WITHOUT_RUNTIME)(function)


packed_views = _generate(PACKED, "views")
"""The work array's views (:data:`PACKED`), in order: ``packed_views(ws, sizes)``."""
packed_extents = _generate(PACKED, "extents")
float_views = _generate(FLOATS, "views")
"""The float configuration's views (:data:`FLOATS`), in order."""
float_extents = _generate(FLOATS, "extents")
rows_x_views = _generate(ROWS_X, "views")
"""The row blocks of WX (:data:`ROWS_X`), in order: ``rows_x_views(WX, sizes)``."""
rows_x_extents = _generate(ROWS_X, "extents")
rows_v_views = _generate(ROWS_V, "views")
"""The row blocks of WV (:data:`ROWS_V`), in order."""
rows_v_extents = _generate(ROWS_V, "extents")
output_views = _generate(OUTPUT, "views")
"""A step's output block's views (:data:`OUTPUT`), in order."""
output_extents = _generate(OUTPUT, "extents")
_PREFIXES = {"Floats": "F", "Packed": "P", "RowsX": "X", "RowsV": "V", "Output": "O"}
for _group_ in (FLOATS, PACKED, ROWS_X, ROWS_V, OUTPUT):
    for _index, _name in enumerate(_group_.names):
        # the kernel's constant block positions: layout.P_WX is PACKED.at.WX (numba reads
        # a module attribute as a constant, the attribute of a namedtuple it does not)
        globals()[f"{_PREFIXES[type(_group_.at).__name__]}_{_name}"] = _index

EXTENTS = {
    "Floats": float_extents,
    "Packed": packed_extents,
    "RowsX": rows_x_extents,
    "RowsV": rows_v_extents,
    "Output": output_extents,
}


@compiled(inline="always")
def size_vector(cfg_i):
    """(1, *SIZES) from the integer configuration (its entries must be checked first)."""
    m, p, nv = cfg_i[I_M], cfg_i[I_P], cfg_i[I_NV]
    nx = m + nv
    p_lin = 3 if cfg_i[I_KIND] == KIND_POSE else p
    nx_terminal = nx if cfg_i[I_TERMINAL] != 0 and cfg_i[I_PREVIEW] != 0 else 0
    return (1, m, p, nv, nx, cfg_i[I_FRAMES], cfg_i[I_SAMPLES], p_lin, nx_terminal)


# ---------------------------------------------------------- the Python side of it
def sizes_of(cfg_i: np.ndarray) -> tuple[int, ...]:
    """:func:`size_vector` in Python, as plain ints."""
    return tuple(int(n) for n in size_vector.py_func(cfg_i))


def blocks(group: Group, sizes: tuple[int, ...]) -> dict[str, tuple[int, tuple[int, ...]]]:
    """Every block of ``group`` as (start, shape), the shape as declared.

    Args:
        group: one of the groups above.
        sizes: (1, *SIZES), from :func:`sizes_of`.
    """
    extents, _ = EXTENTS[type(group.at).__name__].py_func(sizes)
    return {
        name: (int(start), tuple(int(n) for n in shape[: group.ndims[index]]))
        for index, (name, (start, *shape)) in enumerate(zip(group.names, extents, strict=True))
    }


def total(group: Group, sizes: tuple[int, ...]) -> int:
    """Floats (or rows) of the whole group for the sizes."""
    return int(EXTENTS[type(group.at).__name__].py_func(sizes)[1])


def views(array: np.ndarray, group: Group, sizes: tuple[int, ...]) -> dict[str, np.ndarray]:
    """Views of ``array`` (1-D, at least :func:`total` long) on every block, by name."""
    return {
        name: array[start : start + math.prod(shape)].reshape(shape)
        for name, (start, shape) in blocks(group, sizes).items()
    }
