#!/usr/bin/env python3
"""Writes the synthetic test fixtures under tests/data/runs/ (see the README.md there).

    /usr/bin/python3 tests/scripts/make_fixtures.py [--out tests/data/runs]

Every file written is a SYNTHETIC TEST FIXTURE: made-up numbers with plausible shapes, in the
output formats of `triaxcal run`, `triaxcal calibrate` and `triaxcal sweep` (as specified for
scripts/plot/). None of it is a simulation result and none of it is laboratory data. The
calibration fixture names real laboratory tests in data/lab/ (by path) as the curves it was
"fitted" to; it copies none of their data.

Deterministic (standard library only, fixed seeds, fixed number formatting): the same script gives
byte-identical files, which tests/scripts/test_plots.py checks.
"""

import argparse
import json
import math
import os
import random

NOTE = "synthetic test fixture (tests/data/runs/README.md): not a simulation, not lab data"

CURVE_COLUMNS = [
    "step", "axial_strain_pct", "deviator_kPa", "axial_stress_kPa", "radial_stress_kPa",
    "mean_effective_kPa", "volumetric_strain_pct", "excess_pore_pressure_kPa",
    "coordination_number", "porosity", "bonds_intact", "bonds_broken_tensile",
    "bonds_broken_shear", "inertial_number", "unbalanced_force_ratio",
]
RESPONSES = [
    "peak_deviator_kPa", "axial_strain_at_peak_pct", "E50_MPa", "residual_deviator_kPa",
    "max_contraction_pct", "final_volumetric_strain_pct", "peak_excess_pore_pressure_kPa",
    "coordination_initial", "coordination_max", "coordination_final", "bonds_broken",
]


def g(x, digits=6):
    """Fixed, platform-independent number text."""
    if isinstance(x, int):
        return str(x)
    text = "%.*g" % (digits, x)
    return "0" if text in ("-0", "0") else text


def write_csv(path, columns, rows):
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "w", newline="\n") as f:
        f.write(",".join(columns) + "\n")
        for row in rows:
            f.write(",".join(c if isinstance(c, str) else g(c) for c in row) + "\n")


def write_json(path, value):
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "w", newline="\n") as f:
        json.dump(value, f, indent=2, sort_keys=False)
        f.write("\n")


def resolved(drainage, pressures, porosity=0.40):
    return {
        "_note": NOTE,
        "sample": {"diameter_mm": 39.1, "height_mm": 80, "radius_min_mm": 0.85,
                   "radius_max_mm": 1.41, "particle_density_kg_m3": 2700, "porosity": porosity,
                   "seed": 1},
        "contact": {"friction": 0.5, "kn_N_per_m": 60000, "kn_over_ks": 1.33,
                    "local_damping": 0.7, "bond_tensile_N": 0, "bond_shear_N": 0,
                    "bond_gap_mm": 0},
        "test": {"drainage": drainage, "confining_kPa": pressures, "axial_strain_end_pct": 15,
                 "inertial_number": 0.001},
    }


# ----------------------------------------------------------------------------------------------
# Curves


def drained_curve(p, rows=31, end=15.0, n0=0.40, scale=1.0):
    """q: rise to a peak, softening that high pressure suppresses; contraction then dilation."""
    q_peak = scale * (1.9 * p + 20.0 - 0.0004 * p * p)
    eps_peak = 2.0 + 0.01 * p
    q_res = q_peak * min(0.98, 0.72 + 0.0008 * p)
    c_max = 0.3 + 0.002 * p
    dilation_rate = 0.25 * max(0.0, 1.0 - p / 320.0)
    out = []
    for i in range(rows):
        e = end * i / (rows - 1)
        if e <= eps_peak:
            q = q_peak * (e / eps_peak) * math.exp(1.0 - e / eps_peak)
        else:
            q = q_res + (q_peak - q_res) * math.exp(-(e - eps_peak) / 4.0)
        if e <= eps_peak:
            ev = c_max * (1.0 - (1.0 - e / eps_peak) ** 2)
        else:
            ev = c_max - dilation_rate * (e - eps_peak)
        cn = 4.6 + 0.002 * p + 0.5 * (e / 1.5) * math.exp(1.0 - e / 1.5) - 0.03 * e
        out.append(curve_row(i, e, q, p, p, ev, 0.0, cn, n0 - ev / 100.0 * (1.0 - n0)))
    return out


