#!/usr/bin/python3
"""NumPy/SciPy reference of hapticloc's measurement models and particle filter.

The same equations as the C++ library, written the way a researcher would: vectorized NumPy over
the particles, scipy.spatial.cKDTree for the neighbour queries, no lattice, no caching across
steps. It reads the same training CSV + sidecar and the same log as `hapticloc bench` (lengths
converted to inches as hapticloc's reader does), checks that it gives hapticloc's exact-path
(state_grid = 0) log-likelihoods at the states of a reference CSV, and only then times whole filter
steps. `hapticloc bench --matrix` runs it per corpus (docs/performance.md).

Models (paper equations; hapticloc source they mirror):
  local Gaussian  Eq. 4-7: mean and 1/k covariance of the k nearest training measurements, plus the
                  diagonal floor (floor_fraction * corpus std)^2 (1 for a constant channel)
                  (local_gaussian_model.cpp, gaussian.cpp);
  product         Eq. 8: sum of log-likelihoods of the parts; tactile parts one per sensor
                  tact.<sensor>.<k> (model_registry.cpp);
  lazy mixture    Eq. 9: eta * sum_i phi_i(x) N(z; z_i, sigma_t I), phi_i = N(x_i; x, sigma_x I),
                  eta = 1 / sum phi, over training states within cutoff * sqrt(sigma_x) of x, else
                  the k nearest (kernel_mixture.cpp's exact path); sigma_t <= 0: 0.01 * mean channel
                  variance of the group (lazy_mixture_model.cpp). The pairs within the radius come from
                  cKDTree.sparse_distance_matrix (a tree over a chunk of particles against the map's
                  tree, as CSR), the sums are segment reductions (logsumexp per particle);
  on/off          Eq. 10-12: per sensor s at A(x) = x + o_s: on-feature -> Eq. 9 over the pairs whose
                  own sensor position is on-feature; off -> N(z_s; z_off, Sigma_off + floor)
                  (on_off_mixture_model.cpp).
Filter (particle_filter.cpp): systematic resampling, 13 % uniform injection over the map's bounding
box, Gaussian motion N(u, process_var I), log weights, weighted mean/cov/ESS estimate; restart from
the prior at each new swipe (localizer.cpp). Its random streams are NumPy's, not hapticloc's.

Exit status: 0 agreed and timed; 3 disagreed (JSON written with agreement.ok = false, nothing
timed); 2 bad input.
"""
import argparse
import csv
import json
import math
import os
import sys
import time

import numpy as np
from scipy.spatial import cKDTree
from scipy.special import logsumexp

INCHES_PER_UNIT = {"inch": 1.0, "in": 1.0, "mm": 1.0 / 25.4, "cm": 1.0 / 2.54, "m": 1.0 / 0.0254}
LOG2PI = math.log(2.0 * math.pi)
MODELS = ["proprio", "proprio+tactile", "proprio+tactile-gmm", "proprio+tactile-gmm-onoff", "tactile", "tactile-gmm"]
CHUNK_VALUES = 2_000_000  # entries per temporary array: bounds memory at 100,000 particles


def fail(msg):
    print("baseline.py: " + msg, file=sys.stderr)
    sys.exit(2)


# ----------------------------------------------------------------------------------------------
# Data: CSV + sidecar, lengths to inches (io/log_reader.cpp multiplies by inches per unit).
def point(v, ipu):
    if isinstance(v, dict):
        return np.array([v["x"], v["y"]], dtype=float) * ipu
    return np.array(v, dtype=float) * ipu


def read_sidecar(path):
    side = {}
    if os.path.exists(path + ".json"):
        with open(path + ".json") as f:
            side = json.load(f)
    unit = side.get("unit", "inch")
    if unit not in INCHES_PER_UNIT:
        fail(f"{path}.json: unknown unit '{unit}'")
    ipu = INCHES_PER_UNIT[unit]
    region = {"discs": [], "boxes": []}
    for d in side.get("on_feature", {}).get("discs", []):
        region["discs"].append((point(d["center"], ipu), float(d["radius"]) * ipu))
    for b in side.get("on_feature", {}).get("boxes", []):
        region["boxes"].append(tuple(float(b[k]) * ipu for k in ("x_min", "y_min", "x_max", "y_max")))
    offsets = {k: point(v, ipu) for k, v in side.get("hand", {}).get("sensor_offsets", {}).items()}
    return ipu, region, offsets


