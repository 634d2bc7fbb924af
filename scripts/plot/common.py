"""Shared reading and figure helpers for the plotting scripts in scripts/plot/.

Reads what `triaxcal run`, `triaxcal calibrate` and `triaxcal sweep` write (the formats are
listed in each loader below) and the laboratory tests of data/lab/ (data/lab/README.md).

Conventions every script follows:
  * columns are read by name, never by position; extra columns are ignored;
  * a missing file, column or key raises InputError, whose message names the file and what is
    missing; `cli()` turns it into one line on stderr and exit code 2 (as `triaxcal` does for bad
    input);
  * one colour per confining pressure across all figures (`pressure_colour`);
  * figures are 6.4 x 4.8 in at 150 dpi unless a script needs more panels, written atomically
    (to <out>.tmp, then renamed).

Python 3 standard library + matplotlib + numpy (Debian's python3-matplotlib). Headless: the Agg
backend is selected here, before pyplot is imported anywhere.
"""

import csv
import json
import math
import os
import re
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  (after the backend is chosen)
import numpy as np  # noqa: E402
from matplotlib.collections import PatchCollection  # noqa: E402
from matplotlib.patches import Circle  # noqa: E402

FIGSIZE = (6.4, 4.8)
DPI = 150

LAB_FORMAT = "triaxcal-lab-test/1"


class InputError(Exception):
    """Bad or missing input: a file, a column or a key. The message says which."""


# ----------------------------------------------------------------------------------------------
# Generic CSV / JSON reading


class Table:
    """A CSV file read by column name. Cells stay text until a column is asked for."""

    def __init__(self, path, columns, rows):
        self.path = path
        self.columns = columns
        self.rows = rows  # list of lists of str, one per data line

    def __len__(self):
        return len(self.rows)

    def has(self, name):
        return name in self.columns

    def _index(self, name):
        try:
            return self.columns.index(name)
        except ValueError:
            raise InputError(
                "%s: no column '%s' (columns: %s)" % (self.path, name, ", ".join(self.columns))
            ) from None

    def text(self, name):
        """The column as a list of strings."""
        i = self._index(name)
        return [row[i] for row in self.rows]

    def column(self, name):
        """The column as floats; an empty cell becomes NaN, 'inf'/'nan' are accepted."""
        i = self._index(name)
        values = np.empty(len(self.rows))
        for k, row in enumerate(self.rows):
            cell = row[i].strip()
            if cell == "":
                values[k] = math.nan
                continue
            try:
                values[k] = float(cell)
            except ValueError:
                raise InputError(
                    "%s:%d: %s = '%s': not a number" % (self.path, k + 2, name, cell)
                ) from None
        return values

    def is_numeric(self, name):
        """True when every non-empty cell of the column parses as a number."""
        try:
            self.column(name)
        except InputError:
            return False
        return True

    def row_dicts(self):
        return [dict(zip(self.columns, row)) for row in self.rows]


def read_table(path, required=()):
    """Reads a comma-separated file with a header line (UTF-8, BOM and CRLF tolerated).

    `required` lists columns that must be present; a missing one raises InputError naming it.
    """
    if not os.path.isfile(path):
        raise InputError("%s: file not found" % path)
    with open(path, newline="", encoding="utf-8-sig") as f:
        reader = csv.reader(f)
        try:
            header = next(reader)
        except StopIteration:
            raise InputError("%s: empty file (no header line)" % path) from None
        header = [h.strip() for h in header]
        rows = []
        for line_no, row in enumerate(reader, start=2):
            if not row:
                continue
            if len(row) != len(header):
                raise InputError(
                    "%s:%d: %d cells, the header has %d" % (path, line_no, len(row), len(header))
                )
            rows.append(row)
    table = Table(path, header, rows)
    for name in required:
        table._index(name)
    return table


def read_json(path):
    if not os.path.isfile(path):
        raise InputError("%s: file not found" % path)
    with open(path, encoding="utf-8-sig") as f:
        try:
            return json.load(f)
        except json.JSONDecodeError as e:
            raise InputError("%s:%d: invalid JSON: %s" % (path, e.lineno, e.msg)) from None


def read_json_if_exists(path):
    return read_json(path) if os.path.isfile(path) else None


def require_dir(path):
    if not os.path.exists(path):
        raise InputError("%s: no such file or directory" % path)
    if not os.path.isdir(path):
        raise InputError("%s: not a directory" % path)


