"""Every result the paper states, set against the same quantity from a reproduction batch.

Each check returns one Row: the paper's statement (or number), ours, a verdict and the rule that
gave it, the evidence (files of the batch, figures) and, where the two disagree or a statement
cannot be tested, why. The rules are written out in RULES below and in the report, so a reader
can disagree with a rule without having to trust a verdict.

Verdicts: "agree", "disagree", "partly" (the rule holds in some of the cases it covers and the
row says which), "not testable" (the paper gives nothing to compare with), "not in this batch"
(the batch lacks the runs the rule needs).

Conventions of the curves (curve.csv): axial strain from the start of shearing; volumetric
strain compression positive, so contraction is positive and dilation negative; "dilation after
the maximum contraction" = max_contraction_pct - final_volumetric_strain_pct.
"""

import math

import numpy as np

import common

AGREE, DISAGREE, PARTLY = "agree", "disagree", "partly"
UNTESTABLE, MISSING = "not testable", "not in this batch"

# The two dry densities the paper names, read as the matrix porosities nearest to their values
# for a specific gravity of 2.70 (docs/paper_facts.md: 1.66 g/cm3 -> 0.385, 1.61 g/cm3 -> 0.404).
DENSE_POROSITY, LOOSE_POROSITY = 0.38, 0.40
DENSITY_NAMES = {DENSE_POROSITY: "1.66 g/cm3", LOOSE_POROSITY: "1.61 g/cm3"}

# The paper's peak-strength drops from porosity 0.32 to 0.45 (kPa, by confining pressure, kPa).
PAPER_PEAK_DROP_KPA = {100.0: 46.7, 200.0: 213.3, 300.0: 317.7}
PEAK_DROP_TOLERANCE = 0.25  # |ours - paper| <= 25 % of the paper's drop
LINEAR_R2 = 0.99            # "nearly linearly": R^2 of peak against confining pressure
NO_DILATANCY_PCT = 0.3      # "no clear dilatancy": dilation after max contraction <= 0.3 %
DILATES_PCT = 0.3           # "a dilatancy tendency": at least 0.3 % of dilation
MAJORITY = 0.5              # "partly": the rule holds in at least half of its cases
ORDERED_R2 = 0.5            # an "ordered" velocity field: R^2 of vz against z >= 0.5
HOMOGENEOUS_CORE = 0.1      # "homogeneous": core force ratio within 10 % of 1
CORE_COLUMN = 1.2           # "a strong core column": core force ratio >= 1.2
LATE_DROP_FACTOR = 1.5      # "drops sharply late": the 10-15 % fall >= 1.5 x the 5-10 % fall


class Row:
    def __init__(self, topic, paper, ours, verdict, rule, evidence, why=""):
        self.topic, self.paper, self.ours = topic, paper, ours
        self.verdict, self.rule, self.evidence, self.why = verdict, rule, evidence, why


def _n(value, digits=4):
    return common.fmt_num(float(value), digits) if value is not None else "n/a"


def _pct(a, b):
    return 100.0 * (a - b) / b if b else math.nan


def _share_verdict(ok, total):
    if total == 0:
        return MISSING
    if ok == total:
        return AGREE
    return PARTLY if ok >= MAJORITY * total else DISAGREE


def _value_at(strain, values, e):
    return float(np.interp(e, strain, values))


# ----------------------------------------------------------------------------------------------
# Per-run shape of the curves


class Shape:
    """What the rules read from one run's curve and summary."""

    def __init__(self, run):
        self.run = run
        e = run.column("axial_strain_pct")
        q = run.column("deviator_kPa")
        self.strain = e
        self.peak = run.metric("peak_deviator_kPa")
        self.peak_strain = run.metric("axial_strain_at_peak_pct")
        self.final_deviator = float(q[-1])
        self.softening = (self.peak - self.final_deviator) / self.peak if self.peak else math.nan
        ev = run.column("volumetric_strain_pct")
        self.max_contraction = float(np.max(ev))
        self.max_contraction_strain = float(e[int(np.argmax(ev))])
        self.final_volumetric = float(ev[-1])
        self.dilation = self.max_contraction - self.final_volumetric
        cn = run.column("coordination_number")
        self.cn = cn
        self.cn_start, self.cn_max, self.cn_final = float(cn[0]), float(np.max(cn)), float(cn[-1])
        self.cn_max_strain = float(e[int(np.argmax(cn))])
        u = run.column("excess_pore_pressure_kPa")
        self.u = u
        self.u_max = float(np.max(u))
        self.u_max_strain = float(e[int(np.argmax(u))])
        self.u_final = float(u[-1])
        negative = np.nonzero((u < 0) & (e > self.u_max_strain))[0]
        self.u_negative_strain = float(e[negative[0]]) if len(negative) else None


def shapes(batch, drainage, bonded=False):
    """{(porosity, confining): Shape} of one drainage."""
    return {(r.porosity, r.confining_kPa): Shape(r) for r in batch.select(drainage, bonded)}


def _grid(s):
    porosities = sorted({k[0] for k in s})
    pressures = sorted({k[1] for k in s})
    return porosities, pressures


