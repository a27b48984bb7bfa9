"""The cartesian-lq command: every subcommand, its outputs and its exit codes."""

from __future__ import annotations

import json
import os
import re
import shlex
import subprocess
import sys
import time
import types
import warnings
from pathlib import Path

import description_fixtures
import pytest
from test_paper import ISSUE_KEYS  # the JSON keys the issue asks for, listed once

from cartesian_lq import CATALOG, Moving, Preview, errors
from cartesian_lq.apps import cli
from cartesian_lq.apps import commands as command_modules
from cartesian_lq.apps.commands import paper as paper_command
from cartesian_lq.apps.commands import robots
from cartesian_lq.apps.commands._options import DEFAULT_PREVIEW_HORIZON
from cartesian_lq.apps.commands.ros import split_ros_args
from cartesian_lq.apps.warmup import LOCK_NAME, compile_kernels
from cartesian_lq.studies import figures, paper
from cartesian_lq.studies.figures import PAPER_FIGURES

SCRIPT = Path(sys.executable).with_name("cartesian-lq")
COMPILING = "compiling the servo and plant kernels"
NUMPY_WHILE_COLD = "this run steps the numpy implementation"
BACKGROUND_TIMEOUT_S = 1800.0
"""How long the test waits for the background compile [s] (a loaded machine's worst)."""


@pytest.fixture(autouse=True, scope="module")
def _kernels_compiled():
    """The kernels compiled before the commands run, so that none says it compiles."""
    compile_kernels()


def assert_user_error(capsys, code: int, *words: str) -> str:
    """Exit 2, one line on stderr naming the problem, no traceback."""
    captured = capsys.readouterr()
    assert code == 2, f"exit code {code}, stderr: {captured.err!r}"
    assert "Traceback" not in captured.err + captured.out
    lines = [line for line in captured.err.splitlines() if line.strip()]
    assert lines, "no error message"
    assert lines[-1].startswith("cartesian-lq: error: "), lines
    for word in words:
        assert word in lines[-1], f"{word!r} not in {lines[-1]!r}"
    return lines[-1]


def test_robots_lists_the_catalog(capsys):
    assert cli.main(["robots"]) == 0
    out = capsys.readouterr().out
    header = out.splitlines()[0]
    for column in ("name", "DoF", "tip", "source file"):
        assert column in header
    for name, entry in CATALOG.items():
        row = next(line for line in out.splitlines() if line.startswith(name + " "))
        assert entry.tip in row
    four_link = next(line for line in out.splitlines() if line.startswith("four_link_planar"))
    assert " 4 " in four_link and "four_link_planar.urdf" in four_link


def test_paper_writes_figures_and_json(tmp_path, capsys):
    out, summary = tmp_path / "figures", tmp_path / "paper.json"
    code = cli.main(
        ["paper", "--duration", "0.25", "--out", str(out), "--json", str(summary), "--quiet"]
    )
    assert code == 0
    assert capsys.readouterr().out == "", "--quiet prints nothing"
    assert sorted(p.name for p in out.iterdir()) == sorted(PAPER_FIGURES)
    values = json.loads(summary.read_text())
    for key in ISSUE_KEYS:
        assert key in values, key
    assert (values["riccati"], values["feedforward"], values["duration"]) == ("warm", "paper", 0.25)


def test_paper_prints_the_claims_table_and_passes_the_options(tmp_path, capsys, monkeypatch):
    seen = {}
    real = paper.run_paper_experiment

    def spy(**kwargs):
        seen.update(kwargs)
        return real(**{**kwargs, "duration": 0.21})

    monkeypatch.setattr(paper, "run_paper_experiment", spy)
    monkeypatch.setattr(figures, "write_paper_figures", lambda run, out: [])
    code = cli.main(
        ["paper", "--riccati", "preview", "--feedforward", "moving", "--out", str(tmp_path)]
    )
    assert code == 0
    # the paper study's preview: its finite-horizon Riccati sweep (as printed)
    assert seen["riccati"] == Preview(DEFAULT_PREVIEW_HORIZON, "zero", "riccati")
    assert seen["model"] == Moving() and seen["dt"] == 1e-3
    out = capsys.readouterr().out
    assert "claim of the paper" in out and "control deviation below 0.2 mm" in out
    assert "max_error_x_mm" in out