# ----------------------------------------------------------------------------------------------
# Runs: `triaxcal run <job.json> --out <dir>`
#
#   <dir>/resolved.json
#   <dir>/mohr_coulomb.json, <dir>/peaks.csv                        (several pressures)
#   <dir>/confining_<P>kPa/{curve.csv, summary.json, fields/}        (several pressures)
#   <dir>/{curve.csv, summary.json, fields/}                         (one pressure)

CURVE_FILE = "curve.csv"
_CONFINING_DIR = re.compile(r"^confining_([0-9]+(?:\.[0-9]*)?)kPa$")


class Run:
    """One sheared sample: one confining pressure of a `triaxcal run` output."""

    def __init__(self, path, confining_kPa, curve, summary):
        self.path = path  # the folder holding curve.csv
        self.confining_kPa = confining_kPa
        self.curve = curve
        self.summary = summary or {}

    @property
    def fields_dir(self):
        return os.path.join(self.path, "fields")


class RunSet:
    """A `triaxcal run` output folder: one Run per confining pressure, sorted by pressure."""

    def __init__(self, path, runs, resolved, mohr_coulomb, peaks):
        self.path = path
        self.runs = runs
        self.resolved = resolved
        self.mohr_coulomb = mohr_coulomb
        self.peaks = peaks

    @property
    def name(self):
        return os.path.basename(os.path.normpath(self.path)) or self.path

    def setting(self, section, key, default=None):
        """A value of resolved.json (e.g. setting("test", "drainage")), or `default`."""
        if not isinstance(self.resolved, dict):
            return default
        value = self.resolved.get(section, {})
        return value.get(key, default) if isinstance(value, dict) else default

    def description(self):
        """A short text such as 'drained, porosity 0.40' from resolved.json (may be empty)."""
        parts = []
        drainage = self.setting("test", "drainage")
        if drainage:
            parts.append(str(drainage))
        porosity = self.setting("sample", "porosity")
        if isinstance(porosity, (int, float)) and not isinstance(porosity, bool):
            parts.append("porosity %s" % fmt_fixed(porosity, 2))
        return ", ".join(parts)

    def run_at(self, confining_kPa):
        for run in self.runs:
            if abs(run.confining_kPa - confining_kPa) <= 1e-6 * max(1.0, abs(confining_kPa)):
                return run
        raise InputError(
            "%s: no run at confining pressure %s kPa (have: %s)"
            % (self.path, fmt_num(confining_kPa),
               ", ".join(fmt_num(r.confining_kPa) for r in self.runs))
        )


def batch_hint(path):
    """For an error about `path`: what to give instead when it is a `triaxcal batch` folder
    (its batch_summary.csv), which holds one output folder per job, not an output itself."""
    summary = os.path.join(path, "batch_summary.csv")
    if not os.path.isfile(summary):
        return ""
    jobs = sorted(e for e in os.listdir(path) if os.path.isdir(os.path.join(path, e)))
    example = " (e.g. %s)" % os.path.join(path, jobs[0]) if jobs else ""
    return "; it is a triaxcal batch folder: give one of its job folders%s" % example


def is_run_dir(path):
    if os.path.isfile(os.path.join(path, CURVE_FILE)):
        return True
    return bool(_confining_subdirs(path))


def _confining_subdirs(path):
    found = []
    if not os.path.isdir(path):
        return found
    for entry in os.listdir(path):
        m = _CONFINING_DIR.match(entry)
        sub = os.path.join(path, entry)
        if m and os.path.isfile(os.path.join(sub, CURVE_FILE)):
            found.append((float(m.group(1)), sub))
    return sorted(found)


def _load_one_run(folder, confining_from_name, resolved):
    curve = read_table(os.path.join(folder, CURVE_FILE), required=("axial_strain_pct",))
    summary = read_json_if_exists(os.path.join(folder, "summary.json"))
    confining = None
    if isinstance(summary, dict) and isinstance(summary.get("confining_kPa"), (int, float)):
        confining = float(summary["confining_kPa"])
    if confining is None:
        confining = confining_from_name
    if confining is None and isinstance(resolved, dict):
        pressures = resolved.get("test", {}).get("confining_kPa")
        if isinstance(pressures, (int, float)):
            confining = float(pressures)
        elif isinstance(pressures, list) and len(pressures) == 1:
            confining = float(pressures[0])
    if confining is None:
        raise InputError(
            "%s: cannot tell the confining pressure (no confining_kPa in summary.json, "
            "no confining_<P>kPa folder name, no single test.confining_kPa in resolved.json)"
            % folder
        )
    return Run(folder, confining, curve, summary)


