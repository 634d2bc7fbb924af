#!/usr/bin/env python3
"""Tests of the plotting scripts (scripts/plot/*.py) and the HTML report (scripts/report.py).

    /usr/bin/python3 tests/scripts/test_plots.py [-v]

Runs every script headless (a subprocess without a display) on the synthetic fixtures in
tests/data/runs/ and checks that it writes a non-empty PNG; runs every plotting script of scripts/
and scripts/plot/ on a folder of every kind (run, sweep, calibration from tests/data/runs/;
prediction and batch, real outputs of tiny jobs, from tests/data/outputs/) and checks a figure
from each kind it accepts and a one-line refusal with exit code 2 from the others; the variants (other inputs, options,
errors) call each script's main() in-process, which is the same code without the interpreter
start-up, to keep the suite fast; that report.py writes one self-contained HTML page (its
figures embedded, nothing written beside it) and reports each kind of folder as what it is; that a missing or wrong input gives a one-line error and exit code 2 (no traceback); that
lab overlays are labelled as lab data and simulated curves never are; and that the committed
fixtures equal a fresh run of tests/scripts/make_fixtures.py. Nothing is written into the source
tree: outputs go to a temporary folder (bytecode writing is off).

unittest from the standard library; needs Debian's python3-matplotlib (run with /usr/bin/python3).
"""

import base64
import contextlib
import filecmp
import html.parser
import importlib.util
import io
import json
import os
import re
import shutil
import struct
import subprocess
import sys
import tempfile
import unittest
from concurrent.futures import ThreadPoolExecutor

sys.dont_write_bytecode = True

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(os.path.dirname(HERE))
PLOT = os.path.join(REPO, "scripts", "plot")
REPORT = os.path.join(REPO, "scripts", "report.py")
REPRODUCE = os.path.join(REPO, "scripts", "reproduce_paper.py")
RUNS = os.path.join(REPO, "tests", "data", "runs")
OUTPUTS = os.path.join(REPO, "tests", "data", "outputs")  # real outputs of tiny runs
LAB = os.path.join(REPO, "data", "lab")

DRAINED = os.path.join(RUNS, "run_drained_3p")
UNDRAINED = os.path.join(RUNS, "run_undrained_1p")
SWEEP_OAT = os.path.join(RUNS, "sweep_oat")
SWEEP_MORRIS = os.path.join(RUNS, "sweep_morris")
CALIBRATION = os.path.join(RUNS, "calibration")
PREDICT = os.path.join(OUTPUTS, "predict")
BATCH = os.path.join(OUTPUTS, "batch")
LAB_DRAINED = os.path.join(LAB, "fundao", "TX-18.json")  # real lab data, drained, 100 kPa
LAB_UNDRAINED = os.path.join(LAB, "kfs", "TMU-MT1.json")  # real lab data, undrained, 104 kPa

SCRIPTS = ["deviator", "volumetric", "pore_pressure", "mohr_coulomb", "coordination",
           "velocity_field", "force_chains", "sweep", "calibration"]
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
MIN_PNG_BYTES = 5000  # a blank 6.4 x 4.8 in PNG at 150 dpi is smaller than a drawn figure
TIMEOUT_S = 180  # per subprocess: a guard against hangs, generous for loaded machines

sys.path.insert(0, PLOT)


def handles_of(legend):
    """The legend's artists (matplotlib 3.6 calls them legendHandles, 3.7+ legend_handles)."""
    return getattr(legend, "legend_handles", None) or legend.legendHandles


def script(name):
    return {"report": REPORT, "reproduce_paper": REPRODUCE}.get(
        name, os.path.join(PLOT, name + ".py"))


def load_module(name):
    """The script as a module (those in scripts/ by path; the plot scripts from scripts/plot/)."""
    if name not in ("report", "reproduce_paper"):
        return importlib.import_module(name)
    if name not in sys.modules:
        spec = importlib.util.spec_from_file_location(name, script(name))
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        sys.modules[name] = module
    return sys.modules[name]


ENV = {}


def setUpModule():
    """One matplotlib config/cache folder for all subprocesses, its font cache built once.

    A fresh MPLCONFIGDIR keeps the user's settings out of the test and works where HOME is not
    writable (matplotlib would warn on stderr); building its font cache once here avoids every
    subprocess rebuilding it at the same time.
    """
    ENV.update(os.environ)
    for key in ("DISPLAY", "WAYLAND_DISPLAY", "MPLBACKEND"):
        ENV.pop(key, None)
    ENV["MPLCONFIGDIR"] = tempfile.mkdtemp(prefix="triaxcal_plot_test_mpl_")
    ENV["PYTHONDONTWRITEBYTECODE"] = "1"
    subprocess.run([sys.executable, "-c", "import matplotlib.pyplot"], env=ENV, check=True,
                   timeout=TIMEOUT_S)


def tearDownModule():
    shutil.rmtree(ENV.get("MPLCONFIGDIR", ""), ignore_errors=True)


