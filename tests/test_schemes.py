"""The Riccati scheme as one typed option: Warm, Exact, Preview, and the flat options.

Every option a scheme would ignore, and every contradictory combination, raises
SchemeError; the flat options of the command line (``riccati="preview", horizon=10``,
:mod:`cartesian_lq.apps.settings`) give the typed scheme, which builds the same
controller, and a scheme's record reads back into the same scheme.
"""

from __future__ import annotations

import dataclasses
import warnings

import numpy as np
import pytest
from conftest import cached_arm

import cartesian_lq as cl
from cartesian_lq.apps.settings import scheme_from_options
from cartesian_lq.controller import Exact, Preview, SchemeError, Warm
from cartesian_lq.controller.schemes import scheme_record
from cartesian_lq.coordinates import TaskCoordinates

DT = 1e-3
EXTRA = (cl.RelativePosition("hand", "link2_end", "xy", reference=[0.1414, 0.0]),)
Q0 = np.radians([30.0, -60.0, 75.0, -90.0])


def paper_arm() -> cl.Arm:
    return cached_arm("four_link_planar")


def make(**options) -> cl.CartesianLQController:
    return cl.CartesianLQController(
        paper_arm(),
        coordinates="planar",
        dt=DT,
        weights=cl.Weights.paper(),
        extra=EXTRA,
        **options,
    )


# ------------------------------------------------------------------ the typed schemes


def test_schemes_are_frozen_and_validated():
    assert Warm() == Warm(iterations=2, costate="passes")
    assert Preview(50, terminal="stationary") == Preview(50, terminal=Warm())
    assert Preview(50).terminal_passes == Warm() and Preview(50).sweep == "costate"
    assert Preview(50, sweep="riccati").terminal_passes is None
    assert Preview(50, terminal=Warm(1)).terminal_passes == Warm(1)
    with pytest.raises(AttributeError):
        Warm().iterations = 3  # type: ignore[misc]
    for bad in (
        lambda: Warm(iterations=0),
        lambda: Warm(iterations=1.5),  # type: ignore[arg-type]
        lambda: Warm(iterations=True),  # type: ignore[arg-type]
        lambda: Warm(costate="iterate"),  # type: ignore[arg-type]
        lambda: Exact(fallback_iterations=0),
        lambda: Preview(0),
        lambda: Preview(None),  # type: ignore[arg-type]
        lambda: Preview(10, terminal="infinite"),  # type: ignore[arg-type]
    ):
        with pytest.raises(cl.ParameterError):
            bad()


def test_the_new_spelling_builds_without_warnings():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for scheme, name in (
            (Warm(3), "warm"),
            (Exact(), "exact"),
            (Preview(10), "preview"),
            ("warm", "warm"),
            ("exact", "exact"),
        ):
            controller = make(riccati=scheme)
            assert controller.scheme.name == name
    assert make(riccati="warm").scheme == Warm()
    assert make(riccati="exact").scheme == Exact()


@pytest.mark.parametrize(
    "options",
    [
        dict(riccati=Warm(), iterations=3),
        dict(riccati=Warm(), costate="passes"),
        dict(riccati=Exact(), iterations=2),
        dict(riccati=Preview(5), horizon=5),
        dict(riccati=Preview(5), preview_terminal="zero"),
    ],
    ids=repr,
)
def test_the_schemes_settings_are_no_constructor_keywords(options):
    with pytest.raises(TypeError, match="unexpected keyword"):
        make(**options)


@pytest.mark.parametrize(
    ("options", "match"),
    [
        (dict(riccati="warm", horizon=10), "horizon"),
        (dict(riccati="exact", horizon=10), "horizon"),
        (dict(riccati="warm", preview_terminal="stationary"), "preview_terminal"),
        (dict(riccati="exact", preview_terminal="stationary"), "preview_terminal"),
        (dict(riccati="preview"), "horizon"),
    ],
    ids=repr,
)
def test_contradictory_flat_options_raise_a_scheme_error(options, match):
    with pytest.raises(SchemeError, match=match):
        scheme_from_options(**options)


def test_scheme_errors_are_parameter_errors():
    assert issubclass(SchemeError, cl.ParameterError)
    assert issubclass(SchemeError, ValueError)


