#!/usr/bin/env python3
"""Converts the read-only laboratory data into triaxcal's lab-test format (data/lab/README.md).

    scripts/convert_lab_data.py --source <raw-data folder> [--output data/lab] [--check]

The raw-data folder is not in the repository: it holds the files as downloaded from the sources
named in data/lab/fundao/README.md and data/lab/kfs/README.md (repository, commit, path of each),
each set beside a PROVENANCE.md that records them. --source is required: there is no default
location. Reads
  <source>/fundao-tailings/test_results.csv          13 triaxial tests of Fundao tailings
  <source>/kfs-karlsruhe-fine-sand/TMD-all/*.dat      25 drained triaxial tests of KFS
  <source>/kfs-karlsruhe-fine-sand/TMU-MT-AP-all/*.dat 12 undrained monotonic tests of KFS
and writes, for each test, <output>/<set>/<test_id>.csv (the curve) and <test_id>.json (the
metadata, including every conversion applied), plus <output>/<set>/index.json. The oedometer tests
(OE-all) are not triaxial tests and are left out; the index notes say so.

Before converting, the script checks every input against its PROVENANCE.md: SHA-256 of each file,
and the tabulated row counts, initial void ratios, initial stresses, maximum strains and maximum
deviators. Any mismatch stops the run, so a changed input cannot slip through.

Deterministic: the same inputs give byte-identical outputs. Numbers already in the target unit are
copied verbatim as text; scaled numbers use exact decimal arithmetic; the one derived quantity
(Fundao volumetric strain) is printed with 10 significant digits. --check converts into a
temporary folder and compares it with <output> instead of writing. It never writes README.md files:
those are maintained by hand in data/lab/.

Python 3 standard library only.
"""

import argparse
import csv
import filecmp
import hashlib
import json
import math
import os
import re
import shutil
import sys
import tempfile
from decimal import Decimal

TEST_FORMAT = "triaxcal-lab-test/1"
INDEX_FORMAT = "triaxcal-lab-index/1"
REPO_ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


class InputError(Exception):
    """An input file does not match what its PROVENANCE.md says about it."""


# ------------------------------------------------------------------------------------------------
# Helpers


def sha256_of(path):
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        digest.update(f.read())
    return digest.hexdigest()


def table_cells(line):
    return [c.strip() for c in line.strip().strip("|").split("|")]


def markdown_tables(text, first_header_cell):
    """Returns the body rows (lists of stripped cells) of every table whose header starts with
    `| first_header_cell |`."""
    lines = text.splitlines()
    tables = []
    for i, line in enumerate(lines):
        if line.startswith("|") and table_cells(line)[0] == first_header_cell:
            rows = []
            for body in lines[i + 2:]:  # skip the |---| separator
                if not body.startswith("|"):
                    break
                rows.append(table_cells(body))
            tables.append(rows)
    if not tables:
        raise InputError("PROVENANCE.md has no table starting with '| %s |'" % first_header_cell)
    return tables


def sha256_block(text):
    """Parses the `<sha256>  <path>` lines of a PROVENANCE.md."""
    return dict((m.group(2), m.group(1))
                for m in re.finditer(r"^([0-9a-f]{64})  (\S+)$", text, re.MULTILINE))


def check_file_hash(path, expected, label):
    actual = sha256_of(path)
    if actual != expected:
        raise InputError("%s: SHA-256 %s, PROVENANCE.md says %s" % (label, actual, expected))
    return actual


def check_rounded(label, value, table_text):
    """The provenance tables print values rounded to as many decimals as shown."""
    decimals = len(table_text.split(".")[1]) if "." in table_text else 0
    if abs(value - float(table_text)) > 0.5 * 10.0**-decimals + 1e-9:
        raise InputError("%s = %r, PROVENANCE.md says %s" % (label, value, table_text))


def check_close(label, value, reference_text, tolerance):
    if abs(value - float(reference_text)) > tolerance:
        raise InputError("%s = %r, reference %s (tolerance %g)" %
                         (label, value, reference_text, tolerance))


def format_derived(x):
    """10 significant digits, no exponent, no negative zero."""
    if not math.isfinite(x):
        raise InputError("derived value %r is not finite" % x)
    text = "%.10g" % x
    if "e" in text:
        text = format(Decimal(text), "f")
    if float(text) == 0.0:
        return "0"
    return text


def times_100(text):
    """Fraction to percent, exactly: '0.00125' -> '0.125'."""
    value = (Decimal(text) * 100).normalize()
    return "0" if value == 0 else format(value, "f")


def write_test(folder, metadata, header, rows):
    if set(header) != set(metadata["columns"]):
        raise AssertionError("columns of %s disagree with its metadata" % metadata["test_id"])
    with open(os.path.join(folder, metadata["curve_file"]), "w", newline="\n") as f:
        f.write(",".join(header) + "\n")
        for row in rows:
            f.write(",".join(row) + "\n")
    write_json(os.path.join(folder, metadata["test_id"] + ".json"), metadata)


def write_json(path, value):
    with open(path, "w", encoding="utf-8", newline="\n") as f:
        json.dump(value, f, indent=2, ensure_ascii=False)
        f.write("\n")


