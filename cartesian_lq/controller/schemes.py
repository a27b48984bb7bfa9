"""The Riccati scheme of the controller as one typed option: Warm, Exact or Preview.

Each scheme carries exactly the settings it uses, so that an option the scheme would
ignore, or one that contradicts another, cannot be written:

* :class:`Warm` (the paper): ``iterations`` passes of (13)-(14) per sample from the
  previous sample's R, h (started from the exact solution); ``costate`` says how h is
  obtained, by the same passes or by one linear solve of (14)'s stationary equation.
* :class:`Exact`: scipy's DARE every sample (the reference), h from (14)'s stationary
  equation; where the exact solve fails (an exactly singular J_A) the step falls back to
  ``fallback_iterations`` warm passes from the previous sample.
* :class:`Preview`: a preview of the next ``horizon`` samples. ``sweep="costate"``
  keeps the infinite-horizon R by warm passes and sweeps only the costate h back over
  the window with the closed loop of that R (O(N nx²)); ``sweep="riccati"`` is the
  paper's finite-horizon sweep of R and h (O(N nx³)), from R(N) = 0
  (``terminal="zero"``, the paper) or from the stationary solution at the window's
  last sample kept up by warm passes (``terminal="stationary"``, or a :class:`Warm`
  to choose its passes; the costate sweep always has that terminal).

:func:`scheme_from_options` reads the spelling of earlier releases (``riccati="preview",
horizon=50, preview_terminal="stationary"``, the CLI's flags) into a scheme.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal, Union

import numpy as np

from ..errors import ParameterError

COSTATES = ("passes", "stationary")
"""How :class:`Warm` obtains h: by the passes of (14), or by its stationary equation."""
TERMINALS = ("zero", "stationary")
"""The boundary of the preview sweep: R(N) = 0, h(N) = 0, or the stationary solution."""
SWEEPS = ("costate", "riccati")
"""What the preview sweeps over its window: the costate h alone, or R and h (the paper)."""
DEFAULT_SWEEP: Literal["costate", "riccati"] = "costate"
"""The preview's sweep when none is given."""


class SchemeError(ParameterError):
    """A Riccati scheme option that the scheme does not use or that contradicts another.

    E.g. a horizon without preview, a costate with the exact scheme, or a scheme object
    together with the deprecated keywords. A :class:`~cartesian_lq.ParameterError` (and
    so a ``ValueError``).
    """


def _count(name: str, value: object, scheme: str) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
        raise ParameterError(f"{scheme}: {name} must be an integer >= 1, got {value!r}")
    return int(value)


def _option(name: str, value: object, options: tuple[str, ...], scheme: str) -> str:
    if not isinstance(value, str) or value not in options:
        allowed = ", ".join(map(repr, options))
        raise ParameterError(f"{scheme}: {name} must be one of {allowed}, got {value!r}")
    return value


@dataclass(frozen=True)
class Warm:
    """The paper's scheme: passes of (13)-(14) per sample from the previous sample's R, h.

    The first step (or the first after :meth:`~CartesianLQController.reset`) starts from
    the exact stationary solution: from zero, a 1 ms sample takes thousands of passes.

    Attributes:
        iterations: passes per sample (the paper: 1-3), >= 1.
        costate: ``"passes"`` (h iterated like R, as the paper does) or
            ``"stationary"`` (one linear solve of (14)'s stationary equation per sample).
            The stationary h of the moving reference model asks for J q̇ = r2 exactly,
            which near a singular J_A demands very large speeds: passes are the default.
    """

    iterations: int = 2
    costate: Literal["passes", "stationary"] = "passes"

    name = "warm"

    def __post_init__(self) -> None:
        object.__setattr__(self, "iterations", _count("iterations", self.iterations, "Warm"))
        _option("costate", self.costate, COSTATES, "Warm")


@dataclass(frozen=True)
class Exact:
    """The stationary solution every sample (scipy's DARE: the reference, and the slowest).

    h is the stationary costate of (14). At an exactly singular J_A the DARE has no
    stabilising solution; the step then takes warm passes from the previous sample.

    Attributes:
        fallback_iterations: warm passes of a step whose exact solve fails, >= 1.
    """

    fallback_iterations: int = 2

    name = "exact"

    def __post_init__(self) -> None:
        value = _count("fallback_iterations", self.fallback_iterations, "Exact")
        object.__setattr__(self, "fallback_iterations", value)


