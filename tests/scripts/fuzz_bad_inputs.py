#!/usr/bin/env python3
"""Generated bad inputs for triaxcal run, sweep, calibrate and batch.

    /usr/bin/python3 tests/scripts/fuzz_bad_inputs.py TRIAXCAL [-v] [--seed N]

Starts from a valid job of each command (and, for calibrate, a valid lab test) and makes a few
hundred bad copies of each: one key at a time given a value of the wrong type, a number beyond a
double (1e999), a subnormal number, one beyond any range (+-1e308), an unknown key beside it, a
section of the wrong type, a very long key; for lab tests also bad metadata values and bad CSV
cells. Each is run as `TRIAXCAL <command> <file> --out <dir>` and must exit 2, with a message that
names the key (its full path) or, for a CSV cell, the file and the column, quotes at most a few
hundred characters, and leaves <dir> uncreated. The cases are drawn by a fixed seed, so a failure
repeats; a case that does not end within 20 s fails (a run that started instead of refusing).

Standard library only. Two cases run at a time.
"""

import argparse
import concurrent.futures
import copy
import json
import os
import random
import shutil
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(os.path.dirname(HERE))
LAB_JSON = os.path.join(REPO, "tests", "data", "lab", "good.json")
LAB_CSV = os.path.join(REPO, "tests", "data", "lab", "good.csv")

# Longest message a bad input may give: quoted keys and values are cut to 200 characters
# (calibrate/io/input_file.h); the rest of a message is key names, a rule and paths.
MAX_MESSAGE = 1500
CASE_TIMEOUT_S = 20

# A small valid run job (quick to parse; never run, every case is refused before).
RUN_JOB = {
    "sample": {"diameter_mm": 10, "height_mm": 20, "radius_min_mm": 0.85, "radius_max_mm": 1.41,
               "particle_density_kg_m3": 2700, "porosity": 0.45, "porosity_tolerance": 0.003,
               "seed": 1, "generation_friction": 0.3, "growth_steps": 12000,
               "max_settle_steps": 2000, "settle_force_ratio": 0.01},
    "contact": {"friction": 0.5, "kn_N_per_m": 60000, "kn_over_ks": 1.33, "local_damping": 0.7,
                "normal_damping_ratio": 0.0, "shear_damping_ratio": 0.0,
                "rolling_friction": 0.0, "rolling_stiffness_factor": 1.0,
                "shear_modulus_MPa": 100, "poisson_ratio": 0.3, "bond_tensile_N": 0,
                "bond_shear_N": 0, "bond_gap_mm": 0},
    "walls": {"kn_N_per_m": 60000, "kn_over_ks": 1.33, "friction": 0.0,
              "normal_damping_ratio": 0.0, "shear_damping_ratio": 0.0, "rolling_friction": 0.0,
              "rolling_stiffness_factor": 1.0},
    "test": {"drainage": "drained", "confining_kPa": 100, "axial_strain_end_pct": 1,
             "inertial_number": 0.001, "output_interval_pct": 0.1,
             "measurement_radius_mm": 4, "start_ramp_pct": 0.2,
             "snapshot_strains_pct": [0, 1]},
    "servo": {"gain": 0.5, "tolerance_pct": 0.5, "force_ratio_tolerance": 0.01,
              "max_consolidation_steps": 200000, "max_speed_fraction": 0.1,
              "integral_fraction": 0.02},
    "engine": {"threads": 1, "time_step_safety": 0.2, "skin_mm": 0.15,
               "reorder_particles": True},
}

# Values no key of its kind accepts: every number key has a finite range (config.h ValueRange
# and the Require... checks), so +-1e308 is outside each; "1e999" stands for the raw token.
OVERFLOW = "__OVERFLOW__"  # replaced by the token 1e999 in the file's text
BAD_NUMBERS = ["text", True, {}, [None], 1e308, -1e308, 5e-324, OVERFLOW]
BAD_STRINGS = [5, True, {}, []]
BAD_BOOLS = [1, "true", {}, None]
# Keys whose string is one of a few choices (any other string is bad too); other string keys
# are free text or paths.
CHOICE_KEYS = {"drainage", "type", "kind", "format", "test_type", "model", "method", "scale",
               "key"}