def read_corpus(path, channels=None):
    with open(path, newline="") as f:
        header = [h.strip() for h in next(csv.reader(f))]
    col = {h: i for i, h in enumerate(header)}
    for need in ("scan", "swipe", "t", "hand_x", "hand_y"):
        if need not in col:
            fail(f"{path}:1: missing column '{need}'")
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    ipu, region, offsets = read_sidecar(path)
    names = channels or [h for h in header if h.startswith("prop.") or h.startswith("tact.")]
    missing = [n for n in names if n not in col]
    if missing:
        fail(f"{path}:1: channels missing: {' '.join(missing)}")
    c = {
        "scan": data[:, col["scan"]].astype(np.int64),
        "swipe": data[:, col["swipe"]].astype(np.int64),
        "hand": data[:, [col["hand_x"], col["hand_y"]]] * ipu,
        "z": np.ascontiguousarray(data[:, [col[n] for n in names]]),
        "names": names,
        "region": region,
        "offsets": offsets,
    }
    if "x" in col and "y" in col:
        c["state"] = np.ascontiguousarray(data[:, [col["x"], col["y"]]] * ipu)
    return c


def region_contains(region, p):
    """p: (N, 2). Union of discs (|p - c| <= r) and boxes (inclusive), as core/region.cpp."""
    inside = np.zeros(len(p), dtype=bool)
    for c, r in region["discs"]:
        inside |= np.hypot(p[:, 0] - c[0], p[:, 1] - c[1]) <= r
    for x0, y0, x1, y1 in region["boxes"]:
        inside |= (p[:, 0] >= x0) & (p[:, 0] <= x1) & (p[:, 1] >= y0) & (p[:, 1] <= y1)
    return inside


# ----------------------------------------------------------------------------------------------
# Models. Each part has loglik(x (N, 2), z (all channels)) -> (N,).
class Map:
    def __init__(self, corpus):
        self.X = corpus["state"]
        self.Z = corpus["z"]
        self.names = corpus["names"]
        self.std = self.Z.std(axis=0)  # population std (1/n), as HapticMap's channel_std
        self.tree = cKDTree(self.X)
        self.region = corpus["region"]
        self.offsets = corpus["offsets"]
        self.lo = self.X.min(axis=0)
        self.hi = self.X.max(axis=0)

    def floor(self, cols, fraction):
        s = self.std[cols]
        return np.where(s > 0, (fraction * s) ** 2, 1.0)

    def select(self, prefix):
        return [i for i, n in enumerate(self.names) if n.startswith(prefix)]

    def sensors(self):
        groups = {}
        for i in self.select("tact."):
            n = self.names[i]
            groups.setdefault(n[5 : n.rfind(".")], []).append(i)
        return list(groups.items())  # insertion order = first appearance, as tactile_groups()


def gaussian_loglik(r, cov):
    """log N(r; 0, cov) for r (N, d) and cov (N, d, d) or (d, d)."""
    d = r.shape[-1]
    L = np.linalg.cholesky(cov)
    logdet = 2.0 * np.log(np.diagonal(L, axis1=-2, axis2=-1)).sum(axis=-1)
    sol = np.linalg.solve(cov, r[..., None])[..., 0] if cov.ndim == 3 else np.linalg.solve(cov, r.T).T
    maha = np.einsum("nd,nd->n", r, sol)
    return -0.5 * (maha + logdet + d * LOG2PI)


