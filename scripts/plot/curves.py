"""One curve.csv column against axial strain, one line per confining pressure (and per run).

The shared body of deviator.py (Fig. 6), volumetric.py (Fig. 8), pore_pressure.py (Fig. 3) and
coordination.py (Fig. 10). Not a script itself.
"""

import argparse

import numpy as np

import common


def plot_column(run_paths, column, ylabel, title, out, labs=(), lab_column=None, zero_line=False,
                note_if_constant=None):
    """Draws `column` of every run's curve.csv against axial strain and writes `out`.

    run_paths: run output folders (see common.load_run_set). labs: LabTest objects overlaid as
    markers from their `lab_column` (default: `column`). note_if_constant: text shown when every
    simulated curve is identically zero (e.g. pore pressure of a drained run). Returns `out`.
    """
    run_sets = [common.load_run_set(p) for p in run_paths]
    lab_column = lab_column or column
    for lab in labs:
        if not lab.curve.has(lab_column):
            raise common.InputError(
                "%s: lab test %s (%s) has no column '%s'; only %s tests carry it"
                % (lab.curve.path, lab.test_id, lab.drainage, lab_column,
                   "drained" if lab_column == "volumetric_strain_pct" else "undrained")
            )
    fig, axes = common.new_figure()
    ax = axes[0][0]
    all_zero = True
    for k, run_set in enumerate(run_sets):
        style = common.LINESTYLES[k % len(common.LINESTYLES)]
        prefix = "DEM" if len(run_sets) == 1 else "DEM %s" % run_set.name
        for run in run_set.runs:
            x = run.curve.column("axial_strain_pct")
            y = run.curve.column(column)
            if (y[np.isfinite(y)] != 0).any():
                all_zero = False
            ax.plot(x, y, style, color=common.pressure_colour(run.confining_kPa), linewidth=1.8,
                    label="%s, %s" % (prefix, common.pressure_label(run.confining_kPa)))
    for i, lab in enumerate(labs):
        common.plot_lab_curve(ax, lab, "axial_strain_pct", lab_column, index=i)
    if zero_line:
        ax.axhline(0.0, color="0.6", linewidth=0.8, zorder=0)
    if all_zero and note_if_constant:
        ax.text(0.5, 0.5, note_if_constant, transform=ax.transAxes, ha="center", va="center",
                fontsize=9, color="0.35")
    ax.set_xlabel("axial strain \u03b5\u2090 (%)")
    ax.set_ylabel(ylabel)
    description = run_sets[0].description() if len(run_sets) == 1 else ""
    ax.set_title(title + (" (%s)" % description if description else ""), fontsize=11)
    ax.set_xlim(left=0.0)
    ax.grid(True, color="0.9", linewidth=0.6)
    ax.legend(fontsize=7.5, loc="best", framealpha=0.85)
    fig.tight_layout()
    common.add_lab_caption(fig, labs)
    return common.save_figure(fig, out)


def make_parser(doc, default_name, with_lab=True):
    parser = argparse.ArgumentParser(description=doc,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("runs", nargs="+", metavar="RUN_DIR",
                        help="output folder of `triaxcal run` (several: one line style each), "
                             "a confining_<P>kPa folder or a curve.csv")
    parser.add_argument("--out", help="PNG to write (default: <first RUN_DIR>/%s)" % default_name)
    if with_lab:
        parser.add_argument("--lab", nargs="+", default=[], metavar="METADATA_JSON",
                            help="laboratory tests to overlay as markers: data/lab/<set>/<id>.json")
    return parser
