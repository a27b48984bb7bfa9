"""The shared test helpers and the run's policies (tests/conftest.py, pyproject.toml)."""

from __future__ import annotations

import pytest
from conftest import assert_names, cached_arm, require_optional, typed_options, write_urdf_text

from cartesian_lq.controller import Preview, Warm


def test_a_missing_optional_module_skips_outside_ci(monkeypatch):
    monkeypatch.delenv("CI", raising=False)
    with pytest.raises(pytest.skip.Exception, match="not installed"):
        require_optional("cartesian_lq_no_such_module")


@pytest.mark.parametrize("value", ["true", "1", "yes"])
def test_a_missing_optional_module_fails_in_ci(monkeypatch, value):
    monkeypatch.setenv("CI", value)
    with pytest.raises(pytest.fail.Exception, match="the dev extra installs it"):
        require_optional("cartesian_lq_no_such_module")


def test_an_installed_optional_module_is_returned(monkeypatch):
    monkeypatch.setenv("CI", "true")
    assert require_optional("json").dumps([]) == "[]"


def test_the_arm_cache_hands_out_one_arm_per_source():
    assert cached_arm("four_link_planar") is cached_arm("four_link_planar")


def test_typed_options_spell_the_scheme_the_typed_way():
    assert typed_options({"riccati": "warm", "iterations": 3}) == {"riccati": Warm(3)}
    assert typed_options({"riccati": "preview", "horizon": 5, "dt": 1e-3}) == {
        "riccati": Preview(5),
        "dt": 1e-3,
    }
    assert typed_options({"riccati": "dare"}) == {"riccati": "dare"}


def test_error_and_urdf_helpers(tmp_path):
    message = assert_names(ValueError("joint 'a' of arm 'b'"), "'a'", "'b'", one_line=True)
    assert message == "joint 'a' of arm 'b'"
    with pytest.raises(AssertionError, match="not named"):
        assert_names(ValueError("x"), "y")
    assert write_urdf_text(tmp_path, "arm", "<robot/>").name == "arm.urdf"
    assert write_urdf_text(tmp_path, "b.urdf", "<robot/>").read_text() == "<robot/>"