def bad_values(value, key=""):
    if isinstance(value, bool):
        return BAD_BOOLS
    if isinstance(value, (int, float)):
        return BAD_NUMBERS
    if isinstance(value, str):
        return BAD_STRINGS + (["no-such-choice"] if key in CHOICE_KEYS else [])
    if isinstance(value, list):
        return ["text", {}, [None], ["text"], [1e308], [OVERFLOW]]
    return ["text", 5]


def leaf_paths(document, prefix=()):
    """(path, value) of every leaf value; a list counts as a leaf."""
    for key, value in document.items():
        path = prefix + (key,)
        if isinstance(value, dict):
            yield from leaf_paths(value, path)
        else:
            yield path, value


def section_paths(document, prefix=()):
    for key, value in document.items():
        if isinstance(value, dict):
            yield prefix + (key,)
            yield from section_paths(value, prefix + (key,))


def set_at(document, path, value):
    node = document
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value


def dotted(path):
    out = ""
    for key in path:
        out += f"[{key}]" if isinstance(key, int) else ("." if out else "") + key
    return out


def to_text(document):
    return json.dumps(document, indent=1).replace(json.dumps(OVERFLOW), "1e999")


class Case:
    def __init__(self, command, name, files, expected):
        self.command = command
        self.name = name
        self.files = files  # {file name: text}; the first is the one given to the command
        # Texts the message must contain; a tuple: one of its texts.
        self.expected = expected


def mutations(document, scope, label_prefix=""):
    """Cases of one document: each leaf given each bad value, an unknown key in each section, each
    section replaced by a number, and a very long key at the top. `scope` is the key path of the
    document's root in messages (("base",) for a sweep's base)."""
    out = []
    for path, value in leaf_paths(document):
        for bad in bad_values(value, path[-1]):
            doc = copy.deepcopy(document)
            set_at(doc, path, bad)
            out.append((doc, dotted(scope + path), f"{label_prefix}{dotted(path)}={bad!r}"))
    for path in section_paths(document):
        doc = copy.deepcopy(document)
        set_at(doc, path + ("bogus_key",), 1)
        out.append((doc, dotted(scope + path + ("bogus_key",)), f"{label_prefix}unknown key"))
        doc = copy.deepcopy(document)
        set_at(doc, path, "text")  # not 7: a number is a calibration parameter's fixed value
        out.append((doc, dotted(scope + path), f"{label_prefix}{dotted(path)} not an object"))
    doc = copy.deepcopy(document)
    doc["k" * 100000] = 1
    out.append((doc, "kkkkkkkkkk", f"{label_prefix}a key of 100000 characters"))
    return out


def run_cases(rng, count):
    cases = [Case("run", label, {"job.json": to_text(doc)}, [key])
             for doc, key, label in rng.sample(mutations(RUN_JOB, ()), count)]
    return cases, Case("run", "the valid job", {"job.json": to_text(RUN_JOB)}, [])


def sweep_cases(rng, count):
    sweep = {"base": RUN_JOB, "design": {"type": "grid"},
             "parameters": [{"key": "contact.friction", "values": [0.3, 0.5]},
                            {"key": "contact.kn_N_per_m", "min": 3e4, "max": 1.2e5, "levels": 2,
                             "scale": "log"}]}
    pool = []
    for base, key, label in mutations(RUN_JOB, ("base",), "base."):
        pool.append((dict(sweep, base=base), key, label))
    for i, parameter in enumerate(sweep["parameters"]):
        for key, value in parameter.items():
            for bad in bad_values(value, key):
                doc = copy.deepcopy(sweep)
                doc["parameters"][i][key] = bad
                # A value the swept key refuses is named at the point that takes it, by the
                # key in the base job ("point 1 (...): base.contact.kn_N_per_m = 1e+308: ...").
                where = (f"parameters[{i}]", "base." + parameter["key"])
                pool.append((doc, where, f"parameters[{i}].{key}={bad!r}"))
    for bad in BAD_STRINGS:
        doc = copy.deepcopy(sweep)
        doc["design"]["type"] = bad
        pool.append((doc, "design.type", f"design.type={bad!r}"))
    for key in ["bogus_key"]:
        doc = copy.deepcopy(sweep)
        doc[key] = 1
        pool.append((doc, key, "unknown top key"))
    cases = [Case("sweep", label, {"sweep.json": to_text(doc)}, [key])
             for doc, key, label in rng.sample(pool, count)]
    return cases, Case("sweep", "the valid sweep", {"sweep.json": to_text(sweep)}, [])