class PlotTestCase(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="triaxcal_plot_test_")
        cls.env = ENV

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp, ignore_errors=True)

    def out(self, name):
        return os.path.join(self.tmp, self.id().split(".")[-1], name)

    def run_script(self, name, *args):
        """Runs the script as a command, headless: a subprocess without a display."""
        return subprocess.run([sys.executable, script(name)] + [str(a) for a in args],
                              env=self.env, cwd=self.tmp, capture_output=True, text=True,
                              timeout=TIMEOUT_S)

    def run_parallel(self, calls):
        """[(name, args)] -> [(name, result)], the subprocesses run a few at a time."""
        with ThreadPoolExecutor(max_workers=4) as pool:
            return list(pool.map(lambda c: (c[0], self.run_script(c[0], *c[1])), calls))

    def call(self, name, *args):
        """Runs the script's main() in-process (same code as the command, no start-up cost)."""
        import common

        module = load_module(name)
        stdout, stderr = io.StringIO(), io.StringIO()
        with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr):
            try:
                code = common.run_main(module.main, [str(a) for a in args], name + ".py")
            except SystemExit as e:  # argparse: --help (0) or a usage error (2)
                code = e.code
        return subprocess.CompletedProcess([name] + list(args), code, stdout.getvalue(),
                                           stderr.getvalue())

    def assert_ok(self, result):
        self.assertEqual(result.returncode, 0, "exit %s\nstdout:\n%s\nstderr:\n%s"
                         % (result.returncode, result.stdout, result.stderr))

    def assert_png(self, path):
        self.assertTrue(os.path.isfile(path), "%s was not written" % path)
        size = os.path.getsize(path)
        self.assertGreater(size, MIN_PNG_BYTES, "%s has only %d bytes" % (path, size))
        with open(path, "rb") as f:
            head = f.read(24)
        self.assertEqual(head[:8], PNG_SIGNATURE, "%s is not a PNG" % path)
        width, height = struct.unpack(">II", head[16:24])
        self.assertGreaterEqual(width, 600, path)
        self.assertGreaterEqual(height, 400, path)

    def assert_plot(self, name, *args, out_name="figure.png"):
        out = self.out(out_name)
        result = self.call(name, *args, "--out", out)
        self.assert_ok(result)
        self.assert_png(out)
        self.assertEqual(result.stdout.strip(), out, "a script prints the file it wrote")
        return out

    class Images(html.parser.HTMLParser):
        def __init__(self):
            super().__init__()
            self.images, self.external = [], []

        def handle_starttag(self, tag, attrs):
            attrs = dict(attrs)
            if tag == "img":
                self.images.append(attrs.get("src", ""))
            for key in ("href", "src"):
                value = attrs.get(key) or ""
                if "://" in value or value.startswith("/"):
                    self.external.append(value)
            if tag in ("link", "script") and (attrs.get("href") or attrs.get("src")):
                self.external.append(attrs.get("href") or attrs.get("src"))

    def assert_embedded_png(self, src):
        """An <img src> that is a PNG data URI of a drawn figure."""
        prefix = "data:image/png;base64,"
        self.assertTrue(src.startswith(prefix), "not an embedded PNG: %s" % src[:60])
        data = base64.b64decode(src[len(prefix):], validate=True)
        self.assertEqual(data[:8], PNG_SIGNATURE)
        self.assertGreater(len(data), MIN_PNG_BYTES)
        width, height = struct.unpack(">II", data[16:24])
        self.assertGreaterEqual(width, 600)
        self.assertGreaterEqual(height, 400)

    def check_report(self, folder, expected_images, *texts, extra=()):
        out = self.out("page/report.html")
        result = self.call("report", folder, "--out", out, *extra)
        self.assert_ok(result)
        self.assertEqual(result.stderr.strip(), "", "the report had problems")
        with open(out, encoding="utf-8") as f:
            page = f.read()
        parser = self.Images()
        parser.feed(page)
        self.assertEqual(parser.external, [], "the page must be self-contained")
        self.assertEqual(len(parser.images), expected_images, [i[:40] for i in parser.images])
        for src in parser.images:
            self.assert_embedded_png(src)
        self.assertEqual(os.listdir(os.path.dirname(out)), ["report.html"],
                         "nothing but the page is written")
        for text in texts:
            self.assertIn(text, page)
        return page

    def assert_input_error(self, result, *fragments):
        self.assertEqual(result.returncode, 2, "exit %s, expected 2\nstderr:\n%s"
                         % (result.returncode, result.stderr))
        self.assertNotIn("Traceback", result.stderr)
        lines = result.stderr.strip().splitlines()
        self.assertEqual(len(lines), 1, "one line of error, got:\n%s" % result.stderr)
        self.assertIn("error:", lines[0])
        for fragment in fragments:
            self.assertIn(fragment, lines[0])


