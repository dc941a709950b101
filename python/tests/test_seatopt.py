"""Tests of the Python package against the `study` CLI and against independent arithmetic
(docs/design.md#14-python-and-cluster-runs): values equal `study evaluate`'s, signals equal `study simulate`'s signals.csv,
the Jacobian matches central differences of full simulations, bad input raises with the CLI's
messages, concurrent calls from threads agree, and a scipy run improves the reference seat
and writes a run record that the Rust type reads."""

import csv
import json
import os
import subprocess
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest

import seatopt
from seatopt import external

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def study_bin():
    """The `study` binary of this checkout (built by `cargo test --release`, else built here)."""
    path = Path(os.environ.get("SEATOPT_STUDY_BIN", ROOT / "target" / "release" / "study"))
    if not path.exists():
        subprocess.run(["cargo", "build", "--release", "--bin", "study"], cwd=ROOT, check=True)
    return str(path)


def cli(study_bin, *args):
    """Runs the CLI; returns (exit code, stdout, stderr)."""
    p = subprocess.run([study_bin, *args], capture_output=True, text=True)
    return p.returncode, p.stdout, p.stderr


@pytest.fixture(scope="module")
def sharp_d1():
    return seatopt.Case("sharp", "omega2", "d1")


@pytest.fixture(scope="module")
def sharp_d3():
    return seatopt.Case("sharp", "omega1", "d3")


def feasible_point(case, seed):
    """A seeded point inside the box, away from the reference seat."""
    lo, hi = case.bounds
    rng = np.random.default_rng(seed)
    return lo + rng.uniform(0.2, 0.8, case.dimension) * (hi - lo)


def rel(a, b):
    return abs(a - b) / abs(b)


def test_value_equals_cli_evaluate(study_bin, sharp_d3):
    x = feasible_point(sharp_d3, 1)
    code, out, err = cli(study_bin, "evaluate", "--bump", "sharp", "--criterion", "omega1",
                         "--variables", "d3", "--x", ",".join(repr(float(v)) for v in x), "--json")
    assert code == 0, err
    report = json.loads(out)
    assert rel(sharp_d3.value(x), report["value"]) <= 1e-12
    metrics = sharp_d3.metrics(x)
    for name in ("omega1", "omega2", "omega_ref", "a_w", "vdv", "peak_acc", "rms_acc"):
        assert rel(metrics[name], report[name]) <= 1e-12, name
    assert rel(sharp_d3.omega_ref(x), report["omega_ref"]) <= 1e-12
    assert sharp_d3.criterion == "omega1" and sharp_d3.variables == "d3"


def test_start_value_equals_cli_default(study_bin, sharp_d1):
    code, out, err = cli(study_bin, "evaluate", "--bump", "sharp", "--criterion", "omega2",
                         "--variables", "d1", "--json")
    assert code == 0, err
    assert rel(sharp_d1.value(sharp_d1.start), json.loads(out)["value"]) <= 1e-12
    lo, hi = sharp_d1.bounds
    assert sharp_d1.dimension == 15 and len(sharp_d1.names) == 15
    assert np.all(lo == 10.0) and np.all(hi == 4000.0) and np.all(sharp_d1.start == 1500.0)


def test_simulate_equals_cli_signals(study_bin, tmp_path):
    code, _, err = cli(study_bin, "simulate", "--bump", "smooth", "--seat-damping", "900",
                       "--out", str(tmp_path))
    assert code == 0, err
    r = seatopt.simulate("smooth", damping=900.0)
    with open(tmp_path / "signals.csv") as f:
        rows = list(csv.reader(f))
    header, data = rows[0], np.array(rows[1:], dtype=float)
    signal_names = [k for k in r if k not in ("criteria", "cpu_seconds")]
    assert signal_names == header
    for k, name in enumerate(header):
        # signals.csv holds 10 significant digits ({:.9e}): equal to half a unit of the 10th
        np.testing.assert_allclose(r[name], data[:, k], rtol=5.0001e-10, atol=0, err_msg=name)
    summary = json.loads((tmp_path / "summary.json").read_text())
    for name, v in summary["criteria"].items():
        assert rel(r["criteria"][name], v) <= 1e-12, name


def test_jacobian_matches_central_differences(sharp_d1):
    case = sharp_d1
    x = feasible_point(case, 2)
    jac = case.jacobian(x)
    assert jac.shape == (len(case.times), case.dimension)
    lo, hi = case.bounds
    grad = case.gradient(x)
    assert np.allclose(grad, jac.T @ omega2_signal_gradient(case, case.signal(x)), rtol=1e-10)
    for j in (2, 9):
        h = 1e-4 * (hi[j] - lo[j])
        xp, xm = x.copy(), x.copy()
        xp[j] += h
        xm[j] -= h
        sp = case.signal(xp)
        fp = case.value(xp)
        sm = case.signal(xm)
        fm = case.value(xm)
        central = (sp - sm) / (2 * h)
        assert np.linalg.norm(jac[:, j] - central) <= 1e-4 * np.linalg.norm(central), j
        assert np.linalg.norm(central) > 0
        assert abs(grad[j] - (fp - fm) / (2 * h)) <= 1e-4 * abs(grad[j]), j