def lab_files(metadata, csv_text):
    return {"lab.json": to_text(metadata), "good.csv": csv_text}


def calibrate_cases(rng, count):
    metadata = json.load(open(LAB_JSON))
    metadata["curve_file"] = "good.csv"
    csv_text = open(LAB_CSV).read()
    simulation = copy.deepcopy(RUN_JOB)
    del simulation["test"]["confining_kPa"]
    del simulation["test"]["drainage"]
    del simulation["test"]["snapshot_strains_pct"]
    job = {"simulation": simulation,
           "conditions": [{"lab_metadata": "lab.json"}],
           "parameters": {"friction": {"initial": 0.5, "lower": 0.2, "upper": 0.9},
                          "kn_N_per_m": {"initial": 6e4, "lower": 1e4, "upper": 3e5,
                                         "log": True}},
           "optimizer": {"max_evaluations": 10}}
    pool = []
    for doc, key, label in mutations(job, ()):
        pool.append((lab_files(metadata, csv_text) | {"job.json": to_text(doc)}, [key], label))
    # The lab metadata: every number and string key given a bad value (null is allowed where a
    # key is nullable, so it is not among them).
    for key, value in metadata.items():
        if key in ("notes", "conversion", "columns") or value is None:
            continue
        for bad in bad_values(value, key):
            meta = copy.deepcopy(metadata)
            meta[key] = bad
            files = {"job.json": to_text(job)} | lab_files(meta, csv_text)
            pool.append((files, ["conditions[0].lab_metadata", key], f"lab {key}={bad!r}"))
    # The curve: a bad cell in each column of a data row.
    header = csv_text.splitlines()[0].split(",")
    for column, name in enumerate(header):
        for bad in ["x", "", "1e999", "nan", "1e308", "-1e308"]:
            rows = csv_text.splitlines()
            cells = rows[2].split(",")
            cells[column] = bad
            rows[2] = ",".join(cells)
            files = {"job.json": to_text(job)} | lab_files(metadata, "\n".join(rows) + "\n")
            pool.append((files, ["good.csv:3", name], f"curve {name}={bad!r}"))
    cases = []
    for files, expected, label in rng.sample(pool, count):
        ordered = {"job.json": files.pop("job.json")} | files
        cases.append(Case("calibrate", label, ordered, expected))
    valid = {"job.json": to_text(job)} | lab_files(metadata, csv_text)
    return cases, Case("calibrate", "the valid job", valid, [])


def batch_cases(rng, count):
    kinds = ["run", "sweep", "calibrate"]
    jobs = {"jobs": [{"kind": kinds[i % 3], "job": f"job{i}.json", "name": f"job_{i}",
                      "threads": 1 + i % 2} for i in range(8)]}
    pool = []
    for i, entry in enumerate(jobs["jobs"]):
        for key, value in entry.items():
            for bad in bad_values(value, key):
                doc = copy.deepcopy(jobs)
                doc["jobs"][i][key] = bad
                pool.append((doc, f"jobs[{i}].{key}", f"jobs[{i}].{key}={bad!r}"))
        for bad in ["", ".hidden", "a/b", "../up", "n" * 5000, "batch_summary.csv", "sp ace",
                    "tab\t", "é"] + [f"job_{j}" for j in range(i)]:
            doc = copy.deepcopy(jobs)
            doc["jobs"][i]["name"] = bad
            pool.append((doc, f"jobs[{i}].name", f"jobs[{i}].name={bad[:20]!r}"))
        doc = copy.deepcopy(jobs)
        doc["jobs"][i]["bogus_key"] = 1
        pool.append((doc, f"jobs[{i}].bogus_key", f"jobs[{i}] unknown key"))
        doc = copy.deepcopy(jobs)
        doc["jobs"][i] = 5
        pool.append((doc, f"jobs[{i}]", f"jobs[{i}] not an object"))
    for bad in ["text", 5, {}, [], None]:
        pool.append(({"jobs": bad}, "jobs", f"jobs={bad!r}"))
    pool.append(({"jobs": jobs["jobs"], "bogus_key": 1}, "bogus_key", "unknown top key"))
    pool.append(({"jobs": [jobs["jobs"][0]] * 10001}, "jobs", "10001 jobs"))
    cases = [Case("batch", label, {"batch.json": to_text(doc)}, [key])
             for doc, key, label in rng.sample(pool, min(count, len(pool)))]
    return cases, Case("batch", "the valid list", {"batch.json": to_text(jobs)}, [])


