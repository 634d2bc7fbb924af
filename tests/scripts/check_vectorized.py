#!/usr/bin/env python3
"""Checks that the compiler vectorized both variants of the contact-force pass.

    /usr/bin/python3 tests/scripts/check_vectorized.py <path to libtriaxcal_kernel.a>

The pass (kernel/contact/undamped_pair_kernel.cpp) is one `#pragma omp simd` loop compiled twice,
with and without contact bonds. Whether GCC vectorizes it depends on details that look harmless
in the source: twice a change left one variant scalar with no warning and every result unchanged,
only 2.5 times slower (a missing -fno-trapping-math; a branchy loop in front of the bonded
variant, which every Table 2 run uses). The numbers cannot tell, so this reads the machine code:
each variant's body must contain packed-double arithmetic (mulpd, vfmadd...pd and the like: SSE2
or AVX, whichever the build targets), as a vectorized loop does and a scalar one does not.
Measured on GCC 12, Zen 3, -march=native: 82 such instructions unbonded, 89 bonded; 0 in the
scalar bonded variant. Needs objdump (binutils, installed with g++).
"""

import re
import subprocess
import sys

# Fewer than this many packed-double arithmetic instructions: the loop stayed scalar.
MIN_PACKED_ARITHMETIC = 40

VARIANTS = {
    "unbonded": "UndampedPairForces<false>",
    "bonded": "UndampedPairForces<true>",
}

SYMBOL = re.compile(r"^[0-9a-f]+ <(.*)>:$")
PACKED_ARITHMETIC = re.compile(r"\tv?(mul|add|sub|div|sqrt|max|min)pd\s|\tvfn?m(add|sub)\d+pd\s")


def packed_counts(library):
    """Packed-double arithmetic instructions per variant, over every function of that variant
    (the OpenMP-outlined loop body included)."""
    listing = subprocess.run(
        ["objdump", "-d", "--no-show-raw-insn", "-C", library],
        check=True, capture_output=True, text=True).stdout
    counts = dict.fromkeys(VARIANTS, 0)
    seen = dict.fromkeys(VARIANTS, False)
    current = None
    for line in listing.splitlines():
        symbol = SYMBOL.match(line)
        if symbol:
            current = next((v for v, name in VARIANTS.items() if name in symbol.group(1)), None)
            if current:
                seen[current] = True
            continue
        if current and PACKED_ARITHMETIC.search(line):
            counts[current] += 1
    return counts, seen


def main(argv):
    if len(argv) != 2:
        print(__doc__.strip().splitlines()[2].strip(), file=sys.stderr)
        return 2
    counts, seen = packed_counts(argv[1])
    failed = False
    for variant, name in VARIANTS.items():
        if not seen[variant]:
            print(f"{name}: not found in {argv[1]}", file=sys.stderr)
            failed = True
        elif counts[variant] < MIN_PACKED_ARITHMETIC:
            print(f"{name} ({variant} contacts): {counts[variant]} packed-double arithmetic "
                  f"instructions, fewer than {MIN_PACKED_ARITHMETIC}: the force loop was not "
                  "vectorized (check with -fopt-info-vec-missed)", file=sys.stderr)
            failed = True
        else:
            print(f"{name} ({variant} contacts): {counts[variant]} packed-double arithmetic "
                  "instructions: vectorized")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
