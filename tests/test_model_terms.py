"""The model-terms study: every variant on a case, shares against the moving model."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from cartesian_lq import Moving
from cartesian_lq.studies.model_terms import VARIANTS, format_table, run_model_terms, track_cases


def test_every_variant_runs_and_the_shares_are_against_the_moving_model():
    (case,) = track_cases(["four_link_planar"], dt=2e-3, duration=0.2)
    case = replace(case, error_from=0.05)
    table = run_model_terms([case], ("moving", "reference+drift", "exact"))
    rows = table[case.name]
    assert tuple(rows) == ("moving", "reference+drift", "exact")
    base = rows["moving"]["max_error_mm"]
    assert rows["moving"]["share"] == 0.0
    for metrics in rows.values():
        assert metrics["all_finite"]
        assert np.isclose(metrics["share"], 1.0 - metrics["max_error_mm"] / base, rtol=1e-12)
    # the accelerations take most of the lag on this circle (measured: 0.98 of it)
    assert rows["reference+drift"]["share"] > 0.5, rows
    text = format_table(table)
    assert text.splitlines()[0] == "| case | moving | reference+drift | exact |"
    assert "track four_link_planar" in text and "%" in text


def test_the_variants_switch_one_term_each():
    assert VARIANTS["moving"] == {"model": Moving()}
    assert VARIANTS["reference"]["model"].terms == ("reference",)  # type: ignore[attr-defined]
    assert VARIANTS["drift"]["model"].terms == ("drift",)  # type: ignore[attr-defined]
    assert VARIANTS["exact"] == {"model": Moving(), "discretization": "zoh"}