def metadata_skeleton(test_id, data_set, drainage, columns):
    """All keys, in the documented order; the caller fills in the values."""
    return {
        "format": TEST_FORMAT,
        "test_id": test_id,
        "data_set": data_set,
        "material": None,
        "test_type": "triaxial_compression",
        "drainage": drainage,
        "curve_file": test_id + ".csv",
        "columns": columns,
        "confining_kPa": None,
        "mean_effective_initial_kPa": None,
        "void_ratio_initial": None,
        "dry_density_g_cm3": None,
        "relative_density_pct": None,
        "density_note": None,
        "specific_gravity": None,
        "specific_gravity_note": None,
        "specimen_preparation": None,
        "source": None,
        "source_file": None,
        "source_sha256": None,
        "licence": None,
        "attribution": None,
        "notes": [],
        "conversion": [],
    }


# ------------------------------------------------------------------------------------------------
# Fundao tailings

FUNDAO_DIR = "fundao-tailings"
FUNDAO_HEADER = ["test_ID", "behaviour", "p_kPa", "q_kPa", "strain_axial", "strain_vol",
                 "void_ratio", "u_kPa"]
FUNDAO_SHA256 = "977f68ccf7339b3b4ce0a02bb3d1f89d376f92bfeace13fc9914788ccf29f7e2"
# The source computed p from q and u; printed to 10 significant digits, it holds to ~1e-7 kPa.
FUNDAO_P_IDENTITY_TOLERANCE_KPA = 1e-6
FUNDAO_SOURCE = ("Laboratory curves ('Test Results') of SRK Consulting (Canada) Inc.'s FLAC3D "
                 "NorSand example Triaxial_102.py, as re-uploaded in GitHub repository "
                 "xzzgameboy/FLAC_soiltest, commit 687435fb5df34ef91c3e9d2edbf0123bd6ed4e39, "
                 "path examples/data/test_results.csv. Processed and probably digitised from "
                 "published curves; the chain back to the laboratory is undocumented.")
FUNDAO_LICENCE = ("CC BY-SA 4.0, inferred: no licence is stated for the data file and the "
                  "repository has no LICENSE; the SRK scripts shipped with it carry 'Licensed "
                  "under CC BY-SA'. Keep the attribution and the ShareAlike condition; confirm "
                  "with SRK (info@srk.com) before redistributing.")
FUNDAO_ATTRIBUTION = ("SRK Consulting (Canada) Inc., 2022 (FLAC3D NorSand example Triaxial_102). "
                      "Underlying tests: 'isotropic triaxial tests from Fundao's failure', "
                      "presumably the Fundao Tailings Dam Review Panel investigation (Morgenstern "
                      "et al., 2016); not verified.")
FUNDAO_MATERIAL = ("Fundao dam mine tailings (sandy tailings; Samarco, Minas Gerais, Brazil). "
                   "Gradation and preparation method not given.")
FUNDAO_STRAIN_VOL_NOTE = (
    "Source column strain_vol is ambiguous: void_ratio = e0 + strain_vol holds to 1e-16 in every "
    "row, so it is either the void-ratio change (delta e) or a volumetric strain from which "
    "void_ratio was computed naively. volumetric_strain_pct here READS IT AS delta e (the "
    "void_ratio column is taken at face value): volumetric_strain_pct = -100 * strain_vol / "
    "(1 + void_ratio_initial). The other reading (strain_vol is the volumetric strain, negative = "
    "contraction) is volumetric_strain_pct = -100 * (void_ratio - void_ratio_initial); the "
    "void_ratio column holds the raw source values, so either reading can be rebuilt. Why delta "
    "e: taking the end states of the contractive drained tests and TX-13 as approximate critical "
    "states, the delta-e reading gives e = 0.90 - 0.036 ln(p'/kPa) with rms scatter 0.021, the "
    "other reading a flat line (slope 0.000, rms 0.029). Weak evidence (the end states need not "
    "be critical states); confirm against the source report before fitting dilatancy.")