def undrained_curve(p, rows=31, end=15.0, n0=0.40):
    """Constant volume; excess pore pressure rises, then falls below 0 (dilative, dense)."""
    out = []
    for i in range(rows):
        e = end * i / (rows - 1)
        du = 0.45 * p * (e / 1.5) * math.exp(1.0 - e / 1.5) - 0.04 * p * e
        sigma3 = p - du
        q = (1.5 * sigma3 + 10.0) * (1.0 - math.exp(-e / 0.6))
        cn = 4.7 + 0.4 * (e / 2.0) * math.exp(1.0 - e / 2.0) - 0.02 * e
        out.append(curve_row(i, e, q, sigma3, p, 0.0, du, cn, n0))
    return out


def curve_row(i, e, q, sigma3, p, ev, du, cn, n):
    rate = 1.0e-3 * (1.0 + 0.15 * math.sin(0.7 * i))
    unbalanced = 2.0e-3 * (1.0 + 0.5 * math.cos(1.3 * i))
    return [i * 1000, e, q, sigma3 + q, sigma3, sigma3 + q / 3.0, ev, du, cn, n, 0, 0, 0, rate,
            unbalanced]


def summary_of(rows, p, drainage):
    col = {name: [r[k] for r in rows] for k, name in enumerate(CURVE_COLUMNS)}
    e, q = col["axial_strain_pct"], col["deviator_kPa"]
    k_peak = max(range(len(q)), key=lambda k: q[k])
    half = q[k_peak] / 2.0
    k = next(k for k in range(1, len(q)) if q[k] >= half)
    e50 = e[k - 1] + (half - q[k - 1]) * (e[k] - e[k - 1]) / (q[k] - q[k - 1])
    ev, du, cn = col["volumetric_strain_pct"], col["excess_pore_pressure_kPa"], col[
        "coordination_number"]
    return {
        "format": "triaxcal-run-summary/1",
        "status": "completed",
        "complete": True,
        "message": "",
        "note": NOTE,
        "drainage": drainage,
        "confining_kPa": float(p),
        "particles": 9012,
        "porosity_generated": 0.4012,
        "porosity_consolidated": round(0.4012 - 0.00002 * p, 5),
        "consolidation_steps": 4200 + 3 * int(p),
        "shear_steps": len(rows) * 1000 - 1000,
        "peak_deviator_kPa": round(q[k_peak], 4),
        "axial_strain_at_peak_pct": round(e[k_peak], 4),
        "residual_deviator_kPa": round(q[-1], 4),
        "E50_MPa": round(half / (e50 / 100.0) / 1000.0, 4),
        "initial_modulus_MPa": round((q[1] - q[0]) / ((e[1] - e[0]) / 100.0) / 1000.0, 4),
        "max_contraction_pct": round(max(ev), 4),
        "final_volumetric_strain_pct": round(ev[-1], 4),
        "peak_excess_pore_pressure_kPa": round(max(du), 4),
        "coordination_initial": round(cn[0], 4),
        "coordination_max": round(max(cn), 4),
        "coordination_final": round(cn[-1], 4),
        "max_inertial_number": round(max(col["inertial_number"]), 6),
        "wall_time_s": 812.5,
        "particle_steps_per_s": 3.3e5,
        "definitions": {"peak_deviator_kPa": "largest deviator q of the curve (fixture)"},
        "notes": [],
    }


def write_run(folder, rows, p, drainage):
    write_csv(os.path.join(folder, "curve.csv"), CURVE_COLUMNS, rows)
    summary = summary_of(rows, p, drainage)
    write_json(os.path.join(folder, "summary.json"), summary)
    return summary


def linear_fit(xs, ys):
    n = float(len(xs))
    mx, my = sum(xs) / n, sum(ys) / n
    sxx = sum((x - mx) ** 2 for x in xs)
    sxy = sum((x - mx) * (y - my) for x, y in zip(xs, ys))
    slope = sxy / sxx
    intercept = my - slope * mx
    ss_res = sum((y - intercept - slope * x) ** 2 for x, y in zip(xs, ys))
    ss_tot = sum((y - my) ** 2 for y in ys)
    return intercept, slope, 1.0 - ss_res / ss_tot


