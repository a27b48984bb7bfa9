"""The servo kernel's layout (cartesian_lq._compiled.layout): declared once, tiled exactly.

The blocks of every group follow one another without gap or overlap for any sizes; the
glue's views and the kernel's are the same generated functions; the chart policy and
the singularity tolerance the kernel compiles are those of cartesian_lq.charts; the
plant imports only the shared dense module.
"""

from __future__ import annotations

import ast
import itertools
import math
from pathlib import Path

import numpy as np
import pytest

from cartesian_lq import charts
from cartesian_lq._compiled import layout, orientation

GROUPS = [layout.FLOATS, layout.PACKED, layout.ROWS_X, layout.ROWS_V, layout.OUTPUT]
VIEWS = {
    "Floats": layout.float_views,
    "Packed": layout.packed_views,
    "RowsX": layout.rows_x_views,
    "RowsV": layout.rows_v_views,
    "Output": layout.output_views,
}


def configurations():
    """cfg_i of several sizes: pose, position, extras, frames, preview, terminal."""
    for (m, p), nv, frames, samples, pose, terminal in itertools.product(
        [(6, 6), (7, 6), (3, 3), (5, 2)], [4, 7, 30], [0, 2], [1, 26], [False, True], [0, 1]
    ):
        if (pose and p != 6) or (terminal and samples < 2):
            continue
        cfg_i = np.zeros(layout.I_EXTRA + 4 * (m - p), dtype=np.int64)
        cfg_i[layout.I_M], cfg_i[layout.I_P], cfg_i[layout.I_NV] = m, p, nv
        cfg_i[layout.I_KIND] = layout.KIND_POSE if pose else layout.KIND_POSITION
        cfg_i[layout.I_FRAMES], cfg_i[layout.I_SAMPLES] = frames, samples
        cfg_i[layout.I_PREVIEW] = samples > 1
        cfg_i[layout.I_TERMINAL] = terminal
        yield cfg_i


@pytest.mark.parametrize("group", GROUPS, ids=lambda g: type(g.at).__name__)
def test_every_group_tiles_without_gap_or_overlap(group):
    for cfg_i in configurations():
        sizes = layout.sizes_of(cfg_i)
        blocks = layout.blocks(group, sizes)
        at = 0
        for name, (start, shape) in blocks.items():
            assert start == at, f"{name} starts at {start}, the previous block ends at {at}"
            assert all(n >= 0 for n in shape), (name, shape)
            at += math.prod(shape)
        assert at == layout.total(group, sizes)
        if any(group.size):  # the declared linear size is the evaluated one
            assert at == sum(f * s for f, s in zip(group.size, sizes, strict=True))


def test_the_sizes_are_read_from_the_integer_configuration():
    for cfg_i in configurations():
        one, m, p, nv, nx, _, _, p_lin, nx_terminal = layout.sizes_of(cfg_i)
        assert (one, nx) == (1, m + nv)
        assert p_lin == (3 if cfg_i[layout.I_KIND] == layout.KIND_POSE else p)
        assert nx_terminal == (nx if cfg_i[layout.I_TERMINAL] else 0)


@pytest.mark.parametrize("group", GROUPS, ids=lambda g: type(g.at).__name__)
def test_the_generated_views_are_the_declared_blocks(group):
    """The functions the kernel inlines give the views blocks() describes."""
    for cfg_i in configurations():
        sizes = layout.sizes_of(cfg_i)
        blocks = layout.blocks(group, sizes)
        total = layout.total(group, sizes)
        rows = group is layout.ROWS_X or group is layout.ROWS_V
        base = np.arange(float(total * 3)).reshape(total, 3) if rows else np.arange(float(total))
        views = VIEWS[type(group.at).__name__].py_func(base, sizes)
        assert len(views) == len(blocks)
        for view, (name, (start, shape)) in zip(views, blocks.items(), strict=True):
            index = getattr(group.at, name)
            assert getattr(layout, f"{layout._PREFIXES[type(group.at).__name__]}_{name}") == index
            if rows:
                if shape == (1,) and group.forms[index][0] == layout._form(1):
                    np.testing.assert_array_equal(view, base[start])
                else:
                    np.testing.assert_array_equal(view, base[start : start + shape[0]])
            else:
                expected = base[start : start + math.prod(shape)].reshape(shape)
                np.testing.assert_array_equal(view, expected)


def test_dimensions_are_read_as_declared():
    assert layout._form("2*nx + 8")[:5] == (8, 0, 0, 0, 2)
    assert layout._form("m - p")[:3] == (0, 1, -1)
    with pytest.raises(ValueError, match="cannot read"):
        layout._form("2*unknown")


def test_the_kernel_compiles_the_charts_policy_and_tolerance():
    """One policy and one tolerance: the kernel compiles charts.py's own functions."""
    assert orientation._policy_switches.py_func is charts.policy_switches
    assert orientation._measure.py_func is charts.measure_of_entry
    assert orientation._SINGULAR_TOLERANCE == charts.SINGULAR_TOLERANCE
    policy = charts.ChartPolicy()
    rng = np.random.default_rng(0)
    for _ in range(200):
        q, _r = np.linalg.qr(rng.normal(size=(3, 3)))
        H = np.eye(4)
        H[:3, :3] = q * np.sign(np.linalg.det(q))
        for current in (0, 1):
            name = charts.CHARTS[current]
            switches = policy.select(H[:3, :3], name) != name
            kernel = orientation.switch_chart.py_func(
                H, current, 0, np.array([0.0, 0.0, 1.0]), (0.2, 0.5)
            )
            assert kernel == switches


def test_the_plant_imports_only_the_shared_dense_module():
    source = Path(__file__).resolve().parent.parent / "cartesian_lq" / "_rk4.py"
    imported = {
        node.module
        for node in ast.walk(ast.parse(source.read_text()))
        if isinstance(node, ast.ImportFrom) and node.module and node.level
    }
    assert imported == {"_compiled.dense"}, imported


def test_the_layout_lists_its_names():
    """One list: every configuration constant of the layout is in its __all__."""
    constants = {
        name
        for name in vars(layout)
        if name.startswith(("I_", "KIND_", "EXTRA_")) and isinstance(getattr(layout, name), int)
    }
    assert constants <= set(layout.__all__), sorted(constants - set(layout.__all__))