def _consolidated(shape):
    return shape.run.metric("porosity_consolidated")


def _evidence_runs(drainage, figure):
    return "%s_n<NN>/confining_<P>kPa/{summary.json, curve.csv}; %s" % (drainage, figure)


# ----------------------------------------------------------------------------------------------
# Peak strength (Fig. 7)


def check_peak_with_density(s):
    porosities, pressures = _grid(s)
    ok = total = 0
    parts, exceptions = [], []
    for p in pressures:
        runs = [(n, s[(n, p)]) for n in porosities if (n, p) in s]
        for (na, a), (nb, b) in zip(runs, runs[1:]):
            total += 1
            ok += b.peak <= a.peak * 1.01
            if b.peak > a.peak * 1.01:
                exceptions.append("n %s -> %s at %s kPa (consolidated %s -> %s)" % (
                    _n(na), _n(nb), _n(p), _n(_consolidated(a), 3), _n(_consolidated(b), 3)))
        parts.append("%s kPa: %s" % (_n(p), " > ".join(_n(x.peak, 4) for _, x in runs)))
    return Row("peak strength vs density",
               "Peak strength rises with dry density (Fig. 7).",
               "Peak deviator (kPa) from porosity %s to %s: %s. %d of %d steps to a looser "
               "porosity lower the peak (ties within 1 %% count)." % (
                   _n(porosities[0]), _n(porosities[-1]), "; ".join(parts), ok, total)
               if porosities else "no drained runs",
               _share_verdict(ok, total),
               "each step to the next looser porosity, at each pressure, gives a peak at most 1 % "
               "above the denser one's",
               _evidence_runs("drained", "fig07_peak_strength.png"),
               "" if ok == total else
               "%s: below nominal ~0.36 distribute's overlapping spheres push apart to nearly the "
               "same packing near random close packing, so the nominal porosity no longer orders "
               "the samples' density and their peaks tie" % _exceptions(exceptions))


def check_peak_linear_in_pressure(s):
    porosities, pressures = _grid(s)
    r2s = []
    for n in porosities:
        pts = [(p, s[(n, p)].peak) for p in pressures if (n, p) in s]
        if len(pts) < 3:
            continue
        x, y = np.array(pts).T
        r2s.append((n, common.line_r2(x, y, if_constant=1.0)))
    ok = sum(r2 >= LINEAR_R2 for _, r2 in r2s)
    return Row("peak strength vs pressure",
               "Peak strength rises nearly linearly with confining pressure (Fig. 7).",
               "R^2 of a straight line through the three peaks: %s." % ", ".join(
                   "%s at n %s" % (_n(r2, 4), _n(n)) for n, r2 in r2s) if r2s else "fewer than "
               "three pressures",
               _share_verdict(ok, len(r2s)),
               "R^2 >= %s of peak against confining pressure at every porosity" % LINEAR_R2,
               _evidence_runs("drained", "fig07_peak_strength.png"))


def check_peak_drops(s):
    porosities, pressures = _grid(s)
    rows = []
    for p, paper in sorted(PAPER_PEAK_DROP_KPA.items()):
        topic = "peak drop 0.32 -> 0.45 at %s kPa" % _n(p)
        statement = ("From porosity 0.32 to 0.45 the peak strength falls by %s kPa at %s kPa."
                     % (_n(paper), _n(p)))
        dense, loose = (0.32, p), (0.45, p)
        if dense not in s or loose not in s:
            rows.append(Row(topic, statement, "the batch lacks porosity 0.32 or 0.45 here",
                            MISSING, "", ""))
            continue
        ours = s[dense].peak - s[loose].peak
        off = _pct(ours, paper)
        rows.append(Row(
            topic, statement,
            "%s kPa (%s -> %s kPa), %+.0f %% of the paper's" % (
                _n(ours), _n(s[dense].peak), _n(s[loose].peak), off),
            AGREE if abs(off) <= 100 * PEAK_DROP_TOLERANCE else DISAGREE,
            "within %d %% of the paper's drop" % (100 * PEAK_DROP_TOLERANCE),
            "drained_n32, drained_n45 summary.json; fig07_peak_strength.png",
            "" if abs(off) <= 100 * PEAK_DROP_TOLERANCE else
            "the nominal porosity is not the sample's: at %s kPa nominal 0.32 consolidates at %s "
            "and nominal 0.45 at %s, so the samples span %s in porosity, not 0.13 (below random "
            "close packing distribute's overlapping spheres push apart, above it the cloud is "
            "compacted); the paper does not say what porosities its own samples reached" % (
                _n(p), _n(_consolidated(s[dense]), 3), _n(_consolidated(s[loose]), 3),
                _n(_consolidated(s[loose]) - _consolidated(s[dense]), 2))))
    return rows


def _stress_ratio_text(s, porosity, pressures):
    """'1.44 / 1.55 / 1.59 at 100 / 200 / 300 kPa': the peak q / sigma_3 of one porosity."""
    pts = [(p, s[(porosity, p)].peak / p) for p in pressures if (porosity, p) in s]
    return "%s at %s kPa" % (" / ".join(_n(r, 3) for _, r in pts),
                             " / ".join(_n(p) for p, _ in pts)) if pts else "n/a"


