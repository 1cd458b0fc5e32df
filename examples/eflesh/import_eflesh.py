#!/usr/bin/env python3
"""Import the eFlesh spatial-resolution recording (data/eflesh-spatial-resolution/) into hapticloc's CSV
contract (docs/data-format.md). The worked example of docs/real-data.md; standard library only.

The recording: a probe pressed into a magnetic tactile skin on a 1 mm grid, raster passes over the grid.
Each run of presses at one x (a y-sweep) becomes one swipe, each raster pass one scan. The probe
position is both the state (x, y) and the hand position (hand_x, hand_y): the filter's action is the
probe's displacement between presses. The first passes are the training corpus, the last the test log.

    /usr/bin/python3 examples/eflesh/import_eflesh.py --data data/eflesh-spatial-resolution --out DIR \
        [--channels baseline|raw] [--test-passes 1]

writes DIR/train.csv, DIR/test.csv and their sidecars ({"unit": "mm"}).
"""
import argparse
import csv
import json
import os
import sys

SENSOR = "skin"  # the tactile sensor's name in the channel columns: tact.skin.<k>


def fail(message):
    print("import_eflesh: error: " + message, file=sys.stderr)
    sys.exit(2)


def read_rows(path, min_fields):
    rows = []
    try:
        with open(path, newline="") as f:
            for line_no, fields in enumerate(csv.reader(f), start=1):
                if not fields:
                    continue
                if len(fields) < min_fields:
                    fail("%s:%d: expected at least %d fields, got %d" % (path, line_no, min_fields, len(fields)))
                try:
                    rows.append([float(v) for v in fields])
                except ValueError as e:
                    fail("%s:%d: %s" % (path, line_no, e))
    except OSError as e:
        fail("%s: %s" % (path, e.strerror))
    if not rows:
        fail(path + ": no rows")
    return rows


def split_sweeps(states):
    """(pass, sweep) of every press: a new sweep when x moves by more than half the grid pitch (the
    median y step; the arm repeats positions only to ~1e-4 mm), a new pass when x steps back."""
    steps = sorted(abs(b[2] - a[2]) for a, b in zip(states, states[1:]) if abs(b[2] - a[2]) > 0)
    tol = 0.5 * steps[len(steps) // 2] if steps else 0.0
    out, p, s = [], 0, 0
    for i, row in enumerate(states):
        if i > 0:
            dx = row[1] - states[i - 1][1]
            if dx < -tol:
                p, s = p + 1, 0
            elif dx > tol:
                s += 1
        out.append((p, s))
    return out


def write(path, header, rows):
    tmp = path + ".tmp"
    with open(tmp, "w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(header)
        w.writerows(rows)
    os.replace(tmp, path)
    with open(path + ".json.tmp", "w") as f:
        json.dump({"unit": "mm", "source": "eFlesh spatial-resolution grid (data/eflesh-spatial-resolution, MIT)"}, f)
        f.write("\n")
    os.replace(path + ".json.tmp", path + ".json")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--data", required=True, help="directory with states.csv, sensor.csv, sensor_post_baselines.csv")
    ap.add_argument("--out", required=True, help="output directory")
    ap.add_argument("--channels", choices=["baseline", "raw"], default="baseline",
                    help="baseline: sensor_post_baselines.csv (no-contact baseline subtracted); raw: sensor.csv")
    ap.add_argument("--test-passes", type=int, default=1, help="last raster passes held out as the test log")
    a = ap.parse_args()

    states = read_rows(os.path.join(a.data, "states.csv"), 4)
    sensor = read_rows(os.path.join(a.data, "sensor_post_baselines.csv" if a.channels == "baseline" else "sensor.csv"), 2)
    if len(states) != len(sensor):
        fail("states.csv has %d rows, the sensor file %d" % (len(states), len(sensor)))
    channels = len(sensor[0]) - 1
    for i, (st, se) in enumerate(zip(states, sensor), start=1):
        if len(se) - 1 != channels:
            fail("sensor file line %d: %d channels, line 1 has %d" % (i, len(se) - 1, channels))
        if abs(st[0] - se[0]) > 0.5:  # the two files are one press per row
            fail("line %d: timestamps differ by %.3f s between states.csv and the sensor file" % (i, st[0] - se[0]))
    ids = split_sweeps(states)
    passes = ids[-1][0] + 1
    if not 1 <= a.test_passes < passes:
        fail("--test-passes %d: the recording has %d raster passes" % (a.test_passes, passes))

    header = ["scan", "swipe", "t", "hand_x", "hand_y", "x", "y", "probe_z"] + [
        "tact.%s.%d" % (SENSOR, k) for k in range(channels)]
    train, test = [], []
    t0 = None
    for i, ((p, s), st, se) in enumerate(zip(ids, states, sensor)):
        if i == 0 or ids[i - 1] != (p, s):
            t0 = st[0]
        # The probe's position is the state and the hand (Eq. 1: u is its displacement between presses).
        row = [p, s, "%.4f" % (st[0] - t0), st[1], st[2], st[1], st[2], st[3]] + se[1:]
        (test if p >= passes - a.test_passes else train).append(row)
    os.makedirs(a.out, exist_ok=True)
    write(os.path.join(a.out, "train.csv"), header, train)
    write(os.path.join(a.out, "test.csv"), header, test)
    print("import_eflesh: %d passes, %d sweeps; train.csv %d rows (passes 1-%d), test.csv %d rows; %d channels (%s)"
          % (passes, len(set(ids)), len(train), passes - a.test_passes, len(test), channels, a.channels))


if __name__ == "__main__":
    main()
