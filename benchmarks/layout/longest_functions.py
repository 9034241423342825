"""The longest functions (and files) in epistrap/ (issue #39): lines from `def` to the last
line, docstring included, and how many pass the style's ~60-line mark.

    python benchmarks/layout/longest_functions.py [--top 15]
"""

from __future__ import annotations

import argparse
import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def functions(package: Path):
    for path in sorted(package.rglob("*.py")):
        tree = ast.parse(path.read_text(), filename=str(path))
        for node in ast.walk(tree):
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                yield (
                    node.end_lineno - node.lineno + 1,
                    f"{path.relative_to(ROOT)}:{node.lineno}",
                    node.name,
                )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--top", type=int, default=15)
    ap.add_argument("--mark", type=int, default=60)
    args = ap.parse_args()
    rows = sorted(functions(ROOT / "epistrap"), reverse=True)
    over = [r for r in rows if r[0] > args.mark]
    print(f"{len(rows)} functions in epistrap/; {len(over)} over {args.mark} lines\n")
    print("| lines | function | where |\n|---|---|---|")
    for n, where, name in rows[: args.top]:
        print(f"| {n} | `{name}` | `{where}` |")
    files = sorted(
        ((len(p.read_text().splitlines()), p) for p in (ROOT / "epistrap").rglob("*.py")),
        reverse=True,
    )
    print(
        "\nlongest files (the style's mark ~400 lines): "
        + ", ".join(f"`{p.relative_to(ROOT)}` {n}" for n, p in files[:5])
    )


if __name__ == "__main__":
    main()
