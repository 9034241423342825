"""A sweep's wall time against its floor, measured side by side in one run.

    python benchmarks/sweep_floor.py --out benchmarks/results/sweep_floor [--jobs 2] [GRID...]

floor = the sweep's env steps / (jobs x the plain gymnasium Walker2d step rate measured here,
random actions, no early termination): the time the env steps alone would take at gymnasium's
speed on ``jobs`` cores. The sweep is ``epistrap multirun`` (its default launcher, ``--jobs``
workers; ``hydra/launcher=joblib`` as a GRID override for the one before) into a fresh dir, the
paper's 120-configuration grid unless GRID overrides are given; its env steps are the jobs'
``timing.env_steps`` (the episodes the sweep writes). The steps it simulated
(``timing.simulated_steps``: fewer where the batched launcher simulates once the episodes that
several jobs share) and the ratio to their floor are reported beside. κ pre-training is cached
per checkpoint and warmed before the timed sweep (one ``epistrap evaluate``), so the ratio is
the sweep's own. Writes OUT.json and OUT.md.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from machine_info import gym_step_rate, machine

ROOT = Path(__file__).resolve().parent


def _cli(args, cwd):
    cmd = [sys.executable, "-c", "from epistrap.cli import main; main()", *args]
    return subprocess.run(cmd, cwd=cwd, capture_output=True, text=True)


def run(grid: list[str], jobs: int, gym_seconds: float) -> dict:
    with tempfile.TemporaryDirectory() as d:
        warm = _cli(["evaluate", "+stressor=combined", "episodes=1", "progress=false",
                     f"hydra.run.dir={d}/warm"], d)  # fmt: skip
        if warm.returncode != 0:
            raise SystemExit(f"warm-up evaluate failed: {warm.stderr[-500:]}")
        rate_before = gym_step_rate(gym_seconds)
        sd = Path(d) / "sweep"
        args = ["multirun", *grid, f"hydra.sweep.dir={sd}", f"hydra.launcher.n_jobs={jobs}",
                "--no-analyze"]  # fmt: skip
        t0 = time.perf_counter()
        r = _cli(args, d)
        wall = time.perf_counter() - t0
        rate_after = gym_step_rate(gym_seconds)
        if r.returncode != 0:
            raise SystemExit(f"sweep failed: {r.stdout[-800:]}{r.stderr[-800:]}")
        summaries = [json.loads(p.read_text()) for p in sd.glob("*/summary.json")]
    steps = sum(int(s["timing"]["env_steps"]) for s in summaries)
    simulated = sum(int(s["timing"].get("simulated_steps", s["timing"]["env_steps"]))
                    for s in summaries)  # fmt: skip
    in_jobs = sum(float(s["wall_s"]) for s in summaries)
    rate = (rate_before + rate_after) / 2
    floor = steps / (jobs * rate)
    return {
        "command": " ".join(["python", "benchmarks/sweep_floor.py", *sys.argv[1:]]),
        "grid": grid or ["(the paper sweep)"], "jobs": jobs, "n_jobs_run": len(summaries),
        "env_steps": steps, "wall_s": wall, "gym_rate": rate,
        "gym_rate_before_after": [rate_before, rate_after], "floor_s": floor,
        "ratio_to_floor": wall / floor,
        # the same against the steps the sweep simulated (its overhead beyond the physics)
        "simulated_steps": simulated,
        "ratio_to_simulated_floor": wall / (simulated / (jobs * rate)),
        "job_wall_s_sum": in_jobs,
        # mean seconds per job of each timer (summary.json timing; a batched job's share)
        "per_job_s": {k: sum(float(s["timing"].get(k, 0.0)) for s in summaries)
                      / max(len(summaries), 1)
                      for k in ("env_s", "policy_s", "kappa_s")} | {
            "evaluate_wall_s": in_jobs / max(len(summaries), 1)},
        "outside_jobs_s_per_job": (wall * jobs - in_jobs) / max(len(summaries), 1),
        "machine": machine(),
    }  # fmt: skip


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("grid", nargs="*", help="multirun overrides (default: the paper sweep)")
    ap.add_argument("--jobs", type=int, default=2, help="joblib workers (cores used)")
    ap.add_argument("--gym-seconds", type=float, default=5.0)
    ap.add_argument("--out", default=None, help="write OUT.json and OUT.md")
    args = ap.parse_args(argv)
    res = run(args.grid, args.jobs, args.gym_seconds)
    line = (f"{res['n_jobs_run']} jobs, {res['env_steps']:,} env steps in {res['wall_s']:.0f} s "
            f"on {res['jobs']} worker(s); gymnasium {res['gym_rate']:,.0f} steps/s -> floor "
            f"{res['floor_s']:.0f} s; ratio {res['ratio_to_floor']:.2f}x; simulated "
            f"{res['simulated_steps']:,} steps (ratio to their floor "
            f"{res['ratio_to_simulated_floor']:.2f}x); "
            f"{res['outside_jobs_s_per_job']:.2f} s per job outside its evaluate; per job "
            + ", ".join(f"{k} {v:.2f}" for k, v in res["per_job_s"].items()))  # fmt: skip
    print(line)
    if args.out:
        out = Path(args.out)
        out.parent.mkdir(parents=True, exist_ok=True)
        out.with_suffix(".json").write_text(json.dumps(res, indent=2))
        out.with_suffix(".md").write_text(f"`{res['command']}`\n\n{line}\n")


if __name__ == "__main__":
    main()