def _exceptions(names):
    return "exceptions: %s" % "; ".join(names) if names else ""


def check_softening_and_peak_strain(s):
    porosities, pressures = _grid(s)
    lo, hi = (pressures[0], pressures[-1]) if pressures else (None, None)
    soft_ok = strain_ok = total = 0
    soft, strains, strain_exceptions = [], [], []
    for n in porosities:
        if (n, lo) not in s or (n, hi) not in s or lo == hi:
            continue
        a, b = s[(n, lo)], s[(n, hi)]
        total += 1
        soft_ok += b.softening < a.softening
        strain_ok += b.peak_strain > a.peak_strain
        soft.append("n %s: %s -> %s" % (_n(n), _n(100 * a.softening, 3), _n(100 * b.softening, 3)))
        strains.append("n %s: %s -> %s" % (_n(n), _n(a.peak_strain, 3), _n(b.peak_strain, 3)))
        if b.peak_strain <= a.peak_strain:
            strain_exceptions.append(
                "n %s (%s -> %s %%; its curves end within %s and %s %% of their peaks, a plateau "
                "on which the maximum's strain is set by fluctuations)" % (
                    _n(n), _n(a.peak_strain, 3), _n(b.peak_strain, 3),
                    _n(100 * a.softening, 2), _n(100 * b.softening, 2)))
    hardening = [n for n in porosities if (n, hi) in s and s[(n, hi)].softening < 0.05]
    ratio_porosity = LOOSE_POROSITY if any(k[0] == LOOSE_POROSITY for k in s) else \
        (porosities[0] if porosities else None)
    where = "%s to %s kPa" % (_n(lo), _n(hi)) if lo is not None else ""
    return [
        Row("softening vs pressure",
            "Higher confining pressure suppresses strain softening (ending in strain hardening).",
            "Softening (peak - final) / peak, %% from %s: %s. At %s kPa the curve ends within "
            "5 %% of its peak (no softening to speak of) at porosity %s." % (
                where, "; ".join(soft), _n(hi), ", ".join(_n(n) for n in hardening) or "none"),
            _share_verdict(soft_ok, total),
            "the softening falls from the lowest to the highest pressure at every porosity",
            _evidence_runs("drained", "fig06_stress_strain.png"),
            "" if soft_ok == total else
            "the model's curves hardly change shape with pressure: rigid linear contacts overlap "
            "by well under 1 %% of a diameter at these stresses, so the response nearly scales with "
            "the confining pressure (peak stress ratio q / sigma_3 at n %s: %s); the paper's "
            "tailings soften less at 300 kPa because their grains crush and the sample compresses, "
            "which unbreakable spheres cannot" % (_n(ratio_porosity) if ratio_porosity else "n/a",
                                                 _stress_ratio_text(s, ratio_porosity, pressures))),
        Row("peak strain vs pressure",
            "Higher confining pressure moves the peak to larger strain.",
            "Axial strain at the peak, %% from %s: %s." % (where, "; ".join(strains)),
            _share_verdict(strain_ok, total),
            "the strain at the peak is larger at the highest than at the lowest pressure, at every "
            "porosity",
            _evidence_runs("drained", "fig06_stress_strain.png"),
            _exceptions(strain_exceptions)),
    ]


# ----------------------------------------------------------------------------------------------
# Volumetric strain (Fig. 8)