def load_run_set(path):
    """Loads a run output. `path` may be the top folder, one confining_<P>kPa folder or a curve.csv.

    Raises InputError when nothing there is a run output.
    """
    if os.path.isfile(path) and os.path.basename(path) == CURVE_FILE:
        path = os.path.dirname(path) or "."
    require_dir(path)
    top = path
    single = None
    m = _CONFINING_DIR.match(os.path.basename(os.path.normpath(path)))
    if m and os.path.isfile(os.path.join(path, CURVE_FILE)):
        # A single pressure folder of a multi-pressure run: the settings live one level up.
        top = os.path.dirname(os.path.normpath(path)) or "."
        single = (float(m.group(1)), path)
    resolved = read_json_if_exists(os.path.join(top, "resolved.json"))
    runs = []
    if single is not None:
        runs.append(_load_one_run(single[1], single[0], resolved))
    else:
        for pressure, sub in _confining_subdirs(path):
            runs.append(_load_one_run(sub, pressure, resolved))
        if not runs and os.path.isfile(os.path.join(path, CURVE_FILE)):
            runs.append(_load_one_run(path, None, resolved))
    if not runs:
        raise InputError(
            "%s: not a triaxcal run output (no %s and no confining_<P>kPa/%s)%s"
            % (path, CURVE_FILE, CURVE_FILE, batch_hint(path))
        )
    runs.sort(key=lambda r: r.confining_kPa)
    mohr = read_json_if_exists(os.path.join(top, "mohr_coulomb.json")) if single is None else None
    peaks_path = os.path.join(top, "peaks.csv")
    peaks = read_table(peaks_path) if single is None and os.path.isfile(peaks_path) else None
    return RunSet(path, runs, resolved, mohr, peaks)


# ----------------------------------------------------------------------------------------------
# Laboratory tests: data/lab/<set>/<test_id>.json + .csv (format triaxcal-lab-test/1)


class LabTest:
    def __init__(self, path, meta, curve):
        self.path = path
        self.meta = meta
        self.curve = curve

    @property
    def test_id(self):
        return str(self.meta.get("test_id", os.path.splitext(os.path.basename(self.path))[0]))

    @property
    def source(self):
        return str(self.meta.get("data_set", "unknown source"))

    @property
    def drainage(self):
        return self.meta.get("drainage")

    @property
    def confining_kPa(self):
        return float(self.meta["confining_kPa"])

    @property
    def synthetic(self):
        """True for a twin experiment's reference (made by triaxcal, data set 'synthetic')."""
        return self.source == "synthetic"

    @property
    def label(self):
        """The legend label of an overlay: 'lab: <test_id> (<data set>)', or 'SYNTHETIC
        reference' for a twin's reference curve (never called lab data)."""
        if self.synthetic:
            return "SYNTHETIC reference"
        return "lab: %s (%s)" % (self.test_id, self.source)

    def attribution_short(self, limit=90):
        text = " ".join(str(self.meta.get("attribution", "")).split())
        return text if len(text) <= limit else text[: limit - 1].rstrip() + "\u2026"


def load_lab_test(meta_path):
    """Reads one lab test's metadata JSON and the curve CSV it names."""
    meta = read_json(meta_path)
    if not isinstance(meta, dict) or meta.get("format") != LAB_FORMAT:
        raise InputError(
            "%s: not a lab test metadata file (expected \"format\": \"%s\"; see data/lab/README.md)"
            % (meta_path, LAB_FORMAT)
        )
    for key in ("test_id", "curve_file", "confining_kPa", "drainage"):
        if key not in meta:
            raise InputError("%s: missing key '%s'" % (meta_path, key))
    curve_path = os.path.join(os.path.dirname(meta_path), meta["curve_file"])
    curve = read_table(curve_path, required=("axial_strain_pct", "deviator_kPa"))
    return LabTest(meta_path, meta, curve)


def load_lab_tests(paths):
    return [load_lab_test(p) for p in (paths or [])]


