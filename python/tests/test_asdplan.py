"""The Python package against the command line: the same library, so the same numbers.

`asdplan eval` and `asdplan plan` are run from the binary cargo built (ASDPLAN_BIN, or
target/release/asdplan); the package is the one `pip install ./python` built.
"""

import json
import os
import subprocess
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import asdplan

ROOT = Path(__file__).resolve().parents[2]
BIN = os.environ.get("ASDPLAN_BIN", str(ROOT / "target" / "release" / "asdplan"))
FIXED = ROOT / "scenarios" / "paper-fixed.toml"
DEEP = ROOT / "scenarios" / "deep-route.toml"
DEPTH_REF = ROOT / "tests" / "data" / "depth"


def cli(*args, check=True):
    p = subprocess.run([BIN, *map(str, args)], capture_output=True, text=True)
    if check:
        assert p.returncode == 0, p.stderr
    return p


def random_paths(s, n, seed):
    rng = np.random.default_rng(seed)
    w, h = s.domain
    lo = np.array([0.0, 0.0] + ([0.0] if s.dims == 3 else []))
    hi = np.array([w, h] + ([s.depth_m] if s.dims == 3 else []))
    return lo + (hi - lo) * rng.random((n, s.control_points, s.dims))


def cli_eval(scenario, cps, tmp_path, backend="cpu"):
    f = tmp_path / "paths.json"
    f.write_text(json.dumps({"paths": cps.tolist()}))
    return json.loads(cli("eval", scenario, f, "--backend", backend).stdout)["results"]


def assert_same(got, want, rel=1e-12):
    assert len(got["reason"]) == len(want)
    for i, w in enumerate(want):
        assert got["reason"][i] == w["reason"], i
        assert bool(got["feasible"][i]) == w["feasible"], i
        for key in ("cost_s", "travel_time_s"):
            a, b = got[key][i], w[key]
            if b is None:
                assert np.isnan(a), (i, key, a)
            else:
                assert abs(a - b) <= rel * abs(b), (i, key, a, b)


def test_properties_say_what_the_file_holds():
    s = asdplan.Scenario.from_file(FIXED)
    assert (s.name, s.dims, s.control_points) == ("paper-fixed", 2, 12)
    assert s.domain == (100.0, 100.0) and s.start == (1.0, 1.0) and s.goal == (60.0, 80.0)
    assert s.depth_m is None and s.obstacles > 0 and s.vortices == 50
    assert abs(s.straight_distance_m - 1000.0 * np.hypot(59.0, 79.0)) < 1e-6
    d = asdplan.Scenario.from_file(DEEP)
    assert d.dims == 3 and d.depth_m == 500.0
    again = asdplan.Scenario.from_toml(FIXED.read_text(), str(FIXED))
    assert again.control_points == 12


def test_evaluate_equals_asdplan_eval(tmp_path):
    s = asdplan.Scenario.from_file(FIXED)
    cps = random_paths(s, 64, 1)
    # Straight lines too, some of them feasible.
    t = np.linspace(0, 1, s.control_points + 2)[1:-1, None]
    line = np.array(s.start) + t * (np.array(s.goal) - np.array(s.start))
    cps = np.concatenate([cps, line[None] + np.array([0.0, -3.0]), line[None]])
    got = s.evaluate(cps, backend="cpu")
    assert_same(got, cli_eval(FIXED, cps, tmp_path))
    assert set(got["reason"]) >= {"collision"}
    # A 3-D scenario: (P, m, 3), every reason of §19 among the Python reference's paths.
    s3 = asdplan.Scenario.from_file(DEPTH_REF / "reference.toml")
    paths = np.array(json.loads((DEPTH_REF / "reference.paths.json").read_text())["paths"])
    got = s3.evaluate(paths, backend="cpu")
    assert_same(got, cli_eval(DEPTH_REF / "reference.toml", paths, tmp_path))
    assert set(got["reason"]) == {None, "collision", "too_steep", "out_of_domain", "current_too_strong"}


def test_a_strided_view_gives_what_its_copy_gives():
    s = asdplan.Scenario.from_file(FIXED)
    cps = random_paths(s, 32, 2)
    fortran = np.asfortranarray(cps)
    every_other = np.repeat(cps, 2, axis=0)[::2]
    base = s.evaluate(cps, backend="cpu")
    # Plain lists are converted (a copy), with the same answers.
    for view in (fortran, every_other, cps.tolist()):
        got = s.evaluate(view, backend="cpu")
        assert got["reason"] == base["reason"]
        np.testing.assert_array_equal(got["travel_time_s"], base["travel_time_s"])
    # So are other dtypes: integers give what the same values in float64 give.
    ints = np.round(cps).astype(np.int64)
    a, b = s.evaluate(ints, backend="cpu"), s.evaluate(np.round(cps), backend="cpu")
    assert a["reason"] == b["reason"]
    np.testing.assert_array_equal(a["travel_time_s"], b["travel_time_s"])