@dataclass(frozen=True)
class Preview:
    """A preview of the next ``horizon`` reference samples: the costate or the Riccati sweep.

    :meth:`~CartesianLQController.step` then takes a window of ``horizon + 1`` samples.

    * ``sweep="costate"``: the classical LQ preview. R is the infinite-horizon one,
      kept from sample to sample by the warm passes of ``terminal`` at the window's
      last sample (which also give the terminal costate h(N)); only the costate (14)
      is swept back over the window with the closed loop A_cl = Φ − ΓK of that R
      (:func:`cartesian_lq.lq.preview_costate`): O(N nx²) per sample.
    * ``sweep="riccati"``: the paper's finite-horizon sweep of (12)-(14), R and h,
      O(N nx³) per sample (:func:`cartesian_lq.lq.preview_sweep`).

    Attributes:
        horizon: N [samples], >= 1.
        terminal: the boundary after the window. ``"stationary"`` (two warm passes, h
            by passes) or a :class:`Warm` giving those passes: the stationary solution
            for the window's last sample, kept up by warm passes (normalised to a
            :class:`Warm`). ``"zero"``: R(N) = 0, h(N) = 0 as the paper states, for
            the Riccati sweep only (the costate sweep keeps the stationary R, whose
            consistent terminal costate is the stationary one). Default: ``Warm()``
            for the costate sweep, ``"zero"`` for the Riccati sweep. With R(N) = 0 a
            short horizon need not stabilise a redundant arm (the small manipulator's
            slow modes lie beyond it); the stationary terminal is the usual
            receding-horizon remedy.
        sweep: ``"costate"`` or ``"riccati"`` (above).
    """

    horizon: int
    terminal: Literal["zero", "stationary"] | Warm | None = None
    sweep: Literal["costate", "riccati"] = DEFAULT_SWEEP

    name = "preview"

    def __post_init__(self) -> None:
        object.__setattr__(self, "horizon", _count("horizon", self.horizon, "Preview"))
        _option("sweep", self.sweep, SWEEPS, "Preview")
        terminal = self.terminal
        if terminal is None:
            terminal = "stationary" if self.sweep == "costate" else "zero"
        if not isinstance(terminal, Warm) and (
            not isinstance(terminal, str) or terminal not in TERMINALS
        ):
            raise ParameterError(
                f"Preview: terminal must be 'zero', 'stationary' or a Warm, got {terminal!r}"
            )
        if terminal == "zero" and self.sweep == "costate":
            raise SchemeError(
                "Preview: terminal='zero' (R(N) = 0) belongs to the Riccati sweep; the "
                "costate sweep keeps the stationary R and its stationary terminal costate: "
                f"write Preview({self.horizon}, terminal='zero', sweep='riccati') or "
                f"Preview({self.horizon})"
            )
        object.__setattr__(self, "terminal", Warm() if terminal == "stationary" else terminal)

    @property
    def terminal_passes(self) -> Warm | None:
        """The warm passes that keep R and the terminal h, None for R(N) = 0."""
        return self.terminal if isinstance(self.terminal, Warm) else None

    @property
    def costate_only(self) -> bool:
        """Whether only the costate is swept (R, K fixed over the window)."""
        return self.sweep == "costate"


RiccatiScheme = Union[Warm, Exact, Preview]  # noqa: UP007 (a runtime alias on Python 3.10)
"""Any of the three schemes."""

SCHEMES: dict[str, type] = {"warm": Warm, "exact": Exact, "preview": Preview}
"""The schemes by name (the ``riccati`` strings of earlier releases and of the CLI)."""

_LEGACY_DEFAULTS = {"iterations": 2, "costate": "passes", "preview_terminal": "zero"}


def scheme_from_options(
    riccati: str,
    *,
    iterations: int | None = None,
    costate: str | None = None,
    horizon: int | None = None,
    preview_terminal: str | None = None,
    preview_sweep: str | None = None,
) -> RiccatiScheme:
    """The scheme of the earlier spelling ``riccati="warm"|"exact"|"preview"`` + keywords.

    A keyword left at None, or at its earlier default (``iterations=2``,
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
        if value is not None and (isinstance(value, bool) or value != _LEGACY_DEFAULTS[name])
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
    """The old keyword's costate (Warm checks the value itself)."""
    return costate or "passes"  # type: ignore[return-value]


def new_spelling(scheme: RiccatiScheme) -> str:
    """The scheme as it is written now, e.g. ``Preview(horizon=50, terminal=Warm())``."""
    if isinstance(scheme, Preview):
        options = [f"horizon={scheme.horizon}"]
        passes = scheme.terminal_passes
        if passes is None:
            options.append("terminal='zero'")
        elif passes != Warm() or scheme.sweep == "riccati":
            options.append(f"terminal={new_spelling(passes)}")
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
