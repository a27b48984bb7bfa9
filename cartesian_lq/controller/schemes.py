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

The flat options of the command line and of the interfaces' settings (``riccati="preview",
horizon=50``) become a scheme in :func:`cartesian_lq.apps.settings.scheme_from_options`.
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

    E.g. a horizon without preview, a costate with the exact scheme, or the accelerating
    reference model with a preview. A :class:`~cartesian_lq.ParameterError` (and so a
    ``ValueError``).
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
"""The schemes by name (``riccati="warm"`` and ``"exact"`` name their defaults)."""


def scheme_record(scheme: RiccatiScheme) -> dict[str, object]:
    """The scheme as flat values, for a run's record (JSON) and its summary tables.

    ``riccati`` (the scheme's name), ``iterations`` (warm passes per sample; Exact: of
    its fallback; a preview from R(N) = 0: none, recorded as 2), ``costate``
    (``"passes"`` or ``"stationary"``; always ``"stationary"`` for Exact), ``horizon``
    (None without a preview), ``preview_terminal`` (``"zero"`` or ``"stationary"``,
    None without a preview) and ``preview_sweep`` (``"costate"`` or ``"riccati"``, None
    without a preview).

    Args:
        scheme: a :class:`Warm`, :class:`Exact` or :class:`Preview`.
    """
    if isinstance(scheme, Exact):
        iterations, costate = scheme.fallback_iterations, "stationary"
    else:
        warm = scheme if isinstance(scheme, Warm) else scheme.terminal_passes
        iterations, costate = (2, "passes") if warm is None else (warm.iterations, warm.costate)
    preview = scheme if isinstance(scheme, Preview) else None
    return {
        "riccati": scheme.name,
        "iterations": iterations,
        "costate": costate,
        "horizon": None if preview is None else preview.horizon,
        "preview_terminal": None
        if preview is None
        else ("zero" if preview.terminal_passes is None else "stationary"),
        "preview_sweep": None if preview is None else preview.sweep,
    }
