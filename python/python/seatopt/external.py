"""External optimisers under the study's protocol (docs/design.md#9-optimisers, #11-certified-optima-and-the-benchmark-protocol, #14-python-and-cluster-runs).

Runs scipy.optimize (L-BFGS-B with the package's Jacobian-based gradient, Powell, COBYLA,
SLSQP) and, where installed, nevergrad's NGOpt on the cases of a study, from the study's
starts (the reference seat and the case's seeded Latin-hypercube points, exactly the points
``compare-optimisers`` starts from), with the study's budget in simulation-equivalents, and
writes one run file per (case, start, optimiser) into ``OUT/runs/<run id>.json`` in the format of
``study compare-optimisers`` (``RunFile`` with its ``RunRecord``), atomically; a rerun skips
finished runs. CPU seconds are the process CPU time (``time.process_time``, all threads)
from the first objective call to the last, as the Rust executor counts thread CPU time of
the objective and the method; the case's construction (equilibrium and reference run) is
not counted, as in the Rust runs.

Every method works in variables scaled to [0, 1] by the bounds (x = lo + z (hi − lo)), as
the Rust methods do. The unpenalised criterion at feasible points is what is recorded; the
methods that may step outside the box see the penalised value (eq. 15).

    python -m seatopt.external --quick --out results --methods scipy-lbfgsb,scipy-powell
"""

import argparse
import json
import math
import os
import sys
import time

import numpy as np

from . import Case, SeatoptError, run_key, study_definition

METHODS = ("scipy-lbfgsb", "scipy-powell", "scipy-cobyla", "scipy-slsqp", "nevergrad-ngopt")


class BudgetSpent(Exception):
    """Raised inside the objective once the run's budget is spent."""


class TrackedRun:
    """The objective of one run in scaled variables, with budget, best point and history."""

    def __init__(self, case, budget):
        self.case = case
        self.budget = budget
        lo, hi = case.bounds
        self.lo, self.hi, self.span = lo, hi, hi - lo
        self.sims0 = case.cost["simulation_equivalents"]
        self.cpu0 = time.process_time()
        self.calls = 0
        self.best = math.inf
        self.x_best = None
        self.omega_best = math.nan
        self.history = []
        self.omega_ref_trajectory = []

    def spent(self):
        """Simulation-equivalents spent by this run."""
        return self.case.cost["simulation_equivalents"] - self.sims0

    def cpu_seconds(self):
        """Process CPU seconds since the run began."""
        return time.process_time() - self.cpu0

    def x_of(self, z):
        """Unscaled x of scaled z."""
        return self.lo + np.asarray(z, dtype=float) * self.span

    def _admit(self):
        if self.calls > 0 and self.spent() >= self.budget:
            raise BudgetSpent()
        self.calls += 1

    def _record(self, x, value, feasible):
        if feasible and value < self.best:
            self.best, self.x_best = value, x.copy()
            self.omega_best = self.case.omega_ref(x)  # the signal is cached: no simulation
        self.history.append(
            {
                "simulation_equivalents": self.spent(),
                "cpu_seconds": self.cpu_seconds(),
                "best_criterion": self.best,
            }
        )
        self.omega_ref_trajectory.append(self.omega_best)

    def feasible(self, x):
        """Whether x lies in the box."""
        return bool(np.all(x >= self.lo) and np.all(x <= self.hi))

    def fun(self, z):
        """Penalised criterion at scaled z (the unpenalised one inside the box)."""
        self._admit()
        x = self.x_of(z)
        f = self.case.penalised_value(x)
        self._record(x, f, self.feasible(x))
        return f

    def fun_and_grad(self, z):
        """Criterion and its gradient in scaled variables at z, projected onto the box."""
        self._admit()
        x = np.clip(self.x_of(z), self.lo, self.hi)
        g = self.case.gradient(x)
        f = self.case.value(x)  # the base run of the gradient is cached
        self._record(x, f, True)
        return f, g * self.span


def _scipy(method, run, z0):
    from scipy.optimize import minimize

    n = len(z0)
    bounds = [(0.0, 1.0)] * n
    big = 10**9
    if method == "scipy-lbfgsb":
        return minimize(run.fun_and_grad, z0, jac=True, method="L-BFGS-B", bounds=bounds,
                        options={"maxiter": big, "maxfun": big})
    if method == "scipy-slsqp":
        return minimize(run.fun_and_grad, z0, jac=True, method="SLSQP", bounds=bounds,
                        options={"maxiter": big})
    if method == "scipy-powell":
        return minimize(run.fun, z0, method="Powell", bounds=bounds,
                        options={"maxiter": big, "maxfev": big, "xtol": 1e-3})
    if method == "scipy-cobyla":
        # rhobeg 0.1 and the final radius 1e-3 as Hooke–Jeeves' initial and last step.
        return minimize(run.fun, z0, method="COBYLA", bounds=bounds,
                        options={"maxiter": big, "rhobeg": 0.1, "tol": 1e-3})
    raise ValueError(f"unknown method '{method}'")