@pytest.mark.parametrize(
    ("argv", "words"),
    [
        (["paper", "--duration", "-1", "--quiet"], ["duration"]),
        (["paper", "--dt", "0", "--quiet"], ["dt"]),
        (["paper", "--horizon", "10", "--quiet"], ["horizon"]),
        (["paper", "--iterations", "0", "--quiet"], ["iterations"]),
        (["track", "nosucharm", "--quiet"], ["nosucharm"]),
        (["track", "four_link_planar", "--tip", "nosuchframe", "--quiet"], ["nosuchframe"]),
        (["track", "four_link_planar", "--duration", "-2", "--quiet"], ["duration"]),
        (["track", "/no/such/arm.urdf", "--quiet"], ["/no/such/arm.urdf"]),
        (
            [
                "track",
                "four_link_planar",
                "--riccati",
                "preview",
                "--acceleration-estimate",
                "first_order",
                "--quiet",
            ],
            ["acceleration_estimate", "accelerating"],
        ),
    ],
)
def test_user_mistakes_exit_2_with_one_line(argv, words, capsys, tmp_path):
    assert_user_error(capsys, cli.main([*argv, "--out", str(tmp_path)]), *words)


@pytest.mark.parametrize(
    "argv",
    [
        ["paper", "--riccati", "psychic"],
        ["paper", "--duration", "soon"],
        ["track", "four_link_planar", "--q0", "a,b"],
        ["track", "four_link_planar", "--acceleration-estimate", "third_order"],
        ["track"],
        ["nosuchcommand"],
        [],
    ],
)
def test_argparse_mistakes_exit_2(argv, capsys):
    code = cli.main(argv)
    captured = capsys.readouterr()
    assert code == 2
    assert "Traceback" not in captured.err
    assert "error:" in captured.err.splitlines()[-1]


def test_track_writes_figures_and_json(tmp_path, capsys):
    out, summary = tmp_path / "track", tmp_path / "track.json"
    code = cli.main(
        [
            "track",
            "four_link_planar",
            "--duration",
            "0.1",
            "--trajectory",
            "line",
            "--out",
            str(out),
            "--json",
            str(summary),
            "--limit-barrier",
            "0.2",
            "--acceleration-estimate",
            "first_order",
            "--quiet",
        ]
    )
    assert code == 0, capsys.readouterr().err
    names = {p.name for p in out.iterdir()}
    assert {"track_path.png", "track_position_error.png", "track_joints.png"} <= names
    values = json.loads(summary.read_text())
    for key in (
        "max_position_error_mm",
        "rms_position_error_mm",
        "max_orientation_error_rad",
        "peak_torque_Nm",
        "saturated_fraction",
        "all_finite",
        "step_time_us_median",
    ):
        assert key in values, key
    assert values["all_finite"] is True
    assert values["limit_barrier"] == 0.2  # --limit-barrier reaches the controller
    assert values["acceleration_estimate"] == "first_order"  # and so does this


def test_compare_is_wired_to_the_comparison_module(tmp_path, capsys, monkeypatch):
    calls = {}

    def run_comparison(out_dir, *, quick=False, progress=True):
        calls.update(out_dir=out_dir, quick=quick, progress=progress)
        return {"rows": [{"controller": "lq", "max_position_error_mm": 0.1}]}

    fake = types.ModuleType("cartesian_lq.studies.comparison")
    fake.run_comparison = run_comparison
    fake.format_table = lambda values: "TABLE " + values["rows"][0]["controller"]
    monkeypatch.setitem(sys.modules, "cartesian_lq.studies.comparison", fake)
    study = types.ModuleType("cartesian_lq.studies.limit_study")
    study.run_limit_study = lambda *, quick, progress: {"plant": "fake", "scenarios": {}}
    study.format_limit_table = lambda values: "LIMITS " + values["plant"]
    monkeypatch.setitem(sys.modules, "cartesian_lq.studies.limit_study", study)
    summary = tmp_path / "compare.json"
    code = cli.main(["compare", "--quick", "--out", str(tmp_path), "--json", str(summary)])
    assert code == 0
    assert calls == {"out_dir": str(tmp_path), "quick": True, "progress": True}
    out = capsys.readouterr().out
    assert "TABLE lq" in out and "LIMITS fake" in out
    saved = json.loads(summary.read_text())
    assert saved["rows"][0]["controller"] == "lq"
    assert saved["limits"]["plant"] == "fake"
    code = cli.main(["compare", "--quick", "--no-limits", "--out", str(tmp_path)])
    assert code == 0 and "LIMITS" not in capsys.readouterr().out


def test_the_acceleration_estimate_choices_are_the_controllers():
    from cartesian_lq.controller.models import ACCELERATION_ESTIMATES

    parser = cli.build_parser()
    for estimate in ACCELERATION_ESTIMATES:
        argv = ["track", "panda", "--acceleration-estimate", estimate]
        assert parser.parse_args(argv).acceleration_estimate == estimate
    assert parser.parse_args(["track", "panda"]).acceleration_estimate is None  # the library's


