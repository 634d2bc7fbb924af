#!/usr/bin/env python3
"""Sensitivity sweep figures: tornado of normalised OAT slopes, Morris mu*/sigma, or scatter.

    scripts/plot/sweep.py SWEEP_DIR [--kind tornado|morris|scatter] [--responses NAME ...]
                          [--out PNG]

SWEEP_DIR is the output folder of `triaxcal sweep`:
  table.csv        one row per point: the parameter columns, then the response columns
                   (peak_deviator_kPa, axial_strain_at_peak_pct, E50_MPa, ...);
  sensitivity.csv  parameter, response, oat_slope_normalised, morris_mu_star, morris_sigma
                   (empty cells where a measure does not apply).

--kind tornado  one panel per response: the parameters' normalised one-at-a-time slopes as bars,
                largest |slope| on top (blue positive, red negative);
--kind morris   one panel per response: Morris mu* against sigma, one labelled point per parameter;
--kind scatter  every response against every parameter (rows: responses, columns: parameters),
                points coloured by confining pressure when confining_kPa is a swept parameter;
                a parameter the sweep moved on a log scale ("scale": "log" in resolved.json,
                e.g. kn) gets a log axis; ticks are few and compact (6x10^4), so they do not
                overlap in narrow panels.
Without --kind: tornado when sensitivity.csv has OAT slopes, else morris. --responses limits the
panels (default: all responses with a non-zero value; scatter: the first four that vary).
Writes <SWEEP_DIR>/sweep_<kind>.png unless --out is given.
"""

import argparse
import json
import math
import os

import numpy as np
from matplotlib.ticker import FixedLocator, FuncFormatter, LogLocator, MaxNLocator, NullFormatter

import common

RESPONSES = [
    "peak_deviator_kPa", "axial_strain_at_peak_pct", "E50_MPa", "residual_deviator_kPa",
    "max_contraction_pct", "final_volumetric_strain_pct", "peak_excess_pore_pressure_kPa",
    "coordination_initial", "coordination_max", "coordination_final", "bonds_broken",
]
NOT_PARAMETERS = {"point", "index", "id", "status", "seed", "message", "wall_time_s"}
KINDS = ("tornado", "morris", "scatter")


def load_sensitivity(sweep_dir):
    """{response: {parameter: (oat, mu_star, sigma)}} in file order; NaN where empty."""
    t = common.read_table(os.path.join(sweep_dir, "sensitivity.csv"),
                          required=("parameter", "response"))
    columns = [t.column(c) if t.has(c) else np.full(len(t), math.nan)
               for c in ("oat_slope_normalised", "morris_mu_star", "morris_sigma")]
    out = {}
    for k, (param, response) in enumerate(zip(t.text("parameter"), t.text("response"))):
        out.setdefault(response, {})[param] = tuple(float(c[k]) for c in columns)
    return out


def load_table(sweep_dir):
    return common.read_table(os.path.join(sweep_dir, "table.csv"))


def column_of_key(key):
    """The table column of a sweep job key (calibrate/study/sweep.cpp, kSweepableKeys):
    contact.kn_N_per_m -> kn_N_per_m, walls.kn_N_per_m -> wall_kn_N_per_m."""
    section, _, name = key.rpartition(".")
    return ("wall_" + name) if section == "walls" else name


def log_scaled_columns(sweep_dir):
    """The table columns the sweep moved on a log scale, from its resolved.json (the sweep job
    with defaults filled in: parameters[].scale). Empty when the file is absent."""
    path = os.path.join(sweep_dir, "resolved.json")
    if not os.path.isfile(path):
        return set()
    try:
        with open(path, encoding="utf-8") as f:
            parameters = json.load(f).get("parameters", [])
    except (OSError, ValueError, AttributeError) as e:
        raise common.InputError("%s: cannot read the sweep's parameters: %s" % (path, e))
    return {column_of_key(p["key"]) for p in parameters
            if isinstance(p, dict) and isinstance(p.get("key"), str) and p.get("scale") == "log"}


def compact_number(value, _position=None):
    """A tick label: 0.45, 120, 6x10^4 (mathtext) for |value| >= 1e4 or < 1e-3."""
    if value == 0 or not math.isfinite(value):
        return "0" if value == 0 else ""
    exponent = int(math.floor(math.log10(abs(value)) + 1e-9))
    if -3 <= exponent < 4:
        return "%g" % float("%.3g" % value)
    mantissa = float("%.2g" % (value / 10.0 ** exponent))
    if mantissa == 1:
        return r"$10^{%d}$" % exponent
    return r"$%g\times10^{%d}$" % (mantissa, exponent)