def run_case(triaxcal, root, index, case, control=False):
    """Runs one case. A control (a valid input) is given an --out that is a file: each command
    reads and checks its whole input before it looks at --out, so "exists and is not a
    directory" says the input passed, and nothing runs."""
    folder = os.path.join(root, f"case{index:04d}")
    os.mkdir(folder)
    for name, text in case.files.items():
        with open(os.path.join(folder, name), "w") as f:
            f.write(text)
    first = next(iter(case.files))
    out = os.path.join(folder, "out")
    if control:
        open(out, "w").close()
        case.expected = ["--out " + out + ": exists and is not a directory"]
    start = time.monotonic()
    try:
        done = subprocess.run([triaxcal, case.command, first, "--out", out], cwd=folder,
                              stdin=subprocess.DEVNULL, capture_output=True, text=True,
                              timeout=CASE_TIMEOUT_S, env=dict(os.environ, OMP_NUM_THREADS="1"))
        code, message = done.returncode, done.stderr.strip()
    except subprocess.TimeoutExpired:
        code, message = "timeout", ""
    problems = []
    if code != 2:
        problems.append(f"exit {code}, not 2")
    for text in case.expected:
        choices = text if isinstance(text, tuple) else (text,)
        if not any(choice in message for choice in choices):
            problems.append(f"the message does not name {' or '.join(choices)[:80]!r}")
    if len(message) > MAX_MESSAGE:
        problems.append(f"the message has {len(message)} characters (at most {MAX_MESSAGE})")
    if os.path.exists(out) and not control:
        problems.append(f"--out was created: {sorted(os.listdir(out))[:5]}")
    shutil.rmtree(folder, ignore_errors=True)
    return case, problems, message, time.monotonic() - start


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("triaxcal")
    parser.add_argument("-v", "--verbose", action="store_true")
    parser.add_argument("--seed", type=int, default=29)
    parser.add_argument("--per-command", type=int, default=250)
    args = parser.parse_args()
    args.triaxcal = os.path.abspath(args.triaxcal)
    rng = random.Random(args.seed)
    n = args.per_command
    cases, controls = [], []
    for make in (run_cases, sweep_cases, calibrate_cases, batch_cases):
        bad, valid = make(rng, n)
        cases += bad
        controls.append(valid)
    start = time.monotonic()
    failures = []
    counts = {}
    with tempfile.TemporaryDirectory(prefix="triaxcal_fuzz_") as root:
        # The valid inputs the bad ones are made from must pass: else every case would fail for
        # the same reason and test nothing.
        for i, control in enumerate(controls):
            case, problems, message, _ = run_case(args.triaxcal, root, 10000 + i, control, True)
            if problems:
                print(f"FAIL {case.command}: {case.name} is refused: {message[:400]}")
                return 1
        with concurrent.futures.ThreadPoolExecutor(max_workers=2) as pool:
            futures = [pool.submit(run_case, args.triaxcal, root, i, case)
                       for i, case in enumerate(cases)]
            for future in futures:
                case, problems, message, seconds = future.result()
                counts[case.command] = counts.get(case.command, 0) + 1
                if problems:
                    failures.append((case, problems, message))
                elif args.verbose:
                    print(f"ok   {case.command} {case.name[:70]} ({seconds:.2f} s): "
                          f"{message[:160]}")
    for case, problems, message in failures:
        print(f"FAIL {case.command} {case.name[:100]}: {'; '.join(problems)}\n"
              f"     message: {message[:400]}")
    summary = ", ".join(f"{k} {v}" for k, v in counts.items())
    print(f"{len(cases)} bad inputs ({summary}): {len(failures)} failed, "
          f"{time.monotonic() - start:.1f} s")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
