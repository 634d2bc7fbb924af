#!/usr/bin/env python3
"""Checks that the compiler vectorized every variant of the contact-force pass.

    /usr/bin/python3 tests/scripts/check_vectorized.py <path to libtriaxcal_kernel.a>

The pass (kernel/contact/undamped_pair_kernel.cpp) is three `#pragma omp simd` loops compiled
twelve times: with and without contact bonds, with and without rolling resistance, linear,
Hertz-Mindlin or its power-law form; and each of those three times, for the build's own target (PortablePairForces),
for AVX2 and FMA (AvxPairForces) and for AVX-512 (Avx512PairForces): the paths a CPU with those
instructions takes at run time, in a portable build too. Whether GCC vectorizes them depends on
details that look
harmless in the source: twice a change left one variant scalar with no warning and every result
unchanged, only 2.5 times slower (a missing -fno-trapping-math; a branchy loop in front of the
bonded variant, which every Table 2 run uses). The numbers cannot tell, so this reads the machine
code: each variant's body must contain packed-double arithmetic (mulpd, vfmadd...pd and the like:
SSE2 or AVX, whichever the build targets; in the AVX variants on 256- or 512-bit registers and
in the AVX-512 ones on 512-bit registers, so that a portable build's wide paths do not run
narrower code), as a vectorized loop does and a scalar one does not,
and no scalar square root or division: each of the three loops has one (the normal's length and
its inverse; the spring's rotation; the Coulomb limit), so one loop left scalar shows even when
the other two keep the packed count high. Measured on GCC 12, Zen 3, -march=native, the law as
one loop: 82 packed instructions unbonded, 89 bonded; 0 in the scalar bonded variant. Zen 5, three
loops: 9 packed square roots and 10 packed divisions in each variant, no scalar ones. Needs
objdump (binutils, installed with g++).
"""

import re
import sys

from machine_code import functions

# Fewer than this many packed-double arithmetic instructions: the loop stayed scalar.
MIN_PACKED_ARITHMETIC = 40

# The paths' entry points and the template's arguments: bonds, rolling resistance, and the
# stiffness scale (StiffnessScaleKind: 0 linear, 1 Hertz-Mindlin, 2 its power-law form).
PATHS = {"portable": "PortablePairForces", "avx2-fma": "AvxPairForces",
         "avx512": "Avx512PairForces"}
SCALES = {0: "", 1: " hertz", 2: " power-law"}
VARIANTS = {
    f"{path} {'bonded' if b else 'unbonded'}{' rolling' if r else ''}{SCALES[s]}":
    f"{entry}<{str(b).lower()}, {str(r).lower()}, {s}>"
    for path, entry in PATHS.items()
    for s in SCALES for r in (False, True) for b in (False, True)
}

PACKED_ARITHMETIC = re.compile(r"\tv?(mul|add|sub|div|sqrt|max|min)pd\s|\tvfn?m(add|sub)\d+pd\s")
# The registers each path's packed arithmetic must use (at least MIN_PACKED_ARITHMETIC of it).
WIDE = {"avx2-fma": re.compile(r"%[yz]mm"), "avx512": re.compile(r"%zmm")}
WIDTH_NAME = {"avx2-fma": "256- or 512-bit", "avx512": "512-bit"}
SCALAR_ROOT_OR_DIVISION = re.compile(r"\tv?(div|sqrt)sd\s")


def path_of(variant):
    """The path of a VARIANTS key: its first word."""
    return variant.split()[0]


def instruction_counts(library):
    """Packed-double arithmetic instructions (all, and those on the registers WIDE requires of
    the variant's path) and scalar square-root or division instructions per variant, over every
    function of that variant (the OpenMP-outlined loop body included)."""
    counts = dict.fromkeys(VARIANTS, 0)
    wide = dict.fromkeys(VARIANTS, 0)
    scalar = dict.fromkeys(VARIANTS, 0)
    seen = dict.fromkeys(VARIANTS, False)
    for name, lines in functions(library):
        variant = next((v for v, pattern in VARIANTS.items() if pattern + "(" in name), None)
        if variant:
            seen[variant] = True
            packed = [line for line in lines if PACKED_ARITHMETIC.search(line)]
            counts[variant] += len(packed)
            registers = WIDE.get(path_of(variant))
            wide[variant] += sum(1 for line in packed if registers and registers.search(line))
            scalar[variant] += sum(1 for line in lines if SCALAR_ROOT_OR_DIVISION.search(line))
    return counts, wide, scalar, seen


def main(argv):
    if len(argv) != 2:
        print(__doc__.strip().splitlines()[2].strip(), file=sys.stderr)
        return 2
    counts, wide, scalar, seen = instruction_counts(argv[1])
    failed = False
    for variant, name in VARIANTS.items():
        path = path_of(variant)
        if not seen[variant]:
            print(f"{name}: not found in {argv[1]}", file=sys.stderr)
            failed = True
        elif counts[variant] < MIN_PACKED_ARITHMETIC:
            print(f"{name} ({variant} contacts): {counts[variant]} packed-double arithmetic "
                  f"instructions, fewer than {MIN_PACKED_ARITHMETIC}: the force loop was not "
                  "vectorized (check with -fopt-info-vec-missed)", file=sys.stderr)
            failed = True
        elif path in WIDE and wide[variant] < MIN_PACKED_ARITHMETIC:
            print(f"{name} ({variant} contacts): {wide[variant]} packed-double arithmetic "
                  f"instructions on {WIDTH_NAME[path]} registers, fewer than "
                  f"{MIN_PACKED_ARITHMETIC}: the variant was not compiled for its instruction "
                  "set (TRIAXCAL_AVX_FUNCTION, TRIAXCAL_AVX512_FUNCTION: kernel/core/simd_path.h)",
                  file=sys.stderr)
            failed = True
        elif scalar[variant] > 0:
            print(f"{name} ({variant} contacts): {scalar[variant]} scalar square root or "
                  "division instructions: one of the force loops was not vectorized (check with "
                  "-fopt-info-vec-missed)", file=sys.stderr)
            failed = True
        else:
            wide_text = f" ({wide[variant]} on {WIDTH_NAME[path]} registers)" if path in WIDE else ""
            print(f"{name} ({variant} contacts): {counts[variant]} packed-double arithmetic "
                  f"instructions{wide_text}: vectorized")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