def lab_sources_caption(labs):
    """One line per data set naming whom to credit, for a figure footnote."""
    seen = {}
    for lab in labs:
        seen.setdefault(lab.source, lab.attribution_short())
    return "\n".join(("Reference curves %s: %s, not laboratory data" if k == "synthetic"
                       else "Lab data %s: %s") % (k, v) for k, v in seen.items())


def add_lab_caption(fig, labs):
    caption = lab_sources_caption(labs)
    if caption:
        lines = caption.count("\n") + 1
        fig.text(0.01, 0.005, caption, fontsize=6, color="0.3", ha="left", va="bottom")
        # The margin is sized for a figure up to 6.4 inches tall; a taller one (bands of panels)
        # keeps the same margin in inches, not the same fraction.
        scale = min(1.0, 6.4 / fig.get_figheight())
        fig.subplots_adjust(bottom=(0.12 + 0.025 * lines) * scale)


LAB_MARKERS = ["o", "s", "^", "D", "v", "P", "X", "<", ">"]


def plot_lab_curve(ax, lab, x_column, y_column, index=0, max_markers=40, with_pressure=True):
    """Draws one lab curve as open markers (at most `max_markers`), coloured by its pressure;
    the legend label names the pressure unless `with_pressure` is False (a panel whose title
    already does)."""
    x = lab.curve.column(x_column)
    y = lab.curve.column(y_column)
    step = max(1, int(math.ceil(len(x) / float(max_markers))))
    colour = pressure_colour(lab.confining_kPa)
    ax.plot(
        x[::step], y[::step], linestyle="none", marker=LAB_MARKERS[index % len(LAB_MARKERS)],
        markersize=4.5, markerfacecolor="none", markeredgecolor=colour, markeredgewidth=1.0,
        label=("%s, %s" % (lab.label, pressure_label(lab.confining_kPa)) if with_pressure
               else lab.label),
    )


def resolve_path(reference, base_dir):
    """Finds a file named in an output (e.g. conditions.csv's lab_metadata).

    Tried in order: absolute; relative to `base_dir`; relative to the working directory;
    relative to each folder above `base_dir` (so a repository-relative path such as
    data/lab/kfs/TMD1.json resolves from anywhere inside the repository).
    """
    if os.path.isabs(reference):
        return reference if os.path.exists(reference) else None
    candidates = [os.path.join(base_dir, reference), reference]
    folder = os.path.abspath(base_dir)
    while True:
        candidates.append(os.path.join(folder, reference))
        parent = os.path.dirname(folder)
        if parent == folder:
            break
        folder = parent
    for c in candidates:
        if os.path.exists(c):
            return c
    return None


# ----------------------------------------------------------------------------------------------
# Field snapshots: <run>/fields/particles_<strain>pct.csv and contacts_<strain>pct.csv

PARTICLE_COLUMNS = ("x_mm", "y_mm", "z_mm", "radius_mm")
CONTACT_COLUMNS = ("x1_mm", "y1_mm", "z1_mm", "x2_mm", "y2_mm", "z2_mm", "normal_force_N")
_SNAPSHOT = re.compile(r"^(particles|contacts)_([-+]?[0-9]+(?:\.[0-9]*)?)pct\.csv$")


def find_snapshots(fields_dir, kind):
    """[(axial strain %, path)] of `kind` ('particles' or 'contacts') snapshots, by strain."""
    found = []
    if os.path.isdir(fields_dir):
        for entry in os.listdir(fields_dir):
            m = _SNAPSHOT.match(entry)
            if m and m.group(1) == kind:
                found.append((float(m.group(2)), os.path.join(fields_dir, entry)))
    return sorted(found)


def locate_fields(path, confining_kPa=None):
    """Finds the fields folder for a path that is a run output, a pressure folder or fields/.

    With several pressures holding fields, `confining_kPa` picks one; without it the lowest
    pressure is taken (the paper shows fields at 100 kPa). Returns (fields_dir, Run or None).
    """
    require_dir(path)
    if os.path.basename(os.path.normpath(path)) == "fields" or find_snapshots(path, "particles") \
            or find_snapshots(path, "contacts"):
        parent = os.path.dirname(os.path.normpath(path)) or "."
        run = None
        if is_run_dir(parent):
            run = load_run_set(parent).runs[0]
        return path, run
    run_set = load_run_set(path)
    candidates = [r for r in run_set.runs if os.path.isdir(r.fields_dir)]
    if confining_kPa is not None:
        run = run_set.run_at(confining_kPa)
        if not os.path.isdir(run.fields_dir):
            raise InputError("%s: no fields/ folder (field snapshots)" % run.path)
        return run.fields_dir, run
    if not candidates:
        raise InputError(
            "%s: no field snapshots (expected fields/particles_<strain>pct.csv in the run folder%s)"
            % (path, " or its confining_<P>kPa folders" if len(run_set.runs) > 1 else "")
        )
    return candidates[0].fields_dir, candidates[0]