def test_console_script_help():
    command = [str(SCRIPT)] if SCRIPT.exists() else [sys.executable, "-m", "cartesian_lq.apps.cli"]
    done = subprocess.run([*command, "--help"], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    for word in ("robots", "paper", "track", "compare"):
        assert word in done.stdout
    done = subprocess.run(
        [*command, "paper", "--duration", "-1", "--quiet"], capture_output=True, text=True
    )
    assert done.returncode == 2
    assert "Traceback" not in done.stderr
    assert done.stderr.strip().splitlines() == [
        "cartesian-lq: error: duration must be a positive finite number, got -1.0"
    ]


def test_a_cold_cache_steps_numpy_compiles_aside_and_the_next_run_is_compiled(tmp_path):
    """A fresh numba cache: the paper run says it steps numpy and compiles in the
    background; once that process is done the cache is complete and a run says nothing."""
    cache = tmp_path / "numba-cache"
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache))
    command = [sys.executable, "-m", "cartesian_lq.apps.cli", "paper", "--duration", "0.003"]
    command += ["--out", str(tmp_path / "out"), "--json", str(tmp_path / "paper.json")]
    check = [sys.executable, "-m", "cartesian_lq.apps.cli", "warmup", "--check", "--no-friction"]
    probe = subprocess.run(check, capture_output=True, text=True, env=env, timeout=600)
    assert probe.returncode == 1, probe.stdout + probe.stderr
    assert not list(cache.rglob("*.nbi")), "the probe compiled nothing"
    cold = subprocess.run(command, capture_output=True, text=True, env=env, timeout=600)
    assert cold.returncode == 0, cold.stderr
    assert NUMPY_WHILE_COLD in cold.stderr and "background" in cold.stderr, cold.stderr
    assert json.loads((tmp_path / "paper.json").read_text())["implementation"] == "numpy"
    lock = cache / LOCK_NAME
    deadline = time.monotonic() + BACKGROUND_TIMEOUT_S
    while lock.exists() and time.monotonic() < deadline:
        time.sleep(0.5)
    assert not lock.exists(), "the background compile still holds the cache"
    probe = subprocess.run(check, capture_output=True, text=True, env=env, timeout=600)
    assert probe.returncode == 0, probe.stdout + probe.stderr
    warm = subprocess.run(command, capture_output=True, text=True, env=env, timeout=600)
    assert warm.returncode == 0, warm.stderr
    assert not any("compil" in line for line in warm.stderr.splitlines()), warm.stderr
    assert json.loads((tmp_path / "paper.json").read_text())["implementation"] == "compiled"


def test_warmup_compiles_a_cold_cache_in_the_foreground_and_says_so(tmp_path):
    """``cartesian-lq warmup`` on a fresh cache: the message, the count and time; again: cached."""
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "numba-cache"))
    command = [sys.executable, "-m", "cartesian_lq.apps.cli", "warmup", "--no-friction"]
    runs = [
        subprocess.run(command, capture_output=True, text=True, env=env, timeout=1800)
        for _ in range(2)
    ]
    for run in runs:
        assert run.returncode == 0, run.stderr
    cold, warm = (run.stdout.splitlines() for run in runs)
    assert cold[0].startswith(COMPILING + " into ") and cold[0].endswith("..."), cold
    assert re.fullmatch(r"compiled \d+ kernels in \d+\.\d s; later runs .*", cold[1]), cold
    assert warm == [f"numba cache {tmp_path / 'numba-cache'}: every kernel is cached already"]


def test_warmup_check_on_a_warm_cache_exits_0_and_compiles_nothing(capsys):
    assert cli.main(["warmup", "--check"]) == 0
    assert capsys.readouterr().out.strip().endswith(": ready")
    assert cli.main(["warmup", "--check", "--quiet"]) == 0
    assert capsys.readouterr().out == ""


# ------------------------------------------------------------- warnings and errors
WARNING = "cartesian-lq: warning: "
MISSING_MESHES = 16
"""Mesh files the ``missing_meshes`` fixture names and does not ship."""
SHOWN_MESHES = 8
"""Missing meshes the warning names before it cuts the list."""


def assert_no_source(text: str) -> None:
    """No Python source path, line number or line of code in what the user reads."""
    assert "Traceback" not in text, text
    assert not re.search(r"\.py:\d+", text), text
    assert "warnings.warn" not in text and "load_arm(" not in text, text


