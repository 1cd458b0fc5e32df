"""`hapticloc report --out DIR` (or `python3 -m hapticloc.report --out DIR`): the paper's experiments over
several seeds through the module, every figure as a PNG, and DIR/index.html that shows them in the paper's
order with a caption each, the summary tables, the seeds and the parameters. Self-contained: images are files
beside index.html, no script, no network.

--quick runs a small configuration (fewer training scans, test swipes, particles and seeds) for tests."""
import argparse
import csv
import datetime
import html
import json
import math
import os
import shutil
import subprocess
import sys
import time

import numpy as np

import hapticloc
from hapticloc import figures as F

FIGURES = ("min_mean_error", "min_at", "window_mean_error", "pre_contact_mean_error", "post_contact_mean_error",
           "final_mean_error", "prior_mean_error", "window_mean_variance")


def progress(msg):
    if sys.stderr.isatty():
        sys.stderr.write("\r\033[K" + msg)
        sys.stderr.flush()


def aggregate_curves(curves, test_swipes, bin_width):
    """Per position bin over seeds: mean, min and max of the mean error and variance. Bins need half the test
    swipes in a seed to count there (evaluation.hpp's min_swipes_for)."""
    need = max(1, test_swipes // 2)
    bins = {}
    for c in curves:
        for i, pos in enumerate(c["position"]):
            if c["swipes"][i] < need:
                continue
            b = bins.setdefault(int(round(pos / bin_width)), {"mean_error": [], "mean_variance": []})
            b["mean_error"].append(c["mean_error"][i])
            b["mean_variance"].append(c["mean_variance"][i])
    keys = sorted(bins)
    out = {"position": np.array([k * bin_width for k in keys])}
    for key in ("mean_error", "mean_variance"):
        vals = [bins[k][key] for k in keys]
        out[key] = np.array([np.mean(v) for v in vals])
        out[key + "_min"] = np.array([np.min(v) for v in vals])
        out[key + "_max"] = np.array([np.max(v) for v in vals])
    out["seeds"] = np.array([len(bins[k]["mean_error"]) for k in keys])
    return out


def run_feature(feature, cfg):
    runs = []
    for seed in cfg["seeds"]:
        progress(f"report: {feature} seed {seed}: simulate, train, evaluate {len(cfg['models'])} models")
        sim = hapticloc.simulate(feature, seed, train_scans=cfg["train_scans"], test_swipes=cfg["test_swipes"])
        hmap = hapticloc.train(sim.train)
        ev = hapticloc.evaluate(hmap, sim.test, models=cfg["models"], seed=seed, particles=cfg["particles"],
                                bin_width=cfg["bin_width"])
        runs.append({"seed": seed, "sim": sim, "map": hmap, "evaluation": ev})
    return runs


def stat(values):
    v = [x for x in values if x is not None and math.isfinite(x)]
    if not v:
        return None
    return float(np.mean(v)), float(np.std(v)), len(v)


def fmt_stat(s, digits=3):
    if s is None:
        return "–"
    m, sd, n = s
    return f"{m:.{digits}f} ± {sd:.{digits}f}" if n > 1 else f"{m:.{digits}f}"


class Report:
    def __init__(self, out):
        self.out = out
        self.sections = []  # (title, intro, [(file, caption)])
        self.files = []

    def section(self, title, intro=""):
        self.sections.append((title, intro, []))

    def add(self, path, kind, caption):
        self.sections[-1][2].append((os.path.basename(path), kind, caption))
        self.files.append({"file": os.path.basename(path), "kind": kind,
                           "width": F.expected_pixels(kind)[0], "height": F.expected_pixels(kind)[1]})

    def path(self, name):
        return os.path.join(self.out, name)


def build(out, cfg):
    os.makedirs(out, exist_ok=True)
    t0 = time.time()
    results = {f: run_feature(f, cfg) for f in cfg["features"]}
    rep = Report(out)
    agg = {}  # (feature, model) -> aggregated curve
    for f, runs in results.items():
        for m in cfg["models"]:
            agg[(f, m)] = aggregate_curves([r["evaluation"]["curves"][m] for r in runs], runs[0]["evaluation"]["test_swipes"],
                                           cfg["bin_width"])

    def has(m):
        return m in cfg["models"]

    seeds = ", ".join(map(str, cfg["seeds"]))
    band = f"the band is the range over seeds {seeds}" if len(cfg["seeds"]) > 1 else "one seed, no band"

    # Fig. 5: the training data.
    rep.section("Fig. 5 — the training data",
                "Each feature's haptic map is its training corpus: (state, measurement) pairs over the patch.")
    for f, runs in results.items():
        hmap = runs[0]["map"]
        p = F.fig5b_samples(hmap, rep.path(f"fig5b_{f}.png"), f"{f}: {len(hmap)} training states (seed {runs[0]['seed']})")
        rep.add(p, "map", f"<b>Fig. 5b, {f}.</b> Where the {len(hmap)} training samples lie in the material frame. "
                "Look for the parallel swipe lines, ~0.1 in apart, and the jitter that stiction and the material's shifts "
                "put on them.")
        prop = "prop.d_middle_thumb" if "prop.d_middle_thumb" in hmap.channels else next(
            c for c in hmap.channels if c.startswith("prop."))
        p = F.fig5_signal(hmap, prop, rep.path(f"fig5c_{f}.png"), f"{f}: {prop} (nearest sample, 0.02 in cells)")
        rep.add(p, "map", f"<b>Fig. 5c, {f}.</b> One proprioceptive signal ({prop}) over the state space, each 0.02 in "
                "cell taking the nearest sample's value. Look for the largest response where the middle fingertip rides "
                "over the feature, and horizontal streaks from swipes whose fingertip stayed on or slid off an edge.")
        tact = [c for c in hmap.channels if c.startswith("tact.middle_tip.")] or [c for c in hmap.channels if c.startswith("tact.")]
        if tact:
            col = [hmap.channels.index(c) for c in tact]
            ch = tact[int(np.argmax(hmap.measurements[:, col].std(axis=0)))]
            p = F.fig5_signal(hmap, ch, rep.path(f"fig5d_{f}.png"), f"{f}: {ch} (nearest sample)")
            rep.add(p, "map", f"<b>Fig. 5d, {f}.</b> One tactile signal ({ch}, the middle fingertip's channel of largest "
                    "spread) over the state space. Look for the strongest response on the feature's edges rather than on "
                    "top, aligned with Fig. 5c.")

    # Fig. 6a-c: neighbourhood means.
    rep.section("Fig. 6 (a)–(c) — neighbourhood means of the pairwise distances",
                "Eq. 4: the mean of each proprioceptive channel over the k = 30 nearest training states, on a 0.02 in grid.")
    for f, runs in results.items():
        hmap = runs[0]["map"]
        model = hapticloc.make_model(hmap, "proprio")
        p = F.fig6_means(model, hmap, rep.path(f"fig6abc_{f}.png"), f"{f}: Eq. 4 neighbourhood means (k = {hmap.k})")
        rep.add(p, "triple", f"<b>Fig. 6a–c, {f}.</b> The three pairwise fingertip distances, smoothed over 30 neighbours. "
                "Look for which finger the feature pushes: the middle finger moves away from both others, the index "
                "away from the thumb and towards the middle finger.")

    # Curves: 6d, 7.
    rep.section("Fig. 6 (d) and Fig. 7 — proprioception alone",
                f"Mean L2 error of the filter's mean over the test swipes against position along the swipe, aligned with "
                f"the feature centre (0; dashed: ± the feature radius); {band}.")
    if has("proprio"):
        for f in results:
            r = results[f][0]["evaluation"]["feature_radius"]
            p = F.fig_curves([("proprio", agg[(f, "proprio")], *F.MODEL_STYLE["proprio"])], rep.path(f"fig6d_{f}.png"),
                             f"{f}: proprio", radius=r)
            rep.add(p, "curve", f"<b>Fig. 6d, {f}.</b> Error with the pairwise distances only. Look for the early drop (the "
                    "filter learns it is <i>not</i> on the feature), the minimum just before the centre, and the error "
                    "growing again once the measurements stop being informative.")
        p = F.fig_curves([(f, agg[(f, "proprio")], *F.FEATURE_STYLE.get(f, ("grey", "-"))) for f in results],
                         rep.path("fig7.png"), "proprio: the three features")
        rep.add(p, "curve", "<b>Fig. 7.</b> Proprioception alone on each feature, centres aligned at 0. Look for the "
                "smallest error just before the centre for all three, and whether it stays low past the centre "
                "(informative over the feature's whole extent) or rises (a narrow feature, or a flat top).")

    # Fig. 8.
    rep.section("Fig. 8 — leading singular vectors of the tactile map",
                "Section III-D: Γ holds the Eq. 6 kNN mean of the middle fingertip's channels on a 0.02 in grid; its "
                "first left singular vectors, shown as images.")
    svd_rows = []
    for f, runs in results.items():
        hmap = runs[0]["map"]
        sensors = sorted({c.split(".")[1] for c in hmap.channels if c.startswith("tact.")})
        if not sensors:
            continue
        sensor = "middle_tip" if "middle_tip" in sensors else sensors[0]
        svd = hapticloc.tactile_svd(hmap, sensor=sensor, grid_step=cfg["svd_step"])
        svd_rows.append((f, sensor, svd["uncentred"]["values"], svd["uncentred"]["rank_energy"]))
        p = F.fig8_singular_vectors(svd, rep.path(f"fig8_{f}.png"), f"{f}: tact.{sensor}.* — first four singular vectors")
        rep.add(p, "quad", f"<b>Fig. 8, {f}.</b> The first four singular vectors of the smoothed tactile map. Look for the "
                "response concentrated on the feature's edges, each vector weighting a different part of the edge, and "
                "the faint structure in the featureless region the mixture model later exploits.")

    # Fig. 9.
    rep.section("Fig. 9 — adding tactile information", f"Proprioception alone vs. proprioception + tactile (Eq. 8); {band}.")
    if has("proprio") and has("proprio+tactile"):
        for f in results:
            r = results[f][0]["evaluation"]["feature_radius"]
            p = F.fig_curves([(m, agg[(f, m)], *F.MODEL_STYLE[m]) for m in ("proprio", "proprio+tactile")],
                             rep.path(f"fig9_{f}.png"), f"{f}: proprio vs proprio+tactile", radius=r)
            rep.add(p, "curve", f"<b>Fig. 9, {f}.</b> Look for the tactile model localizing earlier, while the fingertips "
                    "are only beginning to be pushed by the feature, and for where it does worse (edge neighbourhoods "
                    "whose measurements are bimodal, Fig. 10).")

    # Fig. 10.
    rep.section("Fig. 10 — bimodal neighbourhoods on an edge",
                "For states along a trajectory on which the middle fingertip skirts the feature's edge: the measurement "
                "of one tactile channel at each of the 30 nearest training states.")
    for f, runs in results.items():
        hmap = runs[0]["map"]
        tact = [c for c in hmap.channels if c.startswith("tact.middle_tip.")]
        if not tact or hmap.meta.get("feature_center") is None:
            continue
        col = [hmap.channels.index(c) for c in tact]
        ch = tact[int(np.argmax(hmap.measurements[:, col].std(axis=0)))]
        p = F.fig10_bimodality(hmap, ch, rep.path(f"fig10_{f}.png"), f"{f}: {ch} of the 30 nearest states")
        rep.add(p, "wide", f"<b>Fig. 10, {f}.</b> Away from the feature the 30 neighbours agree; where the fingertip "
                "meets the rim they split into two branches (it stayed on the edge in some training swipes and slid off "
                "in others). Look for the two branches: a single Gaussian fits them poorly, which motivates Eq. 9.")

    # Fig. 11.
    rep.section("Fig. 11 — the Gaussian mixture model (Eq. 9)", f"{band}.")
    if has("proprio+tactile") and has("proprio+tactile-gmm"):
        for f in results:
            r = results[f][0]["evaluation"]["feature_radius"]
            p = F.fig_curves([(m, agg[(f, m)], *F.MODEL_STYLE[m]) for m in ("proprio+tactile", "proprio+tactile-gmm")],
                             rep.path(f"fig11a_{f}.png"), f"{f}: single Gaussian vs mixture", radius=r)
            rep.add(p, "curve", f"<b>Fig. 11a, {f}.</b> Look for the mixture localizing earlier and integrating less error "
                    "after the fingertips leave the edge.")
    if has("proprio+tactile-gmm"):
        p = F.fig_curves([(f, agg[(f, "proprio+tactile-gmm")], *F.FEATURE_STYLE.get(f, ("grey", "-"))) for f in results],
                         rep.path("fig11b.png"), "proprio+tactile-gmm: the three features")
        rep.add(p, "curve", "<b>Fig. 11b.</b> The mixture on each feature. Look for low error <i>before</i> the fingers "
                "reach the feature (left of −radius): the model uses the featureless region's faint structure, i.e. it "
                "overfits the training material.")

    # Fig. 12.
    rep.section("Fig. 12 — on-feature / off-feature (Eq. 10–12)", f"Error (left) and particle variance (right); {band}.")
    if has("proprio+tactile-gmm") and has("proprio+tactile-gmm-onoff"):
        for f in results:
            r = results[f][0]["evaluation"]["feature_radius"]
            ms = ("proprio+tactile-gmm", "proprio+tactile-gmm-onoff")
            p = F.fig_curves([(m, agg[(f, m)], *F.MODEL_STYLE[m]) for m in ms], rep.path(f"fig12_{f}.png"),
                             f"{f}: mixture vs on/off-feature", keys=("mean_error", "mean_variance"), radius=r)
            rep.add(p, "curve2", f"<b>Fig. 12, {f}.</b> Look for the on/off model <i>not</i> localizing before contact, its "
                    "variance staying high until the fingers reach the feature (about −radius) and then dropping: the "
                    "signal that the estimate has become trustworthy.")

    # Every model, error and variance.
    rep.section("Every model — error and variance", f"All evaluated models on one axis per feature; {band}.")
    for f in results:
        r = results[f][0]["evaluation"]["feature_radius"]
        p = F.fig_curves([(m, agg[(f, m)], *F.MODEL_STYLE.get(m, ("grey", "-"))) for m in cfg["models"]],
                         rep.path(f"curves_{f}.png"), f"{f}: every model", keys=("mean_error", "mean_variance"), radius=r)
        rep.add(p, "curve2", f"<b>{f}, every model.</b> Mean error (left) and mean particle variance (right). Look for which "
                "model is lowest where, and whether low error comes with low variance (a filter that knows it is right).")

    # Beyond the paper.
    model_name = "proprio+tactile-gmm" if has("proprio+tactile-gmm") else cfg["models"][0]
    rep.section("Beyond the paper — the particle cloud and one measurement's likelihood",
                f"Model {model_name}, seed {cfg['seeds'][0]}, {cfg['particles']} particles.")
    for f, runs in results.items():
        hmap, test = runs[0]["map"], runs[0]["sim"].test
        swipes = np.unique(test.swipe)
        sw = swipes[len(swipes) // 2]
        rows = np.flatnonzero(test.swipe == sw)
        run = hapticloc.localize(hmap, test, model=model_name, seed=cfg["seeds"][0], particles=cfg["particles"],
                                 particles_every=1)
        frames = [int(rows[int(round(i))]) for i in np.linspace(0, len(rows) - 1, 6)]
        tact = [c for c in hmap.channels if c.startswith("tact.middle_tip.")]
        bgch = tact[0] if tact else hmap.channels[0]
        p = F.fig_particle_strip(hmap, bgch, run, test, frames, rep.path(f"particles_{f}.png"),
                                 f"{f}: test swipe {sw}, particles over the haptic map ({bgch})")
        rep.add(p, "strip", f"<b>{f}: the particle cloud as one swipe proceeds</b> (six frames, start to end, left to right then top to bottom), over the "
                "nearest-sample map of one tactile channel; marker size is the particle's weight; green × the ground truth, "
                "red + the estimate. Look for the cloud spreading over the prior, collapsing as the fingers reach the "
                "feature, and the 13 % re-drawn particles that keep exploring.")
        step = max(1, len(rows) // 40)
        p = F.fig_particle_gif(hmap, bgch, run, test, [int(r) for r in rows[::step]], rep.path(f"particles_{f}.gif"),
                               f"{f}: test swipe {sw}")
        rep.add(p, "gif", f"<b>{f}: the same swipe animated</b> (every {step}th row). Look for the moment the cloud "
                "collapses onto the truth, and whether it stays there after the fingers leave the feature.")
        centre = np.array(hmap.meta["feature_center"])
        i = int(rows[np.argmin(np.linalg.norm(test.state[rows] - (centre - np.array([0.3, 0.0])), axis=1))])
        model = hapticloc.make_model(hmap, model_name)
        p = F.fig_loglik_field(model, test.z[i], test.state[i], rep.path(f"loglik_{f}.png"),
                               f"{f}: log p(z | x), {model_name}, test row {i}")
        rep.add(p, "map", f"<b>{f}: the log-likelihood of one measurement over the state space</b> (a row 0.3 in before the "
                "centre; red × its true state). Look for how many separate regions explain the measurement equally well: "
                "that ambiguity is what the particle filter carries until later measurements resolve it.")

    run_tasks(rep, cfg)
    run_real_data(rep, cfg)

    write_html(rep, results, agg, svd_rows, cfg, time.time() - t0)
    with open(rep.path("figures.json"), "w") as fh:
        json.dump({"figures": rep.files, "config": {k: v for k, v in cfg.items()}}, fh, indent=1)
    progress("")
    return rep.path("index.html")


def _cli():
    """The hapticloc CLI that runs the tasks and the real-data example (`hapticloc report` sets it)."""
    cli = os.environ.get("HAPTICLOC_CLI") or shutil.which("hapticloc")
    return cli if cli and os.access(cli, os.X_OK) else None


def _run(argv):
    r = subprocess.run(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if r.returncode != 0:
        raise ValueError(f"{' '.join(argv)} failed ({r.returncode}): {r.stderr.strip()[-400:]}")
    return r.stdout


def _read_csv(path):
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def run_tasks(rep, cfg):
    """Section IV-B: both insertion tasks in closed loop (hapticloc task), success against the stopping threshold."""
    cli = _cli()
    rep.section("Section IV-B — the insertion tasks",
                "Each trial places the material anywhere in a 2 × 2 in square, swipes, and acts at the estimate once the "
                "particle covariance trace is below the threshold (docs/tasks.md). " +
                ("" if cli else "Not run: the hapticloc CLI was not found (HAPTICLOC_CLI)."))
    if not cli:
        return
    trials = 6 if cfg["quick"] else 40
    sweeps, rows = [], []
    # The sweep brackets each task's default threshold, tol^2 / ln(1 / (1 - 0.99)) (stopping_threshold in
    # insertion_task.cpp, the paper's tolerances 0.35 and 0.2 in): 0.4x, 1x and 2.5x of it.
    def sweep(tol):
        t = tol * tol / -math.log1p(-0.99)
        return ",".join(f"{f * t:.5g}" for f in (0.4, 1.0, 2.5))
    for task, thresholds in (("thumb-in-bump", sweep(0.35)), ("grommet", sweep(0.2))):
        progress(f"task {task}: {trials} trials")
        d = rep.path(os.path.join("tasks", task))
        os.makedirs(os.path.dirname(d), exist_ok=True)
        argv = [cli, "task", "--task", task, "--trials", str(trials), "--seed", str(cfg["seeds"][0]), "--out", d,
                "--thresholds", thresholds]
        if cfg["quick"]:
            argv += ["--particles", "600"]
        _run(argv)
        sweeps.append((task, _read_csv(os.path.join(d, "sweep.csv"))))
        with open(os.path.join(d, "summary.json")) as fh:
            rows.append((task, json.load(fh)))
    rep.task_rows = rows
    p = F.fig_task_tradeoff(sweeps, rep.path("tasks_tradeoff.png"),
                            f"insertion tasks: {trials} trials each, seed {cfg['seeds'][0]}")
    rep.add(p, "curve2", "<b>The tasks' trade-off.</b> Left: success rate with its Wilson 95 % interval at each stopping "
            "threshold; right: the median simulated time until the hand acts. Look for the threshold below which "
            "success no longer improves while the time to act keeps growing: the paper's stopping rule at work "
            "(thumb-in-bump tolerance 0.35 in, grommet 0.2 in).")


def run_real_data(rep, cfg):
    """The real sensor (docs/real-data.md): import, train with the paper's defaults, fit, evaluate pass 5."""
    cli = _cli()
    src = os.environ.get("HAPTICLOC_SOURCE_DIR", "")
    data = os.path.join(src, "data", "eflesh-spatial-resolution")
    importer = os.path.join(src, "examples", "eflesh", "import_eflesh.py")
    ok = cli and os.path.isdir(data) and os.path.isfile(importer)
    rep.section("A real sensor — the eFlesh indentation grid",
                "A soft magnetic skin pressed on a 1 mm grid (data/eflesh-spatial-resolution, MIT licence): passes 1–4 "
                "train, pass 5 is the test log; no feature, so the curves are indexed by step (docs/real-data.md). " +
                ("" if ok else "Not run: the recording or the hapticloc CLI was not found (HAPTICLOC_SOURCE_DIR, "
                               "HAPTICLOC_CLI)."))
    if not ok:
        return
    progress("real data: import, train, fit, evaluate")
    d = rep.path("real-data")
    os.makedirs(d, exist_ok=True)
    _run([sys.executable, importer, "--data", data, "--out", d, "--channels", "baseline"])
    _run([cli, "train", "--corpus", os.path.join(d, "train.csv"), "--out", os.path.join(d, "default.hlmap")])
    fit = [cli, "fit", "--corpus", os.path.join(d, "train.csv"), "--out", os.path.join(d, "fitted.hlmap")]
    if cfg["quick"]:
        fit += ["--rows-per-fold", "100", "--swipes-per-fold", "4"]
    _run(fit)
    models = ["tactile", "tactile-gmm"]
    series, finals = [], []
    for which, ls in (("default", "--"), ("fitted", "-")):
        out = os.path.join(d, "eval-" + which)
        _run([cli, "evaluate", "--map", os.path.join(d, which + ".hlmap"), "--log", os.path.join(d, "test.csv"),
              "--out", out, "--models", ",".join(models), "--seed", str(cfg["seeds"][0])])
        with open(os.path.join(out, "summary.json")) as fh:
            summary = json.load(fh)
        scale = 25.4 if summary.get("length_unit", "inch") in ("inch", "in") else 1.0
        curve = _read_csv(os.path.join(out, "step_curve.csv"))
        for m, colour in zip(models, ("tab:blue", "tab:red")):
            pts = [(float(r["step"]), scale * float(r["mean_error"])) for r in curve if r["model"] == m]
            series.append((f"{m}, {which} parameters", [a for a, _ in pts], [b for _, b in pts], colour, ls))
            finals.append((m, which, scale * summary["models"][m]["final_mean_error"]))
    rep.real_rows = finals
    p = F.fig_step_curves(series, rep.path("real_data_steps.png"), "eFlesh pass 5: mean error against the step", "mm")
    rep.add(p, "wide", "<b>The real sensor, default vs fitted parameters.</b> Mean error over pass 5's 31 sweeps against "
            "the step within the sweep, for the paper's parameters (dashed) and those `hapticloc fit` chose on passes "
            "1–4 (solid). Look for the fitted curves ending lower: the paper's values were tuned for another robot, "
            "material and sensor. The grid pitch is 1 mm.")


def write_html(rep, results, agg, svd_rows, cfg, wall):
    e = html.escape
    parts = ["<!DOCTYPE html><html><head><meta charset='utf-8'><title>hapticloc report</title><style>",
             "body{font-family:sans-serif;max-width:1500px;margin:1em auto;padding:0 1em;color:#222}",
             ".figs{display:flex;flex-wrap:wrap;gap:1.5em;align-items:flex-start}",
             "figure{margin:0.5em 0 1.5em 0;max-width:100%}figcaption{max-width:min(100%,900px);font-size:0.9em}"
             "img{max-width:100%;height:auto;border:1px solid #ddd}",
             "table.settings td{text-align:left}td{white-space:nowrap}",
             "table{border-collapse:collapse;font-size:0.85em;margin:0.5em 0 1.5em 0}td,th{border:1px solid #ccc;padding:2px 6px;"
             "text-align:right}th{background:#f0f0f0}td:first-child,th:first-child{text-align:left}",
             "</style></head><body>",
             "<h1>hapticloc — localizing features in flexible materials by touch</h1>",
             "<p>Platt, Permenter, Pfeiffer, <i>Using Bayesian filtering to localize flexible materials during "
             "manipulation</i>, reproduced on hapticloc's simulator. Every number and image below was computed by "
             f"hapticloc {e(hapticloc.__version__)} for this report.</p>"]
    # Settings.
    parts.append("<h2>Settings</h2><table class='settings'><tr><th>setting</th><th>value</th></tr>")
    rows = [("features", ", ".join(cfg["features"])), ("seeds", ", ".join(map(str, cfg["seeds"]))),
            ("models", ", ".join(cfg["models"])), ("training scans per run", cfg["train_scans"]),
            ("test swipes per run", cfg["test_swipes"]), ("particles", cfg["particles"]),
            ("process noise Q", "diag(0.0004) in²"), ("injected fraction", "0.13"), ("k (Eq. 4–7)", 30),
            ("model parameters", ", ".join(f"{k}={v}" for k, v in
                                           next(iter(results.values()))[0]["evaluation"]["params"].items())),
            ("curve bin width", f"{cfg['bin_width']} in"), ("quick mode", "yes" if cfg["quick"] else "no"),
            ("made", datetime.datetime.utcnow().strftime("%Y-%m-%d %H:%M UTC")), ("wall time", f"{wall:.0f} s"),
            ("command", cfg["command"])]
    for k, v in rows:
        parts.append(f"<tr><td>{e(str(k))}</td><td>{e(str(v))}</td></tr>")
    parts.append("</table>")
    # Summary tables.
    parts.append("<h2>Summary figures</h2><p>Mean ± standard deviation over the seeds (docs/evaluation.md defines each "
                 "figure; errors in inches, variance in in²).</p>")
    for f, runs in results.items():
        parts.append(f"<h3>{e(f)}</h3><table><tr><th>model</th>" + "".join(f"<th>{e(x)}</th>" for x in FIGURES) + "</tr>")
        for m in cfg["models"]:
            cells = [fmt_stat(stat([r["evaluation"]["models"][m].get(x) for r in runs]),
                              4 if "variance" in x else 3) for x in FIGURES]
            parts.append(f"<tr><td>{e(m)}</td>" + "".join(f"<td>{e(c)}</td>" for c in cells) + "</tr>")
        parts.append("</table>")
    if svd_rows:
        parts.append("<h3>Tactile SVD (Section III-D, first seed)</h3><table><tr><th>feature</th><th>sensor</th>"
                     "<th>singular values</th><th>energy rank (99 %)</th></tr>")
        for f, sensor, values, rank in svd_rows:
            parts.append(f"<tr><td>{e(f)}</td><td>{e(sensor)}</td><td>{e(', '.join(f'{v:.4g}' for v in values))}</td>"
                         f"<td>{rank}</td></tr>")
        parts.append("</table>")
    if getattr(rep, "task_rows", None):
        def pct(v):
            return "–" if v is None else f"{100 * v:.1f} %"

        parts.append("<h3>Insertion tasks (Section IV-B)</h3><table><tr><th>task</th><th>threshold (in²)</th><th>trials</th>"
                     "<th>success</th><th>95 % CI</th><th>coverage95</th><th>median time to act (s)</th></tr>")
        for task, sj in rep.task_rows:
            lo, hi = (sj.get("ci95") or [None, None])[:2]
            sec = (sj.get("seconds_to_stop") or {}).get("median")
            parts.append(f"<tr><td>{e(task)}</td><td>{sj.get('threshold')}</td><td>{sj.get('trials')}</td>"
                         f"<td>{pct(sj.get('success_rate'))}</td><td>[{pct(lo)}, {pct(hi)}]</td>"
                         f"<td>{pct(sj.get('coverage95'))}</td><td>{'–' if sec is None else f'{sec:.2f}'}</td></tr>")
        parts.append("</table>")
    if getattr(rep, "real_rows", None):
        parts.append("<h3>Real sensor (eFlesh, pass 5): final mean error</h3><table><tr><th>model</th><th>parameters</th>"
                     "<th>final mean error (mm)</th></tr>")
        for m, which, v in rep.real_rows:
            parts.append(f"<tr><td>{e(m)}</td><td>{e(which)}</td><td>{v:.3f}</td></tr>")
        parts.append("</table>")
    # Figures.
    for title, intro, figs in rep.sections:
        if not figs:
            continue
        parts.append(f"<h2>{e(title)}</h2><p>{e(intro)}</p><div class='figs'>")
        for name, kind, caption in figs:
            w, h = F.expected_pixels(kind)
            parts.append(f"<figure><img src='{e(name)}' width='{w}' height='{h}' alt='{e(name)}'>"
                         f"<figcaption style='width:{w}px'>{caption}</figcaption></figure>")
        parts.append("</div>")
    parts.append("</body></html>\n")
    with open(rep.path("index.html"), "w", encoding="utf-8") as fh:
        fh.write("\n".join(parts))


def main(argv=None):
    ap = argparse.ArgumentParser(prog="hapticloc report", description=__doc__.splitlines()[0])
    ap.add_argument("--out", required=True, help="directory for index.html and the figures (created)")
    ap.add_argument("--seeds", default=None, help="comma-separated run seeds (default 1,2,3; quick: 1,2)")
    ap.add_argument("--features", default="bump,snap,grommet")
    ap.add_argument("--models", default=",".join(hapticloc.PAPER_MODELS))
    ap.add_argument("--quick", action="store_true", help="small runs for tests: 2 training scans, 6 test swipes, "
                    "40 particles, seeds 1,2")
    args = ap.parse_args(argv)
    try:
        seeds = [int(s) for s in (args.seeds or ("1,2" if args.quick else "1,2,3")).split(",") if s]
    except ValueError:
        ap.error(f"--seeds: not a list of integers: {args.seeds}")
    if not seeds:
        ap.error("--seeds names no seed")
    models = [m for m in args.models.split(",") if m]
    for m in models:
        if m not in hapticloc.model_names():
            ap.error(f"--models: unknown model '{m}' (valid: {', '.join(hapticloc.model_names())})")
    cfg = {"features": [f for f in args.features.split(",") if f], "seeds": seeds, "models": models,
           "train_scans": 2 if args.quick else 6, "test_swipes": 6 if args.quick else 20,
           "particles": 40 if args.quick else 75, "bin_width": 0.05, "svd_step": 0.04 if args.quick else 0.02,
           "quick": args.quick, "command": " ".join(["hapticloc report"] + (argv if argv is not None else sys.argv[1:]))}
    try:
        path = build(args.out, cfg)
    except ValueError as ex:
        sys.stderr.write(f"hapticloc report: error: {ex}\n")
        return 2
    except OSError as ex:
        sys.stderr.write(f"hapticloc report: error: {ex}\n")
        return 3
    print(f"hapticloc report: {os.path.abspath(path)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