def omega2_signal_gradient(case, a):
    """∇_a Ω2 written independently: Ω2 = (1/t_e) (∫ a⁴ dt)^{1/4}, trapezoidal rule."""
    t = case.times
    w = np.zeros_like(t)
    dt = np.diff(t)
    w[:-1] += dt / 2
    w[1:] += dt / 2
    s = np.sum(w * a**4)
    return (1.0 / t[-1]) * s ** (-0.75) * w * a**3


def test_wrong_length_raises_cli_message(study_bin, sharp_d3):
    code, _, err = cli(study_bin, "evaluate", "--bump", "sharp", "--criterion", "omega1",
                       "--variables", "d3", "--x", "1,2,3")
    assert code == 1
    with pytest.raises(seatopt.SeatoptError) as e:
        sharp_d3.value([1.0, 2.0, 3.0])
    assert err.strip() == f"error: {e.value}"
    assert "x has 3 values; variables d3 need 30" in str(e.value)
    with pytest.raises(ValueError):
        sharp_d3.jacobian(np.ones(29))


def test_out_of_bounds_raises_cli_message(study_bin, sharp_d1):
    x = sharp_d1.start
    x[4] = -5.0
    code, _, err = cli(study_bin, "evaluate", "--bump", "sharp", "--criterion", "omega2",
                       "--variables", "d1", "--x", ",".join(repr(float(v)) for v in x))
    assert code == 1
    with pytest.raises(seatopt.SeatoptError) as e:
        sharp_d1.value(x)
    assert err.strip() == f"error: {e.value}"
    # the penalised value takes the point and adds the exterior penalty of eq. 15
    assert sharp_d1.penalised_value(x) > sharp_d1.value(np.clip(x, *sharp_d1.bounds))


def test_unknown_bump_raises_cli_message(study_bin):
    code, _, err = cli(study_bin, "evaluate", "--bump", "bumpy")
    assert code != 0
    for call in (lambda: seatopt.Case("bumpy", "omega2", "d3"), lambda: seatopt.simulate("bumpy")):
        with pytest.raises(seatopt.SeatoptError) as e:
            call()
        assert str(e.value) == "unknown bump 'bumpy' (expected smooth, sharp or a .csv file)"
        assert str(e.value) in err


def test_missing_vehicle_raises_cli_message(study_bin, tmp_path):
    missing = str(tmp_path / "no-such-truck.toml")
    code, _, err = cli(study_bin, "simulate", "--vehicle", missing, "--out", str(tmp_path))
    assert code == 1
    with pytest.raises(seatopt.SeatoptError) as e:
        seatopt.simulate(vehicle=missing)
    assert err.strip() == f"error: {e.value}"
    assert missing in str(e.value)


def test_threads_agree_with_sequential_calls(sharp_d1):
    xs = [feasible_point(sharp_d1, s) for s in (3, 4)]
    sequential = [sharp_d1.value(x) for x in xs]
    with ThreadPoolExecutor(max_workers=2) as pool:
        parallel = list(pool.map(sharp_d1.value, xs))
    assert parallel == sequential
    assert sequential[0] != sequential[1]


def test_scipy_lbfgsb_improves_the_reference_seat(sharp_d1):
    before = sharp_d1.cost["simulation_equivalents"]
    record, run = external.run_method(sharp_d1, "scipy-lbfgsb", budget=20)
    assert record["criterion_start"] == pytest.approx(sharp_d1.value(sharp_d1.start), rel=1e-14)
    assert record["criterion_best"] < 0.99 * record["criterion_start"]
    x = np.asarray(record["x_best"])
    lo, hi = sharp_d1.bounds
    assert np.all(x >= lo) and np.all(x <= hi)
    assert sharp_d1.value(x) == record["criterion_best"]
    assert 20 <= record["evaluations"] <= sharp_d1.cost["simulation_equivalents"] - before
    assert record["termination"] == "SimulationBudgetSpent"
    best = [h["best_criterion"] for h in record["history"]]
    assert best == sorted(best, reverse=True) and best[-1] == record["criterion_best"]
    assert len(run.omega_ref_trajectory) == len(record["history"])
    seatopt.check_run_record(json.dumps(record))
    with pytest.raises(seatopt.SeatoptError, match="not a run record"):
        seatopt.check_run_record(json.dumps({**record, "termination": "Finished"}))


