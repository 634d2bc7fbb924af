#!/usr/bin/env python3
"""The contact laws side by side: peak friction angle against rolling friction, E50 against
confining pressure for the linear and the Hertz-Mindlin law.

    scripts/plot/contact_laws.py --rolling SWEEP_DIR --pressure LABEL=SWEEP_DIR [...]
                                 [--out PNG]

--rolling   a `triaxcal sweep` folder whose table.csv moves rolling_friction (one drained
            confining pressure): the peak friction angle phi = asin(q / (q + 2 sigma3')) of each
            point, from its peak deviator q and the base job's confining pressure;
--pressure  LABEL=SWEEP_DIR, one per law: a sweep over confining_kPa; E50 against pressure,
            each law's line labelled, with the ratio of its last E50 to its first.
Writes <first SWEEP_DIR>/contact_laws.png unless --out is given. Simulation output, not lab data.
"""

import argparse
import math
import os

import common

DEFAULT_NAME = "contact_laws.png"


def completed_rows(sweep_dir, needed):
    table = common.read_table(os.path.join(sweep_dir, "table.csv"), required=needed + ("status",))
    rows = [r for r in table.row_dicts() if r["status"] == "completed"]
    if not rows:
        raise common.InputError("%s: no completed point in table.csv" % sweep_dir)
    return rows


def base_confining_kPa(sweep_dir):
    resolved = common.read_json(os.path.join(sweep_dir, "base_resolved.json"))
    value = resolved.get("test", {}).get("confining_kPa")
    if isinstance(value, list):
        if len(value) != 1:
            raise common.InputError("%s: the rolling sweep must run at one confining pressure"
                                    % sweep_dir)
        value = value[0]
    if not isinstance(value, (int, float)) or value <= 0:
        raise common.InputError("%s: base_resolved.json has no test.confining_kPa" % sweep_dir)
    return float(value)


def peak_friction_angle_deg(q_kPa, sigma3_kPa):
    # Drained triaxial compression: sigma1 = sigma3 + q, sin(phi) = (s1 - s3) / (s1 + s3).
    return math.degrees(math.asin(q_kPa / (q_kPa + 2.0 * sigma3_kPa)))


def plot(rolling_dir, pressure_dirs, out):
    fig, axes = common.new_figure(1, 2, figsize=(10, 4))
    ax = axes[0][0]
    sigma3 = base_confining_kPa(rolling_dir)
    rows = sorted(completed_rows(rolling_dir, ("rolling_friction", "peak_deviator_kPa")),
                  key=lambda r: float(r["rolling_friction"]))
    mu_r = [float(r["rolling_friction"]) for r in rows]
    phi = [peak_friction_angle_deg(float(r["peak_deviator_kPa"]), sigma3) for r in rows]
    ax.plot(mu_r, phi, "o-", color="black")
    for x, y in zip(mu_r, phi):
        ax.annotate("%.1f\u00b0" % y, (x, y), textcoords="offset points", xytext=(4, -12),
                    fontsize=8)
    ax.set_xlabel("rolling friction \u03bc_r")
    ax.set_ylabel("peak friction angle \u03c6 (\u00b0)")
    ax.set_title("Peak friction angle, %s" % common.pressure_label(sigma3), fontsize=10)
    ax.grid(True, alpha=0.3)

    ax = axes[0][1]
    for k, (label, folder) in enumerate(pressure_dirs):
        rows = sorted(completed_rows(folder, ("confining_kPa", "E50_MPa")),
                      key=lambda r: float(r["confining_kPa"]))
        p = [float(r["confining_kPa"]) for r in rows]
        e50 = [float(r["E50_MPa"]) for r in rows]
        ratio = " (x%.2f from %s to %s kPa)" % (e50[-1] / e50[0], common.fmt_num(p[0]),
                                                 common.fmt_num(p[-1])) if len(p) > 1 else ""
        ax.plot(p, e50, "o" + common.LINESTYLES[k % len(common.LINESTYLES)], label=label + ratio)
    ax.set_xlabel("confining pressure \u03c3\u2083' (kPa)")
    ax.set_ylabel("E50 (MPa)")
    ax.set_title("Secant modulus at half the peak", fontsize=10)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    fig.suptitle("Contact laws (simulation output, not lab data)", fontsize=10)
    fig.tight_layout()
    return common.save_figure(fig, out)


def parse_labelled(text):
    label, sep, folder = text.partition("=")
    if not sep or not label or not folder:
        raise common.InputError("--pressure %s: expected LABEL=SWEEP_DIR" % text)
    return label, folder


def main(argv):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rolling", required=True, metavar="SWEEP_DIR")
    parser.add_argument("--pressure", action="append", default=[], metavar="LABEL=SWEEP_DIR")
    parser.add_argument("--out")
    args = parser.parse_args(argv)
    pressure_dirs = [parse_labelled(t) for t in args.pressure]
    if not pressure_dirs:
        raise common.InputError("--pressure: give at least one LABEL=SWEEP_DIR")
    for folder in [args.rolling] + [f for _, f in pressure_dirs]:
        common.require_dir(folder)
    out = args.out or common.default_out(args.rolling, DEFAULT_NAME)
    return plot(args.rolling, pressure_dirs, out)


if __name__ == "__main__":
    common.cli(main)
