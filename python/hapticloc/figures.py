"""The paper's figures (and what it could not print) from the module's arrays, with matplotlib's Agg backend.

Every function draws one figure from data the library computed (a map, an evaluation, a localize run) and saves
it as a PNG of a fixed pixel size (FIGSIZES x DPI: no tight bounding box, so a test can check the size). Nothing
here computes a model: the numbers come from hapticloc."""
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

DPI = 100
FIGSIZES = {"map": (5.0, 4.2), "triple": (13.0, 4.2), "quad": (14.0, 3.8), "curve": (7.0, 4.2),
            "curve2": (12.0, 4.2), "strip": (12.0, 8.6), "wide": (8.0, 4.2), "gif": (5.0, 4.2)}

# One colour and line style per model, kept across figures (the paper's line styles where it names them).
MODEL_STYLE = {
    "proprio": ("tab:blue", ":"),
    "proprio+tactile": ("black", "-"),
    "proprio+tactile-gmm": ("tab:red", "-"),
    "proprio+tactile-gmm-onoff": ("tab:purple", "-"),
    "tactile": ("tab:olive", "--"),
    "tactile-gmm": ("tab:cyan", "--"),
}
FEATURE_STYLE = {"bump": ("tab:blue", "-"), "snap": ("tab:green", "--"), "grommet": ("black", ":")}


def expected_pixels(kind):
    w, h = FIGSIZES[kind]
    return int(round(w * DPI)), int(round(h * DPI))


def _save(fig, path):
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return path


def grid_over(bounds, step):
    """Cell centres of a regular grid over the map's bounds (Section III-A: 0.02 in cells)."""
    xs = np.arange(bounds["x_min"] + step / 2, bounds["x_max"], step)
    ys = np.arange(bounds["y_min"] + step / 2, bounds["y_max"], step)
    X, Y = np.meshgrid(xs, ys)
    return xs, ys, np.column_stack([X.ravel(), Y.ravel()])


def _extent(xs, ys):
    return [xs[0], xs[-1], ys[0], ys[-1]]


def _image(ax, fig, values, xs, ys, title, cmap="jet", label=None):
    im = ax.imshow(values.reshape(len(ys), len(xs)), origin="lower", extent=_extent(xs, ys), cmap=cmap,
                   aspect="equal", interpolation="nearest")
    ax.set_title(title, fontsize=9)
    ax.set_xlabel("x (in)")
    ax.set_ylabel("y (in)")
    cb = fig.colorbar(im, ax=ax, fraction=0.046, pad=0.04)
    if label:
        cb.set_label(label, fontsize=8)
    return im


def _feature_marks(ax, meta):
    c = meta.get("feature_center")
    r = meta.get("feature_radius")
    if c is not None and r is not None:
        ax.add_patch(plt.Circle(c, r, fill=False, ls="--", lw=0.8, color="white"))


# ---- Fig. 5 (b)-(d)

def fig5b_samples(hmap, path, title):
    fig, ax = plt.subplots(figsize=FIGSIZES["map"])
    s = hmap.states
    ax.scatter(s[:, 0], s[:, 1], s=0.6, c="k", marker=".", linewidths=0, alpha=0.5)
    ax.set_aspect("equal")
    ax.set_xlabel("x (in)")
    ax.set_ylabel("y (in)")
    ax.set_title(title, fontsize=9)
    fig.subplots_adjust(left=0.14, right=0.95, bottom=0.12, top=0.9)
    return _save(fig, path)


def nearest_grid(hmap, channel, step=0.02):
    """Each grid cell takes the measurement of the nearest training sample (as Fig. 5c, 5d)."""
    xs, ys, pts = grid_over(hmap.bounds, step)
    idx, _ = hmap.nearest(pts, 1)
    col = hmap.channels.index(channel)
    return xs, ys, hmap.measurements[idx[:, 0], col]


def fig5_signal(hmap, channel, path, title):
    xs, ys, v = nearest_grid(hmap, channel)
    fig, ax = plt.subplots(figsize=FIGSIZES["map"])
    _image(ax, fig, v, xs, ys, title, label=channel)
    fig.subplots_adjust(left=0.12, right=0.9, bottom=0.12, top=0.9)
    return _save(fig, path)


# ---- Fig. 6 (a)-(c): Eq. 4's neighbourhood means of the pairwise distances

