#!/usr/bin/env python3
"""Fig. 11: particle velocity vectors in a slice through the sample axis, one panel per strain.

    scripts/plot/velocity_field.py RUN_DIR [--confining KPA] [--strains PCT ...]
                                   [--field velocity|displacement] [--half-width-mm MM] [--out PNG]

RUN_DIR is a `triaxcal run` output (its confining_<P>kPa folder is chosen by --confining; default:
the lowest pressure that has fields), a confining_<P>kPa folder, or a fields/ folder. It reads
fields/particles_<strain>pct.csv (id, x_mm, y_mm, z_mm, radius_mm, vx_mm_s, vy_mm_s, vz_mm_s,
ux_mm, uy_mm, uz_mm; the sample axis is z, centred at x = y = 0).

The slice keeps the particles with |y| below one mean particle diameter (or --half-width-mm); each
arrow is the particle's velocity projected on the x-z plane (vx, vz), drawn from its centre, with
grey discs for the spheres' cross-sections at y = 0. Arrow lengths are scaled per panel, the
longest 1.5 slice half widths (the key above each panel gives the scale); colour is the in-plane
speed on one scale for all panels.
--field displacement draws (ux, uz), the displacement since the start of shearing, instead.
Writes <RUN_DIR>/velocity_field.png (displacement_field.png) unless --out is given.
"""

import argparse
import math

import numpy as np
from matplotlib.colors import Normalize

import common

DEFAULT_NAMES = {"velocity": "velocity_field.png", "displacement": "displacement_field.png"}
COMPONENTS = {"velocity": ("vx_mm_s", "vz_mm_s", "in-plane speed (mm/s)", "mm/s", "velocity"),
              "displacement": ("ux_mm", "uz_mm", "in-plane displacement (mm)", "mm",
                               "displacement since the start of shearing")}


def nice_number(x):
    """1, 2 or 5 times a power of ten, at most x."""
    if x <= 0 or not math.isfinite(x):
        return 0.0
    exponent = math.floor(math.log10(x))
    for m in (5.0, 2.0, 1.0):
        if m * 10 ** exponent <= x:
            return m * 10 ** exponent
    return 10 ** exponent


def plot(path, out, confining_kPa=None, strains=(), field="velocity", half_width_mm=None):
    if field not in COMPONENTS:
        raise common.InputError("--field %s: must be velocity or displacement" % field)
    cx, cz, bar_label, unit, what = COMPONENTS[field]
    fields_dir, run = common.locate_fields(path, confining_kPa)
    snapshots = common.select_snapshots(common.find_snapshots(fields_dir, "particles"), strains,
                                        "particles", fields_dir)
    data = []
    for strain, snap_path in snapshots:
        t = common.read_particles(snap_path)
        half = half_width_mm if half_width_mm else common.mean_diameter_mm(t)
        y = t.column("y_mm")
        keep = np.abs(y) < half
        u, w = t.column(cx)[keep], t.column(cz)[keep]
        data.append((strain, t, half, keep, u, w))
    speeds = np.concatenate([np.hypot(d[4], d[5]) for d in data])
    top_speed = float(np.nanmax(speeds)) if speeds.size else 0.0
    norm = Normalize(0.0, top_speed if top_speed > 0 else 1.0)

    n = len(data)
    extent_x = max(float(np.nanmax(np.abs(d[1].column("x_mm")) + d[1].column("radius_mm")))
                   for d in data)
    z_lo = min(float(np.nanmin(d[1].column("z_mm") - d[1].column("radius_mm"))) for d in data)
    z_hi = max(float(np.nanmax(d[1].column("z_mm") + d[1].column("radius_mm"))) for d in data)
    fig, axes = common.slice_figure(n, 2.0 * extent_x, z_hi - z_lo, right=0.86)
    quiver = None
    for ax, (strain, t, half, keep, u, w) in zip(axes[0], data):
        common.draw_sections(ax, t, half)
        x, z = t.column("x_mm")[keep], t.column("z_mm")[keep]
        speed = np.hypot(u, w)
        top = float(np.nanmax(speed)) if speed.size else 0.0
        arrow_mm = 1.5 * half  # the longest arrow: 1.5 mean diameters (the slice half width)
        if top > 0.0:
            quiver = ax.quiver(x, z, u, w, speed, cmap="viridis", norm=norm, angles="xy",
                               scale_units="xy", scale=top / arrow_mm, width=0.007,
                               headwidth=4.0, headlength=4.5, zorder=2)
            ref = nice_number(top)
            ax.quiverkey(quiver, 0.5, 1.015, ref, "%s %s" % (common.fmt_num(ref), unit),
                         labelpos="E", coordinates="axes", fontproperties={"size": 7})
        else:
            ax.text(0.5, 0.5, "no motion", transform=ax.transAxes, ha="center", fontsize=8)
        ax.set_title("\u03b5\u2090 = %s %%" % common.fmt_num(strain), fontsize=10, pad=16)
        ax.set_xlim(-extent_x, extent_x)
        ax.set_ylim(z_lo, z_hi)
        ax.set_aspect("equal")
        ax.set_xlabel("x (mm)")
        ax.tick_params(labelsize=8)
    axes[0][0].set_ylabel("z (mm)")
    if quiver is not None:
        box = axes[0][-1].get_position()
        bar = fig.colorbar(quiver, cax=fig.add_axes([0.89, box.y0 + 0.15 * box.height, 0.018,
                                                     0.7 * box.height]))
        bar.set_label(bar_label)
    where = common.pressure_label(run.confining_kPa) if run is not None else fields_dir
    fig.suptitle("DEM particle %s (%s)\n%s" % (what, where, common.slice_text(data[0][2])),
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
    parser.add_argument("--field", choices=sorted(COMPONENTS), default="velocity",
                        help="velocity (default) or displacement since the start of shearing")
    parser.add_argument("--half-width-mm", type=float, metavar="MM",
                        help="slice half width (default: one mean particle diameter)")
    parser.add_argument("--out", help="PNG to write (default: <RUN_DIR>/%s)"
                                      % DEFAULT_NAMES["velocity"])
    args = parser.parse_args(argv)
    out = args.out or common.default_out(args.run, DEFAULT_NAMES[args.field])
    return plot(args.run, out, args.confining, args.strains, args.field, args.half_width_mm)


if __name__ == "__main__":
    common.cli(main)