def convert_fundao(source_root, out_dir):
    folder = os.path.join(source_root, FUNDAO_DIR)
    csv_path = os.path.join(folder, "test_results.csv")
    provenance = open(os.path.join(folder, "PROVENANCE.md"), encoding="utf-8").read()
    if FUNDAO_SHA256 not in provenance:
        raise InputError("Fundao PROVENANCE.md no longer lists SHA-256 " + FUNDAO_SHA256)
    check_file_hash(csv_path, FUNDAO_SHA256, csv_path)
    table = markdown_tables(provenance, "test_ID")[0]

    with open(csv_path, encoding="utf-8-sig", newline="") as f:
        reader = csv.reader(f)
        header = next(reader)
        if header != FUNDAO_HEADER:
            raise InputError("%s: header %r, expected %r" % (csv_path, header, FUNDAO_HEADER))
        tests = {}  # test_ID -> list of (source line number, row); dicts keep file order
        for line_number, row in enumerate(reader, start=2):
            if len(row) != len(FUNDAO_HEADER):
                raise InputError("%s:%d: %d cells" % (csv_path, line_number, len(row)))
            for cell in row[2:]:
                if not math.isfinite(float(cell)):
                    raise InputError("%s:%d: %r is not finite" % (csv_path, line_number, cell))
            tests.setdefault(row[0], []).append((line_number, row))

    if sorted(tests) != sorted(r[0] for r in table):
        raise InputError("Fundao tests %s differ from PROVENANCE.md" % sorted(tests))
    expected = dict((r[0], r) for r in table)
    test_files = []
    for test_id, numbered_rows in tests.items():
        rows = [r for _, r in numbered_rows]
        first_line, last_line = numbered_rows[0][0], numbered_rows[-1][0]
        _, behaviour, p0_text, e0_text, n_text, max_strain_text, max_q_text = \
            expected[test_id][:7]
        label = "Fundao " + test_id
        drained = rows[0][1] == "Drained"
        if rows[0][1] not in ("Drained", "Undrained") or any(r[1] != rows[0][1] for r in rows):
            raise InputError("%s: behaviour %r" % (label, rows[0][1]))
        if behaviour.split()[0] != rows[0][1]:
            raise InputError("%s: behaviour %s, PROVENANCE.md says %s" %
                             (label, rows[0][1], behaviour))
        if len(rows) != int(n_text):
            raise InputError("%s: %d rows, PROVENANCE.md says %s" % (label, len(rows), n_text))
        e0 = Decimal(rows[0][6])
        check_rounded(label + " e0", float(e0), e0_text)
        check_rounded(label + " max q", max(float(r[3]) for r in rows), max_q_text)
        check_rounded(label + " max strain_axial", max(float(r[4]) for r in rows),
                      max_strain_text)
        strains = [Decimal(r[4]) for r in rows]
        if any(b <= a for a, b in zip(strains, strains[1:])):
            raise InputError(label + ": strain_axial not strictly increasing")
        if float(rows[0][3]) != 0.0 or float(rows[0][4]) != 0.0:
            raise InputError(label + ": first row is not the start of shearing (q = 0, eps = 0)")
        p0 = rows[0][2]
        check_rounded(label + " p0", float(p0), p0_text)
        # p' = p0 + q/3 - u in every row (PROVENANCE.md): also confirms that u is the excess
        # pore pressure, positive = rise.
        for line_number, r in numbered_rows:
            residual = float(r[2]) - (float(p0) + float(r[3]) / 3.0 - float(r[7]))
            if abs(residual) > FUNDAO_P_IDENTITY_TOLERANCE_KPA:
                raise InputError("%s:%d: p != p0 + q/3 - u by %g kPa" %
                                 (csv_path, line_number, residual))
        if drained:
            if any(float(r[7]) != 0.0 for r in rows):
                raise InputError(label + ": drained test with non-zero u_kPa")
        else:
            if any(float(r[5]) != 0.0 or Decimal(r[6]) != e0 for r in rows):
                raise InputError(label + ": undrained test with volume change")

        if drained:
            header = ["axial_strain_pct", "deviator_kPa", "volumetric_strain_pct",
                      "mean_effective_kPa", "void_ratio"]
            columns = {
                "axial_strain_pct": "100 * strain_axial (source: fraction)",
                "deviator_kPa": "q_kPa, unchanged",
                "volumetric_strain_pct": "-100 * strain_vol / (1 + void_ratio_initial): "
                                         "strain_vol read as the void-ratio change, sign "
                                         "flipped to compression positive (see notes)",
                "mean_effective_kPa": "p_kPa, unchanged (derived in the source as p0 + q/3)",
                "void_ratio": "void_ratio, unchanged (raw; equals void_ratio_initial + "
                              "strain_vol in every row)",
            }
        else:
            header = ["axial_strain_pct", "deviator_kPa", "excess_pore_pressure_kPa",
                      "mean_effective_kPa"]
            columns = {
                "axial_strain_pct": "100 * strain_axial (source: fraction)",
                "deviator_kPa": "q_kPa, unchanged",
                "excess_pore_pressure_kPa": "u_kPa, unchanged (excess pore pressure, 0 at the "
                                            "start of shearing, positive = increase)",
                "mean_effective_kPa": "p_kPa, unchanged (derived in the source as p0 + q/3 - u)",
            }
        steps = sorted(set(times_100(str(b - a)) for a, b in zip(strains, strains[1:])),
                       key=Decimal)
        step_text = steps[0] if len(steps) == 1 else "%s to %s" % (steps[0], steps[-1])
        out_rows = []
        for r in rows:
            strain = times_100(r[4])
            if drained:
                volumetric = format_derived(-100.0 * float(r[5]) / (1.0 + float(e0)))
                out_rows.append([strain, r[3], volumetric, r[2], r[6]])
            else:
                out_rows.append([strain, r[3], r[7], r[2]])

        meta = metadata_skeleton(test_id, "fundao", "drained" if drained else "undrained",
                                 columns)
        meta.update({
            "material": FUNDAO_MATERIAL,
            "confining_kPa": float(p0),
            "mean_effective_initial_kPa": float(p0),
            "void_ratio_initial": float(e0),
            "density_note": "void_ratio_initial from the source's first row (void_ratio), "
                            "equal to the e0 listed in Triaxial_102.py; dry density not given.",
            "specific_gravity_note": "not given in the source file or in Triaxial_102.py.",
            "source": FUNDAO_SOURCE,
            "source_file": FUNDAO_DIR + "/test_results.csv",
            "source_sha256": FUNDAO_SHA256,
            "licence": FUNDAO_LICENCE,
            "attribution": FUNDAO_ATTRIBUTION,
        })
        meta["notes"] = [
            "Isotropically consolidated %s triaxial compression (%s in the source's list)."
            % (("drained", "CID") if drained else ("undrained", "CIU")),
            "confining_kPa is the effective isotropic consolidation pressure p0' at the start of "
            "shearing, the p_kPa of the first row; Triaxial_102.py lists it as %s kPa." % p0_text,
            "Digitising accuracy: axial strain sits on a regular grid (steps of %s %%), and p "
            "was computed from q (and u) in the source (PROVENANCE.md)." % step_text,
        ]
        if drained:
            meta["notes"].append(FUNDAO_STRAIN_VOL_NOTE)
        else:
            meta["notes"] += [
                "Undrained: the source's strain_vol is 0 and void_ratio constant (= "
                "void_ratio_initial) in every row; both were left out.",
                "Small digitising noise in q around 0 after static liquefaction (if any) is kept "
                "as is.",
            ]
        meta["conversion"] = [
            "Rows %d-%d of %s (test_ID %s), all %d kept, in order."
            % (first_line, last_line, FUNDAO_DIR + "/test_results.csv", test_id, len(rows)),
            "Checked in every row: p_kPa = p0 + q_kPa/3 - u_kPa (to 1e-6 kPa), with p0 = %s "
            "kPa; so u_kPa is the excess pore pressure, positive = rise." % p0,
            "axial_strain_pct = 100 * strain_axial (fraction to percent, exact decimal).",
        ]
        if drained:
            meta["conversion"] += [
                "volumetric_strain_pct = -100 * strain_vol / (1 + %s): strain_vol read as delta "
                "e; sign flipped from the source's 'negative = contraction' to the project's "
                "compression positive; printed with 10 significant digits." % e0,
                "Dropped u_kPa (0 in every row of a drained test).",
            ]
        else:
            meta["conversion"].append("Dropped strain_vol (0) and void_ratio (constant).")
        meta["conversion"].append("Dropped test_ID and behaviour (now test_id and drainage).")
        write_test(out_dir, meta, header, out_rows)
        test_files.append(test_id + ".json")

    write_json(os.path.join(out_dir, "index.json"), {
        "format": INDEX_FORMAT,
        "data_set": "fundao",
        "description": "Fundao dam sandy tailings: 9 drained (CID) and 4 undrained (CIU) "
                       "isotropically consolidated triaxial compression tests, p0' = 50-600 kPa, "
                       "e0 = 0.595-0.882. Lab data at digitising accuracy. See README.md.",
        "tests": test_files,
        "notes": [
            "Drained tests: volumetric_strain_pct reads the source's strain_vol as the "
            "void-ratio change; see each test's notes and README.md for the other reading.",
            "Licence inferred (CC BY-SA 4.0, SRK Consulting (Canada) Inc.); confirm before "
            "redistributing.",
        ],
    })
    return len(test_files)


