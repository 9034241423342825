"""Profile one PPO update (80 minibatch steps on one 2048-frame batch) with each implementation.

    pip install -e ".[bench]"     # pyinstrument
    python benchmarks/profile_update.py --out benchmarks/results/profile_update.md

Both implementations run on the same collected batch, from the same weights; the file shows the
wall time of each and the top of its pyinstrument profile (`agent.impl=torchrl` is the
ClipPPOLoss path the fused one replaced).
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from throughput import machine  # beside this script

from epistrap.api import compose_config


def collected_batch(trainer):
    """One batch from ``trainer``'s own collector, processed as its update reads it."""
    col = trainer.make_collector(trainer.frames_per_batch)
    try:
        return trainer.process_batch(next(iter(col)))
    finally:
        col.shutdown()


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--out", default="benchmarks/results/profile_update.md")
    ap.add_argument("--repeats", type=int, default=3, help="timed updates per implementation")
    args = ap.parse_args(argv)
    from pyinstrument import Profiler

    from epistrap.api import PPOTrainer

    trainers = {
        impl: PPOTrainer(
            compose_config(
                "train", ["progress=false", "agent.checkpoint_interval=0", f"agent.impl={impl}"]
            ),
            Path(tempfile.mkdtemp()),
        )
        for impl in ("torchrl", "fused")
    }
    trainers["fused"].load_state_dict(trainers["torchrl"].state_dict())
    batch = collected_batch(trainers["torchrl"])
    m = machine()
    lines = [
        f"Measured by `python benchmarks/profile_update.py --out {args.out}` at commit "
        f"{m['commit']} on {m['cores']} cores ({m['cpu']}), torch threads 1.",
        "",
    ]
    for impl, tr in trainers.items():
        tr.update(batch.clone())  # warm-up
        times = []
        for _ in range(args.repeats):
            t0 = time.perf_counter()
            tr.update(batch.clone())
            times.append(time.perf_counter() - t0)
        prof = Profiler(interval=0.0005)
        prof.start()
        tr.update(batch.clone())
        prof.stop()
        text = prof.output_text(unicode=False, color=False, show_all=False)
        top = [
            ln
            for ln in text.splitlines()
            if ln.strip() and not ln.strip().startswith(("_", "/", "Recorded", "Profile"))
        ]
        lines += [
            f"## agent.impl={impl}: {min(times):.3f} s per update (best of {args.repeats})",
            "",
            "```",
            *top[:28],
            "```",
            "",
        ]
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text("\n".join(lines))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
