#!/usr/bin/env python3
"""Fig. 12: contact-force chains in a slice through the sample axis, one panel per strain.

    scripts/plot/force_chains.py RUN_DIR [--confining KPA] [--strains PCT ...]
                                 [--half-width-mm MM] [--out PNG]

RUN_DIR as for velocity_field.py. Reads fields/contacts_<strain>pct.csv (id1, id2, x1_mm ... z2_mm,
normal_force_N, shear_force_N, bonded) and, when present, the particles_<strain>pct.csv beside it.

A contact is in the slice when the midpoint of its two centres has |y| below one mean particle
diameter (from the particles file; without it, the mean centre distance of the contacts; or
--half-width-mm). Each contact is a line between the two centres projected on the x-z plane, its
width proportional to |normal force| on one scale for all panels (the legend gives it in N; the
largest force is 4 pt wide, less in a dense slice).
Positive normal force is read as compression (black); negative as tension (red: only bonds carry
it). Writes <RUN_DIR>/force_chains.png unless --out is given.
"""

import argparse
import os

import numpy as np
from matplotlib.collections import LineCollection
from matplotlib.lines import Line2D

import common

DEFAULT_NAME = "force_chains.png"
# Line width of the largest normal force: 4 pt for a few hundred contacts in the slice, thinner
# for a dense slice (a paper-size sample has thousands) so that chains stay distinguishable.
MAX_WIDTH_PT = 4.0
MIN_MAX_WIDTH_PT = 1.2
SPARSE_SLICE_CONTACTS = 300


def max_width_pt(contacts_in_slice):
    scale = (SPARSE_SLICE_CONTACTS / float(max(contacts_in_slice, 1))) ** 0.5
    return max(MIN_MAX_WIDTH_PT, min(MAX_WIDTH_PT, MAX_WIDTH_PT * scale))


def plot(path, out, confining_kPa=None, strains=(), half_width_mm=None):
    fields_dir, run = common.locate_fields(path, confining_kPa)
    snapshots = common.select_snapshots(common.find_snapshots(fields_dir, "contacts"), strains,
                                        "contacts", fields_dir)
    panels = []
    for strain, snap_path in snapshots:
        t = common.read_contacts(snap_path)
        particles_path = os.path.join(fields_dir, os.path.basename(snap_path).replace(
            "contacts_", "particles_", 1))
        particles = common.read_particles(particles_path) if os.path.isfile(particles_path) \
            else None
        p1 = np.column_stack([t.column(c) for c in ("x1_mm", "y1_mm", "z1_mm")])
        p2 = np.column_stack([t.column(c) for c in ("x2_mm", "y2_mm", "z2_mm")])
        if half_width_mm:
            half = half_width_mm
        elif particles is not None:
            half = common.mean_diameter_mm(particles)
        else:
            half = float(np.nanmean(np.linalg.norm(p2 - p1, axis=1)))
        keep = np.abs((p1[:, 1] + p2[:, 1]) / 2.0) < half
        fn = t.column("normal_force_N")[keep]
        bonded = t.column("bonded")[keep] if t.has("bonded") else np.zeros(fn.shape)
        panels.append((strain, p1[keep], p2[keep], fn, bonded, particles, half, len(t)))
    f_all = np.concatenate([np.abs(p[3]) for p in panels])
    f_max = float(np.nanmax(f_all)) if f_all.size and np.nanmax(f_all) > 0 else 1.0

    n = len(panels)
    points = np.concatenate([np.vstack([p[1], p[2]]) for p in panels])
    if not len(points):
        raise common.InputError("%s: no contact in the slice |y| < %s mm" % (
            fields_dir, common.fmt_num(panels[0][6], 3)))
    pad = 1.5
    extent_x = float(np.nanmax(np.abs(points[:, 0]))) + pad
    z_lo, z_hi = float(np.nanmin(points[:, 2])) - pad, float(np.nanmax(points[:, 2])) + pad
    fig, axes = common.slice_figure(n, 2.0 * extent_x, z_hi - z_lo, right=0.84)
    width = max_width_pt(max(len(p[3]) for p in panels))
    any_tension = False
    for ax, (strain, p1, p2, fn, bonded, particles, half, total) in zip(axes[0], panels):
        if particles is not None:
            common.draw_sections(ax, particles, half, facecolor="none", edgecolor="0.82")
        order = np.argsort(np.abs(fn))  # strong chains drawn on top
        segments = np.stack([p1[order][:, [0, 2]], p2[order][:, [0, 2]]], axis=1)
        tension = fn[order] < 0
        any_tension = any_tension or bool(tension.any())
        colours = np.where(tension[:, None], np.array([[0.84, 0.15, 0.16, 1.0]]),
                           np.array([[0.1, 0.1, 0.1, 1.0]]))
        ax.add_collection(LineCollection(segments, linewidths=width * np.abs(fn[order])
                                         / f_max, colors=colours, capstyle="round", zorder=2))
        ax.set_title("\u03b5\u2090 = %s %%\n%d contacts, max %s N" % (
            common.fmt_num(strain), len(fn), common.fmt_num(float(np.nanmax(np.abs(fn)))
                                                            if fn.size else 0.0, 3)),
            fontsize=8.5)
        ax.set_xlim(-extent_x, extent_x)
        ax.set_ylim(z_lo, z_hi)
        ax.set_aspect("equal")
        ax.set_xlabel("x (mm)")
        ax.tick_params(labelsize=8)
    axes[0][0].set_ylabel("z (mm)")
    handles = [Line2D([], [], color="0.1", linewidth=width * f,
                      label="%s N" % common.fmt_num(f * f_max, 3)) for f in (1.0, 0.5, 0.25)]
    if any_tension:
        handles.append(Line2D([], [], color="#d62728", linewidth=2, label="tension (bond)"))
    fig.legend(handles=handles, title="|normal force|", loc="center right", fontsize=7.5,
               title_fontsize=8, frameon=False)
    where = common.pressure_label(run.confining_kPa) if run is not None else fields_dir
    fig.suptitle("DEM contact normal forces (%s)\n%s" % (where, common.slice_text(panels[0][6])),
                 fontsize=9.5)
    return common.save_figure(fig, out, tight=True)


def main(argv):
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("run", metavar="RUN_DIR",
                        help="run output, confining_<P>kPa folder or fields/ folder")
    parser.add_argument("--confining", type=float, metavar="KPA",
                        help="which confining pressure's fields (default: the lowest with fields)")
    parser.add_argument("--strains", type=float, nargs="+", default=[], metavar="PCT",
                        help="snapshot strains to show (default: all)")
    parser.add_argument("--half-width-mm", type=float, metavar="MM",
                        help="slice half width (default: one mean particle diameter)")
    parser.add_argument("--out", help="PNG to write (default: <RUN_DIR>/%s)" % DEFAULT_NAME)
    args = parser.parse_args(argv)
    out = args.out or common.default_out(args.run, DEFAULT_NAME)
    return plot(args.run, out, args.confining, args.strains, args.half_width_mm)


if __name__ == "__main__":
    common.cli(main)