# ------------------------------------------------------------------------------------------------
# Karlsruhe fine sand (KFS)

KFS_DIR = "kfs-karlsruhe-fine-sand"
KFS_HEADERS = {
    ("eps1 epsv eps3 epsq Void ratio q p eta = q/p",
     "[%] [%] [%] [%] [%] [kPa] [kPa] [-]"): "TMD",
    # TMD10.dat alone: one German header line ('Porenzahl' = void ratio), no units line.
    ("** eps1 epsv eps3 epsq Porenzahl q p eta = q/p",): "TMD",
    ("eps1 sigma3 sigma3' sigma1 sigma1' u p q",
     "[%] [kPa] [kPa] [kPa] [kPa] [kPa] [kPa] [kPa]"): "TMU",
}
KFS_SOURCE = ("Wichtmann & Triantafyllidis KFS database (laboratory records, full logger "
              "resolution), as found in GitHub repository gagankaushikmanyam/mechanics-sand-model,"
              " commit 1372ef2edf61c293dda3137a690cbd64400b4e7d (data added in 13397505dae0981e685"
              "cced2c2c80efebdc5ca87), path %s.")
KFS_ATTRIBUTION = ("Wichtmann, T. & Triantafyllidis, T. (2016). An experimental database for the "
                   "development, calibration and verification of constitutive models for sand "
                   "with focus to cyclic loading: part I. Acta Geotechnica 11(4), 739-761, "
                   "doi:10.1007/s11440-015-0402-z. Tests at the Institute of Soil Mechanics and "
                   "Rock Mechanics, Karlsruhe Institute of Technology.")
KFS_TMD_LICENCE = ("Raw file: public, terms unstated (the source repository has no licence; no "
                   "licence text found for the KFS database). The same test is redistributed "
                   "under CC-BY-4.0 in Wang, H. (2026) Sand Triaxial Test Database (NGI), "
                   "4TU.ResearchData, doi:10.4121/086847a6-ba39-4d66-973b-6b93028c7ad8, file "
                   "01_Karlsruhe_fine_sand.csv (resampled to 0.1 % steps); confining, e0 and Dr0 "
                   "metadata here are checked against that compilation. Confirm the terms before "
                   "redistributing this full-resolution file.")
