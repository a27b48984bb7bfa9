"""The ``cartesian-lq`` command: robots, paper, track, compare, sweep, tune, ros and franka.

Exit codes: 0 on success, 2 on a user mistake (bad argument, unknown arm or frame, any
:class:`~cartesian_lq.errors.CartesianLQError`) with a one-line message on stderr and no
traceback, 3 when a simulated run diverged or became non-finite (one line on stderr, no
summary printed: it would show errors of a run that did not happen; ``--json`` still
writes it, with those errors null), 1 when a part of the library the command needs is
missing (or a library of the optional extra it needs: ``sweep`` and ``tune`` need the
``sweep`` extra, ``ros`` the ``ros2`` extra, ``franka`` the ``franka`` extra), 4 when
``tune`` did not meet its target, 130 on Ctrl-C. ``franka`` (a run on a real arm) exits
3 when the run did not complete (a robot error, a lost connection: the arm was stopped)
and 130 when Ctrl-C stopped it (the arm was stopped cleanly first).
A progress bar (tqdm) appears for runs that take more than a couple of seconds;
``--quiet`` turns it, and everything but errors, off. ``paper``, ``track`` and
``compare`` compile the numba kernels before their work starts
(:func:`~cartesian_lq.apps.warmup.compile_kernels`); when the cache is cold (the first
run after an install) they say so on stderr, and how long it took.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from .._checks import positive_float
from ..errors import CartesianLQError, DivergedError

__all__ = ["main"]

PROG = "cartesian-lq"
PROGRESS_DELAY = 2.0
"""A progress bar is shown once a run has taken this long [s]."""
DEFAULT_PREVIEW_HORIZON = 100
"""Preview horizon [samples] used with ``--riccati preview`` when --horizon is not given."""
EXIT_DIVERGED = 3
"""Exit code of a command one of whose simulated runs diverged or became non-finite."""
EXIT_NOT_MET = 4
"""Exit code of ``tune`` when no trial met the accuracy target."""
EXTRA_MODULES = {"pyarrow": "sweep", "distributed": "sweep", "optuna": "sweep", "yaml": "sweep"}
"""Third-party modules of the optional extras, by the extra that installs them."""


# ------------------------------------------------------------------- helpers
def _say(quiet: bool, text: str = "") -> None:
    if not quiet:
        print(text)


def _progress(quiet: bool) -> Callable[[int, int], None] | None:
    """A simulate() progress callback drawing a tqdm bar after PROGRESS_DELAY seconds."""
    if quiet:
        return None
    from tqdm.auto import tqdm

    state: dict[str, object] = {}

    def update(k: int, total: int) -> None:
        bar = state.get("bar")
        if bar is None:
            bar = state["bar"] = tqdm(
                total=total, unit="step", leave=False, delay=PROGRESS_DELAY, file=sys.stderr
            )
        bar.update(1)  # type: ignore[attr-defined]
        if k + 1 == total:
            bar.close()  # type: ignore[attr-defined]
            state.pop("bar")

    return update


def _compile_kernels(quiet: bool, friction: bool = True) -> None:
    """Compile the kernels before a run; on a cold cache say so (stderr) and how long.

    ``friction``: whether the run's plant has viscous friction (its exponential scheme
    is compiled only then).
    """
    from .warmup import COMPILE_ESTIMATE_S, compile_kernels

    def announce() -> None:
        if not quiet:
            print(
                f"compiling the servo and plant kernels (first run only, about "
                f"{COMPILE_ESTIMATE_S:.0f} s)...",
                file=sys.stderr,
                flush=True,
            )

    report = compile_kernels(announce, friction=friction)
    if report.cold and not quiet:
        print(f"compiled in {report.compile_seconds:.1f} s", file=sys.stderr, flush=True)


def _check_times(args: argparse.Namespace) -> None:
    """The run's duration and dt, checked before the kernels are compiled for nothing."""
    positive_float("duration", args.duration)
    positive_float("dt", args.dt)


