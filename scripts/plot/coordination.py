#!/usr/bin/env python3
"""Fig. 10: coordination number against axial strain, one curve per confining pressure.

    scripts/plot/coordination.py RUN_DIR [RUN_DIR ...] [--out PNG]

RUN_DIR as for deviator.py. The coordination number is curve.csv's coordination_number
(Cn = 2 Nc / Nb in the measurement sphere, eq. 2 of the paper). Several RUN_DIRs (e.g. one per
dry density) get one line style each. Writes <first RUN_DIR>/coordination.png unless --out.
"""

import common
import curves

DEFAULT_NAME = "coordination.png"


def plot(run_paths, out):
    return curves.plot_column(run_paths, "coordination_number", "coordination number Cn (-)",
                              "Coordination number vs axial strain", out)


def main(argv):
    parser = curves.make_parser(__doc__, DEFAULT_NAME, with_lab=False)
    args = parser.parse_args(argv)
    out = args.out or common.default_out(args.runs[0], DEFAULT_NAME)
    return plot(args.runs, out)


if __name__ == "__main__":
    common.cli(main)
