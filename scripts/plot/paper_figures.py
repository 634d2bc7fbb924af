"""The analogues of the paper's Figures 3, 6, 7, 8 and 10-12 from a reproduction batch.

Every figure is labelled "DEM (triaxcal)": the paper's own curves are figures without numbers,
so nothing of theirs is redrawn here. One colour per porosity (viridis, dense dark, loose light)
where a panel holds one pressure; the usual pressure colours (common.pressure_colour) otherwise.
"""

import os

import numpy as np
from matplotlib import cm

import common
import force_chains
import paper_checks
import velocity_field


def porosity_colour(n, porosities):
    lo, hi = min(porosities), max(porosities)
    t = (n - lo) / (hi - lo) if hi > lo else 0.0
    return cm.viridis(0.85 * t)


def _by_pressure_panels(batch, drainage, column, ylabel, title, out, zero_line=False):
    runs = batch.select(drainage)
    if not runs:
        return None
    pressures = batch.pressures(drainage)
    porosities = batch.porosities(drainage)
    fig, axes = common.new_figure(1, len(pressures), figsize=(4.2 * len(pressures), 4.0),
                                  sharey=False)
    for ax, p in zip(axes[0], pressures):
        for r in batch.select(drainage, confining_kPa=p):
            ax.plot(r.column("axial_strain_pct"), r.column(column),
                    color=porosity_colour(r.porosity, porosities), lw=1.2,
                    label="n %s" % common.fmt_fixed(r.porosity, 2))
        if zero_line:
            ax.axhline(0.0, color="0.6", lw=0.6)
        ax.set_title(common.pressure_label(p), fontsize=10)
        ax.set_xlabel("axial strain (%)")
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel(ylabel)
    axes[0][-1].legend(fontsize=7, title="nominal porosity", title_fontsize=7)
    fig.suptitle("%s: DEM (triaxcal), %s, Table 2 contacts" % (title, drainage), fontsize=10)
    fig.tight_layout()
    return common.save_figure(fig, out)


def fig06_stress_strain(batch, out):
    return _by_pressure_panels(batch, "drained", "deviator_kPa", "deviator stress q (kPa)",
                               "Fig. 6 analogue: stress-strain", out)


def fig08_volumetric(batch, out):
    return _by_pressure_panels(batch, "drained", "volumetric_strain_pct",
                               "volumetric strain (%, compression +)",
                               "Fig. 8 analogue: volumetric strain", out, zero_line=True)


def fig03_pore_pressure(batch, out):
    runs = [r for r in batch.select("undrained") if r.porosity in paper_checks.DENSITY_NAMES]
    if not runs:
        return None
    fig, axes = common.new_figure(1, 2, figsize=(10, 4.2))
    styles = {paper_checks.DENSE_POROSITY: "-", paper_checks.LOOSE_POROSITY: "--"}
    for r in runs:
        label = "%s kPa, n %s (%s)" % (common.fmt_num(r.confining_kPa),
                                       common.fmt_fixed(r.porosity, 2),
                                       paper_checks.DENSITY_NAMES[r.porosity])
        style = dict(color=common.pressure_colour(r.confining_kPa), ls=styles[r.porosity], lw=1.2)
        axes[0][0].plot(r.column("axial_strain_pct"), r.column("deviator_kPa"), label=label,
                        **style)
        axes[0][1].plot(r.column("axial_strain_pct"), r.column("excess_pore_pressure_kPa"),
                        **style)
    axes[0][0].set_ylabel("deviator stress q (kPa)")
    axes[0][1].set_ylabel("excess pore pressure (kPa)")
    axes[0][1].axhline(0.0, color="0.6", lw=0.6)
    for ax in axes[0]:
        ax.set_xlabel("axial strain (%)")
        ax.grid(alpha=0.3)
    axes[0][0].legend(fontsize=7)
    fig.suptitle("Fig. 3 analogue: undrained (constant volume) DEM (triaxcal), the paper's two "
                 "densities", fontsize=10)
    fig.tight_layout()
    return common.save_figure(fig, out)