def test_evaluate_genes_is_evaluate_of_the_schemes_points():
    s = asdplan.Scenario.from_file(FIXED)
    rng = np.random.default_rng(3)
    b = s.gene_bounds("asd")
    assert b.shape == (2 * s.control_points, 2) and (b[:, 0] <= b[:, 1]).all()
    genes = b[:, 0] + (b[:, 1] - b[:, 0]) * rng.random((16, b.shape[0]))
    got = s.evaluate_genes(genes, scheme="asd", backend="cpu")
    # The map (MODEL.md §7): point j at s_j metres from S on the bearing theta_j (from +y,
    # clockwise); the same points through evaluate give the same answers.
    r, th = genes[:, 0::2] / s.cell_size_m, genes[:, 1::2]
    pts = np.stack([s.start[0] + r * np.sin(th), s.start[1] + r * np.cos(th)], -1)
    want = s.evaluate(pts, backend="cpu")
    assert got["reason"] == want["reason"]
    np.testing.assert_allclose(got["travel_time_s"], want["travel_time_s"], rtol=1e-12)
    with pytest.raises(asdplan.EvaluationError, match=r"genes: expected an array of shape \(P, 24\)"):
        s.evaluate_genes(genes[:, :5])
    bad = genes.copy()
    bad[0, 0] = np.nan
    with pytest.raises(asdplan.EvaluationError, match="finite"):
        s.evaluate_genes(bad)


def without_wall_times(v):
    if isinstance(v, dict):
        return {k: without_wall_times(x) for k, x in v.items() if k != "wall_s"}
    if isinstance(v, list):
        return [without_wall_times(x) for x in v]
    return v


def test_plan_seed_1_equals_the_cli_bit_for_bit():
    s = asdplan.Scenario.from_file(FIXED)
    r = asdplan.plan(s, seed=1, backend="cpu")
    want = json.loads(cli("plan", FIXED, "--seed", "1", "--backend", "cpu", "--json", "--quiet").stdout)
    d = r.to_dict()
    assert r.best_cost_s == want["best_cost_s"]
    assert d["best_genes"] == want["best_genes"]
    assert d["control_points_cells"] == want["control_points_cells"]
    assert r.gap == want["gap"]
    # to_dict() is result.json: every field the same but the wall times.
    assert without_wall_times(d) == without_wall_times(want)
    np.testing.assert_array_equal(r.control_points, np.array(want["control_points_cells"]))
    path = np.array([[p["x_m"], p["y_m"], p["t_s"]] for p in want["path"]])
    np.testing.assert_array_equal(r.path, path)
    assert r.feasible and r.reason is None and r.depths_m is None


def test_a_3d_plan_has_depths():
    s = asdplan.Scenario.from_file(DEEP)
    r = asdplan.plan(s, seed=0, backend="cpu", budget=4000)
    assert r.control_points.shape == (s.control_points, 3)
    assert len(r.depths_m) == r.path.shape[0]
    assert r.gap["reference"] == "graph3d"


def test_mission_equals_the_cli():
    s = asdplan.Scenario.from_file(FIXED)
    m = asdplan.mission(s, s, replan_every_s=8000.0, backend="cpu", budget=3000, baseline=False)
    want = json.loads(
        cli("mission", FIXED, "--truth", FIXED, "--replan-every", "8000", "--budget", "3000",
            "--no-baseline", "--backend", "cpu", "--json", "--quiet").stdout
    )
    assert m.succeeded and m.executed_time_s == want["executed_time_s"]
    np.testing.assert_array_equal(m.track, np.array(want["track"]))
    assert m.once_executed_time_s == want["once"]["executed_time_s"]
    assert [p["control_points"] for p in m.plans] == [p["control_points"] for p in want["plans"]]
    d = m.to_dict()
    assert d["track"] == want["track"] and d["plans"] == want["plans"]
    assert m.track_depths_m is None


