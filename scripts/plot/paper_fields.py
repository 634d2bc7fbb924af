"""Numbers from field snapshots for the paper's statements on velocity fields and force chains.

The paper describes its Figures 11 and 12 in words only ("ordered", "radial outward motion",
"a strong core column"). These measures turn each word into a number that a stated rule can
test (paper_checks.py); every one is computed from a run's fields/ snapshots:

  velocity_order_r2      R^2 of the straight line fitted to vz against z over every particle.
                         Platens moving toward each other at equal speed give the affine field
                         vz = -rate (z - z_mid): R^2 near 1 is the ordered field, near 0 disorder.
  top_down_fraction      share of the particles in the top fifth of the sample moving down (vz < 0)
  bottom_up_fraction     share of the particles in the bottom fifth moving up (vz > 0)
  wall_outflow_fraction  share of the particles within one mean diameter of the lateral wall that
                         move outward (radial velocity > 0)
  wall_outflow_speed     their mean radial velocity over the platen speed (rate x height / 2)
  core_force_ratio       mean vertical force component |Fn nz| of the contacts whose midpoint lies
                         in the core (radius < half the sample's) over that of all contacts:
                         1 is a homogeneous network, > 1 a core carrying more than its share
  force_cov              coefficient of variation of the compressive normal forces
"""

import csv
import math
import os

import numpy as np

import common

FIELD_COLUMNS = ["job", "porosity", "confining_kPa", "snapshot_pct", "axial_strain_pct",
                 "velocity_order_r2", "top_down_fraction", "bottom_up_fraction",
                 "wall_outflow_fraction", "wall_outflow_speed", "core_force_ratio", "force_cov"]


def _walls(fields_dir, strain):
    name = "walls_%spct.json" % common.fmt_num(strain)
    path = os.path.join(fields_dir, name)
    return common.read_json(path)


def _snapshot_strain_reached(fields_dir, snapshot_pct):
    path = os.path.join(fields_dir, "snapshots.csv")
    if not os.path.isfile(path):
        return snapshot_pct
    table = common.read_table(path, required=("snapshot_pct", "axial_strain_pct"))
    for s, e in zip(table.column("snapshot_pct"), table.column("axial_strain_pct")):
        if abs(s - snapshot_pct) < 1e-9:
            return float(e)
    return snapshot_pct


def velocity_measures(particles, walls, platen_speed_mm_s):
    x, y, z = (particles.column(c) for c in ("x_mm", "y_mm", "z_mm"))
    vx, vy, vz = (particles.column(c) for c in ("vx_mm_s", "vy_mm_s", "vz_mm_s"))
    radius = particles.column("radius_mm")
    bottom, top = float(walls["bottom_z_mm"]), float(walls["top_z_mm"])
    height = top - bottom
    r2 = common.line_r2(z, vz, if_constant=0.0)
    top_layer = z > top - 0.2 * height
    bottom_layer = z < bottom + 0.2 * height
    r = np.hypot(x, y)
    d_mean = 2.0 * float(np.mean(radius))
    near_wall = (r + radius) > float(walls["lateral_radius_mm"]) - d_mean
    radial = (x * vx + y * vy) / np.maximum(r, 1e-12)
    return {
        "velocity_order_r2": r2,
        "top_down_fraction": float(np.mean(vz[top_layer] < 0)) if top_layer.any() else math.nan,
        "bottom_up_fraction":
            float(np.mean(vz[bottom_layer] > 0)) if bottom_layer.any() else math.nan,
        "wall_outflow_fraction":
            float(np.mean(radial[near_wall] > 0)) if near_wall.any() else math.nan,
        "wall_outflow_speed": float(np.mean(radial[near_wall])) / platen_speed_mm_s
        if near_wall.any() and platen_speed_mm_s > 0 else math.nan,
    }


def force_measures(contacts, walls):
    x1, y1, z1, x2, y2, z2 = (contacts.column(c) for c in
                              ("x1_mm", "y1_mm", "z1_mm", "x2_mm", "y2_mm", "z2_mm"))
    fn = contacts.column("normal_force_N")
    length = np.sqrt((x2 - x1) ** 2 + (y2 - y1) ** 2 + (z2 - z1) ** 2)
    nz = np.abs(z2 - z1) / np.maximum(length, 1e-12)
    vertical = np.maximum(fn, 0.0) * nz
    mid_r = np.hypot(0.5 * (x1 + x2), 0.5 * (y1 + y2))
    core = mid_r < 0.5 * float(walls["lateral_radius_mm"])
    compressive = fn[fn > 0]
    mean_all = float(np.mean(vertical)) if len(vertical) else math.nan
    return {
        "core_force_ratio": float(np.mean(vertical[core])) / mean_all
        if core.any() and mean_all > 0 else math.nan,
        "force_cov": float(np.std(compressive) / np.mean(compressive))
        if len(compressive) else math.nan,
    }


def run_field_measures(run):
    """[dict] of FIELD_COLUMNS, one per snapshot of a MatrixRun that has fields (else [])."""
    fields_dir = run.fields_dir
    particle_snaps = dict(common.find_snapshots(fields_dir, "particles"))
    contact_snaps = dict(common.find_snapshots(fields_dir, "contacts"))
    rate = run.metric("axial_strain_rate_per_s") or 0.0
    out = []
    for strain in sorted(set(particle_snaps) & set(contact_snaps)):
        walls = _walls(fields_dir, strain)
        platen_speed = rate * float(walls["height_mm"]) / 2.0
        row = {"job": run.job, "porosity": run.porosity, "confining_kPa": run.confining_kPa,
               "snapshot_pct": strain,
               "axial_strain_pct": _snapshot_strain_reached(fields_dir, strain)}
        row.update(velocity_measures(common.read_table(particle_snaps[strain]), walls,
                                     platen_speed))
        row.update(force_measures(common.read_contacts(contact_snaps[strain]), walls))
        out.append(row)
    return out


def write_field_measures(rows, path):
    tmp = path + ".tmp"
    with open(tmp, "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(FIELD_COLUMNS)
        for row in rows:
            writer.writerow([common.fmt_num(row[c], 6) if isinstance(row[c], float) else row[c]
                             for c in FIELD_COLUMNS])
    os.replace(tmp, path)
    return path


def read_field_measures(path):
    """The rows of a field_measures.csv written earlier (the committed results keep the numbers
    after the multi-megabyte snapshots are left out)."""
    table = common.read_table(path, required=FIELD_COLUMNS)
    rows = []
    for d in table.row_dicts():
        row = {"job": d["job"]}
        for c in FIELD_COLUMNS[1:]:
            row[c] = float(d[c]) if d[c] not in ("", "nan") else math.nan
        rows.append(row)
    return rows