def fig07_peak_strength(batch, out):
    runs = batch.select("drained")
    if not runs:
        return None
    porosities = batch.porosities("drained")
    pressures = batch.pressures("drained")
    fig, axes = common.new_figure(1, 2, figsize=(10, 4.2))
    for n in porosities:
        pts = [(r.confining_kPa, r.metric("peak_deviator_kPa"))
               for r in batch.select("drained", porosity=n)]
        x, y = np.array(pts).T
        axes[0][0].plot(x, y, "o-", color=porosity_colour(n, porosities),
                        label="n %s" % common.fmt_fixed(n, 2))
    for p in pressures:
        pts = [(r.porosity, r.metric("peak_deviator_kPa"))
               for r in batch.select("drained", confining_kPa=p)]
        x, y = np.array(pts).T
        axes[0][1].plot(x, y, "o-", color=common.pressure_colour(p),
                        label=common.pressure_label(p))
    axes[0][0].set_xlabel("confining pressure (kPa)")
    axes[0][1].set_xlabel("nominal porosity (-)")
    for ax in axes[0]:
        ax.set_ylabel("peak deviator (kPa)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle("Fig. 7 analogue: peak strength, drained DEM (triaxcal)", fontsize=10)
    fig.tight_layout()
    return common.save_figure(fig, out)


def fig10_coordination(batch, out):
    runs = batch.select("drained", confining_kPa=100.0)
    if not runs:
        return None
    porosities = batch.porosities("drained")
    fig, axes = common.new_figure()
    ax = axes[0][0]
    for r in runs:
        named = paper_checks.DENSITY_NAMES.get(r.porosity)
        ax.plot(r.column("axial_strain_pct"), r.column("coordination_number"),
                color=porosity_colour(r.porosity, porosities), lw=2.0 if named else 1.0,
                label="n %s%s" % (common.fmt_fixed(r.porosity, 2),
                                  " (%s)" % named if named else ""))
    ax.set_xlabel("axial strain (%)")
    ax.set_ylabel("coordination number Cn (-), measurement sphere")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    ax.set_title("Fig. 10 analogue: coordination number, drained, 100 kPa, DEM (triaxcal)",
                 fontsize=10)
    fig.tight_layout()
    return common.save_figure(fig, out)


def field_figures(batch, out_dir):
    """Figs. 11 and 12 for the paper's two densities at 100 kPa, where the runs have fields.

    Without the fields (a committed copy of the results leaves out their ~200 MB), figures drawn
    earlier in `out_dir` are kept and listed."""
    written = []
    for n in sorted(paper_checks.DENSITY_NAMES):
        r = batch.one("drained", n, 100.0)
        tag = "n%02d" % round(100 * n)
        velocity = os.path.join(out_dir, "fig11_velocity_%s.png" % tag)
        chains = os.path.join(out_dir, "fig12_force_chains_%s.png" % tag)
        if r is not None and common.find_snapshots(r.fields_dir, "particles"):
            written.append(velocity_field.plot(r.path, velocity))
            written.append(force_chains.plot(r.path, chains))
        else:
            written += [f for f in (velocity, chains) if os.path.isfile(f)]
    return written


def table2_bond_loads(batch, out):
    runs = [r for r in batch.runs if r.bonded and r.has_column("bond_max_tension_N")]
    if not runs:
        return None
    fig, axes = common.new_figure(1, 2, figsize=(10, 4.2), sharey=True)
    styles = {"drained": "-", "undrained": "--"}
    for r in runs:
        style = dict(color=common.pressure_colour(r.confining_kPa), ls=styles.get(r.drainage, ":"),
                     lw=1.0 if r.porosity == paper_checks.LOOSE_POROSITY else 1.8)
        label = "%s, n %s, %s kPa" % (r.drainage, common.fmt_fixed(r.porosity, 2),
                                      common.fmt_num(r.confining_kPa))
        axes[0][0].plot(r.column("axial_strain_pct"), r.column("bond_max_tension_N"),
                        label=label, **style)
        axes[0][1].plot(r.column("axial_strain_pct"), r.column("bond_max_shear_N"), **style)
    strength = max(r.bond_N for r in runs)
    for ax, what in zip(axes[0], ("tension", "shear force")):
        ax.axhline(strength, color="k", lw=1.0)
        ax.text(0.2, strength * 1.15, "bond strength %s N (Table 2)" % common.fmt_num(strength),
                fontsize=8)
        ax.set_yscale("log")
        ax.set_xlabel("axial strain (%)")
        ax.set_title("largest %s on an intact bond" % what, fontsize=10)
        ax.grid(alpha=0.3, which="both")
    axes[0][0].set_ylabel("force (N)")
    axes[0][0].legend(fontsize=6)
    fig.suptitle("Table 2's 5 kN bond against the loads it carries, DEM (triaxcal)", fontsize=10)
    fig.tight_layout()
    return common.save_figure(fig, out)


def all_figures(batch, out_dir):
    os.makedirs(out_dir, exist_ok=True)
    written = [
        fig03_pore_pressure(batch, os.path.join(out_dir, "fig03_pore_pressure.png")),
        fig06_stress_strain(batch, os.path.join(out_dir, "fig06_stress_strain.png")),
        fig07_peak_strength(batch, os.path.join(out_dir, "fig07_peak_strength.png")),
        fig08_volumetric(batch, os.path.join(out_dir, "fig08_volumetric.png")),
        fig10_coordination(batch, os.path.join(out_dir, "fig10_coordination.png")),
        table2_bond_loads(batch, os.path.join(out_dir, "table2_bond_loads.png")),
    ]
    written += field_figures(batch, out_dir)
    return [w for w in written if w]