def fig6_means(proprio_model, hmap, path, title, step=0.02):
    xs, ys, pts = grid_over(hmap.bounds, step)
    moments = proprio_model.local_moments(pts)
    part = next(iter(moments.values()))
    fig, axes = plt.subplots(1, len(part["channels"]), figsize=FIGSIZES["triple"])
    axes = np.atleast_1d(axes)
    for i, (ax, ch) in enumerate(zip(axes, part["channels"])):
        _image(ax, fig, part["mean"][:, i], xs, ys, f"({'abc'[i] if i < 3 else i}) {ch}", label="in")
    fig.suptitle(title, fontsize=10)
    fig.subplots_adjust(left=0.05, right=0.97, bottom=0.13, top=0.83, wspace=0.35)
    return _save(fig, path)


# ---- Fig. 8: leading singular vectors of the tactile map

def fig8_singular_vectors(svd, path, title):
    nx, ny = svd["nx"], svd["ny"]
    b = svd["bounds"]
    step = svd["grid_step"]
    xs = b["x_min"] + step / 2 + step * np.arange(nx)
    ys = b["y_min"] + step / 2 + step * np.arange(ny)
    n = svd["left"].shape[1]
    fig, axes = plt.subplots(1, n, figsize=FIGSIZES["quad"])
    axes = np.atleast_1d(axes)
    sv = svd["uncentred"]["values"]
    for i, ax in enumerate(axes):
        _image(ax, fig, svd["left"][:, i], xs, ys, f"u{i + 1} (sigma = {sv[i]:.3g})")
    fig.suptitle(title, fontsize=10)
    fig.subplots_adjust(left=0.04, right=0.98, bottom=0.14, top=0.82, wspace=0.4)
    return _save(fig, path)


# ---- Fig. 10: measurements of the 30 nearest states along an edge-skirting trajectory

def edge_trajectory(hmap, channel, k=30, n=120):
    """The thumb line along the swipe direction whose 30-neighbourhoods of `channel` spread most (the middle
    fingertip riding the feature's rim), from lines offset 0.3..1.2 feature radii from the centre."""
    meta = hmap.meta
    c = np.array(meta["feature_center"])
    r = float(meta["feature_radius"])
    sensor = channel.split(".")[1]
    off = np.array(meta.get("hand", {}).get("sensor_offsets", {}).get(sensor, [0.0, 0.0]))
    d = np.array(meta.get("swipe_direction", [1.0, 0.0]))
    normal = np.array([-d[1], d[0]])
    col = hmap.channels.index(channel)
    along = np.linspace(-2.0 * r, 2.0 * r, n)
    best = None
    for frac in np.linspace(0.3, 1.2, 10):
        for sign in (1.0, -1.0):
            tip = c + np.outer(along, d) + sign * frac * r * normal  # where the fingertip travels
            thumb = tip - off
            b = hmap.bounds
            inside = ((thumb[:, 0] > b["x_min"]) & (thumb[:, 0] < b["x_max"]) & (thumb[:, 1] > b["y_min"])
                      & (thumb[:, 1] < b["y_max"]))
            if inside.sum() < n // 2:
                continue
            idx, _ = hmap.nearest(thumb[inside], k)
            vals = hmap.measurements[idx, col]
            score = vals.std(axis=1).mean()
            if best is None or score > best[0]:
                best = (score, along[inside], thumb[inside], vals, frac * sign)
    return best


def fig10_bimodality(hmap, channel, path, title, k=30):
    best = edge_trajectory(hmap, channel, k)
    fig, ax = plt.subplots(figsize=FIGSIZES["wide"])
    if best is not None:
        _, along, _, vals, frac = best
        ax.plot(np.repeat(along, vals.shape[1]), vals.ravel(), ".", ms=2, color="tab:blue", alpha=0.6)
        ax.set_title(f"{title}\nfingertip line {frac:+.2f} feature radii from the centre", fontsize=9)
    ax.set_xlabel("position along the trajectory from the feature centre (in)")
    ax.set_ylabel(f"{channel} of the {k} nearest states")
    fig.subplots_adjust(left=0.12, right=0.97, bottom=0.13, top=0.86)
    return _save(fig, path)


# ---- Curves (Figs. 6d, 7, 9, 11, 12): mean over seeds with the seed-to-seed range as a band