def style_parameter_axis(ax, values, log):
    """At most four compact x ticks; a log axis (ticks at the swept values when few) if `log`."""
    if log:
        ax.set_xscale("log")
        distinct = sorted(set(float(v) for v in values if math.isfinite(v) and v > 0))
        if 0 < len(distinct) <= 4:
            ax.xaxis.set_major_locator(FixedLocator(distinct))
        else:
            ax.xaxis.set_major_locator(LogLocator(numticks=4))
        ax.xaxis.set_minor_formatter(NullFormatter())
    else:
        ax.xaxis.set_major_locator(MaxNLocator(nbins=4, steps=[1, 2, 2.5, 5, 10]))
    ax.xaxis.set_major_formatter(FuncFormatter(compact_number))


def split_columns(table, sensitivity=None):
    """(parameter columns, response columns) of table.csv.

    Parameters: the columns before the first response column (the documented order), or, when
    no known response column is present, those named as parameters in sensitivity.csv; columns
    such as point/status and non-numeric ones are never parameters.
    """
    known = [c for c in table.columns if c in RESPONSES]
    if known:
        first = table.columns.index(known[0])
        params = table.columns[:first]
        responses = [c for c in table.columns[first:] if table.is_numeric(c)]
    else:
        named = set()
        for per_param in (sensitivity or {}).values():
            named.update(per_param)
        params = [c for c in table.columns if c in named]
        responses = [c for c in table.columns if c not in named and table.is_numeric(c)]
    params = [c for c in params if c not in NOT_PARAMETERS and table.is_numeric(c)]
    responses = [c for c in responses if c not in NOT_PARAMETERS]
    return params, responses


def ordered_responses(names):
    return sorted(names, key=lambda n: (RESPONSES.index(n) if n in RESPONSES else len(RESPONSES)))


def _grid(n, panel_w=3.2, panel_h=2.5):
    ncols = min(3, n)
    nrows = int(math.ceil(n / float(ncols)))
    size = (max(6.4, panel_w * ncols + 0.4), max(4.8, panel_h * nrows + 0.7))
    fig, axes = common.new_figure(nrows, ncols, figsize=size)
    flat = [ax for row in axes for ax in row]
    for ax in flat[n:]:
        ax.set_visible(False)
    return fig, flat[:n]


def _pick(responses_available, wanted, path):
    if not wanted:
        return responses_available
    missing = [w for w in wanted if w not in responses_available]
    if missing:
        raise common.InputError("%s: no values for response(s) %s (have: %s)" % (
            path, ", ".join(missing), ", ".join(responses_available)))
    return list(wanted)


def responses_with(sensitivity, index):
    """Responses with a finite, non-zero value of measure `index` (0 OAT, 1 Morris mu*)."""
    return [r for r in ordered_responses(sensitivity)
            if any(math.isfinite(v[index]) and v[index] != 0 for v in sensitivity[r].values())]


def has_measure(sensitivity, index):
    return any(math.isfinite(v[index]) for per in sensitivity.values() for v in per.values())


def plot_tornado(sweep_dir, out, responses=()):
    sens = load_sensitivity(sweep_dir)
    with_values = responses_with(sens, 0)
    path = os.path.join(sweep_dir, "sensitivity.csv")
    if not with_values:
        raise common.InputError("%s: no oat_slope_normalised values (not a one-at-a-time sweep; "
                                "try --kind morris)" % path)
    chosen = _pick(with_values, responses, path)
    fig, axes = _grid(len(chosen))
    for ax, response in zip(axes, chosen):
        items = [(p, v[0]) for p, v in sens[response].items() if math.isfinite(v[0])]
        items.sort(key=lambda pv: abs(pv[1]))
        names = [p for p, _ in items]
        values = np.array([v for _, v in items])
        ax.barh(range(len(items)), values, color=np.where(values >= 0, "#1f77b4", "#d62728"),
                height=0.6)
        ax.set_yticks(range(len(items)))
        ax.set_yticklabels([common.split_unit(n)[0] for n in names], fontsize=8)
        ax.axvline(0.0, color="0.3", linewidth=0.8)
        ax.set_title(common.axis_label(response), fontsize=9)
        ax.tick_params(axis="x", labelsize=8)
        ax.grid(True, axis="x", color="0.9", linewidth=0.6)
        ax.set_xlabel("normalised OAT slope (-)", fontsize=8)
    fig.suptitle("One-at-a-time sensitivity: (\u0394R/R\u2080)/(\u0394p/p\u2080) around the base "
                 "point", fontsize=10)
    fig.tight_layout()
    return common.save_figure(fig, out)