def check_dilatancy(s):
    porosities, pressures = _grid(s)
    rows = []
    # Contraction first, then dilation.
    dilating = [k for k in s if s[k].dilation >= DILATES_PCT]
    order_ok = sum(s[k].max_contraction > 0 and s[k].max_contraction_strain <= s[k].peak_strain
                   + 0.5 for k in dilating)
    rows.append(Row(
        "contraction then dilatancy",
        "Contraction before the peak, a dilatancy tendency after it (Fig. 8).",
        "%d of %d runs dilate by >= %s %% after their maximum contraction; in %d of them the "
        "maximum contraction comes before the peak (within 0.5 %% strain). Maximum contraction "
        "%s-%s %%." % (len(dilating), len(s), _n(DILATES_PCT), order_ok,
                       _n(min(x.max_contraction for x in s.values()), 3),
                       _n(max(x.max_contraction for x in s.values()), 3)) if s else "no runs",
        _share_verdict(order_ok, len(dilating)) if dilating else DISAGREE,
        "every run that dilates contracts first, its maximum contraction at or before the peak",
        _evidence_runs("drained", "fig08_volumetric.png")))
    # Suppressed by pressure.
    lo, hi = (pressures[0], pressures[-1]) if pressures else (None, None)
    ok = total = 0
    parts, exceptions, changes = [], [], []
    for n in porosities:
        if (n, lo) in s and (n, hi) in s and lo != hi:
            a, b = s[(n, lo)].dilation, s[(n, hi)].dilation
            total += 1
            ok += b < a
            parts.append("n %s: %s -> %s" % (_n(n), _n(a, 3), _n(b, 3)))
            if a > 0:
                changes.append(_pct(b, a))
            if b >= a:
                exceptions.append("n %s" % _n(n))
    rows.append(Row(
        "dilatancy vs pressure",
        "Dilatancy is suppressed by high confining pressure.",
        "Dilation after the maximum contraction, %% (%s to %s kPa): %s." % (
            _n(lo), _n(hi), "; ".join(parts)),
        _share_verdict(ok, total),
        "less dilation at the highest than at the lowest pressure, at every porosity",
        _evidence_runs("drained", "fig08_volumetric.png"),
        "" if ok == total else
        "%s. The suppression is weak throughout (the dilation changes by %s to %s %% from %s to "
        "%s kPa): rigid spheres neither crush nor indent, so a higher pressure barely changes "
        "how they ride over each other" % (
            _exceptions(exceptions), _n(min(changes), 2), _n(max(changes), 2), _n(lo), _n(hi))
        if changes else ""))
    # Suppressed by low density.
    ok = total = 0
    parts = []
    for p in pressures:
        d = [s[(n, p)].dilation for n in porosities if (n, p) in s]
        for a, b in zip(d, d[1:]):
            total += 1
            ok += b <= a + 0.05
        parts.append("%s kPa: %s" % (_n(p), " > ".join(_n(x, 3) for x in d)))
    rows.append(Row(
        "dilatancy vs density",
        "Dilatancy is suppressed by low density.",
        "Dilation after the maximum contraction, %% from the densest to the loosest: %s." %
        "; ".join(parts),
        _share_verdict(ok, total),
        "each step to a looser porosity gives no more dilation (0.05 % slack), at each pressure",
        _evidence_runs("drained", "fig08_volumetric.png")))
    # None at 300 kPa.
    hi_runs = [(n, s[(n, hi)]) for n in porosities if (n, hi) in s]
    named = [(n, x) for n, x in hi_runs if n in DENSITY_NAMES]
    named_ok = sum(x.dilation <= NO_DILATANCY_PCT for _, x in named)
    rows.append(Row(
        "no dilatancy at 300 kPa",
        "At 300 kPa there is no clear dilatancy tendency up to 15 % axial strain.",
        "Dilation after the maximum contraction at %s kPa, %%: %s (the paper's two densities: "
        "%s)." % (_n(hi), ", ".join("n %s: %s" % (_n(n), _n(x.dilation, 3)) for n, x in hi_runs),
                  ", ".join("%s %s" % (DENSITY_NAMES[n], _n(x.dilation, 3)) for n, x in named)),
        _share_verdict(named_ok, len(named)),
        "at the paper's two densities (n %s and %s) the final volumetric strain lies within %s %% "
        "of the maximum contraction" % (_n(DENSE_POROSITY), _n(LOOSE_POROSITY),
                                         _n(NO_DILATANCY_PCT)),
        "drained_n38, drained_n40 confining_300kPa/curve.csv; fig08_volumetric.png",
        "" if named_ok == len(named) else
        "rigid spheres do not crush: at 300 kPa the paper's tailings grains break and contract, "
        "the model's keep dilating; and at %s kPa distribute's packings consolidate denser than "
        "their nominal porosity (%s), which adds dilatancy" % (_n(hi), ", ".join(
            "nominal %s -> %s" % (_n(n), _n(_consolidated(x), 3)) for n, x in named))))
    return rows


# ----------------------------------------------------------------------------------------------
# Coordination number (Fig. 10)