class CommandLineTest(PlotTestCase):
    """Each script as a command: headless, a PNG written, exit codes."""

    def test_every_script_writes_a_png_headless(self):
        calls = [
            ("deviator", [DRAINED, "--lab", LAB_DRAINED]), ("volumetric", [DRAINED]),
            ("pore_pressure", [UNDRAINED, "--lab", LAB_UNDRAINED]), ("mohr_coulomb", [DRAINED]),
            ("coordination", [DRAINED]), ("velocity_field", [DRAINED]),
            ("force_chains", [DRAINED]), ("sweep", [SWEEP_OAT]), ("calibration", [CALIBRATION]),
        ]
        self.assertEqual(sorted(c[0] for c in calls), sorted(SCRIPTS))
        calls = [(name, args + ["--out", self.out(name + ".png")]) for name, args in calls]
        calls.append(("report", [DRAINED, "--out", self.out("page/report.html")]))
        for (name, args), (_, result) in zip(calls, self.run_parallel(calls)):
            with self.subTest(script=name):
                self.assert_ok(result)
                if name == "report":
                    with open(args[-1], encoding="utf-8") as f:
                        self.assertIn('src="data:image/png;base64,', f.read())
                else:
                    self.assert_png(args[-1])
                    self.assertEqual(result.stdout.strip(), args[-1])

    def test_missing_input_exits_2_with_one_line(self):
        missing = os.path.join(self.tmp, "no_such_run")
        # As commands for a few (the exit code comes from the interpreter), in-process for all.
        calls = [(name, [missing, "--out", self.out("x")])
                 for name in ("deviator", "velocity_field", "report")]
        results = self.run_parallel(calls)
        results += [(name, self.call(name, missing, "--out", self.out("x")))
                    for name in SCRIPTS + ["report"]]
        for name, result in results:
            with self.subTest(script=name):
                self.assert_input_error(result, missing)


# One folder of each kind of output a triaxcal command writes.
FOLDER_KINDS = {"run": DRAINED, "sweep": SWEEP_OAT, "calibration": CALIBRATION,
                "predict": PREDICT, "batch": BATCH}
# The kinds each script draws from, as its docstring says; it must refuse every other kind.
ACCEPTS = {
    "deviator": {"run"}, "volumetric": {"run"}, "pore_pressure": {"run"},
    "coordination": {"run"}, "mohr_coulomb": {"run"}, "velocity_field": {"run"},
    "force_chains": {"run"}, "rate_study": {"run"}, "sweep": {"sweep"},
    "contact_laws": {"sweep"}, "calibration": {"calibration", "predict"},
    "report": {"run", "sweep", "calibration", "predict"}, "reproduce_paper": {"batch"},
}
# Command-line scripts that draw nothing: not part of the matrix (model_limits and mpi_schedule
# write tables and have their own tests, tests/scripts/test_model_limits.py and
# test_mpi_schedule.py).
NOT_PLOTTING = {"convert_lab_data", "model_limits", "mpi_schedule"}


def command_scripts():
    """The name of every script under scripts/ and scripts/plot/ that runs as a command."""
    names = set()
    for folder in (os.path.join(REPO, "scripts"), PLOT):
        for entry in os.listdir(folder):
            if entry.endswith(".py"):
                with open(os.path.join(folder, entry), encoding="utf-8") as f:
                    if "__main__" in f.read():
                        names.add(entry[:-3])
    return names - NOT_PLOTTING


class FolderKindMatrixTest(PlotTestCase):
    """Every plotting script on every kind of output folder, as a command: a figure from the
    kinds it accepts, a one-line refusal with exit code 2 from the others."""

    def contact_law_sweeps(self):
        """The two sweeps contact_laws.py reads (a rolling-friction and a pressure sweep), with
        synthetic numbers: the shared fixtures move other parameters."""
        folders = {}
        for name, columns, rows in (
                ("rolling", ["rolling_friction", "peak_deviator_kPa"], [(0, 200.0), (0.3, 300.0)]),
                ("pressure", ["confining_kPa", "E50_MPa"], [(100, 10.0), (300, 12.0)])):
            folder = self.out(name)
            os.makedirs(folder, exist_ok=True)
            with open(os.path.join(folder, "table.csv"), "w") as f:
                f.write(",".join(["point"] + columns + ["status", "message"]) + "\n")
                for k, row in enumerate(rows):
                    f.write(",".join([str(k)] + [str(v) for v in row] + ["completed", ""]) + "\n")
            with open(os.path.join(folder, "base_resolved.json"), "w") as f:
                f.write('{"test": {"confining_kPa": [100]}}\n')
            folders[name] = folder
        return folders

    def arguments(self, name, kind, out):
        folder = FOLDER_KINDS[kind]
        if name == "rate_study":
            # Two single-pressure runs that differ in their rate: the batch's two real runs.
            runs = [os.path.join(BATCH, "rate_fast"), os.path.join(BATCH, "rate_slow")]
            return (runs if kind == "run" else [folder, folder]) + ["--out", out]
        if name == "contact_laws":
            if kind == "sweep":
                sweeps = self.contact_law_sweeps()
                return ["--rolling", sweeps["rolling"], "--pressure", "linear=" + sweeps["pressure"],
                        "--out", out]
            return ["--rolling", folder, "--out", out]
        return [folder, "--out", out]

    def test_every_script_on_every_folder_kind(self):
        self.assertEqual(set(ACCEPTS), command_scripts(), "a script missing from the matrix")
        accepted, refused = [], []
        for name in sorted(ACCEPTS):
            for kind in FOLDER_KINDS:
                out = {"report": self.out("%s_%s/report.html" % (name, kind)),
                       "reproduce_paper": self.out("%s_%s" % (name, kind))}.get(
                    name, self.out("%s_%s.png" % (name, kind)))
                (accepted if kind in ACCEPTS[name] else refused).append((name, kind, out))
        # The figures as commands, headless; the refusals in-process (the same main(), without
        # an interpreter start-up each).
        results = self.run_parallel([(name, self.arguments(name, kind, out))
                                     for name, kind, out in accepted])
        results += [(name, self.call(name, *self.arguments(name, kind, out)))
                    for name, kind, out in refused]
        for (name, kind, out), (_, result) in zip(accepted + refused, results):
            with self.subTest(script=name, kind=kind):
                if kind not in ACCEPTS[name]:
                    self.assert_input_error(result)
                    self.assertFalse(os.path.exists(out), "a refusal writes nothing")
                    continue
                self.assert_ok(result)
                if name == "report":
                    with open(out, encoding="utf-8") as f:
                        page = f.read()
                    srcs = re.findall(r'<img src="([^"]+)"', page)
                    self.assertTrue(srcs, "a report without figures")
                    for src in srcs:
                        self.assert_embedded_png(src)
                elif name == "reproduce_paper":
                    self.assertTrue(os.path.isfile(os.path.join(out, "paper_comparison.md")))
                    figures = sorted(os.listdir(os.path.join(out, "figures")))
                    self.assertTrue(figures, "no figure from the batch")
                    for figure in figures:
                        self.assert_png(os.path.join(out, "figures", figure))
                else:
                    self.assert_png(out)

    def test_a_batch_folder_is_named_as_such(self):
        result = self.call("deviator", BATCH, "--out", self.out("x.png"))
        self.assert_input_error(result, "a triaxcal batch folder",
                                os.path.join(BATCH, "rate_fast"))
        result = self.call("report", BATCH, "--out", self.out("page/report.html"))
        self.assert_input_error(result, "a triaxcal batch folder")
        result = self.run_script("reproduce_paper", DRAINED, "--out", self.out("reproduced"))
        self.assert_input_error(result, "a triaxcal run output, not a batch")

    def test_both_calibration_figures_of_a_real_prediction(self):
        self.assert_plot("calibration", PREDICT, out_name="convergence.png")
        self.assert_plot("calibration", PREDICT, "--kind", "fit", out_name="fit.png")