KFS_TMU_LICENCE = ("Public, terms unstated (the source repository has no licence; no licence "
                   "text found for the KFS database). Confirm the terms with the authors before "
                   "redistributing.")
KFS_MATERIAL = ("Karlsruhe fine sand (KFS): natural silica sand, Rhine valley, Germany; d50 = "
                "0.14 mm, Cu = 1.5, e_max = 1.054, e_min = 0.677, phi_c = 33.1 deg (Wang 2026 "
                "compilation, from Wichtmann & Triantafyllidis 2016).")
KFS_GS_NOTE = "2.65: Wang (2026) compilation, from Wichtmann & Triantafyllidis (2016)."
# Wang (2026) resampled the curves; its start values differ from row 1 of the raw files by up to
# 1.2e-4 in e0 and 0.12 kPa in sigma_r0' (both TMD10, whose raw first row is rounded).
KFS_WANG_E0_TOLERANCE = 1.5e-4
KFS_WANG_STRESS_TOLERANCE_KPA = 0.15
KFS_SPIKE_RULE = ("Where the source's axial strain decreases from one row to the next, one of "
                  "the two rows is dropped: the earlier row if the later one is not below the "
                  "row before the pair (the earlier row is a spike up), else the later row (a "
                  "dip down); repeated until the strain never decreases. No value is changed "
                  "or interpolated.")


def read_kfs_file(path, label):
    """Returns (kind, [(line number, [cell texts])], [line numbers whose cells were padded]);
    checks header, cell count and finiteness."""
    text = open(path, encoding="ascii", newline="").read()
    if "\r\n" not in text:
        raise InputError(label + ": expected CRLF line endings")
    lines = text.split("\r\n")
    if "" not in lines:
        raise InputError(label + ": no blank line after the header")
    blank = lines.index("")
    header = tuple(" ".join(line.split()) for line in lines[:blank])
    if header not in KFS_HEADERS:
        raise InputError("%s: unknown header %r" % (label, header))
    rows = []
    padded = []
    for number, line in enumerate(lines[blank + 1:], start=blank + 2):
        if line == "" and number == len(lines):
            continue  # the final CRLF
        cells = [c.strip(" ") for c in line.split("\t")]  # TMD25 line 4 pads cells with spaces
        if any(" " in c for c in line.split("\t")):
            padded.append(number)
        if len(cells) != 8:
            raise InputError("%s:%d: %d cells, expected 8" % (label, number, len(cells)))
        if not all(math.isfinite(float(c)) for c in cells):
            raise InputError("%s:%d: non-finite value" % (label, number))
        rows.append((number, cells))
    return KFS_HEADERS[header], rows, padded


def drop_strain_reversals(rows):
    """KFS_SPIKE_RULE on [(line, cells)] with the axial strain in cells[0]. Returns (kept,
    dropped)."""
    kept = list(rows)
    dropped = []
    i = 1
    while i < len(kept):
        strain = float(kept[i][1][0])
        if strain >= float(kept[i - 1][1][0]):
            i += 1
        elif i >= 2 and strain >= float(kept[i - 2][1][0]):
            dropped.append(kept.pop(i - 1))
            i = max(i - 1, 1)
        else:
            dropped.append(kept.pop(i))
    return kept, sorted(dropped)


# The raw columns are tied by identities; a row breaking one is a corrupt row. The TMD strains
# hold them to ~1.5e-8 % (e to ~1e-9), the TMU stresses to the 0.001 kPa they are printed with.
KFS_STRAIN_IDENTITY_TOLERANCE_PCT = 1e-6
KFS_VOID_RATIO_IDENTITY_TOLERANCE = 1e-6
KFS_STRESS_IDENTITY_TOLERANCE_KPA = 0.0015


def check_identity(label, rows, what, residual, tolerance):
    """Raises unless |residual(values)| <= tolerance in every row."""
    for number, cells in rows:
        value = residual([float(c) for c in cells])
        if abs(value) > tolerance:
            raise InputError("%s:%d: %s violated by %g" % (label, number, what, value))


def check_kfs_identities(label, rows, drained):
    if drained:  # eps1 epsv eps3 epsq e q p eta
        e0 = float(rows[0][1][4])
        check_identity(label, rows, "epsv = eps1 + 2 eps3",
                       lambda r: r[1] - (r[0] + 2 * r[2]), KFS_STRAIN_IDENTITY_TOLERANCE_PCT)
        check_identity(label, rows, "epsq = 2/3 (eps1 - eps3)",
                       lambda r: r[3] - 2.0 / 3.0 * (r[0] - r[2]),
                       KFS_STRAIN_IDENTITY_TOLERANCE_PCT)
        check_identity(label, rows, "e = e0 - epsv/100 (1 + e0)",
                       lambda r: r[4] - (e0 - r[1] / 100.0 * (1.0 + e0)),
                       KFS_VOID_RATIO_IDENTITY_TOLERANCE)
    else:  # eps1 sigma3 sigma3' sigma1 sigma1' u p q
        for what, residual in (
                ("sigma3' = sigma3 - u", lambda r: r[2] - (r[1] - r[5])),
                ("sigma1' = sigma1 - u", lambda r: r[4] - (r[3] - r[5])),
                ("p = (sigma1' + 2 sigma3')/3", lambda r: r[6] - (r[4] + 2 * r[2]) / 3.0),
                ("q = sigma1 - sigma3", lambda r: r[7] - (r[3] - r[1]))):
            check_identity(label, rows, what, residual, KFS_STRESS_IDENTITY_TOLERANCE_KPA)


