"""The Python module gives the CLI's numbers at the same seed, documented shapes and dtypes, and exceptions
(never a crash) on bad input."""
import csv
import json
import re
import math
import os
import threading

import numpy as np
import pytest

import hapticloc
from conftest import run_cli


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    return {k: np.array([r[k] for r in rows]) for k in rows[0]}


# ---- corpus

def test_read_corpus_columns_are_typed_views_and_the_sidecar_a_dict(run_dir, test_log):
    c = test_log
    n = len(c)
    assert n > 0
    assert c.z.shape == (n, len(c.channels)) and c.z.dtype == np.float64
    assert c.hand.shape == (n, 2) and c.state.shape == (n, 2)
    assert c.scan.dtype == np.int64 and c.swipe.shape == (n,) and c.t.dtype == np.float64
    assert not c.z.flags.writeable and not c.z.flags.owndata  # a view of the library's buffer
    assert c.channels[0].startswith("prop.") and any(ch.startswith("tact.") for ch in c.channels)
    sc = c.sidecar
    assert isinstance(sc, dict) and sc["feature"] == "bump" and sc["unit"] == "inch"
    # The same values the CSV holds (full precision).
    raw = read_csv(run_dir / "test.csv")
    np.testing.assert_array_equal(c.t, raw["t"].astype(float))
    np.testing.assert_array_equal(c.column(c.channels[3]), raw[c.channels[3]].astype(float))
    np.testing.assert_array_equal(c.columns["hand_x"], raw["hand_x"].astype(float))
    assert len(np.unique(c.swipe)) == 20


def test_a_view_outlives_its_corpus(run_dir):
    z = hapticloc.read_corpus(str(run_dir / "test.csv")).z  # the corpus object is gone at once
    assert np.isfinite(z).all() and z.shape[0] > 0


def test_corpus_from_arrays_round_trips_through_a_file(tmp_path):
    rng = np.random.default_rng(0)
    z = rng.normal(size=(50, 3))
    hand = rng.uniform(size=(50, 2))
    c = hapticloc.Corpus.from_arrays(["prop.a", "prop.b", "tact.s.0"], z, hand, state=hand,
                                     swipe=np.repeat([0, 1], 25), sidecar={"unit": "inch", "feature": "dot"})
    p = tmp_path / "c.csv"
    c.write(str(p))
    back = hapticloc.read_corpus(str(p))
    np.testing.assert_array_equal(back.z, z)
    np.testing.assert_array_equal(back.state, hand)
    assert back.sidecar["feature"] == "dot"
    assert list(np.unique(back.swipe)) == [0, 1]


# ---- simulate, train, maps

def test_simulate_matches_the_cli_and_train_matches_its_map(run_dir, bump_map, tmp_path):
    sim = hapticloc.simulate("bump", 4, train_scans=2)
    disk = hapticloc.read_corpus(str(run_dir / "train.csv"))
    assert len(sim.train) == len(disk)
    np.testing.assert_allclose(sim.train.z, disk.z, rtol=1e-15, atol=0)
    np.testing.assert_allclose(sim.test.state, hapticloc.read_corpus(str(run_dir / "test.csv")).state, rtol=1e-15)
    m = hapticloc.train(sim.train)
    assert len(m) == len(bump_map) and m.channels == bump_map.channels and m.k == 30
    np.testing.assert_allclose(m.states, bump_map.states, rtol=1e-15)
    m.save(str(tmp_path / "m.hlmap"))
    again = hapticloc.load_map(str(tmp_path / "m.hlmap"))
    np.testing.assert_array_equal(again.measurements, m.measurements)
    assert again.meta["feature"] == "bump"
    b = m.bounds
    assert b["x_min"] < b["x_max"] and b["y_min"] < b["y_max"]


def test_nearest_returns_sorted_neighbours(bump_map):
    q = np.array([[1.0, 1.0], [0.5, 1.5]])
    idx, dist = bump_map.nearest(q, 30)
    assert idx.shape == (2, 30) and idx.dtype == np.int64 and dist.shape == (2, 30)
    assert np.all(np.diff(dist, axis=1) >= 0)
    np.testing.assert_allclose(np.linalg.norm(bump_map.states[idx[0]] - q[0], axis=1), dist[0], rtol=1e-12)


# ---- models