class FixtureTest(PlotTestCase):
    def test_fixtures_match_the_generator(self):
        fresh = os.path.join(self.tmp, "fresh_fixtures")
        subprocess.run([sys.executable, os.path.join(HERE, "make_fixtures.py"), "--out", fresh],
                       check=True, env=self.env, timeout=TIMEOUT_S)
        mismatches = []

        def compare(a, b, rel):
            cmp = filecmp.dircmp(a, b)
            mismatches.extend(os.path.join(rel, f) for f in cmp.left_only + cmp.diff_files
                              + cmp.funny_files)
            mismatches.extend(os.path.join(rel, f) for f in cmp.right_only if f != "README.md")
            for sub in cmp.common_dirs:
                compare(os.path.join(a, sub), os.path.join(b, sub), os.path.join(rel, sub))

        compare(fresh, RUNS, "")
        self.assertEqual(mismatches, [], "committed fixtures differ from make_fixtures.py: "
                         "rerun it (see tests/data/runs/README.md)")

    def test_readme_marks_every_fixture_file_as_synthetic(self):
        with open(os.path.join(RUNS, "README.md")) as f:
            readme = f.read()
        self.assertIn("SYNTHETIC TEST FIXTURE", readme)
        for folder, _, files in os.walk(RUNS):
            for name in files:
                rel = os.path.relpath(os.path.join(folder, name), RUNS)
                if rel != "README.md":
                    self.assertIn("`%s`" % rel, readme, "README.md does not list %s" % rel)


class ScriptTest(PlotTestCase):
    def test_help(self):
        for name in SCRIPTS + ["report"]:
            result = self.call(name, "--help")
            with self.subTest(script=name):
                self.assert_ok(result)
                self.assertIn("usage:", result.stdout)
                self.assertIn("--out", result.stdout)

    def test_deviator_with_lab_overlay(self):
        self.assert_plot("deviator", DRAINED, "--lab", LAB_DRAINED)

    def test_deviator_of_two_runs(self):
        self.assert_plot("deviator", DRAINED, UNDRAINED)

    def test_volumetric(self):
        self.assert_plot("volumetric", DRAINED, "--lab", LAB_DRAINED)

    def test_pore_pressure_single_pressure_run_with_lab(self):
        self.assert_plot("pore_pressure", UNDRAINED, "--lab", LAB_UNDRAINED)

    def test_pore_pressure_accepts_a_pressure_folder(self):
        self.assert_plot("pore_pressure", os.path.join(DRAINED, "confining_200kPa"))

    def test_coordination(self):
        self.assert_plot("coordination", DRAINED)

    def test_mohr_coulomb_sigma1_and_q(self):
        self.assert_plot("mohr_coulomb", DRAINED, out_name="sigma1.png")
        self.assert_plot("mohr_coulomb", DRAINED, "--y", "q", out_name="q.png")

    def test_velocity_field(self):
        self.assert_plot("velocity_field", DRAINED)
        self.assert_plot("velocity_field", os.path.join(DRAINED, "confining_100kPa", "fields"),
                         "--field", "displacement", "--strains", "10", out_name="u.png")

    def test_force_chains(self):
        self.assert_plot("force_chains", DRAINED, "--confining", "100")

    def test_sweep_kinds(self):
        self.assert_plot("sweep", SWEEP_OAT, out_name="default_kind.png")
        self.assert_plot("sweep", SWEEP_OAT, "--kind", "scatter", out_name="scatter.png")
        self.assert_plot("sweep", SWEEP_MORRIS, "--kind", "morris", "--responses",
                         "peak_deviator_kPa", "E50_MPa", out_name="morris.png")

    def test_calibration_kinds(self):
        self.assert_plot("calibration", CALIBRATION, out_name="convergence.png")
        self.assert_plot("calibration", CALIBRATION, "--kind", "fit", out_name="fit.png")

    def test_default_output_goes_into_the_input_folder(self):
        copy = os.path.join(self.tmp, "copied_run")
        shutil.copytree(DRAINED, copy)
        self.assert_ok(self.call("deviator", copy))
        self.assert_png(os.path.join(copy, "deviator.png"))
        self.assert_ok(self.call("force_chains", copy))
        self.assert_png(os.path.join(copy, "force_chains.png"))


