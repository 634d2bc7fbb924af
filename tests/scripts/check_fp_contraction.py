#!/usr/bin/env python3
"""Checks that the compiler fused multiply-adds only where the source asks for them.

    /usr/bin/python3 tests/scripts/check_fp_contraction.py <library.a> [<library.a> ...]

Results are meant to be the same bits on every x86-64 build of the same source (README, "How
the test is simulated"): a portable build, an AVX2 one and an AVX-512 one. A fused
multiply-add rounds once where a * b + c rounds twice, so the build contracts nothing
(-ffp-contract=off) and fuses only where the source says so: the particle update's FMA
intrinsics and std::fma calls (kernel/state/leapfrog_update.cpp), which a portable build
computes the same way through the library's fma(). GCC 12 broke that promise once with no
warning: its basic-block vectorizer turned lane pairs a*b - c*d, a*b + c*d in Eigen's
tridiagonal eigensolver into vfmaddsub despite -ffp-contract=off, and the network stability
limit of a native build differed from a portable one's in the last bit (hence
-fno-tree-slp-vectorize in CMakeLists.txt). The numbers alone rarely show it, so this reads the
machine code: outside the functions allowed below, no fused multiply-add instruction of any
kind may appear. Needs objdump (binutils, installed with g++).
"""

import re
import sys

from machine_code import functions

# Functions whose source asks for fused multiply-adds (FMA intrinsics, std::fma).
ALLOWED = ("MoveFour", "MoveScalar", "MoveParticleBlock", "LargestSquare")

FUSED = re.compile(r"\tvfn?m(add|sub)(sub|add)?\d+[sp][sd]\s")


def fused_outside_allowed(library):
    """{function: count} of fused multiply-add instructions in functions not in ALLOWED."""
    found = {}
    for name, lines in functions(library):
        if any(allowed in name for allowed in ALLOWED):
            continue
        count = sum(1 for line in lines if FUSED.search(line))
        if count:
            found[name] = count
    return found


def main(argv):
    if len(argv) < 2:
        print(__doc__.strip().splitlines()[2].strip(), file=sys.stderr)
        return 2
    failed = False
    for library in argv[1:]:
        found = fused_outside_allowed(library)
        for function, count in sorted(found.items()):
            print(f"{library}: {count} fused multiply-add instruction(s) the source does not ask "
                  f"for in {function[:200]}", file=sys.stderr)
            failed = True
        if not found:
            print(f"{library}: fused multiply-adds only in {', '.join(ALLOWED)}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