class LocalGaussian:  # Eq. 4-7
    def __init__(self, m, cols, k, floor_fraction):
        self.m, self.cols, self.k = m, cols, k
        self.zc = m.Z[:, cols]
        self.floor = np.diag(m.floor(cols, floor_fraction))

    def loglik(self, x, z):
        zs = z[self.cols]
        d, k = len(self.cols), self.k
        out = np.empty(len(x))
        step = max(1, CHUNK_VALUES // (k * d + d * d))
        for a in range(0, len(x), step):
            _, idx = self.m.tree.query(x[a : a + step], k=k)
            idx = idx.reshape(len(idx), k)
            nb = self.zc[idx]  # (n, k, d)
            mean = nb.mean(axis=1)
            dev = nb - mean[:, None, :]
            cov = np.einsum("nki,nkj->nij", dev, dev) / k + self.floor
            out[a : a + step] = gaussian_loglik(zs - mean, cov)
        return out


class LazyMixture:  # Eq. 9 over the pairs (X, Zc)
    def __init__(self, X, Zc, sigma_x, sigma_t, cutoff, fallback_k):
        self.X, self.Zc = X, Zc
        self.tree = cKDTree(X)
        self.sx, self.st = sigma_x, sigma_t
        self.r = cutoff * math.sqrt(sigma_x)
        self.fk = fallback_k
        self.log_norm_t = -0.5 * Zc.shape[1] * math.log(2.0 * math.pi * sigma_t)
        ext = X.max(axis=0) - X.min(axis=0)
        self.area = max(float(ext[0] * ext[1]), math.pi * self.r**2 / len(X), 1e-12)

    def loglik_group(self, x, zs):
        # log N(zs; z_i, st I) without its constant, once per measurement for every pair.
        ln = -((self.Zc - zs) ** 2).sum(axis=1) / (2.0 * self.st)
        out = np.empty(len(x))
        # Pairs within r come as sparse arrays (no Python lists), for chunks of particles sized so a
        # chunk has about CHUNK_VALUES pairs at the map's mean density (bounded memory at 100,000).
        per_particle = len(self.X) * min(1.0, math.pi * self.r**2 / self.area)
        step = int(max(1, CHUNK_VALUES // max(per_particle, 1.0)))
        for a in range(0, len(x), step):
            xa = x[a : a + step]
            m = len(xa)
            # CSR by particle: row i's training pairs are indices[indptr[i]:indptr[i + 1]].
            csr = cKDTree(xa).sparse_distance_matrix(self.tree, self.r, output_type="coo_matrix").tocsr()
            counts = np.diff(csr.indptr)
            idx = csr.indices.astype(np.int64)
            seg = np.repeat(np.arange(m), counts)
            empty = np.flatnonzero(counts == 0)
            if len(empty):  # off the map: the k nearest pairs
                _, nn = self.tree.query(xa[empty], k=self.fk)
                seg = np.concatenate((seg, np.repeat(empty, self.fk)))
                idx = np.concatenate((idx, nn.reshape(-1)))
                order = np.argsort(seg, kind="stable")
                seg, idx = seg[order], idx[order]
                counts[empty] = self.fk
            d2 = ((self.X[idx] - xa[seg]) ** 2).sum(axis=1)
            lp = -d2 / (2.0 * self.sx)
            lt = lp + ln[idx]
            starts = np.concatenate(([0], np.cumsum(counts)[:-1]))
            out[a : a + m] = self.log_norm_t + seg_lse(lt, starts, seg) - seg_lse(lp, starts, seg)
        return out


def seg_lse(v, starts, seg):
    mx = np.maximum.reduceat(v, starts)
    with np.errstate(invalid="ignore"):
        s = np.add.reduceat(np.exp(v - mx[seg]), starts)
    return mx + np.log(s)


def resolve_sigma_t(m, cols, configured):
    if configured > 0:
        return configured
    return 0.01 * float(np.mean(m.std[cols] ** 2))


class MixturePart:  # Eq. 9 on one sensor's channels
    def __init__(self, m, cols, a):
        self.cols = cols
        self.mix = LazyMixture(m.X, m.Z[:, cols], a.sigma_x, resolve_sigma_t(m, cols, a.sigma_t), a.cutoff_sigmas,
                               min(max(a.k, 1), len(m.X)))

    def loglik(self, x, z):
        return self.mix.loglik_group(x, z[self.cols])


class OnOff:  # Eq. 10-12
    def __init__(self, m, a):
        if not m.region["discs"] and not m.region["boxes"]:
            raise ValueError("no on-feature region in the sidecar")
        self.region = m.region
        self.sensors = []
        for name, cols in m.sensors():
            if name not in m.offsets:
                raise ValueError(f"no hand offset for sensor '{name}'")
            o = m.offsets[name]
            on = region_contains(m.region, m.X + o)
            if on.all() or not on.any():
                raise ValueError(f"sensor '{name}' has no {'off' if on.all() else 'on'}-feature training pair")
            zc = m.Z[:, cols]
            mix = LazyMixture(m.X[on], zc[on], a.sigma_x, resolve_sigma_t(m, cols, a.sigma_t), a.cutoff_sigmas,
                              min(max(a.k, 1), int(on.sum())))
            off = zc[~on]
            mean = off.mean(axis=0)
            dev = off - mean
            cov = dev.T @ dev / len(off) + np.diag(m.floor(cols, a.floor_fraction))
            self.sensors.append((cols, o, mix, mean, cov))

    def loglik(self, x, z):
        out = np.zeros(len(x))
        for cols, o, mix, mean, cov in self.sensors:
            zs = z[cols]
            log_off = gaussian_loglik((zs - mean)[None, :], cov)[0]
            on = region_contains(self.region, x + o)
            part = np.full(len(x), log_off)
            if on.any():
                part[on] = mix.loglik_group(x[on], zs)
            out += part
        return out


class Product:  # Eq. 8
    def __init__(self, parts):
        self.parts = parts

    def loglik(self, x, z):
        out = self.parts[0].loglik(x, z)
        for p in self.parts[1:]:
            out = out + p.loglik(x, z)
        return out


def make_model(name, m, a):
    parts = []
    if name.startswith("proprio"):
        cols = m.select("prop.")
        if not cols:
            raise ValueError("no prop.* channel")
        parts.append(LocalGaussian(m, cols, a.k, a.floor_fraction))
    if name in ("proprio+tactile", "tactile", "proprio+tactile-gmm", "tactile-gmm", "proprio+tactile-gmm-onoff"):
        if not m.sensors():
            raise ValueError("no tact.* channel")
    if name in ("proprio+tactile", "tactile"):
        parts += [LocalGaussian(m, cols, a.k, a.floor_fraction) for _, cols in m.sensors()]
    if name in ("proprio+tactile-gmm", "tactile-gmm"):
        parts += [MixturePart(m, cols, a) for _, cols in m.sensors()]
    if name == "proprio+tactile-gmm-onoff":
        parts.append(OnOff(m, a))
    return Product(parts)


# ----------------------------------------------------------------------------------------------
# The SIR filter (Section III-B) and the localizer's per-swipe restart.
class Filter:
    def __init__(self, model, lo, hi, n, a, seed):
        self.model, self.lo, self.hi, self.n = model, lo, hi, n
        self.q, self.inject = a.process_var, a.inject_fraction
        self.rng = np.random.default_rng(seed)
        self.reset()

    def reset(self):
        self.p = self.rng.uniform(self.lo, self.hi, size=(self.n, 2))
        self.logw = np.full(self.n, -math.log(self.n))
        self.fresh = True

    def step(self, u, z):
        n = self.n
        if not self.fresh:
            cum = np.cumsum(np.exp(self.logw))
            pos = (self.rng.random() + np.arange(n)) / n
            idx = np.minimum(np.searchsorted(cum, pos, side="left"), n - 1)
            self.p = self.p[idx]
            m = int(math.floor(self.inject * n + 0.5))
            sel = self.rng.choice(n, m, replace=False)
            self.p[sel] = self.rng.uniform(self.lo, self.hi, size=(m, 2))
            self.logw = np.full(n, -math.log(n))
        self.fresh = False
        self.p = self.p + u + self.rng.normal(0.0, math.sqrt(self.q), size=(n, 2))
        self.logw = self.logw + self.model.loglik(self.p, z)
        lse = logsumexp(self.logw)
        if not np.isfinite(lse):
            self.logw = np.full(n, -math.log(n))
        else:
            self.logw = self.logw - lse
        w = np.exp(self.logw)
        mean = w @ self.p / w.sum()
        d = self.p - mean
        cov = (d * w[:, None]).T @ d / w.sum()
        return mean, cov, 1.0 / np.sum(w * w), self.p[np.argmax(self.logw)]


def time_filter(model, m, log, n, a, seed):
    f = Filter(model, m.lo, m.hi, n, a, seed)
    timed = [0.0]
    inner = f.model

    class Timed:
        def loglik(self, x, z):
            t = time.perf_counter()
            r = inner.loglik(x, z)
            timed[0] += time.perf_counter() - t
            return r

    f.model = Timed()
    rows = len(log["z"])
    prev = None
    steps = 0
    t0 = time.perf_counter()
    elapsed = 0.0
    for k in range(a.steps):
        i = k % rows
        key = (log["scan"][i], log["swipe"][i])
        u = np.zeros(2)
        if prev is None or prev[0] != key:
            f.reset()
        else:
            u = log["hand"][i] - prev[1]
        prev = (key, log["hand"][i])
        f.step(u, log["z"][i])
        steps += 1
        elapsed = time.perf_counter() - t0
        if steps >= 2 and elapsed > a.max_seconds:
            break
    return {"model": None, "particles": n, "steps": steps, "seconds": elapsed,
            "updates_per_s": steps / elapsed if elapsed > 0 else 0.0, "model_seconds": timed[0]}


# ----------------------------------------------------------------------------------------------
def check(models, log, path, tol):
    """Compares with hapticloc's exact-path log-likelihoods: |ours - hapticloc| <= tol * max(1, |hapticloc|)."""
    refs = {}
    with open(path, newline="") as f:
        for r in csv.DictReader(f):
            refs.setdefault((r["model"], int(r["row"])), []).append((float(r["x"]), float(r["y"]), float(r["loglik"])))
    worst = {"abs": 0.0, "rel": 0.0, "where": None}
    checked, bad = 0, 0
    for (name, row), pts in sorted(refs.items()):
        if name not in models:
            continue
        arr = np.array(pts)
        got = models[name].loglik(np.ascontiguousarray(arr[:, :2]), log["z"][row])
        for (x, y, ref), g in zip(pts, got):
            checked += 1
            if math.isinf(ref) or math.isinf(g):
                err = 0.0 if ref == g else math.inf
            else:
                err = abs(g - ref)
            rel = err / max(1.0, abs(ref)) if math.isfinite(err) else math.inf
            if rel > tol:
                bad += 1
            if rel >= worst["rel"]:
                worst = {"abs": err, "rel": rel, "where": {"model": name, "row": row, "x": x, "y": y,
                                                            "hapticloc": ref, "baseline": float(g)}}
    return {"ok": bad == 0 and checked > 0, "checked": checked, "failed": bad, "tolerance": tol,
            "max_abs_err": worst["abs"], "max_rel_err": worst["rel"], "worst": worst["where"]}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--train", required=True)
    ap.add_argument("--log", required=True)
    ap.add_argument("--check", help="reference CSV model,row,x,y,loglik (hapticloc exact path)")
    ap.add_argument("--json", required=True)
    ap.add_argument("--models", default=",".join(MODELS))
    ap.add_argument("--particle-counts", default="75,100000")
    ap.add_argument("--steps", type=int, default=100)
    ap.add_argument("--max-seconds", type=float, default=2.0)
    ap.add_argument("--tolerance", type=float, default=1e-8)
    ap.add_argument("--k", type=int, default=30)
    ap.add_argument("--floor-fraction", type=float, default=0.05)
    ap.add_argument("--sigma-x", type=float, default=0.0075)
    ap.add_argument("--sigma-t", type=float, default=0.001)
    ap.add_argument("--cutoff-sigmas", type=float, default=4.0)
    ap.add_argument("--process-var", type=float, default=0.0004)
    ap.add_argument("--inject-fraction", type=float, default=0.13)
    ap.add_argument("--seed", type=int, default=1)
    a = ap.parse_args()
    names = [s for s in a.models.split(",") if s]
    for n in names:
        if n not in MODELS:
            fail(f"unknown model '{n}'")
    counts = [int(s) for s in a.particle_counts.split(",") if s]
    train = read_corpus(a.train)
    if "state" not in train:
        fail(f"{a.train}: a training corpus needs x, y")
    m = Map(train)
    log = read_corpus(a.log, channels=m.names)
    a.k = min(a.k, len(m.X))
    t0 = time.perf_counter()
    models, skipped = {}, []
    for n in names:
        try:
            models[n] = make_model(n, m, a)
        except ValueError as e:
            skipped.append({"model": n, "reason": str(e)})
    build = time.perf_counter() - t0
    out = {"numpy": np.__version__, "scipy": __import__("scipy").__version__, "build_seconds": build,
           "skipped": skipped, "rows": []}
    if a.check:
        out["agreement"] = check(models, log, a.check, a.tolerance)
        if not out["agreement"]["ok"]:
            with open(a.json, "w") as f:
                json.dump(out, f, indent=2)
            print(f"baseline.py: disagrees with hapticloc: {out['agreement']}", file=sys.stderr)
            sys.exit(3)
    else:
        out["agreement"] = {"ok": False, "checked": 0, "note": "no --check file given"}
    for n, model in models.items():
        for c in counts:
            r = time_filter(model, m, log, c, a, a.seed)
            r["model"] = n
            out["rows"].append(r)
    with open(a.json, "w") as f:
        json.dump(out, f, indent=2)


if __name__ == "__main__":
    main()
