#!/usr/bin/env python3
"""Load a corpus, train a haptic map, run the particle filter over a log and plot its error.

    PYTHONPATH=build/python /usr/bin/python3 examples/localize_and_plot.py [TRAIN.csv TEST.csv] [--out error.png]

Without files it simulates a small bump run first (hapticloc.simulate). Copy and edit it for your own logs:
CSV as in docs/data-format.md, with a JSON sidecar for the unit and the feature centre.
"""
import argparse

import matplotlib

matplotlib.use("Agg")  # headless: writes a file, opens no window
import matplotlib.pyplot as plt
import numpy as np

import hapticloc


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("train", nargs="?", help="training corpus CSV (default: simulate one)")
    ap.add_argument("test", nargs="?", help="log CSV with ground truth x, y")
    ap.add_argument("--model", default="proprio+tactile-gmm", choices=hapticloc.model_names())
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--out", default="error.png")
    args = ap.parse_args()

    if args.train:
        train = hapticloc.read_corpus(args.train, require_state=True)
        test = hapticloc.read_corpus(args.test or args.train, require_state=True)
    else:
        sim = hapticloc.simulate("bump", seed=args.seed, train_scans=3)
        train, test = sim.train, sim.test
    hmap = hapticloc.train(train)                      # the haptic map (k = 30)
    run = hapticloc.localize(hmap, test, model=args.model, seed=args.seed)  # one estimate per log row

    error = np.linalg.norm(run["mean"] - test.state, axis=1)
    swipe_start = np.flatnonzero(run["reset"])
    print(f"{len(test)} rows, {len(swipe_start)} swipes, model {args.model}: "
          f"mean error {error.mean():.3f} in, final-row error {error[-1]:.3f} in")

    fig, ax = plt.subplots(figsize=(7, 3.2))
    for a, b in zip(swipe_start, list(swipe_start[1:]) + [len(test)]):
        ax.plot(test.t[a:b] - test.t[a], error[a:b], lw=0.7, alpha=0.6)
    ax.set_xlabel("time within swipe (s)")
    ax.set_ylabel("L2 error of the mean (in)")
    ax.set_title(f"{args.model}: error along each swipe")
    fig.tight_layout()
    fig.savefig(args.out, dpi=110)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
