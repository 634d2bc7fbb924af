#!/usr/bin/env python3
"""The loading-rate study: peak deviator and E50 against the inertial number.

    scripts/plot/rate_study.py RUN_DIR [RUN_DIR ...] [--out PNG]

Each RUN_DIR is the output folder of one `triaxcal run` of the same sample at one confining
pressure, differing only in `test.inertial_number` (read from its resolved.json). The left panel
shows the peak deviator, the right one E50, both against the inertial number on a log axis, with
each point's change from the next slower rate written beside it: where halving the rate moves
the peak by less than 1 %, the loading is quasi-static. Writes <first RUN_DIR>/rate_study.png
unless --out is given.
"""

import argparse
import os

import common

DEFAULT_NAME = "rate_study.png"


def load_points(run_paths):
    points = []
    for path in run_paths:
        common.require_dir(path)
        resolved = common.read_json(os.path.join(path, "resolved.json"))
        summary = common.read_json(os.path.join(path, "summary.json"))
        try:
            inertial = float(resolved["test"]["inertial_number"])
            peak = summary["peak_deviator_kPa"]
            e50 = summary["E50_MPa"]
        except (KeyError, TypeError, ValueError) as e:
            raise common.InputError("%s: no inertial number, peak or E50 (%s)" % (path, e))
        if peak is None or e50 is None:
            raise common.InputError("%s: the run has no peak or E50 (status %s)"
                                    % (path, summary.get("status")))
        points.append((inertial, float(peak), float(e50)))
    if len(points) < 2:
        raise common.InputError("need at least two runs at different rates")
    return sorted(points)


def plot(run_paths, out):
    points = load_points(run_paths)
    rates = [p[0] for p in points]
    fig, axes = common.new_figure(1, 2, figsize=(9.6, 4.2))
    for ax, column, label in ((axes[0][0], 1, "peak deviator (kPa)"),
                              (axes[0][1], 2, "E50 (MPa)")):
        values = [p[column] for p in points]
        ax.plot(rates, values, "o-", color="black")
        for k in range(1, len(points)):
            change = 100.0 * (values[k] - values[k - 1]) / values[k - 1]
            ax.annotate("%+.1f %%" % change, (rates[k], values[k]), textcoords="offset points",
                        xytext=(4, 6), fontsize=8)
        ax.set_xscale("log")
        ax.set_xlabel("inertial number I")
        ax.set_ylabel(label)
        ax.grid(True, which="both", alpha=0.3)
    axes[0][0].set_title("Peak: change from the next slower rate")
    axes[0][1].set_title("E50")
    fig.suptitle("Loading-rate study (simulation output, not lab data)", fontsize=10)
    fig.tight_layout()
    return common.save_figure(fig, out)


def main(argv):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+", metavar="RUN_DIR")
    parser.add_argument("--out")
    args = parser.parse_args(argv)
    out = args.out or common.default_out(args.runs[0], DEFAULT_NAME)
    return plot(args.runs, out)


if __name__ == "__main__":
    common.cli(main)
