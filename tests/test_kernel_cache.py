"""The numba cache of every kernel is keyed on all the files whose code it contains.

numba keys a cached function on its own source file only, but a kernel holds the stages
it inlines and the helpers it calls from other modules: without the package's locators
an edit of ``stages.py`` or ``charts.py`` would leave the cached ``servo_step`` in use.
"""

from __future__ import annotations

import shutil
from pathlib import Path

from cartesian_lq import _rk4
from cartesian_lq._compiled import dense, servo


def test_every_kernel_is_cached_by_the_package_locator():
    assert dense.CACHE_KEYED_ON_ALL_SOURCES
    for kernel in (servo.servo_step, dense.gemm, _rk4.rk4_stage, _rk4.etd_stage):
        locator = kernel._cache._impl.locator
        assert getattr(type(locator), "_cartesian_lq", False), (kernel, type(locator))
        _own, stamp = locator.get_source_stamp()
        assert stamp == dense.kernel_source_stamp()


def test_the_stamp_covers_the_inlined_and_called_modules():
    names = {path.name for path in dense.kernel_sources()}
    assert {"servo.py", "stages.py", "riccati.py", "dense.py", "_rk4.py", "charts.py"} <= names


def test_an_edit_of_any_kernel_file_changes_the_stamp(tmp_path: Path):
    copies = []
    for path in dense.kernel_sources():
        copy = tmp_path / path.name
        shutil.copyfile(path, copy)
        copies.append(copy)
    before = dense.kernel_source_stamp(tuple(copies))
    assert before == dense.kernel_source_stamp()
    stages = tmp_path / "stages.py"
    stages.write_text(stages.read_text() + "\n# an edit\n")
    assert dense.kernel_source_stamp(tuple(copies)) != before
