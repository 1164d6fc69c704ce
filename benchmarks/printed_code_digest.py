"""The printed C of every bundled example, as one SHA-256 digest per example.

Run it before and after a change that must not change the printed code (a refactoring) and
compare the two lists:

    python benchmarks/printed_code_digest.py > before.txt
    ... change ...
    python benchmarks/printed_code_digest.py > after.txt && diff before.txt after.txt

Each example is formed and reduced by ``robosym run`` in a fresh database (``--lang c``);
the digest is of the printed file.
"""

from __future__ import annotations

import hashlib
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = sorted(p for p in (ROOT / "examples").iterdir() if p.suffix in (".yaml", ".urdf"))


def digest(example: Path, work: Path) -> str:
    out = work / f"{example.stem}.c"
    subprocess.run([sys.executable, "-m", "robosym", "run", str(example), "--db",
                    str(work / f"{example.stem}.db"), "--lang", "c", "-o", str(out), "-q"],
                   check=True, cwd=ROOT)
    return hashlib.sha256(out.read_bytes()).hexdigest()


def main() -> None:
    names = set(sys.argv[1:])
    with tempfile.TemporaryDirectory() as tmp:
        for ex in EXAMPLES:
            if not names or ex.stem in names:
                print(f"{ex.name:24s} {digest(ex, Path(tmp))}", flush=True)


if __name__ == "__main__":
    main()