def _jsonable(value: object) -> object:
    """NaN and infinities become None (JSON has neither); containers recursively."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_jsonable(v) for v in value]
    if hasattr(value, "tolist"):
        return _jsonable(value.tolist())
    return value


def _write_json(path: str | None, values: dict[str, object], quiet: bool) -> None:
    if path is None:
        return
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    target.write_text(json.dumps(_jsonable(values), indent=2) + "\n")
    _say(quiet, f"summary written to {target}")


def _q0(text: str) -> list[float]:
    try:
        return [float(part) for part in text.split(",") if part.strip()]
    except ValueError as error:
        raise argparse.ArgumentTypeError(
            f"--q0 must be comma-separated numbers [rad], got {text!r}"
        ) from error


def _horizon(riccati: str, horizon: int | None) -> int | None:
    if riccati == "preview" and horizon is None:
        return DEFAULT_PREVIEW_HORIZON
    return horizon


# ------------------------------------------------------------------ commands
def _robots(args: argparse.Namespace) -> int:
    from ..catalog import CATALOG, load_arm

    rows = [("name", "DoF", "tip", "source file")]
    for name, entry in CATALOG.items():
        try:
            dof = str(load_arm(name).nv)
            source = str(entry.urdf())
        except CartesianLQError as error:  # e.g. example-robot-data not installed
            dof, source = "?", f"unavailable: {error}"
        rows.append((name, dof, entry.tip, source))
    widths = [max(len(row[i]) for row in rows) for i in range(3)]
    for index, row in enumerate(rows):
        print("  ".join([*(row[i].ljust(widths[i]) for i in range(3)), row[3]]))
        if index == 0:
            print("  ".join("-" * w for w in [*widths, len(row[3])]))
    return 0


def _paper(args: argparse.Namespace) -> int:
    from ..studies import figures, paper

    _check_times(args)
    _compile_kernels(args.quiet, friction=False)  # the paper's arm has no friction
    run = paper.run_paper_experiment(
        dt=args.dt,
        duration=args.duration,
        riccati=args.riccati,
        iterations=args.iterations,
        feedforward=args.feedforward,
        horizon=_horizon(args.riccati, args.horizon),
        costate=args.costate,
        preview_sweep=args.preview_sweep,
        progress=_progress(args.quiet) or False,
    )
    values = paper.summary(run)
    if not values["all_finite"]:
        values = {k: None if "error" in k else v for k, v in values.items()}
        _write_json(args.json, values, True)
        raise DivergedError(
            f"the paper's run diverged (non-finite state) after {run.result.t[-1]:.4g} s of "
            f"{args.duration:g} s; no error to report (try a smaller --dt)"
        )
    claims = paper.claims(values)
    paths = figures.write_paper_figures(run, args.out)
    _say(args.quiet, paper.format_claims_table(claims))
    _say(args.quiet)
    _say(args.quiet, paper.format_summary(values))
    _say(args.quiet)
    _say(args.quiet, f"{len(paths)} figures written to {Path(args.out)}")
    values["claims"] = [
        {"claim": c.text, "measured": c.measured, "holds": c.holds, "criterion": c.note}
        for c in claims
    ]
    _write_json(args.json, values, args.quiet)
    return 0


def _track(args: argparse.Namespace) -> int:
    import numpy as np

    from ..catalog import load_arm
    from ..studies import figures, paper
    from ..tuning import TARGET_ERROR
    from . import track

    _check_times(args)
    arm = load_arm(args.source, tip=args.tip, base=args.base)  # a wrong arm fails first
    arm.require_dynamics()
    _compile_kernels(args.quiet, friction=bool(np.any(arm.damping + arm.actuators.damping)))
    run = track.run_track(
        arm,
        coordinates=args.coordinates,
        trajectory=args.trajectory,
        size=args.size,
        period=args.period,
        duration=args.duration,
        dt=args.dt,
        riccati=args.riccati,
        iterations=args.iterations,
        feedforward=args.feedforward,
        acceleration_estimate=args.acceleration_estimate,
        horizon=_horizon(args.riccati, args.horizon),
        preview_sweep=args.preview_sweep,
        q0=args.q0,
        weights=args.weights,
        target_error=TARGET_ERROR if args.target_error is None else args.target_error * 1e-3,
        progress=not args.quiet,
        limits=args.limits,
        limit_barrier=args.limit_barrier,
    )
    if not run.summary["all_finite"]:
        _write_json(args.json, run.summary, True)
        raise DivergedError(
            f"{run.summary['arm']}: the run diverged (non-finite state) after "
            f"{run.summary['diverged_at_s']:.4g} s of {args.duration:g} s; no error to report"
        )
    paths = figures.write_tracking_figures(run.result, args.out, prefix="track")
    _say(args.quiet, paper.format_summary(run.summary))
    _say(args.quiet)
    _say(args.quiet, f"{len(paths)} figures written to {Path(args.out)}")
    _write_json(args.json, run.summary, args.quiet)
    return 0


def _compare(args: argparse.Namespace) -> int:
    from ..studies.comparison import format_table, run_comparison

    _compile_kernels(args.quiet)
    values = run_comparison(args.out, quick=args.quick, progress=not args.quiet)
    _say(args.quiet, format_table(values))
    if args.limits:
        from ..studies.limit_study import format_limit_table, run_limit_study

        study = run_limit_study(quick=args.quick, progress=not args.quiet)
        _say(args.quiet, f"Limits ({study['plant']}):\n" + format_limit_table(study))
        values = {**values, "limits": study}
    _write_json(args.json, values, args.quiet)
    scenarios: Any = values.get("scenarios", {})
    failed = [
        f"{name}/{controller}"
        for name, scenario in scenarios.items()
        for controller, metrics in scenario["controllers"].items()
        if not metrics.get("error") and not metrics.get("all_finite")
    ]
    if failed:
        raise DivergedError(
            f"{len(failed)} run(s) diverged (non-finite state): {', '.join(failed)}; "
            "their errors are not reported"
        )
    return 0


def _sweep(args: argparse.Namespace) -> int:
    import contextlib

    from ..sweep import dask_executor, sweep
    from ..sweep.config import load_config
    from ..sweep.engine import TABLE
    from ..sweep.plots import write_sweep_figures
    from ..sweep.statistics import format_robustness, robustness

    config = load_config(args.config)
    runs = config.grid.runs()  # a bad grid fails before any worker starts
    out = Path(args.out)
    _say(args.quiet, f"{len(runs)} runs from {args.config}")
    connect = dask_executor(args.scheduler) if args.scheduler else contextlib.nullcontext(None)
    with connect as executor:
        table = sweep(
            runs,
            executor=executor,
            workers=args.workers,
            out=out,
            table_format=config.table_format,
            progress=not args.quiet,
        )
    rows = table.to_pylist()
    summary = robustness(rows)
    paths = write_sweep_figures(rows, out)
    (out / "robustness.json").write_text(json.dumps(_jsonable(summary), indent=2) + "\n")
    statuses = [row["status"] for row in rows]
    _say(args.quiet, format_robustness(summary))
    _say(args.quiet)
    _say(
        args.quiet,
        f"{statuses.count('ok')} ok, {statuses.count('diverged')} diverged, "
        f"{statuses.count('error')} raised; table {out / f'{TABLE}.{config.table_format}'}, "
        f"{len(paths)} figures and robustness.json in {out}",
    )
    failed = len(rows) - statuses.count("ok")
    if failed:
        first = next(row for row in rows if row["status"] != "ok")
        raise DivergedError(
            f"{failed} of {len(rows)} runs failed (diverged or raised; first: run "
            f"{first['run']}, {first['error'] or 'diverged'}); their rows say why"
        )
    return 0


def _tune(args: argparse.Namespace) -> int:
    import contextlib

    from ..errors import ParameterError
    from ..sweep import dask_executor
    from ..sweep.config import load_config
    from ..sweep.tune import tune

    config = load_config(args.config)
    options = dict(config.tune)
    runs = config.grid.runs()
    if config.grid.axes or len(config.grid.cases) > 1:
        raise ParameterError(
            f"{args.config}: tune takes one base run ([base], at most one case), not axes"
        )
    if "target_error_mm" not in options:
        raise ParameterError(f"{args.config}: [tune] needs target_error_mm (the accuracy asked)")
    allowed = {"target_error_mm", "quantile", "seeds", "trials", "search", "sampler_seed"}
    unknown = sorted(set(options) - allowed)
    if unknown:
        raise ParameterError(
            f"{args.config}: unknown [tune] key(s) {', '.join(unknown)}; "
            f"the keys are {', '.join(sorted(allowed))}"
        )
    trials = args.trials if args.trials is not None else int(options.get("trials", 40))
    connect = dask_executor(args.scheduler) if args.scheduler else contextlib.nullcontext(None)
    with connect as executor:
        result = tune(
            runs[0],
            target_error=1e-3 * positive_float("target_error_mm", options["target_error_mm"]),
            quantile_level=float(options.get("quantile", 0.9)),
            seeds=int(options.get("seeds", config.grid.seeds or 8)),
            trials=trials,
            search=options.get("search"),
            executor=executor,
            workers=args.workers,
            sampler_seed=int(options.get("sampler_seed", 0)),
            progress=not args.quiet,
        )
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    record = {
        "met": result.met,
        "message": result.message,
        "target_error_m": result.target_error,
        "quantile": result.quantile,
        "error_m": result.error,
        "torque": result.torque,
        "settings": result.settings.as_dict(),
        "code": result.code(),
        "trials": list(result.trials),
    }
    (out / "tuned.json").write_text(json.dumps(_jsonable(record), indent=2) + "\n")
    _say(args.quiet, result.code())
    _say(args.quiet)
    _say(args.quiet, f"{len(result.trials)} trials written to {out / 'tuned.json'}")
    if not result.met:
        print(f"{PROG}: error: {result.message}", file=sys.stderr)
        return EXIT_NOT_MET
    return 0


def _add_cluster_options(parser: argparse.ArgumentParser, out: str) -> None:
    parser.add_argument("config", help="the sweep's TOML or YAML file (cartesian_lq.sweep.config)")
    parser.add_argument(
        "--workers",
        type=int,
        default=None,
        help="local worker processes (default: every core); without --scheduler",
    )
    parser.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help="a Dask scheduler (e.g. tcp://host:8786): run there instead of locally",
    )
    parser.add_argument("--out", default=out, help=f"output folder (default {out})")
    parser.add_argument(
        "--quiet", action="store_true", help="no progress bar and no printed output"
    )


def _ros(args: argparse.Namespace) -> int:
    try:
        from ..ros.run import run_nodes
    except ImportError as error:  # rclpy or a message package (the ros2 extra)
        print(
            f"{PROG}: error: 'ros' needs the ros2 extra (pip install 'cartesian-lq[ros2]'): "
            f"{error}",
            file=sys.stderr,
        )
        return 1
    if args.role == "launch-file":
        from importlib.resources import files

        print(files("cartesian_lq.ros") / "launch" / "cartesian_lq.launch.py")
        return 0
    if args.duration is not None:
        positive_float("duration", args.duration)
    common = {"arm": args.source, "tip": args.tip, "base": args.base}
    common["controller_name"] = args.controller_name
    controller = {
        **common,
        "dt": args.dt,
        "riccati": args.riccati,
        "iterations": args.iterations,
        "horizon": args.horizon,
        "weights": args.weights,
        "delay_periods": args.delay_periods,
    }
    if args.mode == "lockstep" and args.delay_periods is None:
        controller["delay_periods"] = 0  # the lock-step arm applies each command at once
    simulation = {**common, "period": args.period or args.dt, "mode": args.mode}
    summary = run_nodes(
        args.role,
        controller={k: v for k, v in controller.items() if v is not None},
        simulation={k: v for k, v in simulation.items() if v is not None},
        duration=args.duration,
        domain_id=args.domain_id,
        ros_args=args.ros_args,
        record=args.record,
    )
    for name in ("controller", "sim"):
        part = summary.get(name)
        if part:
            shown = ", ".join(f"{k} {_short(v)}" for k, v in part.items())
            _say(args.quiet, f"{name}: {shown}")
    _write_json(args.json, summary, args.quiet)
    failure = summary.get("sim", {}).get("failure")
    if failure:
        raise DivergedError(f"the simulated arm stopped: {failure}")
    return 0


def _short(value: object) -> str:
    return f"{value:.4g}" if isinstance(value, float) else str(value)


def _split_ros_args(argv: Sequence[str]) -> tuple[list[str], list[str]]:
    """``argv`` before ``--ros-args``, and ``--ros-args ...`` (for rclpy) itself."""
    argv = list(argv)
    if "--ros-args" not in argv:
        return argv, []
    index = argv.index("--ros-args")
    return argv[:index], argv[index:]


def _step_statistics(seconds: Any) -> dict[str, float]:
    """Median, 99th percentile and maximum of step times [s], in µs (the run's key names)."""
    import numpy as np

    if not len(seconds):
        return {}
    micro = np.asarray(seconds) * 1e6
    return {
        "step_median_us": float(np.median(micro)),
        "step_p99_us": float(np.percentile(micro, 99)),
        "step_max_us": float(np.max(micro)),
    }


def _franka(args: argparse.Namespace) -> int:
    try:
        from ..franka import runner
    except ImportError as error:  # pragma: no cover - the package ships with the library
        raise ModuleNotFoundError(str(error), name="cartesian_lq.franka") from error
    from ..studies import paper

    try:
        robot = runner.connect(args.host, realtime=args.realtime)
    except runner.FrankaUnavailableError as error:
        print(f"{PROG}: error: {error}", file=sys.stderr)
        return 1
    state = robot.read_once()
    setup = runner.prepare(
        args.arm,
        list(state.q),
        tip=args.tip,
        trajectory=args.trajectory,
        size=args.size,
        period=args.period,
        duration=args.duration,
        rotor_inertia=args.rotor_inertia,
        joint_damping=args.joint_damping,
        torque_scale=args.torque_scale,
    )
    meta = {"host": args.host, "torque_scale": args.torque_scale}
    if args.dry_run:
        rehearsal = runner.rehearse(setup)
        metrics = rehearsal.metrics()
        values: dict[str, object] = {
            **meta,
            "dry_run": True,
            "arm": setup.arm.name,
            "q0": setup.q0.tolist(),
            "trajectory": setup.trajectory,
            "size": setup.size,
            "duration": setup.duration,
            "predicted_max_position_error_mm": metrics["max_position_error_mm"],
            "predicted_peak_torque_Nm": metrics["peak_torque_Nm"],
            "predicted_saturated_fraction": metrics["saturated_fraction"],
            "all_finite": metrics["all_finite"],
            # the controller's step on this machine (the loop's share of a 1 ms cycle), the
            # first (it compiles the kernels or loads them) left out; the loop's period and
            # missed cycles exist only on the robot
            **_step_statistics(rehearsal.step_time[1:]),
        }
        _say(args.quiet, "dry run: nothing was sent to the robot; the run simulated on the model:")
        _say(args.quiet, paper.format_summary(values))
        _say(
            args.quiet,
            "step_*: the controller's step here, its first (compiling) left out; the loop's "
            "period, missed cycles and overruns are measured on the robot (a run without "
            "--dry-run prints them)",
        )
        _write_json(args.json, values, args.quiet)
        return 0 if metrics["all_finite"] else EXIT_DIVERGED
    _say(
        args.quiet,
        f"tracking a {args.size * 1e3:g} mm {args.trajectory} for {args.duration:g} s on "
        f"{args.host} (Ctrl-C stops the arm)...",
    )
    run = runner.run_on_robot(robot, setup, meta=meta)
    _say(args.quiet, paper.format_summary(run.summary))
    _write_json(args.json, run.summary, args.quiet)
    if args.log is not None:
        _say(args.quiet, f"every cycle written to {run.log.save(args.log)}")
    if run.outcome.reason == "interrupted":
        print(f"{PROG}: interrupted: the arm was stopped", file=sys.stderr)
        return 130
    if not run.ok:
        errors = ", ".join(run.outcome.robot_errors)
        print(
            f"{PROG}: error: the run did not complete: {run.outcome.reason}"
            + (f" ({errors})" if errors else ""),
            file=sys.stderr,
        )
        return EXIT_DIVERGED
    return 0


# -------------------------------------------------------------------- parser
TRAJECTORY_CHOICES = ("circle", "line", "figure8", "sine", "point")
"""The standard trajectories (``cartesian_lq.defaults.TRAJECTORIES``, not imported here:
``--help`` should not load the numerics)."""


def _add_links(parser: argparse.ArgumentParser, tip: str, base: str | None) -> None:
    """``--tip`` and, unless ``base`` is None, ``--base``: the tracked and the base link."""
    parser.add_argument("--tip", default=None, help=tip)
    if base is not None:
        parser.add_argument("--base", default=None, help=base)


def _add_motion_options(
    parser: argparse.ArgumentParser,
    *,
    around: str,
    size: float | None,
    size_help: str,
    period: float | None,
    duration: float,
    duration_help: str,
) -> None:
    """``--trajectory``, ``--size`` [m], ``--period`` [s], ``--duration`` [s]."""
    parser.add_argument(
        "--trajectory",
        choices=TRAJECTORY_CHOICES,
        default="circle",
        help=f"trajectory{around} (default circle)",
    )
    parser.add_argument("--size", type=float, default=size, help=f"size [m] (default {size_help})")
    parser.add_argument("--period", type=float, default=period, help="period [s] (default 2)")
    parser.add_argument("--duration", type=float, default=duration, help=duration_help)


def _add_summary_options(parser: argparse.ArgumentParser, quiet: str) -> None:
    """``--json FILE`` (the summary) and ``--quiet``."""
    parser.add_argument("--json", default=None, metavar="FILE", help="write the summary here")
    parser.add_argument("--quiet", action="store_true", help=quiet)


LIBRARY_FEEDFORWARD = "library"
"""``feedforward=`` of :func:`_add_scheme_options` for the library's default reference model
(``--feedforward`` then defaults to None: :func:`cartesian_lq.controller.default_feedforward`
of the scheme)."""


def _add_scheme_options(
    parser: argparse.ArgumentParser, *, node: bool, feedforward: str | None = None
) -> None:
    """The controller's sample time and Riccati scheme (and, given, its reference model).

    ``node``: options of the ROS node, every default None (the node's parameter keeps its
    own default); else the library's defaults, shown in the help.
    """

    def default(value: object) -> object:
        return None if node else value

    parser.add_argument(
        "--dt",
        type=float,
        default=default(1e-3),
        help="control period [s] (default 0.004)" if node else "sample time [s] (default 1e-3)",
    )
    parser.add_argument(
        "--riccati",
        choices=("warm", "exact", "preview"),
        default=default("warm"),
        help=None
        if node
        else "warm passes from the previous sample (the paper), the exact stationary "
        "solution, or a preview of the reference window (default warm)",
    )
    parser.add_argument(
        "--iterations",
        type=int,
        default=default(2),
        help="warm passes per sample" if node else "warm Riccati passes per sample (default 2)",
    )
    if feedforward is not None:
        library = feedforward == LIBRARY_FEEDFORWARD
        parser.add_argument(
            "--feedforward",
            choices=("paper", "moving", "accelerating"),
            default=None if library else feedforward,
            help="reference model: eq. 8-14 as printed, a moving reference, or one with the "
            "task's acceleration (default "
            + ("accelerating; moving with --riccati preview" if library else feedforward)
            + ")",
        )
    parser.add_argument(
        "--horizon",
        type=int,
        default=None,
        help="preview horizon [samples]"
        if node
        else f"preview horizon [samples] (riccati preview only; default {DEFAULT_PREVIEW_HORIZON})",
    )


def _add_solver_options(parser: argparse.ArgumentParser, feedforward: str) -> None:
    _add_scheme_options(parser, node=False, feedforward=feedforward)
    parser.add_argument(
        "--preview-sweep",
        choices=("costate", "riccati"),
        default=None,
        help="riccati preview only: sweep the costate h alone with the stationary R "
        "(track's default) or the paper's finite-horizon Riccati sweep from R(N) = 0 "
        "(paper's default)",
    )


def _add_output_options(parser: argparse.ArgumentParser, out: str) -> None:
    parser.add_argument("--out", default=out, help=f"folder for the figures (default {out})")
    _add_summary_options(parser, quiet="no progress bar and no printed output")


def _add_weights_option(parser: argparse.ArgumentParser, default: str | None) -> None:
    parser.add_argument(
        "--weights",
        choices=("tuned", "bryson"),
        default=default,
        help="torque weight tuned to the run (cartesian_lq.tuning), or the Bryson defaults"
        + ("" if default is None else f" (default {default})"),
    )


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``cartesian-lq``."""
    parser = argparse.ArgumentParser(
        prog=PROG,
        description="Cartesian LQ trajectory tracking for URDF arms (Pinocchio).",
    )
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    robots = commands.add_parser("robots", help="list the catalog's arms")
    robots.set_defaults(handler=_robots)

    paper = commands.add_parser(
        "paper",
        help="run the paper's four-link experiment (section 4) and check its claims",
        description="Run section 4 of the paper, write figures 3-8, print each claim "
        "with what this run measured. Defaults: the method as printed.",
    )
    paper.add_argument("--duration", type=float, default=1.0, help="simulated time [s] (default 1)")
    _add_solver_options(paper, feedforward="paper")
    paper.add_argument(
        "--costate",
        choices=("passes", "stationary"),
        default="passes",
        help="warm only: iterate h like R (the paper) or solve its stationary equation",
    )
    _add_output_options(paper, "out/paper")
    paper.set_defaults(handler=_paper)

    track = commands.add_parser(
        "track",
        help="track a standard trajectory with a catalog arm or a URDF file",
        description="Track a standard trajectory around the arm's start tip pose, "
        "with default weights, coordinates and start derived from the arm.",
    )
    track.add_argument("source", help="catalog name (see 'robots') or path to a URDF file")
    _add_links(
        track,
        tip="tip link (default: catalog's or the leaf)",
        base="base link (default: catalog's or root)",
    )
    track.add_argument(
        "--coordinates",
        choices=("pose", "position", "planar"),
        default=None,
        help="task coordinates of the tip (default from the arm)",
    )
    _add_motion_options(
        track,
        around="",
        size=None,
        size_help="5%% reach",
        period=None,
        duration=2.0,
        duration_help="simulated time [s] (default 2)",
    )
    _add_solver_options(track, feedforward=LIBRARY_FEEDFORWARD)
    track.add_argument(
        "--acceleration-estimate",
        choices=("second_order", "first_order", "next_sample"),  # controller.ACCELERATION_ESTIMATES
        default=None,
        help="accelerating model only: the task acceleration by the second-order backward "
        "difference of the samples (default), the first-order one (less noise gain), or "
        "the reference's from the next sample (next_sample: the mean over the hold interval)",
    )
    _add_weights_option(track, "tuned")
    track.add_argument(
        "--target-error",
        type=float,
        default=None,
        help="the tuning's target tip error [mm] (default cartesian_lq.tuning.TARGET_ERROR)",
    )
    track.add_argument(
        "--q0", type=_q0, default=None, help="start configuration, comma-separated [rad]"
    )
    track.add_argument(
        "--limits",
        choices=("all", "torque", "off"),
        default="all",
        help="torque, speed and range limits inside the step (all, default), the command "
        "clipped (torque) or none (off): cartesian_lq.limits",
    )
    track.add_argument(
        "--limit-barrier",
        type=float,
        default=None,
        metavar="D0",
        help="width [rad or m] of the range barrier that moves the null space off the "
        "joint limits (cartesian_lq.redundancy); 0: off; default 0.3 with --limits all "
        "on an arm with extra coordinates",
    )
    _add_output_options(track, "out/track")
    track.set_defaults(handler=_track)

    compare = commands.add_parser(
        "compare", help="compare the LQ variants and baselines on standard tasks"
    )
    compare.add_argument("--quick", action="store_true", help="short runs (smoke test)")
    compare.add_argument(
        "--no-limits",
        dest="limits",
        action="store_false",
        help="skip the limit scenarios (clipped and constrained LQ, baselines; MuJoCo plant "
        "with its joint limits on)",
    )
    _add_output_options(compare, "out/compare")
    compare.set_defaults(handler=_compare)

    sweep = commands.add_parser(
        "sweep",
        help="run a grid of closed-loop runs on all cores or a Dask cluster (sweep extra)",
        description="Run every run of the grid a TOML or YAML file describes; write the "
        "table (runs.parquet or runs.csv), error-against-torque, Pareto and error "
        "distribution figures and the quantiles per variant (robustness.json). A "
        "restarted sweep skips the runs already in OUT/runs.jsonl.",
    )
    _add_cluster_options(sweep, "out/sweep")
    sweep.set_defaults(handler=_sweep)

    tune = commands.add_parser(
        "tune",
        help="search the least-torque weights meeting an accuracy under perturbations",
        description="Optuna search of the weight scales of the file's [base] run that "
        "meet [tune] target_error_mm at the quantile over the seeds' plants; prints "
        "weights to paste, writes OUT/tuned.json.",
    )
    _add_cluster_options(tune, "out/tune")
    tune.add_argument("--trials", type=int, default=None, help="Optuna trials (default [tune])")
    tune.set_defaults(handler=_tune)

    ros = commands.add_parser(
        "ros",
        help="run the controller as a ROS 2 node, a simulated arm, or both (extra ros2)",
        description="Start the Cartesian LQ controller node (JointState in, efforts out on "
        "/<controller>/commands), the simulated arm behind the same topics, or both in one "
        "process. Options set the nodes' parameters; anything after --ros-args goes to ROS "
        "(-p name:=value, --params-file FILE, remappings). 'launch-file' prints the path "
        "of the launch description for ros2 launch.",
    )
    ros.add_argument("role", choices=("controller", "sim", "both", "launch-file"))
    ros.add_argument(
        "source",
        nargs="?",
        default=None,
        help="catalog name or URDF path (else the robot_description parameter)",
    )
    _add_links(ros, tip="tip link", base="base link")
    ros.add_argument(
        "--controller-name",
        default=None,
        help="the forward command controller's name: efforts on /NAME/commands "
        "(default effort_controller)",
    )
    _add_scheme_options(ros, node=True)
    ros.add_argument(
        "--period", type=float, default=None, help="simulated arm's period [s] (default dt)"
    )
    _add_weights_option(ros, None)
    ros.add_argument(
        "--delay-periods",
        type=int,
        default=None,
        help="periods a command takes to act, predicted over (default 1; 0 in lock-step)",
    )
    ros.add_argument("--mode", choices=("realtime", "lockstep"), default=None)
    ros.add_argument("--duration", type=float, default=None, help="run time [s] (default: Ctrl-C)")
    ros.add_argument("--domain-id", type=int, default=None, help="ROS_DOMAIN_ID of the nodes")
    ros.add_argument(
        "--record",
        default=None,
        metavar="FILE",
        help="sim: write every period (t, q, v, command) to this .npz file",
    )
    _add_summary_options(ros, quiet="print nothing but errors")
    ros.set_defaults(handler=_ros)

    franka = commands.add_parser(
        "franka",
        help="track a trajectory with a Franka arm (Panda, FR3) through libfranka, at 1 kHz",
        description="Connect to the arm, start at its current pose, track a trajectory "
        "with joint torques (gravity left to the robot), stop cleanly. Needs the [franka] "
        "extra; a real arm needs a real-time kernel and FCI enabled (see the README).",
    )
    franka.add_argument("host", help="the robot's (or a simulator's) address")
    franka.add_argument(
        "--arm",
        default="panda",
        help="catalog name or URDF of the robot (default panda; an FR3: its URDF)",
    )
    _add_links(franka, tip="tracked link (default the description's)", base=None)
    _add_motion_options(
        franka,
        around=" around the tool's current pose",
        size=0.05,
        size_help="0.05",
        period=2.0,
        duration=4.0,
        duration_help="run time [s] (default 4)",
    )
    franka.add_argument(
        "--rotor-inertia",
        type=float,
        default=None,
        help="reflected rotor inertia the model adds per joint [kg m^2] (default 0)",
    )
    franka.add_argument(
        "--joint-damping",
        type=float,
        default=None,
        help="viscous joint friction the model assumes [N m s/rad] (default the URDF's)",
    )
    franka.add_argument(
        "--torque-scale",
        type=float,
        default=100.0,
        help="factor on the default torque weight; larger is softer (default 100, the "
        "setting tested on the protocol simulator)",
    )
    franka.add_argument(
        "--realtime",
        choices=("enforce", "ignore"),
        default="enforce",
        help="libfranka's real-time check: enforce (a real arm) or ignore (a simulator)",
    )
    franka.add_argument(
        "--dry-run",
        action="store_true",
        help="read the arm's state, simulate the run on the model, send nothing",
    )
    franka.add_argument(
        "--log", default=None, metavar="FILE.npz", help="write every cycle's record here"
    )
    _add_summary_options(franka, quiet="print nothing but errors")
    franka.set_defaults(handler=_franka)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``cartesian-lq`` with ``argv`` (default ``sys.argv[1:]``); return the exit code."""
    parser = build_parser()
    argv, ros_args = _split_ros_args(sys.argv[1:] if argv is None else argv)
    try:
        args = parser.parse_args(argv)
    except SystemExit as exit_:  # argparse has printed its usage line and error
        return int(exit_.code or 0)
    args.ros_args = ros_args
    try:
        return int(args.handler(args))
    except DivergedError as error:
        print(f"{PROG}: error: {' '.join(str(error).split())}", file=sys.stderr)
        return EXIT_DIVERGED
    except CartesianLQError as error:
        message = " ".join(str(error).split())
        print(f"{PROG}: error: {message}", file=sys.stderr)
        return 2
    except ModuleNotFoundError as error:
        name = error.name or ""
        extra = EXTRA_MODULES.get(name.partition(".")[0])
        if extra is not None:
            print(
                f"{PROG}: error: '{args.command}' needs {name}, not installed "
                f"(pip install 'cartesian-lq[{extra}]')",
                file=sys.stderr,
            )
            return 1
        if not name.startswith("cartesian_lq."):
            raise
        print(f"{PROG}: error: '{args.command}' needs {error.name}, not installed", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