def check_coordination(s):
    porosities, pressures = _grid(s)
    rows = []
    p100 = pressures[0] if pressures else None
    at100 = [(n, s[(n, p100)]) for n in porosities if (n, p100) in s]
    ok = sum(x.cn_start >= 4.0 and x.cn_max > x.cn_start * 1.005 and x.cn_max_strain > 0
             and x.cn_final < x.cn_max for _, x in at100)
    rows.append(Row(
        "coordination rises then falls",
        "The coordination number is large at the start, first rises then falls during loading "
        "(Fig. 10).",
        "At %s kPa, start / maximum (its strain, %%) / end: %s." % (_n(p100), "; ".join(
            "n %s: %s / %s (%s) / %s" % (_n(n), _n(x.cn_start, 3), _n(x.cn_max, 3),
                                        _n(x.cn_max_strain, 2), _n(x.cn_final, 3))
            for n, x in at100)),
        _share_verdict(ok, len(at100)),
        "start >= 4 (a jammed packing), a maximum at least 0.5 % above the start after it, and "
        "an end below that maximum, at every porosity",
        _evidence_runs("drained", "fig10_coordination.png"),
        "" if ok == len(at100) else
        "%s; these numbers never rise 0.5 %% above their start: they hold, then fall" %
        _exceptions(["n %s (start %s, maximum %s)" % (_n(n), _n(x.cn_start, 3), _n(x.cn_max, 3))
                     for n, x in at100 if not (x.cn_max > x.cn_start * 1.005)])))
    # Denser -> higher throughout, at the two named densities and across the matrix.
    pairs_ok = pairs = 0
    named_text = "n/a"
    for p in pressures:
        for a, b in zip(porosities, porosities[1:]):
            if (a, p) not in s or (b, p) not in s:
                continue
            xa, xb = s[(a, p)], s[(b, p)]
            e = np.linspace(0, min(xa.strain[-1], xb.strain[-1]), 61)
            higher = np.interp(e, xa.strain, xa.cn) > np.interp(e, xb.strain, xb.cn)
            pairs += 1
            pairs_ok += float(np.mean(higher)) >= 0.9
            if p == p100 and a == DENSE_POROSITY and b == LOOSE_POROSITY:
                named_text = "%s of the strains" % ("%.0f %%" % (100 * float(np.mean(higher))))
    rows.append(Row(
        "coordination vs density",
        "Higher density gives a higher coordination number throughout loading.",
        "The denser of two neighbouring porosities has the higher coordination number over "
        ">= 90 %% of the strains in %d of %d pairs (all pressures); 1.66 over 1.61 g/cm3 at %s "
        "kPa: higher at %s." % (pairs_ok, pairs, _n(p100), named_text),
        _share_verdict(pairs_ok, pairs),
        "for each pair of neighbouring porosities at each pressure, the denser one's number is "
        "higher at >= 90 % of 61 strains from 0 to the end",
        _evidence_runs("drained", "fig10_coordination.png"),
        "" if pairs_ok == pairs else
        "in the model the denser samples start with fewer contacts (start at %s kPa: %s): below "
        "random close packing the distribute method relaxes overlapping spheres without friction "
        "into a prestressed packing, which loses contacts as it unloads to the confining "
        "pressure; the paper does not say how its PFC samples reached porosity 0.32, so its "
        "denser samples were made differently" % (_n(p100), ", ".join(
            "n %s %s" % (_n(n), _n(x.cn_start, 3)) for n, x in at100))))
    # Sharp late drop at 1.66 g/cm3, 100 kPa.
    x = s.get((DENSE_POROSITY, p100))
    if x is None or x.strain[-1] < 15 - 1e-6:
        rows.append(Row("late coordination drop", "At 1.66 g/cm3 and 100 kPa the coordination "
                        "number drops sharply late in loading.", "", MISSING, "", ""))
    else:
        c5, c10, c15 = (_value_at(x.strain, x.cn, e) for e in (5, 10, 15))
        late, mid = c10 - c15, c5 - c10
        rows.append(Row(
            "late coordination drop",
            "At 1.66 g/cm3 and 100 kPa the coordination number drops sharply late in loading.",
            "n %s, %s kPa: Cn %s / %s / %s at 5 / 10 / 15 %%: falls %s from 5 to 10 %% and %s "
            "from 10 to 15 %%; the steepest fall is %s-%s %%." % (
                _n(DENSE_POROSITY), _n(p100), _n(c5, 3), _n(c10, 3), _n(c15, 3), _n(mid, 3),
                _n(late, 3), *_steepest_fall(x)),
            AGREE if late >= LATE_DROP_FACTOR * max(mid, 1e-9) else DISAGREE,
            "the fall from 10 to 15 %% is at least %s times the fall from 5 to 10 %%"
            % _n(LATE_DROP_FACTOR),
            "drained_n38/confining_100kPa/curve.csv; fig10_coordination.png",
            "" if late >= LATE_DROP_FACTOR * max(mid, 1e-9) else
            "the model's number falls fastest early, at %s-%s %% strain (maximum contraction at "
            "%s %%, peak at %s %%), where the sample turns from contraction to dilation, and "
            "hardly changes after 10 %% (a critical state); a late collapse would need a late "
            "event, such as grain crushing or a shear band reaching the measurement sphere, that "
            "this run does not show" % (*_steepest_fall(x), _n(x.max_contraction_strain, 3),
                                        _n(x.peak_strain, 3))))
    return rows


def _steepest_fall(x):
    """(from, to) strain (%) of the 1 %-wide window where the coordination number falls most."""
    grid = np.arange(0.0, x.strain[-1] - 1.0 + 1e-9, 0.25)
    if len(grid) == 0:
        return ("n/a", "n/a")
    falls = [np.interp(e, x.strain, x.cn) - np.interp(e + 1.0, x.strain, x.cn) for e in grid]
    k = int(np.argmax(falls))
    return (_n(grid[k], 3), _n(grid[k] + 1.0, 3))


# ----------------------------------------------------------------------------------------------
# Velocity fields and force chains (Figs. 11 and 12), from paper_fields measures


def _by_snapshot(field_rows, porosity):
    return {r["snapshot_pct"]: r for r in field_rows
            if abs(r["porosity"] - porosity) < 1e-9 and abs(r["confining_kPa"] - 100.0) < 1e-6}