def fit_json(sigma3, sigma1):
    """sigma1 = a + N sigma3, N = (1 + sin phi) / (1 - sin phi), a = 2 c sqrt(N)."""
    a, n_phi, r2 = linear_fit(sigma3, sigma1)
    return {
        "points": [{"sigma3_kPa": x, "sigma1_kPa": round(y, 4)} for x, y in zip(sigma3, sigma1)],
        "fitted": True,
        "cohesion_kPa": round(a / (2.0 * math.sqrt(n_phi)), 4),
        "friction_angle_deg": round(math.degrees(math.asin((n_phi - 1.0) / (n_phi + 1.0))), 4),
        "r_squared": round(r2, 6),
        "N": round(n_phi, 6),
        "intercept_kPa": round(a, 4),
        "note": "least squares of sigma1 on sigma3 over %d peaks" % len(sigma3),
    }


def mohr_coulomb_json(peaks):
    """mohr_coulomb.json as calibrate/output/run_outputs.h describes it (total and effective fits)."""
    out = {"format": "triaxcal-mohr-coulomb/1"}
    out.update(fit_json([r[0] for r in peaks], [r[4] for r in peaks]))
    out["definition"] = "sigma1 = N sigma3 + 2 c sqrt(N) (fixture)"
    out["planned_runs"] = len(peaks)
    out["completed_runs"] = len(peaks)
    out["complete"] = True
    out["effective_stress"] = fit_json([r[5] for r in peaks], [r[5] + r[2] for r in peaks])
    return out


def make_drained_run(root):
    folder = os.path.join(root, "run_drained_3p")
    pressures = [100, 200, 300]
    write_json(os.path.join(folder, "resolved.json"), resolved("drained", pressures))
    peaks = []
    for p in pressures:
        s = write_run(os.path.join(folder, "confining_%dkPa" % p), drained_curve(p), p, "drained")
        peaks.append([float(p), "completed", s["peak_deviator_kPa"], s["axial_strain_at_peak_pct"],
                      p + s["peak_deviator_kPa"], float(p), s["E50_MPa"],
                      s["residual_deviator_kPa"], s["peak_excess_pore_pressure_kPa"]])
    # Columns as calibrate/output/run_outputs.h writes them (sigma1_at_peak_kPa = confining + q_peak).
    write_csv(os.path.join(folder, "peaks.csv"),
              ["confining_kPa", "status", "peak_deviator_kPa", "axial_strain_at_peak_pct",
               "sigma1_at_peak_kPa", "radial_stress_at_peak_kPa", "E50_MPa",
               "residual_deviator_kPa", "peak_excess_pore_pressure_kPa"], peaks)
    write_json(os.path.join(folder, "mohr_coulomb.json"), mohr_coulomb_json(peaks))
    make_fields(os.path.join(folder, "confining_100kPa", "fields"))


def make_undrained_run(root):
    folder = os.path.join(root, "run_undrained_1p")
    write_json(os.path.join(folder, "resolved.json"), resolved("undrained", [100]))
    write_run(folder, undrained_curve(100), 100, "undrained")


# ----------------------------------------------------------------------------------------------
# Fields: ~200 particles on a jittered grid in a small cylinder, ~400 contacts, at 0 and 10 %