def plot_morris(sweep_dir, out, responses=()):
    sens = load_sensitivity(sweep_dir)
    with_values = responses_with(sens, 1)
    path = os.path.join(sweep_dir, "sensitivity.csv")
    if not with_values:
        raise common.InputError("%s: no morris_mu_star values (not a Morris sweep; try --kind "
                                "tornado)" % path)
    chosen = _pick(with_values, responses, path)
    fig, axes = _grid(len(chosen))
    for ax, response in zip(axes, chosen):
        unit = common.split_unit(response)[1]
        top = 0.0
        for k, (param, v) in enumerate(sens[response].items()):
            if not math.isfinite(v[1]):
                continue
            sigma = v[2] if math.isfinite(v[2]) else 0.0
            colour = "C%d" % (k % 10)
            ax.plot([v[1]], [sigma], "o", color=colour, markersize=6)
            ax.annotate(common.split_unit(param)[0], (v[1], sigma), textcoords="offset points",
                        xytext=(4, 3 - 9 * (k % 2)), fontsize=7.5, color=colour)
            top = max(top, v[1], sigma)
        top = top * 1.4 if top > 0 else 1.0
        ax.plot([0, top], [0, top], ":", color="0.6", linewidth=0.8)  # sigma = mu*
        ax.set_xlim(0, top)
        ax.set_ylim(0, top)
        ax.set_title(common.axis_label(response), fontsize=9)
        ax.set_xlabel("\u03bc* (%s)" % unit, fontsize=8)
        ax.set_ylabel("\u03c3 (%s)" % unit, fontsize=8)
        ax.tick_params(labelsize=8)
        ax.grid(True, color="0.9", linewidth=0.6)
    fig.suptitle("Morris elementary effects: mean |EE| (\u03bc*) vs spread (\u03c3); "
                 "dotted: \u03c3 = \u03bc*", fontsize=10)
    fig.tight_layout()
    return common.save_figure(fig, out)


def plot_scatter(sweep_dir, out, responses=()):
    table = load_table(sweep_dir)
    sens_path = os.path.join(sweep_dir, "sensitivity.csv")
    sens = load_sensitivity(sweep_dir) if os.path.isfile(sens_path) else None
    params, all_responses = split_columns(table, sens)
    if not params:
        raise common.InputError("%s: no parameter columns before the response columns"
                                % table.path)
    varying = []
    for r in all_responses:
        v = table.column(r)
        v = v[np.isfinite(v)]
        if v.size and np.ptp(v) > 0:
            varying.append(r)
    chosen = _pick(all_responses, responses, table.path) if responses else varying[:4]
    if not chosen:
        raise common.InputError("%s: no response varies over the sweep" % table.path)
    nrows, ncols = len(chosen), len(params)
    fig, axes = common.new_figure(nrows, ncols, figsize=(max(6.4, 2.4 * ncols + 0.8),
                                                         max(4.8, 2.0 * nrows + 0.8)),
                                  sharex="col", sharey="row")
    if "confining_kPa" in params:
        colours = [common.pressure_colour(p) for p in table.column("confining_kPa")]
    else:
        colours = "#1f77b4"
    log_columns = log_scaled_columns(sweep_dir)
    for i, response in enumerate(chosen):
        y = table.column(response)
        for j, param in enumerate(params):
            ax = axes[i][j]
            x = table.column(param)
            ax.scatter(x, y, c=colours, s=18, edgecolors="black", linewidths=0.4)
            style_parameter_axis(ax, x, param in log_columns)
            ax.grid(True, color="0.9", linewidth=0.6)
            ax.tick_params(labelsize=7)
            if i == nrows - 1:
                ax.set_xlabel(common.axis_label(param) + (", log scale" if param in log_columns
                                                          else ""), fontsize=8)
            if j == 0:
                ax.set_ylabel(common.axis_label(response), fontsize=8)
    fig.suptitle("Sweep responses against parameters (%d points)%s" % (
        len(table), ", coloured by confining pressure" if "confining_kPa" in params else ""),
        fontsize=10)
    fig.tight_layout()
    return common.save_figure(fig, out)


PLOTTERS = {"tornado": plot_tornado, "morris": plot_morris, "scatter": plot_scatter}


def default_kind(sweep_dir):
    sens_path = os.path.join(sweep_dir, "sensitivity.csv")
    if not os.path.isfile(sens_path):
        return "scatter"
    return "tornado" if has_measure(load_sensitivity(sweep_dir), 0) else "morris"


def plot(sweep_dir, out=None, kind=None, responses=()):
    common.require_dir(sweep_dir)
    kind = kind or default_kind(sweep_dir)
    if kind not in PLOTTERS:
        raise common.InputError("--kind %s: must be one of %s" % (kind, ", ".join(KINDS)))
    out = out or os.path.join(sweep_dir, "sweep_%s.png" % kind)
    return PLOTTERS[kind](sweep_dir, out, responses)


def main(argv):
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("sweep", metavar="SWEEP_DIR", help="output folder of `triaxcal sweep`")
    parser.add_argument("--kind", choices=KINDS,
                        help="tornado, morris or scatter (default: tornado for OAT sweeps, "
                             "morris otherwise)")
    parser.add_argument("--responses", nargs="+", default=[], metavar="NAME",
                        help="response columns to show, e.g. peak_deviator_kPa E50_MPa")
    parser.add_argument("--out", help="PNG to write (default: <SWEEP_DIR>/sweep_<kind>.png)")
    args = parser.parse_args(argv)
    return plot(args.sweep, args.out, args.kind, args.responses)


if __name__ == "__main__":
    common.cli(main)