def check_fields(field_rows):
    rows = []
    named = [(n, _by_snapshot(field_rows, n)) for n in sorted(DENSITY_NAMES)]
    named = [(n, snaps) for n, snaps in named if all(k in snaps for k in (0, 5, 10, 15))]
    evidence = "field_measures.csv; fig11_velocity_n38.png, fig11_velocity_n40.png"
    statement_v = ("The velocity field is ordered at 5 % strain (the top moves down, the bottom "
                   "up) and disordered later (Fig. 11).")
    statement_r = "Particles near the side wall move radially outward at 10-15 % (Fig. 11)."
    statement_f0 = "Contact forces are homogeneous at 0 % strain (Fig. 12)."
    statement_fc = "At 10-15 % a strong core column between the platens carries most of the " \
                   "load (Fig. 12)."
    if not named:
        for topic, st in (("velocity field order", statement_v), ("radial outflow", statement_r),
                          ("homogeneous forces at 0 %", statement_f0),
                          ("core force column", statement_fc)):
            rows.append(Row(topic, st, "no field snapshots at 0/5/10/15 % at 100 kPa for n "
                            "0.38 or 0.40", MISSING, "", ""))
        return rows
    ordered = sum(s[5]["velocity_order_r2"] >= ORDERED_R2 and s[5]["top_down_fraction"] > 0.5
                  and s[5]["bottom_up_fraction"] > 0.5
                  and s[10]["velocity_order_r2"] < s[5]["velocity_order_r2"]
                  and s[15]["velocity_order_r2"] < s[5]["velocity_order_r2"] for _, s in named)
    rows.append(Row(
        "velocity field order", statement_v,
        "; ".join("%s (n %s): R^2 of vz against z %s / %s / %s at 5 / 10 / 15 %%, top fifth "
                  "moving down %s %%, bottom fifth up %s %% at 5 %%" % (
                      DENSITY_NAMES[n], _n(n), _n(s[5]["velocity_order_r2"], 3),
                      _n(s[10]["velocity_order_r2"], 3), _n(s[15]["velocity_order_r2"], 3),
                      _n(100 * s[5]["top_down_fraction"], 3),
                      _n(100 * s[5]["bottom_up_fraction"], 3)) for n, s in named),
        _share_verdict(ordered, len(named)),
        "at 5 %%: R^2 >= %s, most of the top fifth moving down and of the bottom fifth up; at 10 "
        "and 15 %%: R^2 below its 5 %% value" % _n(ORDERED_R2), evidence))
    outflow = sum(all(s[e]["wall_outflow_fraction"] > 0.5 and s[e]["wall_outflow_speed"] > 0
                      for e in (10, 15)) for _, s in named)
    rows.append(Row(
        "radial outflow", statement_r,
        "; ".join("%s: near the wall %s / %s / %s %% move outward at 5 / 10 / 15 %%, mean radial "
                  "speed %s / %s / %s of the platen speed" % (
                      DENSITY_NAMES[n], *(_n(100 * s[e]["wall_outflow_fraction"], 3)
                                          for e in (5, 10, 15)),
                      *(_n(s[e]["wall_outflow_speed"], 3) for e in (5, 10, 15)))
                  for n, s in named),
        _share_verdict(outflow, len(named)),
        "at 10 and 15 %: more than half of the particles within one mean diameter of the "
        "lateral wall move outward, their mean radial velocity positive", evidence))
    homogeneous = sum(abs(s[0]["core_force_ratio"] - 1.0) <= HOMOGENEOUS_CORE for _, s in named)
    evidence_f = "field_measures.csv; fig12_force_chains_n38.png, fig12_force_chains_n40.png"
    rows.append(Row(
        "homogeneous forces at 0 %", statement_f0,
        "; ".join("%s: core force ratio %s, coefficient of variation of the normal forces %s at "
                  "0 %%" % (DENSITY_NAMES[n], _n(s[0]["core_force_ratio"], 3),
                            _n(s[0]["force_cov"], 3)) for n, s in named),
        _share_verdict(homogeneous, len(named)),
        "at 0 %%: the mean vertical force of the core contacts (radius < R/2) within %d %% of "
        "the whole sample's" % (100 * HOMOGENEOUS_CORE), evidence_f))
    column = sum(all(s[e]["core_force_ratio"] >= CORE_COLUMN
                     and s[e]["core_force_ratio"] > s[0]["core_force_ratio"] for e in (10, 15))
                 for _, s in named)
    rows.append(Row(
        "core force column", statement_fc,
        "; ".join("%s: core force ratio %s / %s / %s / %s at 0 / 5 / 10 / 15 %%" % (
            DENSITY_NAMES[n], *(_n(s[e]["core_force_ratio"], 3) for e in (0, 5, 10, 15)))
            for n, s in named),
        _share_verdict(column, len(named)),
        "at 10 and 15 %%: the core's contacts carry a mean vertical force >= %s times the "
        "sample's, more than at 0 %%" % _n(CORE_COLUMN), evidence_f,
        "" if column == len(named) else
        "the load stays spread over the section (core force ratio %s-%s at 10-15 %%): the "
        "lateral wall is a rigid cylinder whose radius the servo adjusts (PFC's servo wall, as "
        "the paper's), so the specimen cannot barrel and its edge carries as much as its core; "
        "the paper's column may also be a reading of its figure's thickest chains, which it "
        "does not quantify" % (
            _n(min(s[e]["core_force_ratio"] for _, s in named for e in (10, 15)), 3),
            _n(max(s[e]["core_force_ratio"] for _, s in named for e in (10, 15)), 3))))
    return rows


