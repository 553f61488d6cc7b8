"""Judge cargo-mutants' survivors: every missed mutant must be named in the list of equivalent mutants.

    python3 scripts/mutants_check.py MISSED_TXT EQUIVALENT_TXT

A mutant's name is cargo-mutants' (``src/f.rs:LINE:COL: replace ... in fn``) with LINE:COL stripped,
so that edits elsewhere in the file do not invalidate the list; a name appears in the list as many
times as such mutants are equivalent. Lines of the list: ``NAME  # reason``; ``#`` lines are comments.
Exit 1 (and the names) when a survivor is not in the list.
"""

import re
import sys
from collections import Counter
from pathlib import Path

LOC = re.compile(r"^(\S+?\.rs):\d+:\d+: ")


def key(line: str) -> str:
    return LOC.sub(r"\1: ", line.strip())


def main(missed_path: str, equivalent_path: str) -> int:
    missed = Counter(key(s) for s in Path(missed_path).read_text().splitlines() if s.strip())
    known = Counter()
    for s in Path(equivalent_path).read_text().splitlines():
        s = s.split("  #", 1)[0].strip()
        if s and not s.startswith("#"):
            known[key(s)] += 1
    unexplained = missed - known
    for name, k in sorted(unexplained.items()):
        print(f"   MISSED, not an equivalent mutant of {equivalent_path}: {name}" + (f" (x{k})" if k > 1 else ""))
    explained = sum((missed & known).values())
    if explained:
        print(f"   {explained} missed mutant(s) named equivalent in {equivalent_path}")
    return 1 if unexplained else 0


if __name__ == "__main__":
    sys.exit(main(*sys.argv[1:3]))
