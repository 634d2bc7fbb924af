"""Reads a `triaxcal batch` folder of the paper's test matrix (experiments/paper/reproduce.json).

Each job folder of the batch is either a `triaxcal run` output (one confining_<P>kPa folder per
pressure) or a `triaxcal calibrate` output (calibration.json). A run job is classified by its
resolved.json: `test.drainage`, `sample.porosity` (the nominal porosity of the paper's matrix)
and whether it has contact bonds (`contact.bond_tensile_N` > 0). Nothing is assumed about the job
names, so a smaller batch (a test's, a user's subset) is read the same way; what a batch lacks is
reported as missing by the checks, never invented.
"""

import os

import common

BATCH_SUMMARY = "batch_summary.csv"


class MatrixRun:
    """One sheared sample of the matrix: a confining pressure of one run job."""

    def __init__(self, job_name, resolved, run, batch_path):
        self.job = job_name  # the job folder's name in the batch
        self.drainage = run_setting(resolved, "test", "drainage")
        self.porosity = float(run_setting(resolved, "sample", "porosity"))
        self.bond_N = float(run_setting(resolved, "contact", "bond_tensile_N", 0.0))
        self.confining_kPa = run.confining_kPa
        self.curve = run.curve
        self.summary = run.summary
        self.path = run.path
        self.relative_path = os.path.relpath(run.path, batch_path)

    @property
    def bonded(self):
        return self.bond_N > 0.0

    @property
    def fields_dir(self):
        return os.path.join(self.path, "fields")

    def metric(self, key):
        """A number from summary.json (None when absent or null)."""
        value = self.summary.get(key)
        return float(value) if isinstance(value, (int, float)) and not isinstance(value, bool) \
            else None

    def column(self, name):
        return self.curve.column(name)

    def has_column(self, name):
        return self.curve.has(name)

    def completed(self):
        return self.summary.get("status") == "completed"


def run_setting(resolved, section, key, default=None):
    value = resolved.get(section, {}) if isinstance(resolved, dict) else {}
    if isinstance(value, dict) and value.get(key) is not None:
        return value[key]
    if default is not None:
        return default
    raise common.InputError("resolved.json: no %s.%s" % (section, key))


class PaperBatch:
    def __init__(self, path, runs, calibrations, summary):
        self.path = path
        self.runs = runs  # [MatrixRun], completed runs only
        self.calibrations = calibrations  # {job name: folder}
        self.summary = summary  # batch_summary.csv as a Table, or None
        self.failed = []  # [(job, pressure, status)] of runs that did not complete

    def select(self, drainage, bonded=False, porosity=None, confining_kPa=None):
        """The runs of one drainage (and bond state), optionally one porosity or pressure."""
        out = []
        for r in self.runs:
            if r.drainage != drainage or r.bonded != bonded:
                continue
            if porosity is not None and abs(r.porosity - porosity) > 1e-9:
                continue
            if confining_kPa is not None and abs(r.confining_kPa - confining_kPa) > 1e-6:
                continue
            out.append(r)
        return sorted(out, key=lambda r: (r.porosity, r.confining_kPa))

    def one(self, drainage, porosity, confining_kPa, bonded=False):
        found = self.select(drainage, bonded, porosity, confining_kPa)
        return found[0] if found else None

    def porosities(self, drainage, bonded=False):
        return sorted({r.porosity for r in self.select(drainage, bonded)})

    def pressures(self, drainage, bonded=False):
        return sorted({r.confining_kPa for r in self.select(drainage, bonded)})

    def calibration(self):
        """(name, folder) of the first calibration job, or None."""
        for name in sorted(self.calibrations):
            return name, self.calibrations[name]
        return None


def load_batch(path):
    """Loads every job folder under `path`; raises InputError when none is a run or calibration."""
    common.require_dir(path)
    if common.is_run_dir(path):
        raise common.InputError("%s: a triaxcal run output, not a batch: give the batch folder "
                                "that holds one folder per job" % path)
    runs, calibrations, failed = [], {}, []
    for entry in sorted(os.listdir(path)):
        folder = os.path.join(path, entry)
        if not os.path.isdir(folder):
            continue
        if os.path.isfile(os.path.join(folder, "calibration.json")):
            calibrations[entry] = folder
            continue
        if not common.is_run_dir(folder):
            continue
        job = common.load_run_set(folder)
        if not isinstance(job.resolved, dict):
            raise common.InputError("%s: no resolved.json (cannot tell drainage and porosity)"
                                    % folder)
        for run in job.runs:
            matrix_run = MatrixRun(entry, job.resolved, run, path)
            if matrix_run.completed():
                runs.append(matrix_run)
            else:
                failed.append((entry, run.confining_kPa, run.summary.get("status", "unknown")))
    if not runs and not calibrations:
        raise common.InputError("%s: no run or calibration folders (not a triaxcal batch output)"
                                % path)
    summary_path = os.path.join(path, BATCH_SUMMARY)
    summary = common.read_table(summary_path) if os.path.isfile(summary_path) else None
    batch = PaperBatch(path, runs, calibrations, summary)
    batch.failed = failed
    return batch