def _curve(ax, agg, key, label, color, ls):
    if agg is None or len(agg["position"]) == 0:
        return
    ax.fill_between(agg["position"], agg[key + "_min"], agg[key + "_max"], color=color, alpha=0.18, lw=0)
    ax.plot(agg["position"], agg[key], color=color, ls=ls, lw=1.5, label=label)


def _curve_axes(ax, key, radius):
    ax.axvline(0.0, color="grey", lw=0.6)
    if radius:
        for x in (-radius, radius):
            ax.axvline(x, color="grey", lw=0.5, ls="--")
    ax.set_xlabel("position along the swipe from the feature centre (in)")
    ax.set_ylabel("mean L2 error (in)" if key == "mean_error" else "mean particle variance (in²)")
    ax.grid(alpha=0.3)


def fig_curves(series, path, title, keys=("mean_error",), radius=None):
    """series: [(label, aggregated curve, colour, line style)], curves from aggregate_curves."""
    kind = "curve" if len(keys) == 1 else "curve2"
    fig, axes = plt.subplots(1, len(keys), figsize=FIGSIZES[kind])
    axes = np.atleast_1d(axes)
    for ax, key in zip(axes, keys):
        for label, agg, color, ls in series:
            _curve(ax, agg, key, label, color, ls)
        _curve_axes(ax, key, radius)
        ax.legend(fontsize=7)
    fig.suptitle(title, fontsize=10)
    fig.subplots_adjust(left=0.09 if len(keys) == 1 else 0.07, right=0.98, bottom=0.13, top=0.88, wspace=0.25)
    return _save(fig, path)


# ---- The particle cloud over the haptic map as one swipe proceeds

def fig_particle_strip(hmap, channel, run, test, rows, path, title):
    xs, ys, bg = nearest_grid(hmap, channel, step=0.03)
    cols = (len(rows) + 1) // 2
    fig, axes = plt.subplots(2, cols, figsize=FIGSIZES["strip"])
    axes = np.atleast_1d(axes).ravel()
    prow = list(run["particle_rows"])
    t0 = test.t[rows[0]]
    for ax, row in zip(axes, rows):
        j = prow.index(row)
        ax.imshow(bg.reshape(len(ys), len(xs)), origin="lower", extent=_extent(xs, ys), cmap="gray",
                  aspect="equal", interpolation="nearest")
        p = run["particles"][j]
        w = np.exp(run["log_weights"][j])
        ax.scatter(p[:, 0], p[:, 1], s=4 + 400 * w / w.max() * 0.2, c="tab:orange", alpha=0.7, linewidths=0)
        ax.plot(*test.state[row], "x", color="lime", ms=9, mew=2, label="truth")
        ax.plot(*run["mean"][row], "+", color="red", ms=10, mew=2, label="estimate")
        ax.set_title(f"t = {test.t[row] - t0:.2f} s", fontsize=8)
        b = hmap.bounds
        ax.set_xlim(b["x_min"] - 0.3, b["x_max"] + 0.3)
        ax.set_ylim(b["y_min"] - 0.3, b["y_max"] + 0.3)
        ax.set_xticks([])
        ax.set_yticks([])
    axes[0].legend(fontsize=6, loc="lower left")
    fig.suptitle(title, fontsize=10)
    fig.subplots_adjust(left=0.01, right=0.99, bottom=0.02, top=0.9, wspace=0.05, hspace=0.12)
    return _save(fig, path)


def fig_particle_gif(hmap, channel, run, test, rows, path, title, fps=8):
    """The same as an animated GIF, one frame per given row (Pillow writer, as matplotlib ships it)."""
    from matplotlib.animation import FuncAnimation, PillowWriter
    xs, ys, bg = nearest_grid(hmap, channel, step=0.03)
    fig, ax = plt.subplots(figsize=FIGSIZES["gif"])
    ax.imshow(bg.reshape(len(ys), len(xs)), origin="lower", extent=_extent(xs, ys), cmap="gray", aspect="equal",
              interpolation="nearest")
    b = hmap.bounds
    ax.set_xlim(b["x_min"] - 0.3, b["x_max"] + 0.3)
    ax.set_ylim(b["y_min"] - 0.3, b["y_max"] + 0.3)
    ax.set_xlabel("x (in)")
    ax.set_ylabel("y (in)")
    cloud = ax.scatter([], [], s=6, c="tab:orange", alpha=0.7, linewidths=0)
    truth, = ax.plot([], [], "x", color="lime", ms=9, mew=2, label="truth")
    est, = ax.plot([], [], "+", color="red", ms=10, mew=2, label="estimate")
    ax.legend(fontsize=6, loc="lower left")
    prow = list(run["particle_rows"])
    t0 = test.t[rows[0]]
    fig.subplots_adjust(left=0.13, right=0.97, bottom=0.12, top=0.9)

    def frame(k):
        row = rows[k]
        j = prow.index(row)
        w = np.exp(run["log_weights"][j])
        cloud.set_offsets(run["particles"][j])
        cloud.set_sizes(3 + 60 * w / w.max())
        truth.set_data([test.state[row][0]], [test.state[row][1]])
        est.set_data([run["mean"][row][0]], [run["mean"][row][1]])
        ax.set_title(f"{title}\nt = {test.t[row] - t0:.2f} s", fontsize=8)
        return cloud, truth, est

    anim = FuncAnimation(fig, frame, frames=len(rows), blit=False)
    anim.save(path, writer=PillowWriter(fps=fps), dpi=DPI)
    plt.close(fig)
    return path


