"""`epistrap calibrate`: the regime thresholds of paper App. B as a command.

Rolls out a checkpoint under C1 and the stressor's single halves (C2 observation, C3 dynamics;
C4 too, for the table), every step traced, then
  tau_low  = just above the q_low quantile (95 %) of post-onset C1 kappa,
  tau_high = just above the q_high quantile of the most demanding single stressor,
("just above" = the next multiple of `grid`). Writes into the run dir `regime/calibrated.yaml`
(a regime-group option: pass it back with `epistrap evaluate -cd DIR regime=calibrated`),
`calibration.csv` (post-onset kappa table) and `calibration.json`, and prints the table.
"""

from __future__ import annotations

import json
from pathlib import Path

from epistrap.analysis.kappa import PAPER_KAPPA
from epistrap.evaluate import evaluate_frames
from epistrap.kappa import calibrate_thresholds, kappa_by_condition_from_trace, post_onset_table
from epistrap.utils import EpistrapError, atomic_write_csv, atomic_write_text


def calibrate(cfg, run_dir: Path) -> dict:
    if cfg.stressor is None:
        raise EpistrapError("calibrate needs a stressor with two halves, e.g. `stressor=combined`")
    if cfg.kappa.name == "none":
        raise EpistrapError("kappa=none: calibration needs a kappa estimator (kappa=ensemble)")
    from omegaconf import open_dict

    with open_dict(cfg):
        cfg.trace_episodes = cfg.episodes  # kappa samples are read from every traced step
    summary, _, trace = evaluate_frames(cfg, run_dir)  # the trace in memory, not read back
    samples = kappa_by_condition_from_trace(trace, onset=int(cfg.stressor.onset))
    result = calibrate_thresholds(
        samples,
        baseline="C1",
        singles=("C2", "C3"),
        q_low=float(cfg.q_low),
        q_high=float(cfg.q_high),
        grid=float(cfg.grid),
    )
    table = post_onset_table(samples, result["tau_low"], result["tau_high"])
    table["paper_kappa_mean"] = table["condition"].map(PAPER_KAPPA)
    atomic_write_csv(table, run_dir / "calibration.csv")
    yaml = (
        "# epistrap calibrate output (paper App. B); use with:\n"
        f"#   epistrap evaluate -cd {run_dir} regime=calibrated\n"
        "defaults: [schema, _self_]\n"
        "name: passive\n"
        f"tau_low: {result['tau_low']:.4g}\n"
        f"tau_high: {result['tau_high']:.4g}\n"
    )
    atomic_write_text(run_dir / "regime" / "calibrated.yaml", yaml)
    out = {
        "tau_low": result["tau_low"],
        "tau_high": result["tau_high"],
        "details": result["details"],
        "configuration_id": summary["configuration_id"],
        "checkpoint": summary["checkpoint"],
    }
    atomic_write_text(run_dir / "calibration.json", json.dumps(out, indent=2, default=float))
    return {"result": out, "table": table}


def print_calibration(res: dict, run_dir: Path) -> None:
    r, table = res["result"], res["table"]
    print(f"epistrap calibrate: {r['configuration_id']}")
    cols = ["condition", "kappa_mean", "kappa_std", "kappa_p95", "regime", "paper_kappa_mean"]
    print(table[cols].to_string(index=False, float_format=lambda v: f"{v:.3f}"))
    d = r["details"]
    print(f"tau_low  = {r['tau_low']:.3g}  (C1 q{d['q_low']:.0%} = {d['baseline_quantile']:.3f})")
    print(
        f"tau_high = {r['tau_high']:.3g}  "
        f"({d['most_demanding_single']} q{d['q_high']:.0%} = {d['single_quantile']:.3f})"
    )
    print(
        f"  -> {run_dir}/regime/calibrated.yaml  "
        f"(epistrap evaluate -cd {run_dir} regime=calibrated)"
    )
