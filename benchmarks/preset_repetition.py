"""How much of conf/experiment/ repeats itself (#39): the share of preset lines (``key: value``
settings and defaults entries; comments, bare section headers, ``_self_``, each preset's own
name and the entries that name its parent preset excluded) that appear in another preset too.

    python benchmarks/preset_repetition.py            # this tree
    python benchmarks/preset_repetition.py --rev REV  # the presets at a git revision
"""

from __future__ import annotations

import argparse
import re
import subprocess
from collections import Counter
from pathlib import Path

GROUP = "conf/experiment"


def setting_lines(text: str, presets: set[str]) -> list[str]:
    out = []
    for raw in text.splitlines():
        line = raw.split("#", 1)[0].strip()
        if not line or line in ("- _self_", "_self_") or re.fullmatch(r"[\w.]+:", line):
            continue
        if line.startswith("name:") or line.removeprefix("- ").strip() in presets:
            continue  # the preset's own name; the parent it inherits from
        out.append(line)
    return out


def presets_at(rev: str | None) -> dict[str, str]:
    if rev is None:
        return {p.stem: p.read_text() for p in sorted(Path(GROUP).glob("*.yaml"))}
    names = subprocess.run(["git", "ls-tree", "--name-only", rev, f"{GROUP}/"], check=True,
                           capture_output=True, text=True).stdout.split()  # fmt: skip
    return {Path(n).stem: subprocess.run(["git", "show", f"{rev}:{n}"], check=True,
                                         capture_output=True, text=True).stdout
            for n in names}  # fmt: skip


def repetition(texts: dict[str, str]) -> tuple[int, int]:
    per = {k: setting_lines(v, set(texts)) for k, v in texts.items()}
    seen = Counter(line for lines in per.values() for line in set(lines))
    total = sum(len(lines) for lines in per.values())
    return sum(1 for lines in per.values() for line in lines if seen[line] > 1), total


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--rev", default=None)
    args = p.parse_args()
    texts = presets_at(args.rev)
    repeated, total = repetition(texts)
    print(f"{len(texts)} presets, {total} setting lines, {repeated} repeated in another preset "
          f"({100 * repeated / max(total, 1):.0f} %)")  # fmt: skip


if __name__ == "__main__":
    main()
