"""Reading a built library's machine code, for the checks that look at what the compiler made
(check_vectorized.py, check_fp_contraction.py). Needs objdump (binutils, installed with g++)."""

import re
import subprocess

SYMBOL = re.compile(r"^[0-9a-f]+ <(.*)>:$")


def functions(library):
    """Yields (demangled function name, its instruction lines) for every function in `library`."""
    listing = subprocess.run(
        ["objdump", "-d", "--no-show-raw-insn", "-C", library],
        check=True, capture_output=True, text=True).stdout
    name, lines = None, []
    for line in listing.splitlines():
        symbol = SYMBOL.match(line)
        if symbol:
            if name is not None:
                yield name, lines
            name, lines = symbol.group(1), []
        elif name is not None:
            lines.append(line)
    if name is not None:
        yield name, lines