class ContactLawsTest(PlotTestCase):
    """scripts/plot/contact_laws.py on small sweep tables written here (synthetic numbers)."""

    def write_sweep(self, name, columns, rows, confining_kPa=100):
        folder = self.out(name)
        os.makedirs(folder, exist_ok=True)
        with open(os.path.join(folder, "table.csv"), "w") as f:
            f.write(",".join(["point"] + columns + ["status", "message"]) + "\n")
            for k, row in enumerate(rows):
                f.write(",".join([str(k)] + [str(v) for v in row] + ["completed", ""]) + "\n")
        with open(os.path.join(folder, "base_resolved.json"), "w") as f:
            f.write('{"test": {"confining_kPa": [%s]}}' % confining_kPa)
        return folder

    def test_angles_and_moduli(self):
        # q = 200 kPa at sigma3 = 100 kPa: sin(phi) = 200 / 400, phi = 30 degrees.
        rolling = self.write_sweep("rolling", ["rolling_friction", "peak_deviator_kPa"],
                                   [(0.3, 300.0), (0, 200.0)])
        import contact_laws
        self.assertAlmostEqual(contact_laws.peak_friction_angle_deg(200.0, 100.0), 30.0)
        linear = self.write_sweep("linear", ["confining_kPa", "E50_MPa"], [(100, 10), (300, 11)])
        hertz = self.write_sweep("hertz", ["confining_kPa", "E50_MPa"], [(300, 14), (100, 10)])
        self.assert_plot("contact_laws", "--rolling", rolling, "--pressure", "linear=" + linear,
                         "--pressure", "hertz=" + hertz)
        result = self.call("contact_laws", "--rolling", rolling, "--pressure", "no_folder_given")
        self.assertEqual(result.returncode, 2)
        self.assertIn("expected LABEL=SWEEP_DIR", result.stderr)


class OutputVariantTest(PlotTestCase):
    """Variants of the run outputs that triaxcal may write: the readers must cope."""

    def variant(self, name, edit):
        folder = os.path.join(self.tmp, name)
        shutil.copytree(DRAINED, folder)
        edit(folder)
        return folder

    @staticmethod
    def rewrite(path, old, new):
        with open(path) as f:
            text = f.read()
        assert old in text, (old, path)
        with open(path, "w") as f:
            f.write(text.replace(old, new))

    def test_sigma1_peak_column_name_of_the_brief(self):
        folder = self.variant("brief_names", lambda d: self.rewrite(
            os.path.join(d, "peaks.csv"), "sigma1_at_peak_kPa", "sigma1_peak_kPa"))
        self.assert_plot("mohr_coulomb", folder)

    def test_no_fit_and_a_failed_run(self):
        def edit(d):
            self.rewrite(os.path.join(d, "mohr_coulomb.json"), '"fitted": true', '"fitted": false')
            self.rewrite(os.path.join(d, "peaks.csv"), "300,completed,554,5,854,",
                         "300,unstable,,,,")
            self.rewrite(os.path.join(d, "confining_300kPa", "summary.json"),
                         '"peak_deviator_kPa": 554.0', '"peak_deviator_kPa": null')
            self.rewrite(os.path.join(d, "confining_300kPa", "summary.json"),
                         '"status": "completed"', '"status": "unstable"')

        folder = self.variant("no_fit", edit)
        self.assert_plot("mohr_coulomb", folder)
        page = self.check_report(folder, 6, "unstable")
        self.assertIn('<td class="bad">unstable</td>', page)

    def test_effective_stress_envelope(self):
        self.assert_plot("mohr_coulomb", DRAINED, "--envelope", "effective", "--y", "q")