def read_particles(path):
    return read_table(path, required=PARTICLE_COLUMNS)


def read_contacts(path):
    return read_table(path, required=CONTACT_COLUMNS)


def select_snapshots(snapshots, strains, kind, fields_dir):
    """Keeps the snapshots at the requested strains (all when `strains` is empty)."""
    if not snapshots:
        raise InputError("%s: no %s_<strain>pct.csv snapshots" % (fields_dir, kind))
    if not strains:
        return snapshots
    chosen = []
    for s in strains:
        match = [snap for snap in snapshots if abs(snap[0] - s) < 1e-6]
        if not match:
            raise InputError("%s: no %s snapshot at %s %% (have: %s)" % (
                fields_dir, kind, fmt_num(s), ", ".join(fmt_num(t[0]) for t in snapshots)))
        chosen.append(match[0])
    return chosen


def mean_diameter_mm(particles):
    return 2.0 * float(np.nanmean(particles.column("radius_mm")))


def slice_figure(n, width_mm, height_mm, right=0.86):
    """A row of n equal-aspect slice panels, the figure height fitted to their aspect ratio.

    Leaves a fixed 1.1 in above the panels (two-line figure title and two-line panel titles) and
    0.55 in below (axis label).
    """
    header_in, footer_in = 1.1, 0.55
    fig_w = max(6.4 if n > 1 else 4.4, 1.9 * n + 1.6)
    left, wspace = (0.08 if n > 1 else 0.12), 0.08
    panel_w = fig_w * (right - left) / (n + wspace * (n - 1))
    panel_h = min(max(panel_w * height_mm / max(width_mm, 1e-9), 2.0), 8.0)
    fig_h = panel_h + header_in + footer_in
    fig, axes = new_figure(1, n, figsize=(fig_w, fig_h), sharey=True)
    fig.subplots_adjust(left=left, right=right, top=1.0 - header_in / fig_h,
                        bottom=footer_in / fig_h, wspace=wspace)
    return fig, axes


def slice_text(half_width_mm):
    return "slice |y| < %s mm through the axis (x-z plane)" % fmt_num(half_width_mm, 3)


def draw_sections(ax, particles, half_width_mm, **style):
    """Draws the cross-sections of the spheres cut by the plane y = 0 (within the slice)."""
    x, y, z = (particles.column(c) for c in ("x_mm", "y_mm", "z_mm"))
    r = particles.column("radius_mm")
    keep = (np.abs(y) < half_width_mm) & (np.abs(y) < r)
    circles = [Circle((xi, zi), np.sqrt(ri * ri - yi * yi))
               for xi, yi, zi, ri in zip(x[keep], y[keep], z[keep], r[keep])]
    options = dict(facecolor="0.93", edgecolor="0.75", linewidth=0.4, zorder=0)
    options.update(style)
    ax.add_collection(PatchCollection(circles, **options))


# ----------------------------------------------------------------------------------------------
# Names, units, numbers, colours

_UNITS = [
    ("_N_per_m", "N/m"), ("_kg_m3", "kg/m\u00b3"), ("_kPa", "kPa"), ("_MPa", "MPa"),
    ("_Pa", "Pa"), ("_pct", "%"), ("_deg", "\u00b0"), ("_mm_s", "mm/s"), ("_mm", "mm"),
    ("_N", "N"), ("_s", "s"),
]


def split_unit(name):
    """('peak deviator', 'kPa') for 'peak_deviator_kPa'; a name without a unit gives '-'."""
    for suffix, unit in _UNITS:
        if name.endswith(suffix):
            return name[: -len(suffix)].replace("_", " "), unit
    return name.replace("_", " "), "-"


def axis_label(name):
    text, unit = split_unit(name)
    return "%s (%s)" % (text, unit)