def test_unknown_scheme_names_and_types_raise():
    with pytest.raises(cl.ParameterError, match="riccati"):
        make(riccati="dare")
    with pytest.raises(cl.ParameterError, match="riccati"):
        make(riccati=3)


# ------------------------------------------------------------------ the flat options


@pytest.mark.parametrize(
    ("old", "new"),
    [
        (dict(riccati="warm", iterations=3), Warm(3)),
        (dict(riccati="warm", costate="stationary"), Warm(costate="stationary")),
        (dict(riccati="exact", iterations=4), Exact(fallback_iterations=4)),
        (dict(riccati="preview", horizon=10), Preview(10)),
        (dict(riccati="preview", horizon=10, iterations=3), Preview(10, Warm(3))),
        (
            dict(riccati="preview", horizon=10, preview_terminal="stationary", iterations=1),
            Preview(10, terminal=Warm(1)),
        ),
    ],
    ids=repr,
)
def test_flat_options_give_the_typed_scheme_and_mean_the_same(old, new):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        controller = make(riccati=scheme_from_options(**old))
    assert controller.scheme == new
    reference = make(riccati=new)
    # the same steps: identical commands
    window = isinstance(new, Preview)
    for k in range(3):
        t = k * DT
        r1 = np.array([1.883, 0.1 * t])
        r2 = np.array([0.0, 0.1])
        if window:
            r1 = np.repeat(r1[None], new.horizon + 1, axis=0)
            r2 = np.repeat(r2[None], new.horizon + 1, axis=0)
        a = controller.step(Q0, np.zeros(4), r1, r2)
        b = reference.step(Q0, np.zeros(4), r1, r2)
        np.testing.assert_array_equal(a, b)


def test_flag_defaults_forwarded_by_the_cli_are_accepted():
    """The CLI forwards every flag (iterations 2, costate 'passes') whatever the scheme."""
    exact = scheme_from_options("exact", iterations=2, costate="passes", horizon=None)
    assert exact == Exact()
    preview = scheme_from_options("preview", iterations=2, costate="passes", horizon=25)
    assert preview == Preview(25)


def test_the_record_reads_the_scheme():
    warm = make(riccati=Warm(3, costate="stationary")).settings_record()
    assert (warm["riccati"], warm["iterations"], warm["costate"], warm["horizon"]) == (
        "warm",
        3,
        "stationary",
        None,
    )
    assert warm["preview_terminal"] is None
    controller = make(riccati=Preview(7, terminal=Warm(1)))
    preview = controller.settings_record()
    assert (preview["riccati"], preview["horizon"], preview["preview_terminal"]) == (
        "preview",
        7,
        "stationary",
    )
    assert preview["iterations"] == 1 and controller.needs_window
    exact = scheme_record(Exact(fallback_iterations=3))
    assert (exact["iterations"], exact["costate"]) == (3, "stationary")
    # what a record holds builds the same scheme again
    for scheme in (Warm(3, costate="stationary"), Preview(7, terminal=Warm(1)), Exact(3)):
        record = scheme_record(scheme)
        again = scheme_from_options(
            record["riccati"],  # type: ignore[arg-type]
            iterations=record["iterations"],  # type: ignore[arg-type]
            costate=record["costate"],  # type: ignore[arg-type]
            horizon=record["horizon"],  # type: ignore[arg-type]
            preview_terminal=record["preview_terminal"],  # type: ignore[arg-type]
        )
        assert again == scheme


def test_scheme_from_options_reads_the_flags():
    assert scheme_from_options("warm") == Warm()
    assert scheme_from_options("preview", horizon=3, preview_terminal="stationary") == Preview(
        3, terminal=Warm()
    )
    with pytest.raises(SchemeError):
        scheme_from_options("warm", horizon=3)


def test_an_unknown_task_kind_is_never_compiled_as_another():
    """TaskCoordinates validates its kind; a subclass that bypasses it must not compile."""

    class Odd(TaskCoordinates):
        def __post_init__(self) -> None:
            pass

    from cartesian_lq.controller import compiled_step

    config = make().config
    odd = dataclasses.replace(config, task=Odd("planar"))
    object.__setattr__(odd.task, "kind", "cylindrical")
    with pytest.raises(cl.ParameterError, match="cylindrical"):
        compiled_step.compile_config(odd)