def make_fields(folder, strains=(0, 10)):
    rng = random.Random(11)
    radius_sample, height, spacing = 7.0, 26.0, 2.3
    base = []
    nz = int(height / spacing)
    for iz in range(nz):
        for ix in range(-4, 5):
            for iy in range(-4, 5):
                x = ix * spacing + (iz % 2) * spacing / 2.0 + rng.uniform(-0.2, 0.2)
                y = iy * spacing + (iz % 2) * spacing / 2.0 + rng.uniform(-0.2, 0.2)
                z = (iz + 0.5) * spacing + rng.uniform(-0.2, 0.2)
                if math.hypot(x, y) <= radius_sample - 1.2:
                    base.append([x, y, z, rng.uniform(0.85, 1.41)])
    base = base[:200]
    pairs = []
    for i in range(len(base)):
        for j in range(i + 1, len(base)):
            d = math.dist(base[i][:3], base[j][:3])
            pairs.append((d - base[i][3] - base[j][3], i, j))
    pairs.sort()
    pairs = sorted(pairs[:400], key=lambda t: (t[1], t[2]))
    h0 = nz * spacing
    for strain in strains:
        e = strain / 100.0
        rows = []
        pos = []
        for k, (x0, y0, z0, r) in enumerate(base):
            # Platens move toward each other; drained: radial bulging.
            radial = 1.0 + 0.4 * e
            x, y = x0 * radial, y0 * radial
            z = h0 / 2.0 + (z0 - h0 / 2.0) * (1.0 - e)
            order = 1.0 if strain <= 5 else 0.5
            noise = 0.3 if strain == 0 else 1.5
            vz = -5.0 * order * (z0 - h0 / 2.0) / (h0 / 2.0) + rng.gauss(0.0, noise)
            vx = (2.0 * e * 10.0) * x0 / radius_sample + rng.gauss(0.0, noise)
            vy = (2.0 * e * 10.0) * y0 / radius_sample + rng.gauss(0.0, noise)
            pos.append((x, y, z))
            rows.append([k, x, y, z, r, vx, vy, vz, x - x0, y - y0, z - z0])
        write_csv(os.path.join(folder, "particles_%gpct.csv" % strain),
                  ["id", "x_mm", "y_mm", "z_mm", "radius_mm", "vx_mm_s", "vy_mm_s", "vz_mm_s",
                   "ux_mm", "uy_mm", "uz_mm"], [[c if isinstance(c, int) else round(c, 4)
                                                  for c in row] for row in rows])
        crow = []
        for _, i, j in pairs:
            (x1, y1, z1), (x2, y2, z2) = pos[i], pos[j]
            dx, dz = x2 - x1, z2 - z1
            length = math.sqrt(dx * dx + (y2 - y1) ** 2 + dz * dz)
            vertical = abs(dz) / length
            xm = (x1 + x2) / 2.0
            fn = 0.5 * rng.uniform(0.7, 1.3)
            if strain > 0:  # a strong central column carries the load
                fn += 4.0 * e * 10.0 * vertical ** 2 * math.exp(-(xm / 3.0) ** 2) * rng.uniform(
                    0.6, 1.4)
            fs = fn * rng.uniform(0.0, 0.45)
            crow.append([i, j, round(x1, 4), round(y1, 4), round(z1, 4), round(x2, 4),
                         round(y2, 4), round(z2, 4), round(fn, 5), round(fs, 5), 0])
        write_csv(os.path.join(folder, "contacts_%gpct.csv" % strain),
                  ["id1", "id2", "x1_mm", "y1_mm", "z1_mm", "x2_mm", "y2_mm", "z2_mm",
                   "normal_force_N", "shear_force_N", "bonded"], crow)


# ----------------------------------------------------------------------------------------------
# Sweeps


def responses_at(friction, porosity, p, kn=60000.0):
    """A made-up smooth response surface (not DEM physics)."""
    q = (1.9 * p + 20.0) * (1.0 + 1.2 * (friction - 0.5)) * (1.0 - 4.0 * (porosity - 0.40))
    eps_peak = (2.0 + 0.01 * p) * (1.0 + 3.0 * (porosity - 0.40)) * (60000.0 / kn) ** 0.2
    e50 = q / 2.0 / (eps_peak / 3.0 / 100.0) / 1000.0 * (kn / 60000.0) ** 0.5
    cn0 = 4.6 + 0.002 * p - 10.0 * (porosity - 0.40)
    contraction = (0.3 + 0.002 * p) * (1.0 + 5.0 * (porosity - 0.40))
    return [q, eps_peak, e50, q * 0.8, contraction, contraction - 2.0 * (0.45 - porosity),
            0.0, cn0, cn0 + 0.4, cn0 - 0.6 + 0.5 * friction, 0.0]


def make_sweep_oat(root):
    folder = os.path.join(root, "sweep_oat")
    params = ["friction", "kn_N_per_m", "porosity"]
    basep = [0.5, 60000.0, 0.40]
    deltas = [0.1, 12000.0, 0.02]
    points = [list(basep)]
    for k in range(3):
        for sign in (-1.0, 1.0):
            pt = list(basep)
            pt[k] += sign * deltas[k]
            points.append(pt)
    table = [pt + responses_at(pt[0], pt[2], 100.0, pt[1]) for pt in points]
    write_csv(os.path.join(folder, "table.csv"), params + RESPONSES,
              [[round(c, 6) for c in row] for row in table])
    sens = []
    base = table[0][3:]
    for k, name in enumerate(params):
        lo, hi = table[1 + 2 * k][3:], table[2 + 2 * k][3:]
        for r, response in enumerate(RESPONSES):
            if base[r] == 0.0:
                slope = ""
            else:
                slope = ((hi[r] - lo[r]) / base[r]) / (2.0 * deltas[k] / basep[k])
                slope = g(round(slope, 6))
            sens.append([name, response, slope, "", ""])
    write_csv(os.path.join(folder, "sensitivity.csv"),
              ["parameter", "response", "oat_slope_normalised", "morris_mu_star", "morris_sigma"],
              sens)