# ----------------------------------------------------------------------------------------------
# Pore pressure (the paper's Fig. 3: laboratory statements, against the model's undrained runs)


def check_pore_pressure(u):
    porosities, pressures = _grid(u)
    rows = []
    if not u:
        for topic, st in (
                ("pore pressure rises then falls", "Excess pore pressure rises, then falls."),
                ("pore pressure vs density", "Denser: larger peak strength and earlier negative "
                 "pore pressure."),
                ("pore pressure vs pressure", "Higher confining pressure: larger pore pressure.")):
            rows.append(Row(topic, st + " (Fig. 3, laboratory)", "no undrained runs", MISSING,
                            "", ""))
        return rows
    ok = sum(x.u_max > 0 and x.u_max_strain > 0 and x.u_final < x.u_max - 0.1 * abs(x.u_max)
             for x in u.values())
    rows.append(Row(
        "pore pressure rises then falls",
        "Excess pore water pressure rises, then falls (Fig. 3, laboratory).",
        "%d of %d undrained runs: positive maximum after the start, end at least 10 %% below it. "
        "Maximum / end (kPa) at the paper's densities: %s." % (ok, len(u), "; ".join(
            "%s %s kPa: %s / %s" % (DENSITY_NAMES[n], _n(p), _n(u[(n, p)].u_max, 4),
                                    _n(u[(n, p)].u_final, 4))
            for n in sorted(DENSITY_NAMES) for p in pressures if (n, p) in u)),
        _share_verdict(ok, len(u)),
        "maximum > 0 at a strain > 0 and the end at least 10 % of it lower",
        _evidence_runs("undrained", "fig03_pore_pressure.png"),
        "" if ok == len(u) else
        "%s: these tend to contract throughout, so their pore pressure rises and stays within 10 "
        "%% of its maximum to the end (a tendency to static liquefaction that no dilation "
        "follows)" % _exceptions(["n %s %s kPa (maximum %s, end %s kPa)" % (
            _n(k[0]), _n(k[1]), _n(x.u_max, 4), _n(x.u_final, 4)) for k, x in sorted(u.items())
            if not (x.u_max > 0 and x.u_max_strain > 0
                    and x.u_final < x.u_max - 0.1 * abs(x.u_max))])))
    # Denser -> larger peak and earlier negative values.
    peak_ok = peak_total = neg_ok = neg_total = 0
    parts = []
    for p in pressures:
        xs = [(n, u[(n, p)]) for n in porosities if (n, p) in u]
        for (na, a), (nb, b) in zip(xs, xs[1:]):
            peak_total += 1
            peak_ok += b.peak <= a.peak * 1.01
            if a.u_negative_strain is not None or b.u_negative_strain is not None:
                neg_total += 1
                neg_ok += a.u_negative_strain is not None and (
                    b.u_negative_strain is None or a.u_negative_strain <= b.u_negative_strain)
        parts.append("%s kPa: %s" % (_n(p), ", ".join(
            "%s" % (_n(x.u_negative_strain, 3) if x.u_negative_strain is not None else "never")
            for _, x in xs)))
    rows.append(Row(
        "pore pressure vs density",
        "Denser specimens: larger peak and earlier negative pore pressure (Fig. 3, laboratory).",
        "Undrained peak deviator lower at the looser porosity in %d of %d steps; the pore "
        "pressure turns negative earlier at the denser porosity in %d of %d steps. Strain (%%) "
        "where it turns negative, densest to loosest: %s." % (
            peak_ok, peak_total, neg_ok, neg_total, "; ".join(parts)),
        _share_verdict(peak_ok + neg_ok, peak_total + neg_total),
        "each step to a looser porosity: a peak no more than 1 % higher, and a pore pressure that "
        "turns negative later or never",
        _evidence_runs("undrained", "fig03_pore_pressure.png")))
    lo, hi = (pressures[0], pressures[-1])
    ok = total = 0
    for n in porosities:
        if (n, lo) in u and (n, hi) in u and lo != hi:
            total += 1
            ok += u[(n, hi)].u_max > u[(n, lo)].u_max
    rows.append(Row(
        "pore pressure vs pressure",
        "Higher confining pressure gives a larger pore pressure (Fig. 3, laboratory).",
        "The maximum excess pore pressure is larger at %s than at %s kPa at %d of %d porosities "
        "(%s)." % (_n(hi), _n(lo), ok, total, "; ".join(
            "n %s: %s -> %s kPa" % (_n(n), _n(u[(n, lo)].u_max, 4), _n(u[(n, hi)].u_max, 4))
            for n in porosities if (n, lo) in u and (n, hi) in u)),
        _share_verdict(ok, total),
        "maximum excess pore pressure larger at the highest than at the lowest pressure, at "
        "every porosity",
        _evidence_runs("undrained", "fig03_pore_pressure.png")))
    return rows