def test_log_likelihood_has_one_value_per_state_and_matches_the_cli_query(run_dir, bump_map, test_log):
    model = hapticloc.make_model(bump_map, "proprio+tactile")
    states = np.array([[1.0, 1.1], [0.3, 0.4], [1.9, 2.0]])
    ll = model.log_likelihood(states, test_log.z[60])
    assert ll.shape == (3,) and ll.dtype == np.float64 and np.isfinite(ll).all()
    # `hapticloc query --grid` over the same measurement: the same field.
    out = run_dir / "grid.csv"
    run_cli("query", "--map", run_dir / "map.hlmap", "--model", "proprio+tactile",
            "--measurement-row", f"{run_dir / 'test.csv'}:60", "--grid", 0.1, "--out", out)
    cli = read_csv(out)
    f = model.log_likelihood_grid(test_log.z[60], step=0.1)
    X, Y = np.meshgrid(f["x"], f["y"])
    np.testing.assert_allclose(X.ravel(), cli["x"].astype(float), atol=1e-6)
    np.testing.assert_allclose(Y.ravel(), cli["y"].astype(float), atol=1e-6)
    np.testing.assert_allclose(f["log_likelihood"].ravel(), cli["loglik"].astype(float), rtol=1e-5)
    assert model.params["k"] == 30 and model.params["state_grid"] == "auto"
    assert set(model.channels) <= set(bump_map.channels)


def test_grid_field_and_local_moments(bump_map, test_log):
    model = hapticloc.make_model(bump_map, "proprio+tactile")
    f = model.log_likelihood_grid(test_log.z[80], step=0.1)
    assert f["log_likelihood"].shape == (len(f["y"]), len(f["x"]))
    # The grid's values are the model's at the grid points.
    X, Y = np.meshgrid(f["x"], f["y"])
    direct = model.log_likelihood(np.column_stack([X.ravel(), Y.ravel()]), test_log.z[80])
    np.testing.assert_allclose(f["log_likelihood"].ravel(), direct, rtol=1e-12)
    mom = model.local_moments(np.array([[1.0, 1.0], [1.2, 1.0]]))
    assert mom, "proprio+tactile has local-Gaussian parts"
    for part in mom.values():
        d = len(part["channels"])
        assert part["mean"].shape == (2, d) and part["cov"].shape == (2, d, d)
        np.testing.assert_allclose(part["cov"][0], part["cov"][0].T)


# ---- the filter

def test_stepping_the_filter_reproduces_localize(run_dir, bump_map, test_log):
    """ParticleFilter stepped row by row (reset from swipe_seed at each swipe) == hapticloc.localize == the CLI."""
    seed = 7
    out = run_dir / "est.csv"
    run_cli("localize", "--map", run_dir / "map.hlmap", "--log", run_dir / "test.csv", "--out", out,
            "--model", "proprio", "--seed", seed)
    cli = read_csv(out)
    py = hapticloc.localize(bump_map, test_log, model="proprio", seed=seed)
    np.testing.assert_allclose(py["mean"][:, 0], cli["mean_x"].astype(float), rtol=1e-8)
    np.testing.assert_allclose(py["mean"][:, 1], cli["mean_y"].astype(float), rtol=1e-8)
    np.testing.assert_allclose(py["cov"][:, 2], cli["cov_yy"].astype(float), rtol=1e-8)
    np.testing.assert_allclose(py["ess"], cli["ess"].astype(float), rtol=1e-5)
    np.testing.assert_allclose(py["log_evidence"], cli["log_evidence"].astype(float), rtol=1e-8)
    np.testing.assert_array_equal(py["resampled"], cli["resampled"] == "1")
    assert py["mean"].shape == (len(test_log), 2) and py["resampled"].dtype == np.bool_

    # The same by hand.
    f = hapticloc.ParticleFilter(bump_map, model="proprio", seed=seed)
    prev = None
    means = []
    for i in range(len(test_log)):
        key = (test_log.scan[i], test_log.swipe[i])
        if key != prev:
            f.reset(hapticloc.swipe_seed(seed, *map(int, key)))
            u = np.zeros(2)
        else:
            u = test_log.hand[i] - test_log.hand[i - 1]
        prev = key
        e = f.step(u, test_log.z[i])
        means.append(e.mean)
    np.testing.assert_array_equal(np.array(means), py["mean"])


def test_filter_state_is_exposed_as_arrays(bump_map, test_log):
    f = hapticloc.ParticleFilter(bump_map, model=hapticloc.make_model(bump_map, "proprio"), particles=120, seed=3)
    p = f.particles
    assert p.shape == (120, 2) and p.dtype == np.float64 and not p.flags.owndata
    assert f.log_weights.shape == (120,)
    e = f.step([0.0, 0.0], test_log.z[0])
    assert not e.resampled  # first step after construction: from the prior
    e = f.step([0.01, 0.0], test_log.z[1])
    assert e.resampled and e.cov.shape == (2, 2) and e.mean.shape == (2,)
    w = np.exp(f.log_weights)
    assert w.sum() == pytest.approx(1.0)
    np.testing.assert_allclose(e.mean, w @ f.particles, rtol=1e-9)
    assert 1.0 <= e.ess <= 120.0 and math.isfinite(e.log_evidence)
    b = bump_map.bounds
    f.reset(5)
    assert (f.particles[:, 0] >= b["x_min"]).all() and (f.particles[:, 0] <= b["x_max"]).all()


