#!/usr/bin/env python3
"""Fig. 6: deviator stress q against axial strain, one curve per confining pressure.

    scripts/plot/deviator.py RUN_DIR [RUN_DIR ...] [--lab METADATA_JSON ...] [--out PNG]

RUN_DIR is the output folder of `triaxcal run` (confining_<P>kPa/curve.csv per pressure, or
curve.csv directly for one pressure). Several RUN_DIRs (e.g. one per porosity) get one line style
each. --lab overlays laboratory tests (data/lab/<set>/<test_id>.json) as open markers labelled
"lab: <test_id> (<data set>)", coloured like the simulated curve at the same confining pressure.
Writes <first RUN_DIR>/deviator.png unless --out is given.
"""

import common
import curves

DEFAULT_NAME = "deviator.png"


def plot(run_paths, out, lab_paths=()):
    labs = common.load_lab_tests(lab_paths)
    return curves.plot_column(run_paths, "deviator_kPa", "deviator stress q (kPa)",
                              "Deviator stress vs axial strain", out, labs=labs)


def main(argv):
    parser = curves.make_parser(__doc__, DEFAULT_NAME)
    args = parser.parse_args(argv)
    out = args.out or common.default_out(args.runs[0], DEFAULT_NAME)
    return plot(args.runs, out, args.lab)


if __name__ == "__main__":
    common.cli(main)
