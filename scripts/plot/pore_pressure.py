#!/usr/bin/env python3
"""Fig. 3: excess pore pressure against axial strain, one curve per confining pressure.

    scripts/plot/pore_pressure.py RUN_DIR [RUN_DIR ...] [--lab METADATA_JSON ...] [--out PNG]

RUN_DIR as for deviator.py. Excess pore pressure is positive when the pore pressure rises
(contractive response); in an undrained run it is the confining pressure at the end of
consolidation minus the current effective radial stress, in a drained run it is 0. --lab overlays
undrained laboratory tests (those with an excess_pore_pressure_kPa column).
Writes <first RUN_DIR>/pore_pressure.png unless --out is given.
"""

import common
import curves

DEFAULT_NAME = "pore_pressure.png"


def plot(run_paths, out, lab_paths=()):
    labs = common.load_lab_tests(lab_paths)
    return curves.plot_column(
        run_paths, "excess_pore_pressure_kPa", "excess pore pressure \u0394u (kPa)",
        "Excess pore pressure vs axial strain", out, labs=labs, zero_line=True,
        note_if_constant="excess pore pressure is 0 throughout (drained run)")


def main(argv):
    parser = curves.make_parser(__doc__, DEFAULT_NAME)
    args = parser.parse_args(argv)
    out = args.out or common.default_out(args.runs[0], DEFAULT_NAME)
    return plot(args.runs, out, args.lab)


if __name__ == "__main__":
    common.cli(main)