def test_localize_snapshots_every_kth_particle_set(bump_map, test_log):
    r = hapticloc.localize(bump_map, test_log, model="proprio", seed=2, particles=30, particles_every=50)
    k = (len(test_log) + 49) // 50
    assert r["particles"].shape == (k, 30, 2) and r["log_weights"].shape == (k, 30)
    assert list(r["particle_rows"][:3]) == [0, 50, 100]
    np.testing.assert_allclose(np.exp(r["log_weights"]).sum(axis=1), 1.0)
    assert r["seed"] == 2 and r["model"] == "proprio"


def test_filters_in_two_threads_give_what_each_gives_alone(bump_map, test_log):
    # step() drops the GIL; two filters over one map (its model shared) must not disturb each other.
    def run(out):
        f = hapticloc.ParticleFilter(bump_map, seed=11)
        out.append([f.step([0.0, 0.0], test_log.z[i]).mean for i in range(40)])
    a, b = [], []
    ts = [threading.Thread(target=run, args=(x,)) for x in (a, b)]
    [t.start() for t in ts]
    [t.join() for t in ts]
    np.testing.assert_array_equal(np.array(a), np.array(b))


# ---- evaluate

def test_evaluate_gives_summary_json_and_curves_as_the_cli(run_dir, bump_map, test_log):
    models = ["proprio", "proprio+tactile-gmm"]
    run_cli("evaluate", "--map", run_dir / "map.hlmap", "--log", run_dir / "test.csv", "--out", run_dir / "eval",
            "--models", ",".join(models), "--seed", 3, "--quiet")
    cli = json.loads((run_dir / "eval" / "summary.json").read_text())
    py = hapticloc.evaluate(bump_map, str(run_dir / "test.csv"), models=models, seed=3)
    assert py["seed"] == 3 and py["test_swipes"] == 20 and py["feature"] == "bump"
    for m in models:
        for key, v in cli["models"][m].items():
            if key in ("filter_s", "updates_per_s"):
                continue  # wall-clock
            if v is None:
                assert py["models"][m][key] is None
            else:
                assert py["models"][m][key] == pytest.approx(v, rel=1e-9), (m, key)
        c = py["curves"][m]
        n = len(c["position"])
        assert n > 10 and all(c[k].shape == (n,) for k in c)
        assert c["steps"].dtype == np.int64 and np.all(np.diff(c["position"]) > 0)
    # The same from a Corpus object.
    again = hapticloc.evaluate(bump_map, test_log, models=["proprio"], seed=3)
    assert again["models"]["proprio"]["min_mean_error"] == py["models"]["proprio"]["min_mean_error"]


def test_a_fitted_map_s_values_are_used_as_by_the_cli(run_dir, test_log):
    # `hapticloc fit` (a small search) stores values in the map; the bindings use them unless given, as the CLI.
    fitted = run_dir / "fitted.hlmap"
    run_cli("fit", "--corpus", run_dir / "train.csv", "--out", fitted, "--models", "proprio",
            "--rows-per-fold", 60, "--swipes-per-fold", 2, "--steps-per-fold", 200)
    fmap = hapticloc.load_map(str(fitted))
    info = run_cli("info", fitted).stdout
    k = int(re.search(r"^\s*proprio\s+all\s+k\s+(\d+)\s", info, re.M).group(1))  # the k `fit` chose (group: all)
    assert hapticloc.make_model(fmap, "proprio").params["k"] == k
    assert hapticloc.make_model(fmap, "proprio", k=7).params["k"] == 7  # a given value overrides the map's
    run_cli("evaluate", "--map", fitted, "--log", run_dir / "test.csv", "--out", run_dir / "eval-fitted",
            "--models", "proprio", "--seed", 3, "--quiet")
    cli = json.loads((run_dir / "eval-fitted" / "summary.json").read_text())
    py = hapticloc.evaluate(fmap, test_log, models=["proprio"], seed=3)
    for key in ("final_mean_error", "min_mean_error", "window_mean_error"):
        assert py["models"]["proprio"][key] == pytest.approx(cli["models"]["proprio"][key], rel=1e-9), key


