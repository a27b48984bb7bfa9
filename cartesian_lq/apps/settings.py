"""Flat options (command-line flags, ROS parameters, sweep tables) to typed settings.

The command line and the interfaces' settings name each setting by one flat value
(``--riccati preview --horizon 50``, ``feedforward = "accelerating"``); the controller
takes typed settings (:class:`~cartesian_lq.controller.Preview`,
:class:`~cartesian_lq.controller.Accelerating`, :class:`~cartesian_lq.limits.Limits`).
This module is the one translation: :func:`scheme_from_options`,
:func:`model_from_options`, :func:`limits_from_options`, and :func:`default_feedforward`
(the name of the model a scheme gets by default).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Literal

from ..controller.models import (
    ACCELERATION_TERMS,
    MODELS,
    Accelerating,
    ReferenceModel,
    checked_model,
    default_model,
)
from ..controller.schemes import (
    COSTATES,
    DEFAULT_SWEEP,
    SCHEMES,
    SWEEPS,
    TERMINALS,
    Exact,
    Preview,
    RiccatiScheme,
    SchemeError,
    Warm,
    _option,
)
from ..errors import ParameterError
from ..limits import Limits

__all__ = [
    "FEEDFORWARDS",
    "RICCATI",
    "default_feedforward",
    "limits_from_options",
    "model_from_options",
    "scheme_from_options",
    "spelling",
]

RICCATI = tuple(SCHEMES)
"""The values of the ``riccati`` option: ``"warm"``, ``"exact"``, ``"preview"``."""
FEEDFORWARDS = tuple(MODELS)
"""The values of the ``feedforward`` option: ``"paper"``, ``"moving"``, ``"accelerating"``."""

_FLAG_DEFAULTS = {"iterations": 2, "costate": "passes", "preview_terminal": "zero"}


def scheme_from_options(
    riccati: str,
    *,
    iterations: int | None = None,
    costate: str | None = None,
    horizon: int | None = None,
    preview_terminal: str | None = None,
    preview_sweep: str | None = None,
) -> RiccatiScheme:
    """The scheme of the flat options ``riccati="warm"|"exact"|"preview"`` + keywords.

    A keyword left at None, or at its flag's default (``iterations=2``,
    ``costate="passes"``, ``preview_terminal="zero"``), asks for nothing: that is what
    callers that forward every option (the CLI) pass. A keyword set to anything else
    that the named scheme does not use raises :class:`SchemeError`. (With ``"exact"``,
    ``costate="stationary"`` is what the scheme does and ``"passes"`` the default: both
    are accepted.)

    Args:
        riccati: ``"warm"``, ``"exact"`` or ``"preview"``.
        iterations: warm passes per sample (warm; exact: its fallback; preview: the
            stationary terminal's passes).
        costate: ``"passes"`` or ``"stationary"`` (warm, and the stationary terminal).
        horizon: preview horizon [samples] (preview only, required there).
        preview_terminal: ``"zero"`` or ``"stationary"`` (preview only; the costate
            sweep always has the stationary terminal, ``"zero"`` there asks nothing).
        preview_sweep: ``"costate"`` or ``"riccati"`` (preview only; None: the
            default, :data:`DEFAULT_SWEEP`).

    Returns:
        :class:`Warm`, :class:`Exact` or :class:`Preview`.

    Raises:
        ParameterError: an unknown name or a value out of range.
        SchemeError: an option the scheme does not use, or preview without a horizon.
    """
    if not isinstance(riccati, str) or riccati not in SCHEMES:
        raise ParameterError(
            f"riccati must be one of {', '.join(map(repr, SCHEMES))}, a Warm, Exact or "
            f"Preview; got {riccati!r}"
        )
    if costate is not None:
        _option("costate", costate, COSTATES, "riccati")
    if preview_terminal is not None:
        _option("preview_terminal", preview_terminal, TERMINALS, "riccati")
    if preview_sweep is not None:
        _option("preview_sweep", preview_sweep, SWEEPS, "riccati")
    asked = {
        name: value
        for name, value in (
            ("iterations", iterations),
            ("costate", costate),
            ("preview_terminal", preview_terminal),
        )
        if value is not None and (isinstance(value, bool) or value != _FLAG_DEFAULTS[name])
    }

    def unused(names: tuple[str, ...], why: str) -> None:
        given = [f"{n}={asked[n]!r}" for n in names if n in asked]
        if given:
            raise SchemeError(f"{', '.join(given)} {'is' if len(given) == 1 else 'are'} {why}")

    if riccati != "preview":
        if horizon is not None:
            raise SchemeError(
                f"horizon is only used with riccati='preview' (got horizon={horizon!r} "
                f"with riccati={riccati!r}); pass riccati=Preview(horizon={horizon!r})"
            )
        unused(("preview_terminal",), f"only used with riccati='preview', not {riccati!r}")
        if preview_sweep is not None:
            raise SchemeError(
                f"preview_sweep={preview_sweep!r} is only used with riccati='preview', "
                f"not {riccati!r}"
            )
    if riccati == "warm":
        return Warm(2 if iterations is None else iterations, _costate(costate))
    if riccati == "exact":
        # costate: "stationary" is what Exact does, "passes" the earlier default: neither asks
        return Exact(2 if iterations is None else iterations)
    if horizon is None or isinstance(horizon, bool):
        raise SchemeError(f"riccati='preview' needs an integer horizon >= 1, got {horizon!r}")
    sweep = preview_sweep or DEFAULT_SWEEP
    if sweep == "riccati" and preview_terminal != "stationary":
        unused(
            ("iterations", "costate"),
            "only used by the preview's stationary terminal (preview_terminal='stationary')",
        )
        return Preview(horizon, "zero", "riccati")
    warm = Warm(2 if iterations is None else iterations, _costate(costate))
    return Preview(horizon, warm, sweep)  # type: ignore[arg-type]


def _costate(costate: str | None) -> Literal["passes", "stationary"]:
    """The flag's costate (Warm checks the value itself)."""
    return costate or "passes"  # type: ignore[return-value]


def spelling(scheme: RiccatiScheme) -> str:
    """The scheme as Python code with only its non-default settings.

    E.g. ``Preview(horizon=50, terminal='zero', sweep='riccati')``: what a message tells
    the user to write.

    Args:
        scheme: a :class:`Warm`, :class:`Exact` or :class:`Preview`.
    """
    if isinstance(scheme, Preview):
        options = [f"horizon={scheme.horizon}"]
        passes = scheme.terminal_passes
        if passes is None:
            options.append("terminal='zero'")
        elif passes != Warm() or scheme.sweep == "riccati":
            options.append(f"terminal={spelling(passes)}")
        if scheme.sweep != DEFAULT_SWEEP:
            options.append(f"sweep={scheme.sweep!r}")
        return f"Preview({', '.join(options)})"
    if isinstance(scheme, Warm):
        options = []
        if scheme.iterations != 2:
            options.append(f"iterations={scheme.iterations}")
        if scheme.costate != "passes":
            options.append(f"costate={scheme.costate!r}")
        return f"Warm({', '.join(options)})"
    if scheme.fallback_iterations != 2:
        return f"Exact(fallback_iterations={scheme.fallback_iterations})"
    return "Exact()"


def default_feedforward(riccati: str | RiccatiScheme = "warm") -> str:
    """The name of the reference model a scheme gets by default (:func:`default_model`).

    ``"accelerating"``, or ``"moving"`` with a preview (``"preview"`` or a
    :class:`Preview`), whose window already carries the reference's acceleration.

    Args:
        riccati: the scheme, or its name.
    """
    preview = riccati == "preview" or isinstance(riccati, Preview)
    return "moving" if preview else default_model(Warm()).name


def model_from_options(
    feedforward: str | None,
    scheme: RiccatiScheme,
    *,
    acceleration: Sequence[str] | None = None,
    acceleration_time: float | None = None,
    acceleration_estimate: str | None = None,
) -> ReferenceModel | None:
    """The reference model of the flat options ``feedforward`` + the accelerating model's.

    None where nothing is asked (``feedforward`` None and no accelerating option): the
    controller then derives its default from its scheme, again after
    :meth:`~cartesian_lq.controller.CartesianLQController.with_options` changes it.

    Args:
        feedforward: ``"paper"``, ``"moving"``, ``"accelerating"``, or None for the
            scheme's default (:func:`default_feedforward`).
        scheme: the controller's Riccati scheme (its default model, and the check
            that the accelerating model is not used with a preview).
        acceleration: the accelerating model's terms (None: both).
        acceleration_time: its τ [s] (None: its default).
        acceleration_estimate: its estimate (None: its default).

    Returns:
        :class:`~cartesian_lq.controller.Paper`, :class:`~cartesian_lq.controller.Moving`
        or :class:`~cartesian_lq.controller.Accelerating`, or None (above).

    Raises:
        ParameterError: an unknown name, a value out of range, or an accelerating
            model's option with another model.
        SchemeError: the accelerating model with a preview.
    """
    asked = (acceleration, acceleration_time, acceleration_estimate)
    if feedforward is None and all(value is None for value in asked):
        return None
    name = default_feedforward(scheme) if feedforward is None else feedforward
    if not isinstance(name, str) or name not in MODELS:
        raise ParameterError(
            f"feedforward must be one of {', '.join(map(repr, MODELS))}, got {name!r}"
        )
    given = {
        option: value
        for option, value in (
            ("acceleration", acceleration),
            ("acceleration_time", acceleration_time),
            ("acceleration_estimate", acceleration_estimate),
        )
        if value is not None
    }
    if name != "accelerating":
        if given:
            option, value = next(iter(given.items()))
            shown = tuple(value) if option == "acceleration" else value  # type: ignore[arg-type]
            raise ParameterError(
                f"{option}={shown!r} needs feedforward='accelerating', got feedforward={name!r}"
            )
        return checked_model(MODELS[name](), scheme)
    if isinstance(acceleration, str):
        raise ParameterError(
            f"acceleration must be a sequence of {ACCELERATION_TERMS}, got {acceleration!r}"
        )
    settings: dict[str, object] = {}
    if acceleration is not None:
        settings["terms"] = tuple(acceleration)
    if acceleration_time is not None:
        settings["time"] = acceleration_time
    if acceleration_estimate is not None:
        settings["estimate"] = acceleration_estimate
    return checked_model(Accelerating(**settings), scheme)  # type: ignore[arg-type]


def limits_from_options(
    limits: Literal["off", "torque", "all"] | str, barrier: float | None = None
) -> Limits:
    """The :class:`~cartesian_lq.limits.Limits` of the flat options ``limits`` + ``limit_barrier``.

    Args:
        limits: ``"off"``, ``"torque"`` or ``"all"``.
        barrier: the range barrier's width d0 [rad or m], 0 off, None its default.

    Raises:
        ParameterError: an unknown mode or a barrier that is not a number >= 0.
    """
    return Limits(limits, barrier)  # type: ignore[arg-type]
