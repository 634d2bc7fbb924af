#!/usr/bin/env python3
"""Writes the real-output test fixtures under tests/data/outputs/ (see the README.md there).

    /usr/bin/python3 tests/scripts/make_output_fixtures.py [--triaxcal build/triaxcal]

Unlike tests/data/runs/ (synthetic files in triaxcal's formats), these are what the built
`triaxcal` writes, from tiny jobs of ~140 spheres sheared to 1 % (a few seconds in all):

  predict/  `triaxcal predict` of a 2-evaluation calibration (friction only, against the real
            Fundao test TX-18) on the real test TX-30, which it did not fit;
  batch/    `triaxcal batch` of two run jobs that differ only in the inertial number.

The jobs are in tests/data/outputs/jobs/. Left out, to keep the fixtures small: the packing
cache and journal of the prediction and the consolidated packing of each run. Paths into the
repository are written relative (the commands run from its root; an absolute one is rewritten).
"""

import argparse
import os
import shutil
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(os.path.dirname(HERE))
OUTPUTS = os.path.join("tests", "data", "outputs")
JOBS = os.path.join(OUTPUTS, "jobs")
BULK = ("packings", "packing", "fields", "journal.jsonl")


def run(triaxcal, *args):
    done = subprocess.run([triaxcal] + list(args) + ["--quiet"], cwd=REPO, capture_output=True,
                          text=True, env=dict(os.environ, OMP_WAIT_POLICY="PASSIVE"))
    if done.returncode != 0:
        sys.exit("triaxcal %s failed (exit %d): %s" % (args[0], done.returncode, done.stderr))


def prune(folder):
    """Removes the bulk that no script reads, anywhere under `folder`."""
    for dirpath, dirnames, filenames in os.walk(folder, topdown=True):
        for name in list(dirnames):
            if name in BULK:
                shutil.rmtree(os.path.join(dirpath, name))
                dirnames.remove(name)
        for name in filenames:
            if name in BULK:
                os.remove(os.path.join(dirpath, name))


def relative_paths(folder):
    """Rewrites absolute paths into the repository as paths relative to the file's folder
    (`triaxcal predict` records its lab tests by absolute path), so that no fixture names this
    machine's folders."""
    for dirpath, _, filenames in os.walk(folder):
        relative = os.path.relpath(REPO, dirpath) + "/"
        for name in filenames:
            path = os.path.join(dirpath, name)
            with open(path, encoding="utf-8") as f:
                text = f.read()
            if REPO + "/" in text:
                with open(path, "w", encoding="utf-8") as f:
                    f.write(text.replace(REPO + "/", relative))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--triaxcal", default=os.path.join(REPO, "build", "triaxcal"))
    triaxcal = os.path.abspath(parser.parse_args().triaxcal)
    for kind in ("predict", "batch"):
        shutil.rmtree(os.path.join(REPO, OUTPUTS, kind), ignore_errors=True)
    with tempfile.TemporaryDirectory(prefix="triaxcal_fixture_calibration_") as tmp:
        calibration = os.path.join(tmp, "calibration")
        run(triaxcal, "calibrate", os.path.join(JOBS, "tiny_calibration.json"), "--out",
            calibration, "--threads", "1")
        run(triaxcal, "predict", calibration, os.path.join("data", "lab", "fundao", "TX-30.json"),
            "--out", os.path.join(OUTPUTS, "predict"), "--threads", "1")
    run(triaxcal, "batch", os.path.join(JOBS, "tiny_batch.json"), "--out",
        os.path.join(OUTPUTS, "batch"))
    for kind in ("predict", "batch"):
        prune(os.path.join(REPO, OUTPUTS, kind))
        relative_paths(os.path.join(REPO, OUTPUTS, kind))


if __name__ == "__main__":
    main()