# ---- The log-likelihood field of one measurement

def fig_loglik_field(model, z, truth, path, title, step=0.02):
    f = model.log_likelihood_grid(z, step=step)
    ll = f["log_likelihood"]
    top = np.nanmax(ll[np.isfinite(ll)])
    shown = np.clip(np.where(np.isfinite(ll), ll, top - 60), top - 60, top)
    fig, ax = plt.subplots(figsize=FIGSIZES["map"])
    xs, ys = f["x"], f["y"]
    im = ax.imshow(shown, origin="lower", extent=_extent(xs, ys), cmap="viridis", aspect="equal")
    ax.plot(*truth, "x", color="red", ms=10, mew=2)
    cb = fig.colorbar(im, ax=ax, fraction=0.046, pad=0.04)
    cb.set_label("log p(z | x), clipped to 60 below the max", fontsize=7)
    ax.set_title(title, fontsize=9)
    ax.set_xlabel("x (in)")
    ax.set_ylabel("y (in)")
    fig.subplots_adjust(left=0.12, right=0.9, bottom=0.12, top=0.9)
    return _save(fig, path)


def fig_task_tradeoff(sweeps, path, title):
    """Section IV-B: success rate (Wilson 95 % interval) and median time to act against the stopping threshold.
    `sweeps`: [(task name, rows of sweep.csv as dicts)]."""
    def num(v):  # sweep.csv leaves a figure empty where no trial acted
        return float(v) if v not in (None, "") else float("nan")

    fig, (a, b) = plt.subplots(1, 2, figsize=FIGSIZES["curve2"])
    for (name, rows), colour in zip(sweeps, ("tab:blue", "tab:red", "tab:green", "tab:purple")):
        rows = sorted({num(r["threshold"]): r for r in rows}.values(), key=lambda r: num(r["threshold"]))
        t = np.array([num(r["threshold"]) for r in rows])
        s = np.array([num(r["success_rate"]) for r in rows])
        lo = np.array([num(r["ci95_lo"]) for r in rows])
        hi = np.array([num(r["ci95_hi"]) for r in rows])
        sec = np.array([num(r["seconds_median"]) for r in rows])
        a.errorbar(t, 100 * s, yerr=[100 * (s - lo), 100 * (hi - s)], marker="o", capsize=3, color=colour, label=name)
        b.plot(t, sec, marker="o", color=colour, label=name)
    for ax in (a, b):
        ax.set_xscale("log")
        ax.set_xlabel("stopping threshold: trace of the particle covariance (in²)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    a.set_ylabel("success (%), Wilson 95 % interval")
    a.set_ylim(0, 105)
    b.set_ylabel("median simulated time to act (s)")
    fig.suptitle(title)
    fig.tight_layout()
    return _save(fig, path)


def fig_step_curves(series, path, title, unit):
    """Mean error against the step within the swipe (evaluation without a feature). `series`: [(label, steps,
    mean errors, colour, linestyle)]."""
    fig, ax = plt.subplots(figsize=FIGSIZES["wide"])
    for label, steps, err, colour, ls in series:
        ax.plot(steps, err, color=colour, linestyle=ls, label=label)
    ax.set_xlabel("step within the swipe")
    ax.set_ylabel(f"mean error ({unit})")
    ax.set_yscale("log")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(title)
    fig.tight_layout()
    return _save(fig, path)