class LabellingTest(PlotTestCase):
    """Lab curves say they are lab data and where they come from; simulated ones never do."""

    def capture(self, plot, *args):
        import common

        figures = []
        original = common.save_figure

        def keep(fig, out, **kwargs):
            figures.append([(t.get_text(), h) for leg in fig.legends + [
                ax.get_legend() for ax in fig.axes if ax.get_legend() is not None]
                for t, h in zip(leg.get_texts(), handles_of(leg))])
            figures.append([t.get_text() for t in fig.texts])
            return original(fig, out, **kwargs)

        common.save_figure = keep
        try:
            plot(*args)
        finally:
            common.save_figure = original
        return figures

    def test_a_prediction_is_not_called_a_fit(self):
        import calibration

        # A `triaxcal predict` folder is a calibration folder with prediction_table.csv.
        prediction = os.path.join(self.tmp, "prediction")
        shutil.copytree(CALIBRATION, prediction)
        # Its lab paths are repository-relative: made absolute for the copy outside the tree.
        conditions = os.path.join(prediction, "conditions.csv")
        with open(conditions) as f:
            text = f.read()
        with open(conditions, "w") as f:
            f.write(text.replace("data/lab/", os.path.join(REPO, "data", "lab") + os.sep))
        with open(os.path.join(prediction, "prediction_table.csv"), "w") as f:
            f.write("condition\n")
        legend, texts = self.capture(calibration.plot_fit, prediction, self.out("p.png"))
        labels = [t for t, _ in legend]
        self.assertIn("DEM prediction", labels)
        self.assertNotIn("DEM fit", labels)
        legend, _ = self.capture(calibration.plot_fit, CALIBRATION, self.out("f.png"))
        self.assertIn("DEM fit", [t for t, _ in legend])

    def test_many_conditions_wrap_into_bands_of_five(self):
        import calibration
        import common

        # Seven conditions: five in the first band, two in the second, three places left empty.
        folder = copy_calibration(self.out("seven"))
        conditions = os.path.join(folder, "conditions.csv")
        with open(conditions) as f:
            header, *rows = f.read().splitlines()
        names = []
        for k in range(7):
            name, rest = rows[k % len(rows)].split(",", 1)
            names.append("%s_%d" % (name, k))
            shutil.copytree(os.path.join(folder, "fit", name), os.path.join(folder, "fit", names[-1]))
            rows.append("%s,%s" % (names[-1], rest))
        with open(conditions, "w") as f:
            f.write("\n".join([header] + rows[-7:]) + "\n")
        figures = []
        original = common.save_figure

        def keep(fig, out, **kwargs):
            figures.append(fig)
            return original(fig, out, **kwargs)

        common.save_figure = keep
        try:
            calibration.plot_fit(folder, self.out("seven.png"))
        finally:
            common.save_figure = original
        (fig,) = figures
        self.assertEqual(len(fig.axes), 4 * 5)
        visible = [ax for ax in fig.axes if ax.get_visible()]
        self.assertEqual(len(visible), 2 * 7)
        # Each condition's deviator panel (titled) sits above its second panel, band by band.
        place = {}
        for ax in visible:
            spec = ax.get_subplotspec()
            place[(spec.rowspan.start, spec.colspan.start)] = ax
        for index, name in enumerate(names):
            band, column = divmod(index, 5)
            self.assertTrue(place[(2 * band, column)].get_title().startswith(name + "\n"))
            self.assertIn((2 * band + 1, column), place)
        self.assertTrue(os.path.isfile(self.out("seven.png")))

    def test_deviator_labels_and_colours(self):
        import deviator

        legend, texts = self.capture(deviator.plot, [DRAINED], self.out("d.png"), [LAB_DRAINED])
        labels = [t for t, _ in legend]
        lab = [t for t in labels if t.startswith("lab: ")]
        self.assertEqual(lab, ["lab: TX-18 (fundao), \u03c3\u2083' = 100 kPa"])
        simulated = [t for t in labels if not t.startswith("lab: ")]
        self.assertEqual(len(simulated), 3)
        for text in simulated:
            self.assertTrue(text.startswith("DEM"), text)
            self.assertNotIn("lab", text.lower())
        # the source is credited on the figure
        self.assertTrue(any("SRK Consulting" in t for t in texts), texts)
        # same colour for the lab test and the simulated curve at the same pressure
        handles = dict(legend)
        self.assertEqual(handles[lab[0]].get_markeredgecolor(),
                         handles["DEM, \u03c3\u2083' = 100 kPa"].get_color())

    def test_pressure_colours(self):
        import common

        colours = [common.pressure_colour(p) for p in (100, 200, 300)]
        self.assertEqual(len(set(colours)), 3)
        self.assertEqual(common.pressure_colour(104.3), common.pressure_colour(100))
        self.assertEqual(common.pressure_colour(137.0), common.pressure_colour(137.0))

    def test_lab_overlay_without_the_column_is_refused(self):
        result = self.call("pore_pressure", DRAINED, "--lab", LAB_DRAINED,
                                 "--out", self.out("x.png"))
        self.assert_input_error(result, "excess_pore_pressure_kPa", "TX-18")


