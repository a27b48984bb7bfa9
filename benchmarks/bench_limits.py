"""The QP solvers for the constrained step, on the step's own problems (cartesian_lq.limits).

For each arm a short default run is replayed with its middle joint driven into its
upper range limit (``bench_step.driven_states``) through a controller with
``limits="all"``; every QP the step solves is recorded (S', x*, Γ₂⁻¹, the bounds) and
then solved again, in turn, by

* daqp (dual active set) cold, and warm-started from the previous step's active set
  (``dual_start``, what ``cartesian_lq.limits.LimitQP`` does);
* proxsuite's dense ProxQP, built and solved per step (cold); updated and solved from
  the previous solution (``WARM_START_WITH_PREVIOUS_RESULT``, :func:`proxsuite_solver`
  with ``warm=True``) it segfaults in ``QP.update`` on these problems (proxsuite 0.8.0),
  so that variant is not run;
* qpsolvers' ``solve_qp`` with ``solver="daqp"`` and ``solver="proxqp"`` (its wrappers).

Median and p99 per solve [us] over all the recorded problems, and over the feasible
ones (the step relaxes the others) the largest difference of each solution from daqp's
cold one and the solves that failed. Run: ``python benchmarks/bench_limits.py [--json FILE]``.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import daqp
import numpy as np
import proxsuite
import qpsolvers

sys.path.insert(0, str(Path(__file__).parent))
from bench_step import controller_for, driven_states, machine_info, trajectory

import cartesian_lq as cl
from cartesian_lq.controller import servo_threads

ARMS = {"four_link_planar": "planar", "ur5": "pose", "panda": "pose"}


def record(name: str) -> list[dict[str, np.ndarray]]:
    """The QPs of a replay driven into a range limit, as (H, f, A, lower, upper) dicts."""
    arm = cl.load_arm(name)
    run = trajectory(arm, ARMS[name], 0.1)
    states = driven_states(run, (run.result.q, run.result.v))
    controller = controller_for(run, riccati="warm", iterations=2, limits="all")
    qp = controller._numpy.qp
    problems: list[dict[str, np.ndarray]] = []
    solve = qp.solve

    def recording(v, window, table):
        problems.append(
            dict(
                H=qp.S.copy(),
                f=qp.f.copy(),
                A=qp.B_inv.copy(),
                lower=qp.lower.copy(),
                upper=qp.upper.copy(),
            )
        )
        return solve(v, window, table)

    qp.solve = recording  # type: ignore[method-assign]
    for k, (q, v) in enumerate(zip(*states, strict=True)):
        controller.step_reference(q, v, run.reference.sample(k * controller.dt))
    return problems


def daqp_solver(warm: bool):
    state = {"dual": None}

    def solve(p):
        n = p["H"].shape[0]
        sense = np.zeros(2 * n, dtype=np.int32)
        x, _, flag, info = daqp.solve(
            p["H"],
            p["f"],
            p["A"],
            p["upper"],
            p["lower"],
            sense,
            primal_tol=1e-9,
            dual_start=state["dual"] if warm else None,
        )
        if warm:
            state["dual"] = np.array(info["lam"])
        return np.asarray(x), flag >= 1

    return solve


def box_and_rows(p):
    n = p["H"].shape[0]
    parts = (p["lower"][:n], p["upper"][:n], p["lower"][n:], p["upper"][n:])
    return tuple(np.array(part) for part in parts)


def proxsuite_solver(warm: bool):
    state: dict[str, object] = {"qp": None}

    def solve(p):
        n = p["H"].shape[0]
        lb, ub, l_rows, u_rows = box_and_rows(p)
        qp = state["qp"]
        if qp is None or not warm:
            qp = proxsuite.proxqp.dense.QP(n, 0, n, True)
            qp.settings.eps_abs = 1e-9
            qp.settings.verbose = False
            qp.init(p["H"], p["f"], None, None, p["A"], l_rows, u_rows, lb, ub)
            if warm:
                qp.settings.initial_guess = (
                    proxsuite.proxqp.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT
                )
                state["qp"] = qp
        else:
            qp.update(H=p["H"], g=p["f"], C=p["A"], l=l_rows, u=u_rows, l_box=lb, u_box=ub)
        qp.solve()
        ok = qp.results.info.status == proxsuite.proxqp.QPSolverOutput.PROXQP_SOLVED
        return np.array(qp.results.x), ok

    return solve


def qpsolvers_solver(solver: str):
    def solve(p):
        n = p["H"].shape[0]
        lb, ub, l_rows, u_rows = box_and_rows(p)
        G = np.vstack((p["A"], -p["A"]))
        h = np.concatenate((u_rows, -l_rows))
        x = qpsolvers.solve_qp(p["H"], p["f"], G, h, lb=lb, ub=ub, solver=solver)
        return (np.full(n, np.nan) if x is None else np.asarray(x)), x is not None

    return solve


SOLVERS = {
    "daqp (cold)": lambda: daqp_solver(False),
    "daqp (warm active set)": lambda: daqp_solver(True),
    "proxsuite dense (cold)": lambda: proxsuite_solver(False),
    # "proxsuite dense (warm)": proxsuite_solver(True) segfaults in QP.update on these
    # problems (proxsuite 0.8.0, the second call; init + solve alone run): not measured
    "qpsolvers daqp": lambda: qpsolvers_solver("daqp"),
    "qpsolvers proxqp": lambda: qpsolvers_solver("proxqp"),
}


def bench(name: str, repeats: int) -> list[dict[str, object]]:
    problems = record(name)
    cold = [daqp_solver(False)(p) for p in problems]
    feasible = [ok for _, ok in cold]
    rows = []
    for label, make in SOLVERS.items():
        times, errors, failures = [], [], 0
        for _ in range(repeats):
            solve = make()
            for p, (expected, ok_expected) in zip(problems, cold, strict=True):
                start = time.perf_counter()
                x, ok = solve(p)
                times.append(time.perf_counter() - start)
                if not ok_expected:  # infeasible: the step relaxes it (not timed here)
                    continue
                failures += not ok
                scale = max(1.0, float(np.max(np.abs(expected))))
                errors.append(float(np.max(np.abs(x - expected))) / scale)
        row = {
            "arm": name,
            "nv": problems[0]["H"].shape[0] if problems else 0,
            "solver": label,
            "problems": len(problems),
            "infeasible": feasible.count(False),
            "median_us": float(np.median(times) * 1e6),
            "p99_us": float(np.percentile(times, 99) * 1e6),
            "max_relative_difference": float(np.nanmax(errors)) if errors else None,
            "failures": failures,
        }
        print(
            f"{name:18s} {label:24s} median {row['median_us']:8.1f} us  p99 "
            f"{row['p99_us']:8.1f} us  diff {row['max_relative_difference']:.1e}  "
            f"failed {failures}",
            flush=True,
        )
        rows.append(row)
    return rows


def markdown(rows: list[dict[str, object]]) -> str:
    lines = [
        "| arm | nv | solver | QPs (infeasible) | median [us] | p99 [us] | max rel. diff. | "
        "failed |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['arm']} | {r['nv']} | {r['solver']} | {r['problems']} ({r['infeasible']}) | "
            f"{r['median_us']:.1f} | {r['p99_us']:.1f} | {r['max_relative_difference']:.0e} | "
            f"{r['failures']} |"
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", type=Path, help="write the numbers to this file")
    parser.add_argument("--repeats", type=int, default=3, help="passes over the problems")
    parser.add_argument("--arms", nargs="*", default=list(ARMS))
    parser.add_argument("--table", type=Path, help="print the table of a JSON file and exit")
    args = parser.parse_args(argv)
    if args.table:
        print(markdown(json.loads(args.table.read_text())["rows"]))
        return 0
    with servo_threads(1):
        rows = [row for name in args.arms for row in bench(name, args.repeats)]
    report = {"command": " ".join(["python", *sys.argv]), "machine": machine_info(), "rows": rows}
    if args.json:
        args.json.write_text(json.dumps(report, indent=1))
    print(markdown(rows))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