def line_r2(x, y, if_constant):
    """R^2 of the least-squares straight line through (x, y); `if_constant` when y does not vary
    (a constant is fitted exactly, but it says nothing of a trend: callers choose)."""
    slope, intercept = np.polyfit(x, y, 1)
    total = float(np.sum((y - np.mean(y)) ** 2))
    if total <= 0:
        return if_constant
    return 1.0 - float(np.sum((y - (slope * x + intercept)) ** 2)) / total


def fmt_num(value, digits=4):
    """A number for tables and legends: 4 significant digits, no trailing zeros."""
    if value is None:
        return ""
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return "%.*g" % (digits, value)
    return str(value)


def fmt_fixed(value, decimals):
    """At least `decimals` decimals (0.40 stays '0.40'), more when the value needs them."""
    text = "%.*f" % (decimals, value)
    return text if abs(float(text) - value) < 1e-12 else fmt_num(value, 6)


# Fixed colours for the usual confining pressures (the paper's 100/200/300 kPa first), so a
# pressure has the same colour in every figure and a lab test at 104 kPa matches a run at 100 kPa.
_PRESSURE_PALETTE = [
    (100.0, "#1f77b4"), (200.0, "#ff7f0e"), (300.0, "#2ca02c"), (400.0, "#d62728"),
    (50.0, "#9467bd"), (500.0, "#8c564b"), (600.0, "#e377c2"), (150.0, "#17becf"),
    (250.0, "#bcbd22"), (800.0, "#7f7f7f"), (25.0, "#393b79"), (75.0, "#637939"),
    (1000.0, "#843c39"),
]
_PRESSURE_MATCH = 0.075  # a pressure within 7.5 % of a palette entry takes its colour


def pressure_colour(confining_kPa):
    """The colour of a confining pressure, identical in every figure."""
    p = float(confining_kPa)
    best = min(_PRESSURE_PALETTE, key=lambda e: abs(p - e[0]) / e[0])
    if abs(p - best[0]) / best[0] <= _PRESSURE_MATCH:
        return best[1]
    # Other pressures: a fixed position on a colour map, log scale from 10 to 2000 kPa.
    t = (math.log10(max(p, 1e-9)) - 1.0) / (math.log10(2000.0) - 1.0)
    return matplotlib.colors.to_hex(plt.get_cmap("viridis")(min(max(t, 0.0), 1.0)))


def pressure_label(confining_kPa):
    return "\u03c3\u2083' = %s kPa" % fmt_num(confining_kPa)


LINESTYLES = ["-", "--", ":", "-."]


# ----------------------------------------------------------------------------------------------
# Figures and the command line


def new_figure(nrows=1, ncols=1, figsize=FIGSIZE, **kwargs):
    return plt.subplots(nrows, ncols, figsize=figsize, squeeze=False, **kwargs)


def save_figure(fig, out, tight=False):
    """Writes the figure to `out` (format from its extension) through a temporary file.

    tight: crop to the drawn content (for panels of fixed aspect ratio, e.g. field slices).
    """
    folder = os.path.dirname(os.path.abspath(out))
    os.makedirs(folder, exist_ok=True)
    ext = os.path.splitext(out)[1].lstrip(".").lower() or "png"
    tmp = out + ".tmp"
    try:
        extra = {"bbox_inches": "tight", "pad_inches": 0.1} if tight else {}
        fig.savefig(tmp, dpi=DPI, format=ext, **extra)
        os.replace(tmp, out)
    finally:
        plt.close(fig)
        if os.path.exists(tmp):
            os.remove(tmp)
    return out


def default_out(input_path, filename):
    """<input folder>/<filename>: the default output of a script."""
    folder = input_path if os.path.isdir(input_path) else (os.path.dirname(input_path) or ".")
    return os.path.join(folder, filename)


def run_main(main, argv, prog):
    """Calls main(argv) -> the file written; returns the exit code (2 for an InputError)."""
    try:
        out = main(argv)
    except InputError as e:
        print("%s: error: %s" % (prog, e), file=sys.stderr)
        return 2
    if out:
        print(out)
    return 0


def cli(main):
    """The entry point of every script: InputError -> 'prog: error: message', exit code 2."""
    sys.exit(run_main(main, sys.argv[1:], os.path.basename(sys.argv[0])))
