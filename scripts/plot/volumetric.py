#!/usr/bin/env python3
"""Fig. 8: volumetric strain against axial strain (compression positive), per confining pressure.

    scripts/plot/volumetric.py RUN_DIR [RUN_DIR ...] [--lab METADATA_JSON ...] [--out PNG]

RUN_DIR as for deviator.py. Positive volumetric strain is contraction, negative is dilation (the
project's convention, data/lab/README.md). --lab overlays drained laboratory tests (those with a
volumetric_strain_pct column). Writes <first RUN_DIR>/volumetric.png unless --out is given.
"""

import common
import curves

DEFAULT_NAME = "volumetric.png"


def plot(run_paths, out, lab_paths=()):
    labs = common.load_lab_tests(lab_paths)
    return curves.plot_column(
        run_paths, "volumetric_strain_pct",
        "volumetric strain \u03b5\u1d65 (%)  [+ contraction, \u2212 dilation]",
        "Volumetric strain vs axial strain", out, labs=labs, zero_line=True,
        note_if_constant="volumetric strain is 0 throughout (undrained: constant volume)")


def main(argv):
    parser = curves.make_parser(__doc__, DEFAULT_NAME)
    args = parser.parse_args(argv)
    out = args.out or common.default_out(args.runs[0], DEFAULT_NAME)
    return plot(args.runs, out, args.lab)


if __name__ == "__main__":
    common.cli(main)
