"""Fit the θ-conditioned one-step model of DIS on θ (epistrap/belief/predictive.py) on the shipped
belief's training rollouts and ship it beside the belief:

    python benchmarks/belief/theta_model.py --data /work/runs/belief/walker2d_final/data.npz \
        --out epistrap/assets/walker2d_belief/theta_model.pt \
        --report benchmarks/results/belief/theta_model.md

The report: held-out Gaussian NLL (standardised units, per dim) of the shifted transitions
(θ ≠ nominal) with the true θ as input, and with θ replaced by nominal: how much θ tells the
model about o_{t+1} (the information DIS on θ can seek).
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np
import torch

from epistrap.api import theta_predictive as predictive


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", type=Path, required=True)
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--report", type=Path, required=True)
    ap.add_argument("--epochs", type=int, default=4)
    a = ap.parse_args()
    torch.set_num_threads(1)
    data = dict(np.load(a.data))
    spec = json.loads(str(data["spec_json"]))
    t0 = time.time()
    model, val = predictive.fit(data, int(spec["max_delay"]), epochs=a.epochs)
    wall = time.time() - t0
    x, y = predictive.transitions(data, int(spec["max_delay"]))
    n_val = max(1, len(x) // 10)
    x, y = x[-n_val:], y[-n_val:]
    k0 = model.obs_dim + predictive.HISTORY * model.act_dim
    nominal = predictive.theta_features(np.array([[0.0, 1.0, 1.0, 1.0]]), int(spec["max_delay"]))
    shifted = ~np.all(np.isclose(x[:, k0:], nominal), axis=1)
    x_nom = x.copy()
    x_nom[:, k0:] = nominal
    with torch.no_grad():
        rows = {
            "true θ": float(
                predictive.nll(model, torch.as_tensor(x[shifted]), torch.as_tensor(y[shifted]))
            ),
            "θ := nominal": float(
                predictive.nll(model, torch.as_tensor(x_nom[shifted]), torch.as_tensor(y[shifted]))
            ),
        }
    predictive.save(model, a.out, {"spec": spec, "val_nll": val, "data": str(a.data)})
    cmd = (
        f"python benchmarks/belief/theta_model.py --data {a.data} --out {a.out} --report {a.report}"
    )
    lines = [
        "# θ-conditioned one-step model (DIS on θ)", "", f"```bash\n{cmd}\n```", "",
        f"{len(x) * 10} transitions without observation faults, {a.epochs} epochs, {wall:.0f} s; "
        f"held-out NLL of all rows {val:.3f}.", "",
        f"Held-out shifted transitions (θ ≠ nominal, n = {int(shifted.sum())}): Gaussian NLL per "
        "dim (standardised units, lower is better):", "",
        "| θ input | NLL |", "|---|---|", *[f"| {k} | {v:.3f} |" for k, v in rows.items()], "",
    ]  # fmt: skip
    a.report.parent.mkdir(parents=True, exist_ok=True)
    a.report.write_text("\n".join(lines))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