def test_bad_input_raises_with_the_cli_message(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("name = 1\n")
    p = cli("eval", bad, tmp_path / "none.json", check=False)
    assert p.returncode == 2
    message = p.stderr.strip().removeprefix("asdplan: error: ")
    with pytest.raises(asdplan.ScenarioError) as e:
        asdplan.Scenario.from_file(bad)
    assert str(e.value) == message
    with pytest.raises(asdplan.ScenarioError, match="cannot read the file"):
        asdplan.Scenario.from_file(tmp_path / "missing.toml")
    s = asdplan.Scenario.from_file(FIXED)
    with pytest.raises(asdplan.EvaluationError, match=r"shape \(P, 12, 2\)"):
        s.evaluate(np.zeros((3, 11, 2)))
    with pytest.raises(asdplan.EvaluationError, match="control_points: expected an array of numbers"):
        s.evaluate([["a"]])
    with pytest.raises(asdplan.EvaluationError, match="backend"):
        s.evaluate(np.zeros((1, 12, 2)), backend="tpu")
    with pytest.raises(asdplan.PlanError, match="algo"):
        asdplan.plan(s, algo="annealing")
    with pytest.raises(asdplan.PlanError, match=r"key `vehicle.speed_mps`: expected the forecast's"):
        asdplan.mission(asdplan.Scenario.from_file(DEEP), s, budget=1000)
    assert issubclass(asdplan.ScenarioError, asdplan.AsdplanError)


def test_the_gil_is_released_while_paths_are_evaluated():
    s = asdplan.Scenario.from_file(FIXED)
    cps = random_paths(s, 20000, 4)
    s.evaluate(cps[:10], backend="cpu")
    ticks = [0]
    done = threading.Event()

    def count():
        while not done.is_set():
            ticks[0] += 1
            time.sleep(0)

    t = threading.Thread(target=count)
    t.start()
    before = ticks[0]
    s.evaluate(cps, backend="cpu")
    during = ticks[0] - before
    done.set()
    t.join()
    # Holding the GIL, the counter could not move at all while Rust ran (~1 s here).
    assert during > 1000, during


def test_the_gpu_backend_agrees_with_the_cpu():
    s = asdplan.Scenario.from_file(FIXED)
    cps = random_paths(s, 96, 5)
    try:
        g = s.evaluate(cps, backend="gpu")
    except asdplan.EvaluationError as e:
        if os.environ.get("ASDPLAN_REQUIRE_GPU") == "1":
            raise
        pytest.skip(f"NO GPU ADAPTER: {e}")
    c = s.evaluate(cps, backend="cpu")
    assert g["reason"] == c["reason"]
    ok = ~np.isnan(c["travel_time_s"])
    np.testing.assert_allclose(g["travel_time_s"][ok], c["travel_time_s"][ok], rtol=1e-4)
    # The same evaluator (and its buffers) serves the next call.
    again = s.evaluate(cps, backend="gpu")
    np.testing.assert_array_equal(again["travel_time_s"], g["travel_time_s"])


EXAMPLES = ROOT / "python" / "examples"


def run_example(name, *args, cwd):
    p = subprocess.run(
        [os.sys.executable, str(EXAMPLES / name), *map(str, args)],
        capture_output=True, text=True, cwd=cwd,
    )
    assert p.returncode == 0, p.stderr
    return p.stdout


def test_the_differential_evolution_example_finds_a_feasible_path(tmp_path):
    pytest.importorskip("scipy")
    out = run_example("differential_evolution.py", "--maxiter", "15", "--popsize", "8",
                      "--backend", "cpu", cwd=tmp_path)
    assert "best travel time" in out and "asdplan's default plan" in out, out


def test_the_xarray_example_draws_the_plan_over_the_field(tmp_path):
    pytest.importorskip("xarray")
    pytest.importorskip("matplotlib")
    out = run_example("plot_plan_over_field.py", "--budget", "3000", "--out", tmp_path / "p.png",
                      cwd=tmp_path)
    assert (tmp_path / "p.png").stat().st_size > 10_000, out


ENSEMBLE = ROOT / "tests" / "data" / "ensemble"


def test_an_ensemble_gives_every_members_arrival(tmp_path):
    """MODEL.md §20 in the package: `members_s` column k is member k's file alone, the
    cost the objective of the row, `member` the first member a path fails in."""
    s = asdplan.Scenario.from_file(ENSEMBLE / "jet.toml")
    rng = np.random.default_rng(7)
    cps = np.stack([np.linspace([10, 8], [50, 32], 4)] * 64) + rng.normal(0, 4, (64, 4, 2))
    # Some head north across the jet, which member 3's is too strong for.
    cps[:8] = np.array([[6, 12], [6, 20], [7, 28], [30, 34]]) + rng.normal(0, 0.5, (8, 4, 2))
    r = s.evaluate(cps, backend="cpu", objective="worst")
    assert r["members_s"].shape == (64, 5)
    text = (ENSEMBLE / "jet.toml").read_text()
    head = text.split("[current.grid]")[0]
    for k in range(5):
        one = asdplan.Scenario.from_toml(
            head + f'[current.grid]\nfile = "jet-{k}.nc"\n', str(ENSEMBLE / "jet.toml")
        )
        alone = one.evaluate(cps, backend="cpu")
        np.testing.assert_array_equal(r["members_s"][:, k], alone["travel_time_s"])
    feasible = r["feasible"]
    assert feasible.any() and not feasible.all()
    np.testing.assert_array_equal(r["cost_s"][feasible], r["members_s"][feasible].max(axis=1))
    assert all((m is None) == f for m, f in zip(r["member"], feasible))
    with pytest.raises(asdplan.EvaluationError, match="not an ensemble"):
        asdplan.Scenario.from_file(FIXED).evaluate(np.full((1, 12, 2), 10.0), objective="mean")
    plan = asdplan.plan(s, budget=4000, objective="p50").to_dict()
    assert plan["ensemble"]["objective"] == "p50"
    assert len(plan["ensemble"]["arrival_s"]) == 5
