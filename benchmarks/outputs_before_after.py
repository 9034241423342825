"""Same outputs before and after a refactor of the evaluator, on the same seeds and machine.

    git worktree add /tmp/before <commit>
    PYTHONPATH=/tmp/before python benchmarks/outputs_before_after.py write /tmp/out_before
    python benchmarks/outputs_before_after.py write /tmp/out_after
    python benchmarks/outputs_before_after.py compare /tmp/out_before /tmp/out_after

Writes episodes.csv / trace.csv of three runs: the representative evaluate (``+stressor=combined``),
an adaptive evaluate (``checkpoint=adaptive regime=adaptive kappa=dual_ensemble``: DIS, the
online ensemble, λ and α from the checkpoint) and the tiny sweep (4 jobs, in process). ``compare``
checks every CSV byte for byte and prints one line per file; exit 1 on any difference. Bitwise
equality holds only on one machine and one torch build (float kernels differ across CPUs), which
is why this is a before/after script and not a test against committed files.
"""

from __future__ import annotations

import argparse
import filecmp
import sys
import warnings
from pathlib import Path

warnings.filterwarnings("ignore")

COMMON = ["episodes=3", "trace_episodes=2", "progress=false", "env.max_episode_steps=300"]
RUNS = {
    "representative": ["+stressor=combined"],
    "adaptive": ["checkpoint=adaptive", "+stressor=combined", "regime=adaptive",
                 "kappa=dual_ensemble"],
    **{f"tiny_{o}_{d}": ["+stressor=combined", f"+observation={o}", f"+dynamics={d}", "seed=0"]
       for o in ("mask1", "mask2") for d in ("delay1", "mass1_5")},
}


def write(out: Path) -> None:
    from hydra import compose, initialize_config_dir

    from epistrap.config import register_configs
    from epistrap.evaluate import evaluate
    from epistrap.paths import conf_dir

    register_configs()
    for name, overrides in RUNS.items():
        with initialize_config_dir(config_dir=str(conf_dir()), version_base="1.3"):
            cfg = compose(config_name="evaluate", overrides=[*overrides, *COMMON])
        evaluate(cfg, out / name)
        print(f"wrote {out / name}")


def compare(a: Path, b: Path) -> int:
    bad = 0
    for name in RUNS:
        for f in ("episodes.csv", "trace.csv"):
            same = filecmp.cmp(a / name / f, b / name / f, shallow=False)
            bad += not same
            print(f"{'same' if same else 'DIFFERENT'}  {name}/{f}")
    return 1 if bad else 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("mode", choices=["write", "compare"])
    ap.add_argument("dirs", nargs="+", type=Path)
    args = ap.parse_args(argv)
    if args.mode == "write":
        write(args.dirs[0])
        return 0
    return compare(*args.dirs[:2])


if __name__ == "__main__":
    sys.exit(main())