def describe_drops(dropped, source_file):
    return ["Dropped source line %d of %s (eps1 = %s %%): axial strain reversal; see the rule "
            "above." % (number, source_file, cells[0]) for number, cells in dropped]


def convert_kfs(source_root, out_dir):
    folder = os.path.join(source_root, KFS_DIR)
    provenance = open(os.path.join(folder, "PROVENANCE.md"), encoding="utf-8").read()
    hashes = sha256_block(provenance)
    # Three tables start with '| Test |' (TMD, TMU, OE); their first test names tell them apart.
    tables = {}
    for body in markdown_tables(provenance, "Test"):
        tables[re.match(r"[A-Z]+", body[0][0]).group(0)] = dict((r[0], r) for r in body)
    tmd_table, tmu_table = tables.get("TMD", {}), tables.get("TMU", {})
    if len(tmd_table) != 25 or len(tmu_table) != 12:
        raise InputError("KFS PROVENANCE.md: %d TMD and %d TMU rows, expected 25 and 12"
                         % (len(tmd_table), len(tmu_table)))

    test_files = []
    tmd_ids = ["TMD%d" % k for k in range(1, 26)]
    tmu_ids = ["TMU-MT%d" % k for k in range(1, 10)] + ["TMU-AP%d" % k for k in range(1, 4)]
    for test_id in tmd_ids + tmu_ids:
        drained = test_id.startswith("TMD")
        source_file = ("TMD-all/" if drained else "TMU-MT-AP-all/") + test_id + ".dat"
        path = os.path.join(folder, source_file)
        label = "KFS " + source_file
        if source_file not in hashes:
            raise InputError(label + ": no SHA-256 in PROVENANCE.md")
        digest = check_file_hash(path, hashes[source_file], label)
        kind, rows, padded = read_kfs_file(path, label)
        if kind != ("TMD" if drained else "TMU"):
            raise InputError("%s: %s header in a %s file" % (label, kind, test_id))
        first, last = rows[0][1], rows[-1][1]
        column = lambda j: [float(cells[j]) for _, cells in rows]
        expected = (tmd_table if drained else tmu_table)[test_id]
        if len(rows) != int(expected[1]):
            raise InputError("%s: %d data rows, PROVENANCE.md says %s"
                             % (label, len(rows), expected[1]))
        if drained:
            # | Test | rows | sigma_r0' | sigma_v0' | e0 (Wang) | e0 (row 1) | Dr0 | p0' | max eps1
            # | max q | eps_v end |
            _, _, sr0_wang, sv0_wang, e0_wang, e0_row1, dr0_wang, p0_row1, max_e1, max_q, \
                ev_end = expected
            check_rounded(label + " e0", float(first[4]), e0_row1)
            check_close(label + " e0 vs Wang", float(first[4]), e0_wang, KFS_WANG_E0_TOLERANCE)
            check_rounded(label + " p0'", float(first[6]), p0_row1)
            check_rounded(label + " max eps1", max(column(0)), max_e1)
            check_rounded(label + " max q", max(column(5)), max_q)
            check_rounded(label + " epsv at end", float(last[1]), ev_end)
        else:
            # | Test | rows | p0' | sigma3 | u0 | max eps1 | max q | p' at end |
            _, _, p0_row1, s3_row1, u0_row1, max_e1, max_q, p_end = expected
            check_rounded(label + " p0'", float(first[6]), p0_row1)
            check_rounded(label + " sigma3", float(first[1]), s3_row1)
            check_rounded(label + " u0", float(first[5]), u0_row1)
            check_rounded(label + " max eps1", max(column(0)), max_e1)
            check_rounded(label + " max q", max(column(7)), max_q)
            check_rounded(label + " p' at end", float(last[6]), p_end)

        check_kfs_identities(label, rows, drained)
        kept, dropped = drop_strain_reversals(rows)
        conversion = [
            "Data rows = lines %d-%d of %s (%d rows); header line(s) before the blank line %d "
            "skipped." % (rows[0][0], rows[-1][0], source_file, len(rows), rows[0][0] - 1),
            KFS_SPIKE_RULE,
        ] + describe_drops(dropped, source_file)
        conversion += ["Stripped the spaces padding the cells of source line %d." % n
                       for n in padded]
        if not dropped:
            conversion[1] = "No axial strain reversal in the source; all rows kept."
        notes = []
        if drained:
            header = ["axial_strain_pct", "deviator_kPa", "volumetric_strain_pct",
                      "mean_effective_kPa", "void_ratio"]
            columns = {
                "axial_strain_pct": "eps1 [%], unchanged",
                "deviator_kPa": "q [kPa] = sigma1' - sigma3', unchanged",
                "volumetric_strain_pct": "epsv [%], unchanged (source already compression "
                                         "positive)",
                "mean_effective_kPa": "p [kPa] = (sigma1' + 2 sigma3')/3, unchanged",
                "void_ratio": "Void ratio, unchanged (dimensionless although the header says "
                              "[%])",
            }
            out_rows = [[c[0], c[5], c[1], c[6], c[4]] for _, c in kept]
            # Effective radial stress at the start of shearing: p' - q/3, to 0.01 kPa.
            confining = (Decimal(first[6]) - Decimal(first[5]) / 3).quantize(Decimal("0.01"))
            check_close(label + " sigma_r0' vs Wang", float(confining), sr0_wang,
                        KFS_WANG_STRESS_TOLERANCE_KPA)
            conversion += [
                "Checked in every row: epsv = eps1 + 2 eps3, epsq = 2/3 (eps1 - eps3) (to 1e-6 "
                "%) and e = e0 - epsv/100 (1 + e0) (to 1e-6).",
                "Kept eps1, q, epsv, p, void ratio (columns 1, 6, 2, 7, 5) verbatim as text; "
                "dropped eps3, epsq and eta (derivable: eps3 = (epsv - eps1)/2, "
                "epsq = 2/3 (eps1 - eps3), eta = q/p).",
                "confining_kPa = p - q/3 of the first data row, rounded to 0.01 kPa.",
            ]
            notes += [
                "Isotropically consolidated drained triaxial compression (CID), air-pluviated "
                "specimen, lubricated end plates, d = h = about 100 mm, 0.1 mm/min (Wang 2026 "
                "compilation notes).",
                "Wang (2026) test programme: sigma_r0' = %s kPa, sigma_v0' = %s kPa, e0 = %s, "
                "Dr0 = %s %%. confining_kPa here is the file's effective radial stress at the "
                "start of shearing (p' - q/3 of row 1)." % (sr0_wang, sv0_wang, e0_wang,
                                                             dr0_wang),
                "The first row has q = %s kPa, not 0: the deviator at the start of shearing as "
                "recorded (seating load)." % first[5],
            ]
            if kind == "TMD" and rows[0][0] == 3:
                notes.append("TMD10.dat has a one-line German header ('Porenzahl' = void ratio, "
                             "no units line), so its data start on line 3, not line 4.")
            meta = metadata_skeleton(test_id, "kfs", "drained", columns)
            meta.update({
                "void_ratio_initial": float(first[4]),
                "relative_density_pct": float(dr0_wang),
                "density_note": "void_ratio_initial from the first data row (agrees with Wang "
                                "2026 to 1e-4); relative_density_pct = Dr0 from Wang (2026); dry "
                                "density not given (Gs rho_w / (1 + e0) if needed).",
                "specimen_preparation": "air pluviation",
                "licence": KFS_TMD_LICENCE,
                "attribution": KFS_ATTRIBUTION + " Metadata: Wang, H. (2026) Sand Triaxial "
                               "Test Database, NGI, 4TU.ResearchData, CC-BY-4.0.",
            })
        else:
            header = ["axial_strain_pct", "deviator_kPa", "excess_pore_pressure_kPa",
                      "mean_effective_kPa"]
            columns = {
                "axial_strain_pct": "eps1 [%], unchanged",
                "deviator_kPa": "q [kPa] = sigma1 - sigma3, unchanged",
                "excess_pore_pressure_kPa": "u - u(first row) [kPa]: the source's u is the "
                                            "absolute pore pressure including the back pressure",
                "mean_effective_kPa": "p [kPa] = (sigma1' + 2 sigma3')/3, unchanged",
            }
            u0 = Decimal(first[5])
            out_rows = [[c[0], c[7], str(Decimal(c[5]) - u0), c[6]] for _, c in kept]
            preparation = {"MT": "moist tamping", "AP": "air pluviation"}[test_id[4:6]]
            conversion += [
                "excess_pore_pressure_kPa = u - %s (u of the first data row, the back pressure "
                "at the start of shearing), exact decimal subtraction." % first[5],
                "Kept eps1, q, p (columns 1, 8, 7) verbatim as text; dropped sigma3, sigma3', "
                "sigma1, sigma1' (derivable: sigma3' = p - q/3, sigma1' = sigma3' + q; the cell "
                "pressure sigma3 = sigma3' + u).",
                "confining_kPa = sigma3' of the first data row, verbatim.",
            ]
            notes += [
                "Isotropically consolidated undrained monotonic triaxial compression (CIU) with "
                "pore pressure measurement. Columns in the source: eps1 [%], sigma3, sigma3', "
                "sigma1, sigma1', u, p, q [kPa]; checked: sigma3' = sigma3 - u, sigma1' = "
                "sigma1 - u, p = (sigma1' + 2 sigma3')/3 and q = sigma1 - sigma3 to 0.0015 kPa "
                "in every row (the values are printed to 0.001 kPa). Effective stresses are in the file; excess pore pressure is "
                "derived from the absolute u.",
                "Start of shearing (first row): cell pressure sigma3 = %s kPa, back pressure u "
                "= %s kPa, sigma3' = %s kPa, p' = %s kPa, q = %s kPa."
                % (first[1], first[5], first[2], first[6], first[7]),
                "The cell pressure varies by about 1 kPa during the test (PROVENANCE.md).",
                "Initial density NOT in the file: void_ratio_initial must be taken from the "
                "test tables of Wichtmann & Triantafyllidis (2016), which were not available "
                "here. Open question.",
            ]
            if test_id in ("TMU-MT1", "TMU-MT4", "TMU-MT7"):
                notes.append("Static liquefaction: p' falls to about 0 (p' at end = %s kPa), "
                             "which marks a loose specimen." % last[6])
            meta = metadata_skeleton(test_id, "kfs", "undrained", columns)
            meta.update({
                "density_note": "not in the source file; see Wichtmann & Triantafyllidis "
                                "(2016) test tables (open question).",
                "specimen_preparation": preparation + " (inferred from '%s' in the file name; "
                                        "unverified)" % test_id[4:6],
                "licence": KFS_TMU_LICENCE,
                "attribution": KFS_ATTRIBUTION,
            })
        confining_value = float(confining) if drained else float(first[2])
        meta.update({
            "material": KFS_MATERIAL,
            "confining_kPa": confining_value,
            "mean_effective_initial_kPa": float(first[6]),
            "specific_gravity": 2.65,
            "specific_gravity_note": KFS_GS_NOTE,
            "source": KFS_SOURCE % (source_file.split("/")[0] + "/" + test_id + ".dat"),
            "source_file": KFS_DIR + "/" + source_file,
            "source_sha256": digest,
        })
        meta["notes"] = notes
        meta["conversion"] = conversion
        write_test(out_dir, meta, header, out_rows)
        test_files.append(test_id + ".json")

    oe_files = sorted(f for f in os.listdir(os.path.join(folder, "OE-all")) if f.endswith(".dat"))
    write_json(os.path.join(out_dir, "index.json"), {
        "format": INDEX_FORMAT,
        "data_set": "kfs",
        "description": "Karlsruhe fine sand (Wichtmann & Triantafyllidis 2016): 25 drained (TMD) "
                       "and 12 undrained monotonic (TMU-MT, TMU-AP) isotropically consolidated "
                       "triaxial compression tests, full logger resolution. See README.md.",
        "tests": test_files,
        "notes": [
            "Left out: the %d oedometer tests OE1-OE12 (OE-all/, sigma1 [kPa], eps1 [%%], void "
            "ratio, with unloading-reloading cycles) are not triaxial tests; they stay in the "
            "shared source folder for stiffness and compression calibration." % len(oe_files),
            "Not available here: the undrained cyclic tests TMU1-TMU12 (not copied from the "
            "source repository).",
            "Undrained tests carry no initial void ratio (not in the source files).",
        ],
    })
    return len(test_files)


