"""Evaluate env steps/s of two checkouts side by side (the throughput issue's before/after):
    git worktree add /tmp/oldtree 98c779b
    for t in /tmp/oldtree .; do PYTHONPATH=$t python benchmarks/evaluate_before_after.py; done
Prints one JSON line per checkout (whole command incl. kappa pre-training, and the rollout loop)."""

import json
import tempfile
import time
import warnings
from pathlib import Path

# Hydra's compose, not epistrap.compose.compose_config: this script runs against old checkouts
# too (PYTHONPATH=/tmp/oldtree), which have no epistrap.compose.
from hydra import compose, initialize_config_dir

import epistrap
from epistrap.api import conf_dir, register_configs
from epistrap.api import evaluate_config as evaluate

warnings.filterwarnings("ignore")
register_configs()
out = {"epistrap": epistrap.__file__}
for kappa in ("ensemble", "none"):
    with initialize_config_dir(config_dir=str(conf_dir()), version_base="1.3"):
        cfg = compose(
            config_name="evaluate",
            overrides=["+stressor=combined", f"kappa={kappa}", "episodes=10", "progress=false"],
        )
    with tempfile.TemporaryDirectory() as d:
        t0 = time.perf_counter()
        s = evaluate(cfg, Path(d))
        wall = time.perf_counter() - t0
    out[kappa] = {"whole": s["timing"]["env_steps"] / wall, "loop": s["timing"]["steps_per_s"]}
print(json.dumps(out))