def test_tactile_svd_gives_images(bump_map):
    s = hapticloc.tactile_svd(bump_map, grid_step=0.05)
    assert s["left"].shape == (s["nx"] * s["ny"], 4)
    v = s["uncentred"]["values"]
    assert np.all(np.diff(v) <= 0) and v[0] > 0
    # The paper's form (centred, unit-norm channels): its squared singular values sum to the channel count.
    assert np.sum(s["standardized"]["values"] ** 2) == pytest.approx(len(s["channels"]), rel=1e-9)


# ---- errors are exceptions

def test_bad_files_raise_input_error_with_file_line_and_field(tmp_path):
    p = tmp_path / "bad.csv"
    p.write_text("scan,swipe,t,hand_x,hand_y,x,y,prop.a\n0,0,0,1,1,1,1,0.5\n0,0,0.1,1,1,1,1,oops\n")
    with pytest.raises(hapticloc.InputError) as e:
        hapticloc.read_corpus(str(p))
    assert isinstance(e.value, ValueError)
    assert e.value.file == str(p) and e.value.line == 3 and e.value.field == "prop.a"
    assert "bad.csv:3" in str(e.value)
    with pytest.raises(ValueError):
        hapticloc.read_corpus(str(tmp_path / "missing.csv"))
    (tmp_path / "m.hlmap").write_bytes(b"HAPTMAP\0garbage")
    with pytest.raises(hapticloc.InputError):
        hapticloc.load_map(str(tmp_path / "m.hlmap"))


def test_bad_arguments_raise_value_error(bump_map, test_log):
    z = test_log.z[0]
    with pytest.raises(ValueError, match="unknown model|valid"):
        hapticloc.make_model(bump_map, "no-such-model")
    with pytest.raises(ValueError, match="unknown parameter"):
        hapticloc.make_model(bump_map, "proprio", kk=3)
    with pytest.raises(ValueError, match="k ="):
        hapticloc.make_model(bump_map, "proprio", k=10 ** 9)
    model = hapticloc.make_model(bump_map, "proprio")
    with pytest.raises(ValueError, match=r"\[N, 2\]"):
        model.log_likelihood(np.zeros((3, 3)), z)
    with pytest.raises(ValueError, match="channels"):
        model.log_likelihood(np.zeros((3, 2)), z[:5])
    bad = z.copy()
    bad[0] = np.nan
    with pytest.raises(ValueError):
        model.log_likelihood(np.zeros((3, 2)), bad)
    with pytest.raises(ValueError, match="particles"):
        hapticloc.ParticleFilter(bump_map, particles=0)
    with pytest.raises(ValueError, match="inject_fraction"):
        hapticloc.ParticleFilter(bump_map, inject_fraction=2.0)
    with pytest.raises(ValueError, match="negligible_nats"):
        hapticloc.ParticleFilter(bump_map, negligible_nats=-1.0)
    f = hapticloc.ParticleFilter(bump_map)
    with pytest.raises(ValueError):
        f.step([0.0, 0.0, 0.0], z)
    with pytest.raises(ValueError):
        f.step([math.inf, 0.0], z)
    with pytest.raises(ValueError, match="models"):
        hapticloc.evaluate(bump_map, test_log, models=[])
    with pytest.raises(ValueError):
        hapticloc.simulate("no-such-feature", 1)
    with pytest.raises(ValueError, match="seed"):
        hapticloc.simulate("bump", -1)


def test_version_is_the_projects():
    assert hapticloc.__version__ == "0.1.0"
    assert hapticloc.model_names()[:4] == hapticloc.PAPER_MODELS


def test_the_docs_example_runs(capsys):
    """docs/python.md's example is runnable as written."""
    import pathlib
    import re
    text = (pathlib.Path(__file__).resolve().parents[2] / "docs" / "python.md").read_text()
    code = re.search(r"```python\n(.*?)```", text, re.S).group(1)
    exec(compile(code, "docs/python.md", "exec"), {})
    out = capsys.readouterr().out
    assert "error after the swipe:" in out and "particles (75, 2)" in out


def test_the_example_script_plots_the_error(run_dir, tmp_path):
    import pathlib
    import subprocess
    import sys
    script = pathlib.Path(__file__).resolve().parents[2] / "examples" / "localize_and_plot.py"
    out = tmp_path / "error.png"
    r = subprocess.run([sys.executable, str(script), str(run_dir / "train.csv"), str(run_dir / "test.csv"),
                        "--model", "proprio", "--out", str(out)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert "20 swipes" in r.stdout
    import matplotlib.image
    img = matplotlib.image.imread(str(out))
    assert img.shape[0] > 200 and img.shape[1] > 500 and img[..., :3].std() > 0.01  # not blank