def _ngopt(run, z0):
    import nevergrad as ng

    param = ng.p.Array(init=z0).set_bounds(0.0, 1.0)
    param.random_state.seed(0)
    opt = ng.optimizers.NGOpt(parametrization=param, budget=10**6)
    while True:
        cand = opt.ask()
        opt.tell(cand, run.fun(cand.value))


def nevergrad_available():
    """Whether nevergrad can be imported."""
    try:
        import nevergrad  # noqa: F401
    except ImportError:
        return False
    return True


def run_method(case, method, budget, start=None):
    """Runs `method` on `case` from `start` (default: the reference seat); returns (record,
    tracked run)."""
    start = case.start if start is None else np.asarray(start, dtype=float)
    run = TrackedRun(case, budget)
    z0 = (start - run.lo) / run.span
    iterations, termination = 0, None
    try:
        if method == "nevergrad-ngopt":
            _ngopt(run, z0)
        else:
            res = _scipy(method, run, z0)
            iterations = int(getattr(res, "nit", 0) or 0)
            message = str(res.message)
            termination = {"Converged": message} if res.success else {"SolverFailed": message}
    except BudgetSpent:
        termination = "SimulationBudgetSpent"
    except SeatoptError as e:
        if run.x_best is None:
            raise
        termination = {"ObjectiveFailed": str(e)}
    cpu = run.cpu_seconds()
    evaluations = run.spent()
    criterion_start = case.value(start)  # not counted: NGOpt's first point need not be the start
    before = case.omega_ref(start)
    after = case.omega_ref(run.x_best)
    record = {
        "optimiser": method,
        "x_best": [float(v) for v in run.x_best],
        "criterion_best": float(run.best),
        "criterion_start": float(criterion_start),
        "omega_ref_before": before,
        "omega_ref_after": after,
        "delta_percent": 0.0 if before == 0 else (before - after) / before * 100.0,
        "evaluations": evaluations,
        "cpu_seconds": cpu,
        "iterations": iterations,
        "termination": termination,
        "notes": ["external optimiser (python -m seatopt.external), variables scaled to [0, 1]"],
        "history": run.history,
    }
    return record, run


def case_id(case):
    """The study's case id, e.g. sharp-omega2-d3."""
    bump = os.path.splitext(os.path.basename(case["bump"]))[0]
    return f"{bump}-{case['criterion']}-{case['variables']}"


def write_json_atomic(path, value):
    """Writes JSON to a temporary file beside `path`, then renames it."""
    os.makedirs(os.path.dirname(path), exist_ok=True)
    tmp = f"{path}.tmp-{os.getpid()}"
    with open(tmp, "w") as f:
        json.dump(value, f, indent=2)
        f.write("\n")
    os.replace(tmp, path)


def run_id(spec, method, start):
    """The run id as `compare-optimisers` names it: sharp-omega2-d3-scp, …-scp-lhs2."""
    return f"{case_id(spec)}-{method}" + (f"-lhs{start}" if start else "")


def run_file(spec, key, case, record, trajectory, start=0, x0=None):
    """The run file of one finished run from start `start` at x0, as `study
    compare-optimisers` writes it."""
    x0 = case.start if x0 is None else x0
    return {
        "id": run_id(spec, record["optimiser"], start),
        "spec": {"case": spec, "optimiser": record["optimiser"], "start": start},
        "key": key,
        "record": record,
        "omega_ref_trajectory": trajectory,
        "names": case.names,
        "metrics_before": case.metrics(x0),
        "metrics_after": case.metrics(np.asarray(record["x_best"])),
        "signal_after": [float(v) for v in case.signal(np.asarray(record["x_best"]))],
    }