class ReportTest(PlotTestCase):
    def test_run_report(self):
        page = self.check_report(DRAINED, 6, "Mohr-Coulomb", "friction_angle_deg",
                                 "peak_deviator_kPa", "synthetic test fixture",
                                 extra=("--lab", LAB_DRAINED))
        self.assertNotIn("Problems", page)

    def test_single_pressure_undrained_report(self):
        self.check_report(UNDRAINED, 3, "peak_excess_pore_pressure_kPa")

    def test_calibration_report(self):
        self.check_report(CALIBRATION, 2, "Best evaluation", "lab: TX-18 (fundao)",
                          "fundao_TX-02")

    def test_sweep_reports(self):
        self.check_report(SWEEP_OAT, 2, "normalised OAT slope")
        self.check_report(SWEEP_MORRIS, 2, "Morris")

    def test_default_report_location(self):
        copy = os.path.join(self.tmp, "copied_sweep")
        shutil.copytree(SWEEP_OAT, copy)
        self.assert_ok(self.call("report", copy))
        self.assertTrue(os.path.isfile(os.path.join(copy, "report.html")))
        self.assertEqual(sorted(os.listdir(copy)), ["report.html", "sensitivity.csv",
                                                    "table.csv"])

    def test_calibration_with_identifiability_is_not_a_sweep(self):
        # A real calibration folder also holds calibration.json and the identifiability
        # sensitivity.csv (one row per output); the sweep section must not read it.
        folder = copy_calibration(self.out("calibration"))
        with open(os.path.join(folder, "sensitivity.csv"), "w") as f:
            f.write("output,friction,kn_N_per_m\n"
                    "fundao_TX-18:peak_kPa,0.29,-0.0074\nfundao_TX-18:modulus_MPa,0.91,9.7\n")
        with open(os.path.join(folder, "calibration.json"), "w") as f:
            f.write('{"status": "converged", "complete": true, "best_objective": 0.0123,'
                    ' "parameters": {"friction": {"value": 0.47, "lower": 0.3, "upper": 1.5,'
                    ' "identifiable": false, "flags": ["uncertain"]}}}\n')
        page = self.check_report(folder, 2, "Identifiability", "fundao_TX-18:modulus_MPa",
                                 "Result (calibration.json)", "uncertain")
        self.assertNotIn("Sensitivity sweep", page)
        self.assertIn("(calibration)</title>", page)

    def test_report_names_the_build_that_wrote_the_outputs(self):
        # calibration.json's "triaxcal" object (calibrate/output/build_info.h), near the top of the page
        # as `triaxcal --version` words it; outputs without one are said to lack it.
        folder = copy_calibration(self.out("calibration"))
        build = {"version": "9.8.7", "compiler": "GNU 12.2.0", "build_type": "Release",
                 "march_native": False, "sanitizers": False, "simd_path": "portable"}
        with open(os.path.join(folder, "calibration.json"), "w") as f:
            json.dump({"triaxcal": build, "status": "converged", "complete": True}, f)
        page = self.check_report(folder, 2, "Written by: triaxcal 9.8.7 (GNU 12.2.0, Release, "
                                 "portable (no -march=native), SIMD path portable)")
        self.assertLess(page.index("Written by:"), page.index("<h2>"))
        page = self.check_report(CALIBRATION, 2)
        self.assertIn("Written by: a triaxcal that did not record its build", page)


def copy_calibration(folder):
    """The calibration fixture copied to `folder`, its repository-relative lab paths made
    absolute so that the copy outside the tree still finds them."""
    shutil.copytree(CALIBRATION, folder)
    conditions = os.path.join(folder, "conditions.csv")
    with open(conditions) as f:
        text = f.read()
    with open(conditions, "w") as f:
        f.write(text.replace("data/lab/", os.path.join(REPO, "data", "lab") + os.sep))
    return folder