def test_a_warning_is_one_line_without_its_source(tmp_path):
    """The real process: a missing mesh warns in one line, the error follows in one."""
    urdf = description_fixtures.missing_meshes(tmp_path)
    command = [sys.executable, "-m", "cartesian_lq.apps.cli", "track", str(urdf), "--q0", "1,2"]
    command += ["--out", str(tmp_path / "out")]
    done = subprocess.run(command, capture_output=True, text=True, timeout=600)
    assert done.returncode == 2, done.stderr
    assert_no_source(done.stderr)
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 2, lines
    warning, error = lines
    assert warning.startswith(WARNING + f"URDF {urdf}: {MISSING_MESHES} mesh file(s)"), warning
    assert f"... ({MISSING_MESHES} in all)" in warning, warning  # the list is cut
    assert warning.count(".dae") + warning.count(".stl") == SHOWN_MESHES, warning
    assert error == "cartesian-lq: error: q0 must have shape (6,), got shape (2,)", error
    done = subprocess.run([*command, "--quiet"], capture_output=True, text=True, timeout=600)
    assert done.returncode == 2 and done.stdout == ""
    assert done.stderr.strip().splitlines() == [error], done.stderr  # --quiet: errors only


def _warn_then_fail(args):
    warnings.warn("a mesh\n   is missing", errors.MeshWarning, stacklevel=2)
    warnings.warn("overflow in\nmultiply", RuntimeWarning, stacklevel=2)
    raise errors.ParameterError("the first line\n  and the second")


def test_warnings_and_errors_in_process_are_one_line_each(monkeypatch, capsys):
    monkeypatch.setattr(robots, "run", _warn_then_fail)
    assert cli.main(["robots"]) == 2
    captured = capsys.readouterr()
    assert_no_source(captured.err)
    assert captured.err.splitlines() == [
        WARNING + "a mesh is missing",
        WARNING + "RuntimeWarning: overflow in multiply",  # another library's: its category
        "cartesian-lq: error: the first line and the second",
    ]


def test_quiet_silences_warnings_and_the_filters_are_restored(monkeypatch, capsys):
    monkeypatch.setattr(paper_command, "run", _warn_then_fail)
    shown_before, filters_before = warnings.showwarning, list(warnings.filters)
    assert cli.main(["paper", "--quiet"]) == 2
    assert capsys.readouterr().err.splitlines() == [
        "cartesian-lq: error: the first line and the second"
    ]
    assert warnings.showwarning is shown_before and warnings.filters == filters_before


# ------------------------------------------------------------------- help texts
COMMANDS = tuple(module.__name__.rpartition(".")[2] for module in command_modules.COMMANDS)
"""Every command ``cartesian-lq`` registers, by its module's name."""


def help_examples(capsys, argv: list[str]) -> list[str]:
    """The example commands of the help ``argv`` prints (the lines after "examples:")."""
    assert cli.main([*argv, "--help"]) == 0
    text = capsys.readouterr().out
    assert "\nexamples:\n" in text, f"{argv}: no examples in the help"
    tail = text.split("\nexamples:\n", 1)[1].splitlines()
    assert all(line.startswith("  ") for line in tail), tail  # nothing after the examples
    comments = [line.strip() for line in tail if line.strip().startswith("#")]
    commands = [line.strip() for line in tail if not line.strip().startswith("#")]
    assert commands and len(comments) == len(commands), tail  # each example says what it does
    return commands


@pytest.mark.parametrize("command", COMMANDS)
def test_every_command_has_examples_that_parse(command, capsys):
    parser = cli.build_parser()
    examples = help_examples(capsys, [command])
    ours = [line for line in examples if line.startswith("cartesian-lq ")]
    assert ours, examples
    for line in ours:
        argv, _ = split_ros_args(shlex.split(line)[1:])
        assert argv[0] == command, line  # the example is of this command
        parser.parse_args(argv)  # exits (and fails the test) on an option that is not there


def test_the_top_level_help_lists_every_command_and_examples(capsys):
    parser = cli.build_parser()
    for line in help_examples(capsys, []):
        argv = shlex.split(line)[1:]
        if "--help" not in argv:
            parser.parse_args(argv)
    assert cli.main(["--help"]) == 0
    text = capsys.readouterr().out
    listed = re.findall(r"^    ([a-z-]+) ", text, flags=re.MULTILINE)
    assert tuple(listed) == COMMANDS, listed  # each command module is a command, in order
    assert set(COMMANDS) >= {
        "robots",
        "paper",
        "track",
        "compare",
        "sweep",
        "tune",
        "ros",
        "franka",
    }