def check_laboratory_agreement():
    return Row(
        "agreement with the laboratory by pressure",
        "The simulations agree better with the laboratory at 100 and 200 kPa than at 300 kPa "
        "(particle crushing in the laboratory, rigid spheres in the model).",
        "no comparison: the paper's laboratory curves exist only as its Figures 3 and 6, with no "
        "numbers in the text, and no Hengyang tailings test is in data/lab/",
        UNTESTABLE, "", "",
        "the paper's silence: digitising its figures would be the only source, and the model "
        "here is rigid spheres too, so the crushing explanation cannot be tested either")


# ----------------------------------------------------------------------------------------------
# Table 2: the twin recovery and the 5 kN bond


def check_twin(calibration):
    if calibration is None:
        return [Row("Table 2 twin recovery", "Table 2: friction 0.5, kn 60 kN/m, kn/ks 1.33, "
                    "bond 5 kN.", "no calibration in this batch", MISSING, "", "")]
    name, folder = calibration
    result = common.read_json("%s/calibration.json" % folder)
    rows = []
    for key, label in (("friction", "friction"), ("kn_N_per_m", "kn (N/m)"),
                       ("kn_over_ks", "kn/ks"), ("bond_tensile_N", "bond tensile strength (N)")):
        p = result.get("parameters", {}).get(key)
        if not isinstance(p, dict):
            continue
        truth, value = p.get("synthetic_true_value"), p.get("value")
        err = p.get("recovery_error_pct")
        flags = ", ".join(p.get("flags", [])) or "none"
        reasons = "; ".join(r.rstrip(".") for r in p.get("reasons", []))
        if truth is None:
            continue
        within = err is not None and abs(err) <= 5.0
        undetermined = not p.get("identifiable", True)
        rows.append(Row(
            "Table 2 twin: %s" % label,
            "Table 2: %s = %s." % (label, _n(truth)),
            "recovered %s (%+.1f %%), standard error %s, sample-scatter standard error %s; "
            "flags: %s" % (_n(value), err, _n(p.get("standard_error"), 3),
                           _n(p.get("scatter_standard_error"), 3), flags),
            AGREE if within else (PARTLY if undetermined else DISAGREE),
            "recovered within 5 % of the value that made the synthetic curves; a miss that the "
            "calibration itself flags as undetermined is 'partly'",
            "%s/calibration.json, identifiability.json" % name,
            "" if within else reasons))
    return rows


def check_bonds(bonded, unbonded):
    """bonded, unbonded: {(drainage, porosity, confining): Shape}."""
    if not bonded:
        return [Row("the 5 kN bond", "Table 2 prints a tensile strength of 5 kN.",
                    "no bonded runs in this batch", MISSING, "", "")]
    tension = max(float(np.max(x.run.column("bond_max_tension_N"))) for x in bonded.values()
                  if x.run.has_column("bond_max_tension_N"))
    shear = max(float(np.max(x.run.column("bond_max_shear_N"))) for x in bonded.values()
                if x.run.has_column("bond_max_shear_N"))
    broken = sum(int(x.run.column("bonds_broken_tensile")[-1] + x.run.column(
        "bonds_broken_shear")[-1]) for x in bonded.values())
    installed = sum(int(x.run.metric("bonds_installed") or 0) for x in bonded.values())
    strength = max(x.run.bond_N for x in bonded.values())
    rows = [Row(
        "the 5 kN bond never breaks",
        "Table 2 prints a tensile strength of 5 kN (contact forces at 100-300 kPa are of order "
        "0.5-1.5 N: a bond that strong never breaks).",
        "%d bonds installed over %d bonded runs, %d broken; the largest tension on a bond was "
        "%s N and the largest shear force %s N, %s times below the %s N strength" % (
            installed, len(bonded), broken, _n(tension, 3), _n(shear, 3),
            _n(strength / max(tension, shear, 1e-12), 3), _n(strength)),
        AGREE if broken == 0 else DISAGREE,
        "no bond breaks in any bonded run",
        "bond5kN_*/confining_<P>kPa/curve.csv (bond_max_tension_N, bond_max_shear_N); "
        "table2_bond_loads.png")]
    parts = []
    for key, x in sorted(bonded.items()):
        y = unbonded.get(key)
        if y is not None:
            parts.append("%s n %s %s kPa: %s -> %s kPa (%+.0f %%)" % (
                key[0], _n(key[1]), _n(key[2]), _n(y.peak), _n(x.peak), _pct(x.peak, y.peak)))
    rows.append(Row(
        "what the unbreakable bond does",
        "Table 2's bond is part of the calibrated parameter set.",
        "Peak deviator without -> with the 5 kN bond: %s." % "; ".join(parts) if parts else
        "no matching unbonded runs",
        UNTESTABLE if parts else MISSING,
        "", "bond5kN_* and the matching drained_/undrained_ runs",
        "the paper states no curve with and without the bond; a bond that never breaks still "
        "acts: bonded contacts do not slide, so it stiffens and strengthens the sample by the "
        "amounts in this row, and a bond 100 times weaker would do the same (twin rows). Peaks "
        "of several MPa at 100-300 kPa are not those of the paper's simulations, which it "
        "compares with laboratory curves of a few hundred kPa (its Fig. 6): the printed bond "
        "cannot have been active as printed"))
    return rows
