"""Mutation testing of the core modules with mutmut 3 (#13; not part of CI: it is slow).

    pip install mutmut==3.8.1
    python benchmarks/mutation.py                       # every module in MODULES
    python benchmarks/mutation.py epistrap/analysis/stats.py
    python benchmarks/mutation.py --out benchmarks/results/mutation.json

For each module: a scratch copy of this repository's working tree (``git ls-files``: tracked
and untracked-but-not-ignored files, so uncommitted tests count) gets a
``[tool.mutmut]`` section that mutates only that file and selects only its test files, then
``mutmut run``; the per-mutant exit codes in ``mutants/<module>.meta`` give killed (tests failed),
survived (tests passed), timeout (tests ran past mutmut's CPU limit) and the rest;
score = killed / total (a timeout is not a detection; mutmut's badge counts it as one:
score_with_timeouts). Merged into ``mutation.json`` as
``{module: {killed, survived, timeout, other, total, score, tests, seconds, survivors}}``
(an existing file keeps the modules not rerun). About 0.7 mutants/s on the 2-core machine.
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from epistrap.api import md_table

ROOT = Path(__file__).resolve().parents[1]
#: triaged survivors kept on purpose: {module: {"-old | +new": one-line reason}}
REASONS = json.loads((Path(__file__).with_name("mutation_survivors.json")).read_text())
#: core module -> the test files that exercise it
MODULES = {
    "epistrap/analysis/stats.py": ["tests/test_stats.py", "tests/test_expectations.py"],
    "epistrap/analysis/effects.py": ["tests/test_effects.py", "tests/test_expectations.py"],
    "epistrap/kappa/estimator.py": [
        "tests/test_estimator.py",
        "tests/test_expectations.py",
        "tests/test_kappa.py",
    ],
    "epistrap/kappa/features.py": ["tests/test_features.py"],
    "epistrap/envs/stressors.py": ["tests/test_stressors.py", "tests/test_envs.py"],
    "epistrap/policy/checkpoint.py": ["tests/test_checkpoint.py"],
}


def _copy_tree(dest: Path) -> None:
    files = (
        subprocess.run(
            ["git", "ls-files", "-z", "--cached", "--others", "--exclude-standard"],
            cwd=ROOT,
            check=True,
            capture_output=True,
        )
        .stdout.decode()
        .split("\0")
    )
    for rel in filter(None, files):
        src, out = ROOT / rel, dest / rel
        out.parent.mkdir(parents=True, exist_ok=True)
        if src.is_symlink():  # epistrap/conf -> ../conf
            out.symlink_to(src.readlink())
        elif src.is_file():
            shutil.copy2(src, out)


def run_module(module: str, tests: list[str], keep: Path | None = None) -> dict:
    with tempfile.TemporaryDirectory(prefix="epistrap_mutation_") as tmp:
        work = (keep / module.replace("/", "_")) if keep else Path(tmp) / "repo"
        if work.exists():
            shutil.rmtree(work)
        work.mkdir(parents=True)
        _copy_tree(work)
        with open(work / "pyproject.toml", "a") as f:
            f.write(
                '\n[tool.mutmut]\nsource_paths = ["epistrap"]\n'
                f'only_mutate = ["{module}"]\n'
                f"pytest_add_cli_args_test_selection = {json.dumps(tests)}\n"
                'also_copy = ["conf", "tests"]\n'
            )
        t0 = time.time()
        subprocess.run(
            [sys.executable, "-m", "mutmut", "run"],
            cwd=work,
            check=True,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        meta = json.loads((work / "mutants" / f"{module}.meta").read_text())
        from mutmut.stats import status_by_exit_code  # mutmut's own exit-code -> status table

        status = {k: status_by_exit_code[c] for k, c in meta["exit_code_by_key"].items()}
        survived = sorted(k for k, v in status.items() if v == "survived")
        diffs = {k: mutant_change(work, k) for k in survived}
    killed = sum(1 for v in status.values() if v == "killed")
    timeout = sum(1 for v in status.values() if v == "timeout")
    total = len(status)
    other = total - killed - len(survived) - timeout
    return {
        "killed": killed,
        "survived": len(survived),
        "timeout": timeout,
        "other": other,
        "total": total,
        # killed / total: a "timeout" is not counted as detected (run by hand, most of ours
        # pass: mutmut's CPU limit, not the tests, stopped them); mutmut's own badge score,
        # (killed + timeout) / total, is kept beside it
        "score": killed / total if total else float("nan"),
        "score_with_timeouts": (killed + timeout) / total if total else float("nan"),
        "tests": tests,
        "seconds": round(time.time() - t0, 1),
        "survivors": [
            {"name": k, "change": diffs[k], "reason": REASONS.get(module, {}).get(diffs[k])}
            for k in survived
        ],
    }


def mutant_change(work: Path, name: str) -> str:
    """``-old | +new``: the mutated source line(s) of one mutant (from ``mutmut show``)."""
    out = subprocess.run(
        [sys.executable, "-m", "mutmut", "show", name], cwd=work, capture_output=True, text=True
    ).stdout
    lines = [ln for ln in out.splitlines() if ln[:1] in "+-" and not ln.startswith(("+++", "---"))]
    return " | ".join(ln[0] + ln[1:].strip() for ln in lines)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("modules", nargs="*", help="module paths (default: every key of MODULES)")
    p.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "results" / "mutation.json")
    p.add_argument(
        "--keep",
        type=Path,
        default=None,
        help="keep each module's mutmut directory under KEEP "
        "(then `cd KEEP/<module> && mutmut show NAME`)",
    )
    a = p.parse_args(argv)
    bad = [m for m in a.modules if m not in MODULES]
    if bad:
        print(
            f"mutation.py: error: unknown module {bad[0]!r}; expected one of {', '.join(MODULES)}",
            file=sys.stderr,
        )
        return 2
    results = json.loads(a.out.read_text()) if a.out.is_file() else {}
    for module in a.modules or list(MODULES):
        r = run_module(module, MODULES[module], a.keep)
        results[module] = r
        print(
            f"{module}: {r['killed']}/{r['total']} killed (score {r['score']:.0%}), "
            f"{r['survived']} survived, {r['timeout']} timeout, {r['seconds']:.0f} s"
        )
        a.out.parent.mkdir(parents=True, exist_ok=True)
        a.out.write_text(json.dumps(results, indent=2))
        a.out.with_suffix(".md").write_text(
            report(results, " ".join(["python benchmarks/mutation.py", *(argv or sys.argv[1:])]))
        )
    untriaged = [
        (m, s["name"]) for m, r in results.items() for s in r["survivors"] if not s.get("reason")
    ]
    for m, name in untriaged:
        print(
            f"untriaged survivor in {m}: {name} "
            "(add a reason to benchmarks/mutation_survivors.json or a test)"
        )
    return 0


def report(results: dict, cmd: str) -> str:
    """mutation.md: the per-module table and every surviving mutant with its reason."""
    header = [
        "module",
        "mutants",
        "killed",
        "timeout",
        "survived",
        "other",
        "score (killed)",
        "with timeouts",
        "tests",
        "wall",
    ]
    rows = []
    for m, r in results.items():
        # a mutation.json written before score_with_timeouts was recorded
        loose = r.get("score_with_timeouts", (r["killed"] + r["timeout"]) / r["total"])
        rows.append(
            [
                f"`{m}`",
                r["total"],
                r["killed"],
                r["timeout"],
                r["survived"],
                r["other"],
                f"{r['score']:.1%}",
                f"{loose:.1%}",
                ", ".join(r["tests"]),
                f"{r['seconds']:.0f} s",
            ]
        )
    lines = [
        f"Written by `{cmd}` (mutmut {_mutmut_version()}).",
        "",
        md_table(header, rows),
        "",
        "score = killed / mutants. A timeout is a mutant whose tests ran past mutmut's CPU limit; "
        "mutmut's badge counts it as detected (the 'with timeouts' column), we do not.",
        "",
        "## Surviving mutants kept, with the reason",
        "",
    ]
    for m, r in results.items():
        lines += [f"### `{m}`", ""]
        for s in r["survivors"]:
            reason = s.get("reason") or "UNTRIAGED"
            lines.append(f"- `{s['name'].rsplit('.', 1)[-1]}`: `{s['change']}` — {reason}")
        lines.append("")
    return "\n".join(lines)


def _mutmut_version() -> str:
    from importlib.metadata import version

    return version("mutmut")


if __name__ == "__main__":
    sys.exit(main())