def make_sweep_morris(root):
    folder = os.path.join(root, "sweep_morris")
    params = ["friction", "porosity", "confining_kPa"]
    lo, hi = [0.3, 0.36, 100.0], [0.7, 0.45, 300.0]
    delta = 2.0 / 3.0  # Morris step on a 4-level grid
    rng = random.Random(5)
    rows, effects = [], {(p, r): [] for p in params for r in RESPONSES}
    for _ in range(3):
        x = [rng.choice([0.0, 1.0 / 3.0]) for _ in params]
        order = list(range(len(params)))
        rng.shuffle(order)
        trajectory = [list(x)]
        for k in order:
            x = list(x)
            x[k] += delta
            trajectory.append(x)
        values = []
        for u in trajectory:
            real = [lo[k] + u[k] * (hi[k] - lo[k]) for k in range(3)]
            real[2] = round(real[2], 4)
            resp = responses_at(real[0], real[1], real[2])
            values.append(resp)
            rows.append(real + resp)
        for step, k in enumerate(order):
            for r, response in enumerate(RESPONSES):
                effects[(params[k], response)].append(
                    (values[step + 1][r] - values[step][r]) / delta)
    write_csv(os.path.join(folder, "table.csv"), params + RESPONSES,
              [[round(c, 6) for c in row] for row in rows])
    sens = []
    for name in params:
        for response in RESPONSES:
            ee = effects[(name, response)]
            mu_star = sum(abs(v) for v in ee) / len(ee)
            mean = sum(ee) / len(ee)
            sigma = math.sqrt(sum((v - mean) ** 2 for v in ee) / (len(ee) - 1))
            sens.append([name, response, "", g(round(mu_star, 6)), g(round(sigma, 6))])
    write_csv(os.path.join(folder, "sensitivity.csv"),
              ["parameter", "response", "oat_slope_normalised", "morris_mu_star", "morris_sigma"],
              sens)


# ----------------------------------------------------------------------------------------------
# Calibration: fitted (made-up) curves beside the real lab tests they name


def make_calibration(root):
    folder = os.path.join(root, "calibration")
    rng = random.Random(3)
    rows, best = [], math.inf
    for i in range(24):
        if i < 8:  # exploration, then convergence towards (0.52, 61000)
            friction = 0.35 + 0.3 * rng.random()
            kn = 40000.0 + 40000.0 * rng.random()
        else:
            friction = 0.52 + rng.gauss(0.0, 0.06 / (1 + i / 6))
            kn = 61000.0 + rng.gauss(0.0, 8000.0 / (1 + i / 6))
        objective = 0.05 + 4.0 * (friction - 0.52) ** 2 + ((kn - 61000.0) / 40000.0) ** 2 \
            + 0.01 * rng.random()
        text = g(round(objective, 6))
        if i == 5:  # a failed evaluation (e.g. servo not converged) has no finite objective
            text = "inf"
        else:
            best = min(best, objective)
        rows.append([i, text, g(round(best, 6)), round(friction, 5), round(kn, 1)])
    write_csv(os.path.join(folder, "history.csv"),
              ["evaluation", "objective", "best_objective", "friction", "kn_N_per_m"], rows)
    conditions = [
        ["fundao_TX-18", "data/lab/fundao/TX-18.json", "100", "drained"],
        ["fundao_TX-02", "data/lab/fundao/TX-02.json", "200", "undrained"],
    ]
    write_csv(os.path.join(folder, "conditions.csv"),
              ["condition", "lab_metadata", "confining_kPa", "drainage"], conditions)
    fit_drained = drained_curve(100, rows=31, end=20.0, scale=1.05)
    write_run(os.path.join(folder, "fit", "fundao_TX-18"), fit_drained, 100, "drained")
    fit_undrained = []
    for i in range(31):
        e = 10.0 * i / 30
        du = 195.0 * (1.0 - math.exp(-e / 0.8))
        q = 70.0 * (e / 0.3) * math.exp(1.0 - e / 0.3)
        fit_undrained.append(curve_row(i, e, q, 200.0 - du, 200.0, 0.0, du, 4.3 - 0.08 * e, 0.40))
    write_run(os.path.join(folder, "fit", "fundao_TX-02"), fit_undrained, 200, "undrained")


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=os.path.join(here, "..", "data", "runs"),
                        help="folder to write (default: tests/data/runs)")
    args = parser.parse_args()
    make_drained_run(args.out)
    make_undrained_run(args.out)
    make_sweep_oat(args.out)
    make_sweep_morris(args.out)
    make_calibration(args.out)


if __name__ == "__main__":
    main()