def comparison_table(out):
    """The optimiser comparison of every case in OUT/runs (Rust and external run files alike),
    as Markdown with the columns of tables.md: CPU s to 1 % of the best any run of the case
    found."""
    runs = []
    for name in sorted(os.listdir(os.path.join(out, "runs"))):
        if name.endswith(".json") and not name.startswith("reference-"):
            with open(os.path.join(out, "runs", name)) as f:
                runs.append(json.load(f))
    lines = ["| case | optimiser | final Ω_ref | Δ % | criterion | simulations | CPU s "
             "| CPU s to 1 % of best | termination |", "|---|---|---|---|---|---|---|---|---|"]
    keys = {r["key"] for r in runs}
    if len(keys) > 1:
        print(f"warning: the run files come from {len(keys)} different inputs: {sorted(keys)}", file=sys.stderr)
    for cid in sorted({case_id(r["spec"]["case"]) for r in runs}):
        mine = [r for r in runs if case_id(r["spec"]["case"]) == cid]
        best = min(r["record"]["criterion_best"] for r in mine)
        target = best + 0.01 * abs(best)
        for r in sorted(mine, key=lambda r: r["record"]["criterion_best"]):
            rec = r["record"]
            hit = next((h["cpu_seconds"] for h in rec["history"] if h["best_criterion"] <= target), None)
            term = rec["termination"] if isinstance(rec["termination"], str) else next(iter(rec["termination"]))
            lines.append(f"| {cid} | {r['spec']['optimiser']} | {rec['omega_ref_after']:.2f} | {rec['delta_percent']:.2f} "
                         f"| {rec['criterion_best']:.4f} | {rec['evaluations']:.0f} | {rec['cpu_seconds']:.1f} "
                         f"| {'—' if hit is None else f'{hit:.1f}'} | {term} |")
    return "\n".join(lines)


def parse_args(argv):
    p = argparse.ArgumentParser(prog="python -m seatopt.external", description=__doc__.split("\n\n")[0])
    p.add_argument("--study", help="study definition (TOML); default: the built-in paper study")
    p.add_argument("--quick", action="store_true", help="the study's quick budget")
    p.add_argument("--budget", type=float, help="budget per run, simulation-equivalents (overrides the study's)")
    p.add_argument("--out", default="results", help="results folder (run files go to OUT/runs)")
    p.add_argument("--methods", default=",".join(METHODS[:4]),
                   help=f"comma-separated, of {', '.join(METHODS)}")
    p.add_argument("--cases", help="comma-separated case ids (default: every case of the study)")
    p.add_argument("--table", action="store_true",
                   help="only print the comparison of every run file in OUT/runs (Rust and external)")
    return p.parse_args(argv)


def main(argv=None):
    args = parse_args(sys.argv[1:] if argv is None else argv)
    if args.table:
        print(comparison_table(args.out))
        return
    definition = json.loads(study_definition(args.study))
    budget = args.budget or (definition["quick_budget"] if args.quick else definition["budget"])
    key = run_key(args.study, budget, args.quick)
    methods = [m.strip() for m in args.methods.split(",") if m.strip()]
    for m in methods:
        if m not in METHODS:
            sys.exit(f"error: --methods: unknown method '{m}' (expected {', '.join(METHODS)})")
    if "nevergrad-ngopt" in methods and not nevergrad_available():
        print("nevergrad is not installed: skipping nevergrad-ngopt", file=sys.stderr)
        methods.remove("nevergrad-ngopt")
    specs = [{"bump": b, "criterion": c, "variables": v}
             for b in definition["bumps"] for c in definition["criteria"] for v in definition["variables"]]
    if args.cases:
        wanted = set(args.cases.split(","))
        specs = [s for s in specs if case_id(s) in wanted]
    manoeuvre = definition["manoeuvre"]
    if (manoeuvre["bump_distance"], manoeuvre["dx"]) != (1.0, 0.01):
        sys.exit("error: the study's manoeuvre sets bump_distance or dx; Case knows only step and duration")
    default_integrator = json.loads(study_definition(None))["manoeuvre"]["integrator"]
    if manoeuvre["integrator"] != default_integrator:
        sys.exit(f"error: the study's manoeuvre sets integrator = {manoeuvre['integrator']}; "
                 f"Case simulates with the default, {default_integrator}")
    starts = definition.get("quick_starts" if args.quick else "starts", 1)
    for spec in specs:
        case = None
        for start in range(starts):
            for method in methods:
                rid = run_id(spec, method, start)
                path = os.path.join(args.out, "runs", f"{rid}.json")
                if os.path.exists(path):
                    with open(path) as f:
                        if json.load(f).get("key") == key:
                            continue
                if case is None:
                    case = Case(spec["bump"], spec["criterion"], spec["variables"],
                                vehicle=definition.get("vehicle"), step=manoeuvre["step"],
                                duration=manoeuvre["duration"])
                x0 = case.start_point(start, starts)
                record, run = run_method(case, method, budget, x0)
                write_json_atomic(path, run_file(spec, key, case, record, run.omega_ref_trajectory,
                                                 start, x0))
                print(f"{rid}: Δ = {record['delta_percent']:.2f} %, "
                      f"criterion {record['criterion_start']:.4f} → {record['criterion_best']:.4f}, "
                      f"{record['evaluations']:.1f} simulations, {record['cpu_seconds']:.1f} CPU s "
                      f"({record['termination']})", flush=True)


if __name__ == "__main__":
    main()