class FigureContentTest(PlotTestCase):
    """What a figure says, read from the matplotlib figure before it is saved."""

    def figure_of(self, plot, *args):
        import common

        figures = []
        original = common.save_figure

        def keep(fig, out, **kwargs):
            fig.canvas.draw()  # lays out the tick labels, so their extents are final
            figures.append(fig)
            return original(fig, out, **kwargs)

        common.save_figure = keep
        stderr = io.StringIO()
        try:
            with contextlib.redirect_stderr(stderr):
                plot(*args)
        finally:
            common.save_figure = original
        self.assertEqual(len(figures), 1)
        return figures[0], stderr.getvalue()

    def assert_tick_labels_apart(self, ax):
        renderer = ax.figure.canvas.get_renderer()
        boxes = [t.get_window_extent(renderer) for t in ax.get_xticklabels()
                 if t.get_visible() and t.get_text()]
        boxes.sort(key=lambda b: b.x0)
        for left, right in zip(boxes, boxes[1:]):
            self.assertLess(left.x1, right.x0, "x tick labels overlap")

    def test_mohr_coulomb_on_one_pressure_says_why_there_is_no_line(self):
        import mohr_coulomb

        fig, stderr = self.figure_of(mohr_coulomb.plot, [UNDRAINED], self.out("mc.png"))
        why = "only one confining pressure (100 kPa): a Mohr-Coulomb line needs peaks at two " \
              "or more"
        self.assertIn(why, [t.get_text() for ax in fig.axes for t in ax.texts])
        self.assertIn(why, stderr)
        self.assertEqual(len(fig.axes[0].lines), 1, "one peak marker and no line")
        # With several pressures: a line and no such note.
        fig, stderr = self.figure_of(mohr_coulomb.plot, [DRAINED], self.out("mc3.png"))
        self.assertEqual(stderr, "")
        self.assertFalse(any("only one" in t.get_text() for ax in fig.axes for t in ax.texts))

    def assert_ticks_readable(self, ax):
        """At most 5 x tick labels, apart from each other, and no offset text ("1e6" under
        the axis, which runs into the next panel)."""
        labels = [t for t in ax.get_xticklabels() if t.get_visible() and t.get_text()]
        self.assertLessEqual(len(labels), 5, [t.get_text() for t in labels])
        self.assertEqual(ax.xaxis.get_offset_text().get_text(), "", ax.get_xlabel())
        self.assert_tick_labels_apart(ax)

    def test_sweep_scatter_uses_the_sweep_scale_and_keeps_ticks_apart(self):
        import sweep

        # The committed fixture (no resolved.json): linear axes.
        fig, _ = self.figure_of(sweep.plot, SWEEP_OAT, self.out("linear.png"), "scatter")
        bottom = [ax for ax in fig.axes if ax.get_xlabel()]
        self.assertEqual([ax.get_xscale() for ax in bottom], ["linear"] * 3)
        for ax in bottom:
            self.assert_ticks_readable(ax)
        # Four parameters, kn over two and a half decades (synthetic numbers), moved on a log
        # scale as resolved.json records it.
        folder = self.out("log_sweep")
        os.makedirs(folder)
        with open(os.path.join(folder, "table.csv"), "w") as f:
            f.write("point,friction,kn_N_per_m,kn_over_ks,porosity,peak_deviator_kPa,E50_MPa,"
                    "status,message\n")
            for k, row in enumerate([(0.5, 60000, 1.5, 0.4, 210, 10.5), (0.4, 60000, 1.5, 0.4,
                                     185, 9.2), (0.5, 3000, 1.5, 0.4, 200, 7.1),
                                     (0.5, 1000000, 1.5, 0.4, 221, 14.0),
                                     (0.5, 60000, 2.0, 0.42, 204, 9.9)]):
                f.write("%d,%s,completed,\n" % (k, ",".join(str(v) for v in row)))
        for log in (False, True):
            with open(os.path.join(folder, "resolved.json"), "w") as f:
                f.write('{"parameters": [{"key": "contact.kn_N_per_m", "scale": "%s"}]}\n'
                        % ("log" if log else "linear"))
            fig, _ = self.figure_of(sweep.plot, folder, self.out("log%s.png" % log), "scatter")
            bottom = {ax.get_xlabel(): ax for ax in fig.axes if ax.get_xlabel()}
            kn = "kn (N/m), log scale" if log else "kn (N/m)"
            self.assertEqual({label: ax.get_xscale() for label, ax in bottom.items()},
                             {"friction (-)": "linear", kn: "log" if log else "linear",
                              "kn over ks (-)": "linear", "porosity (-)": "linear"})
            for ax in bottom.values():
                self.assert_ticks_readable(ax)
        self.assertEqual(sweep.column_of_key("walls.kn_N_per_m"), "wall_kn_N_per_m")
        self.assertEqual(sweep.compact_number(60000.0), r"$6\times10^{4}$")
        self.assertEqual(sweep.compact_number(0.45), "0.45")


class InputErrorTest(PlotTestCase):
    def test_folder_without_run_output(self):
        self.assert_input_error(self.call("deviator", SWEEP_OAT, "--out", self.out("x.png")),
                                "not a triaxcal run output")

    def test_missing_column(self):
        bad = os.path.join(self.tmp, "bad_run")
        os.makedirs(bad, exist_ok=True)
        with open(os.path.join(bad, "curve.csv"), "w") as f:
            f.write("axial_strain_pct,volumetric_strain_pct\n0,0\n1,0.1\n")
        with open(os.path.join(bad, "summary.json"), "w") as f:
            f.write('{"confining_kPa": 100}\n')
        self.assert_input_error(self.call("deviator", bad, "--out", self.out("x.png")),
                                "deviator_kPa", "curve.csv")

    def test_run_without_fields(self):
        for name in ("velocity_field", "force_chains"):
            with self.subTest(script=name):
                self.assert_input_error(self.call(name, UNDRAINED, "--out",
                                                        self.out("x.png")), "no field snapshots")

    def test_missing_lab_file(self):
        missing = os.path.join(self.tmp, "no_such_lab.json")
        self.assert_input_error(self.call("deviator", DRAINED, "--lab", missing, "--out",
                                                self.out("x.png")), missing)

    def test_nothing_to_report(self):
        empty = os.path.join(self.tmp, "empty_folder")
        os.makedirs(empty, exist_ok=True)
        self.assert_input_error(self.call("report", empty), "nothing to report")

    def test_wrong_sweep_kind_for_the_data(self):
        self.assert_input_error(self.call("sweep", SWEEP_MORRIS, "--kind", "tornado",
                                                "--out", self.out("x.png")),
                                "oat_slope_normalised")


if __name__ == "__main__":
    unittest.main()