# ------------------------------------------------------------------------------------------------


def convert_all(source_root, output_root):
    counts = {}
    for name, convert in (("fundao", convert_fundao), ("kfs", convert_kfs)):
        out_dir = os.path.join(output_root, name)
        os.makedirs(out_dir, exist_ok=True)
        for stale in os.listdir(out_dir):  # README.md is hand-written and kept
            if stale.endswith(".csv") or stale.endswith(".json"):
                os.remove(os.path.join(out_dir, stale))
        counts[name] = convert(source_root, out_dir)
    return counts


def compare_trees(expected_root, actual_root):
    """Returns the generated files that differ or are missing/extra in actual_root."""
    problems = []
    for name in ("fundao", "kfs"):
        expected_dir = os.path.join(expected_root, name)
        actual_dir = os.path.join(actual_root, name)
        generated = lambda d: sorted(f for f in os.listdir(d) if f.endswith((".csv", ".json"))) \
            if os.path.isdir(d) else []
        want, have = generated(expected_dir), generated(actual_dir)
        problems += ["%s/%s: missing" % (name, f) for f in want if f not in have]
        problems += ["%s/%s: not produced by the converter" % (name, f)
                     for f in have if f not in want]
        problems += ["%s/%s: differs" % (name, f) for f in want if f in have and not
                     filecmp.cmp(os.path.join(expected_dir, f), os.path.join(actual_dir, f),
                                 shallow=False)]
    return problems


def main(argv):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--source", required=True,
                        help="the raw-data folder: fundao-tailings/ and kfs-karlsruhe-fine-sand/, "
                             "each with its PROVENANCE.md (required; no default location)")
    parser.add_argument("--output", default=os.path.join(REPO_ROOT, "data", "lab"),
                        help="folder that receives fundao/ and kfs/ (default: data/lab)")
    parser.add_argument("--check", action="store_true",
                        help="convert into a temporary folder and compare with --output")
    args = parser.parse_args(argv)
    try:
        if args.check:
            with tempfile.TemporaryDirectory() as scratch:
                convert_all(args.source, scratch)
                problems = compare_trees(scratch, args.output)
            for problem in problems:
                print("convert_lab_data: " + problem, file=sys.stderr)
            if problems:
                return 1
            print("convert_lab_data: %s is up to date" % args.output)
            return 0
        counts = convert_all(args.source, args.output)
    except (InputError, OSError, ValueError) as error:
        print("convert_lab_data: %s" % error, file=sys.stderr)
        return 2
    print("convert_lab_data: wrote %s" % ", ".join(
        "%d %s tests" % (n, name) for name, n in sorted(counts.items())))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