def test_external_writes_run_files_of_the_study(tmp_path, capsys):
    # The paper study with the protocol's 3 starts (the built-in one runs from the reference).
    paper = (ROOT / "studies" / "paper.toml").read_text()
    assert "\nstarts = 1\n" in paper
    study = tmp_path / "paper-3-starts.toml"
    study.write_text(paper.replace("\nstarts = 1\n", "\nstarts = 3\n"))
    args = ["--study", str(study), "--budget", "2", "--cases", "smooth-omega2-d1",
            "--methods", "scipy-powell", "--out", str(tmp_path)]
    external.main(args)
    path = tmp_path / "runs" / "smooth-omega2-d1-scipy-powell.json"
    text = path.read_text()
    seatopt.check_run_file(text)
    run = json.loads(text)
    assert run["id"] == "smooth-omega2-d1-scipy-powell"
    assert run["spec"] == {"case": {"bump": "smooth", "criterion": "omega2", "variables": "d1"},
                           "optimiser": "scipy-powell", "start": 0}
    assert run["key"] == seatopt.run_key(str(study), 2.0) and "budget=2 " in run["key"]
    # The key names the integrator and the starts, whose hypercube points differ with --quick.
    assert "integrator=etdrk4-substeps" in run["key"] and " starts=3" in run["key"]
    # The study's stopping rules are part of the key (studies/paper.toml's optimiser_settings).
    assert "nelder-mead:[max_restarts=2,relative_sd_tolerance=0.000001]" in run["key"]
    assert " starts=1" in seatopt.run_key(str(study), 2.0, quick=True)
    assert " starts=1" in seatopt.run_key(None, 2.0)
    case = seatopt.Case("smooth", "omega2", "d1")
    x = np.asarray(run["record"]["x_best"])
    assert run["record"]["criterion_best"] == case.value(x)
    assert run["metrics_after"]["omega_ref"] == case.omega_ref(x) == run["record"]["omega_ref_after"]
    assert run["signal_after"] == list(case.signal(x))
    assert len(run["omega_ref_trajectory"]) == len(run["record"]["history"])
    with pytest.raises(seatopt.SeatoptError, match="not a run file"):
        seatopt.check_run_file(text.replace('"metrics_after"', '"metrics_later"'))
    # The protocol's other starts (this study has 3): the case's Latin-hypercube points.
    case = seatopt.Case("smooth", "omega2", "d1")
    lo, hi = case.bounds
    points = []
    for k in (1, 2):
        other = json.loads((tmp_path / "runs" / f"smooth-omega2-d1-scipy-powell-lhs{k}.json").read_text())
        assert other["spec"]["start"] == k and other["id"].endswith(f"-lhs{k}")
        x0 = case.start_point(k, 3)
        assert other["record"]["criterion_start"] == case.value(x0)
        points.append((x0 - lo) / (hi - lo))
    # A 2-point Latin hypercube: in every coordinate, one point in each half of the box.
    a, b = points
    assert np.all((np.minimum(a, b) < 0.5) & (np.maximum(a, b) >= 0.5))
    assert np.array_equal(case.start_point(0, 3), case.start)
    capsys.readouterr()
    external.main(args)  # a rerun skips the finished runs
    assert capsys.readouterr().out == ""
    assert path.read_text() == text


def test_evaluate_policy_runs_the_committed_policy_beside_skyhook(tmp_path):
    policy = ROOT / "studies" / "policy.json"
    rows = seatopt.evaluate_policy(policy=str(policy), bump="smooth", criterion="omega1",
                                   speed_kmh=10.0, quick=True, folder=str(tmp_path))
    assert set(rows) == {"reference", "skyhook", "policy"}
    for row in rows.values():
        assert np.isfinite(row["criterion"]) and row["criterion"] > 0
        assert 0 < row["travel_m"] < 0.2
    # The policy is its own controller: its row does not depend on what else runs (the
    # design sets are now in tmp_path, so this second call reuses them).
    again = seatopt.evaluate_policy(policy=str(policy), bump="smooth", criterion="omega1",
                                    speed_kmh=10.0, quick=True, with_mpc=True, folder=str(tmp_path))
    assert "mpc" in again
    assert again["policy"]["criterion"] == rows["policy"]["criterion"]
    assert again["policy"]["criterion"] != rows["reference"]["criterion"]


def test_evaluate_policy_names_a_bad_policy_file(tmp_path):
    bad = tmp_path / "policy.json"
    bad.write_text('{"format": "other"}')
    with pytest.raises(seatopt.SeatoptError, match="policy.json"):
        seatopt.evaluate_policy(policy=str(bad), quick=True, folder=str(tmp_path))
