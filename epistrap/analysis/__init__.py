"""`epistrap analyze SWEEP_DIR`: super-additivity (paper Sec. 1.2) and κ (Figure 2) of a sweep.

Reads run files only (episodes.csv, trace.csv, summary.json of each evaluate job; see
:mod:`epistrap.analysis.collect`) and never imports agents/train/evaluate/torch, so it starts
fast. :func:`run_analyze` computes everything first, then writes each output atomically:

- ``interaction_effects.csv``: one row per configuration (:data:`effects.EFFECT_COLUMNS`)
- ``kappa_by_condition.csv``, ``kappa_by_configuration.csv``: post-onset κ + regime occupancy
- ``failed_jobs.csv``: ``job, configuration_id, status, reason, overrides`` (header only
  when none)
- ``summary.md``, ``tables.tex``: headline numbers beside the paper's
- ``figure2_replica.png``, ``synergy_heatmap.png``, ``kappa_by_condition.png``, ``loss_bars.png``
- ``provenance.json`` (command, config hash, versions, machine, date), then ``report.html``:
  one self-contained page built from the files above (:mod:`epistrap.analysis.report_html`)
"""

from __future__ import annotations

from pathlib import Path

from epistrap.analysis.outputs import CSV_FILES, FIGURES, figure_paths, load_analysis
from epistrap.utils import EpistrapError, atomic_write_bytes, atomic_write_csv, atomic_write_text

__all__ = ["run_analyze", "load_analysis", "figure_paths", "CSV_FILES", "FIGURES"]


def _check_args(sweep_dir: Path, out_dir: Path, n_boot: int) -> None:
    if not sweep_dir.exists():
        raise EpistrapError(f"sweep dir {sweep_dir} does not exist")
    if not sweep_dir.is_dir():
        raise EpistrapError(f"sweep dir {sweep_dir} is not a directory")
    if out_dir.exists() and not out_dir.is_dir():
        raise EpistrapError(f"output dir {out_dir} exists and is not a directory")
    if isinstance(n_boot, bool) or not isinstance(n_boot, int) or n_boot < 1:
        raise EpistrapError(f"n_boot must be a positive integer, got {n_boot!r}")


def _pick(sweep, effects, rep) -> dict | None:
    """The traced episode Figure 2 and the clip show: the representative case's (else the most
    synergistic traced configuration's) — ``configuration_id``, ``episode``, ``job``,
    ``representative`` (whether it is the representative case)."""
    from epistrap.analysis import plots

    preferred = rep["configuration_ids"] if rep else []
    fallback = list(effects.sort_values("synergy_frac", ascending=False)["configuration_id"])
    pick = plots.pick_traced(sweep.trace, preferred, fallback)
    if pick is None:
        return None
    cid, episode = pick
    job = sweep.meta.set_index("configuration_id").loc[cid, "job"]
    return dict(configuration_id=cid, episode=int(episode), representative=cid in preferred,
                job=str(sweep.sweep_dir / str(job)))  # fmt: skip


def _figure2(sweep, effects, pick: dict | None) -> bytes:
    """Figure 2 replica of ``pick`` (:func:`_pick`: the representative case, else the most
    synergistic traced one)."""
    from epistrap.analysis import plots

    if pick is None:
        return plots.placeholder("Figure 2 replica", "no usable trace.csv in this sweep")
    cid, episode = pick["configuration_id"], pick["episode"]
    m = sweep.meta.set_index("configuration_id").loc[cid]
    e = effects.set_index("configuration_id").loc[cid]
    which = (
        "representative" if pick["representative"] else "no mask:1 × action_delay:1 trace; showing"
    )
    title = (
        f"{which} {cid}: {e['env']}, {e['observation_stressor'] or 'none'} × "
        f"{e['dynamics_stressor'] or 'none'}, seed {e['seed']}, episode {episode}"
    )
    return plots.figure2_replica(
        sweep.trace,
        cid,
        episode,
        float(m["onset"]),
        float(m["tau_low"]),
        float(m["tau_high"]),
        title,
    )


def _analyse(sweep, n_boot: int, seed: int, k: int) -> dict:
    """Every table and headline of one agent's configurations."""
    from epistrap.analysis import kappa, safety, validity
    from epistrap.analysis.effects import headline, interaction_effects, representative

    effects = interaction_effects(sweep.episodes, n_boot=n_boot, seed=seed)
    by_cond, by_cfg = kappa.kappa_tables(sweep.episodes, sweep.trace, n_boot=n_boot, seed=seed)
    rep = representative(effects, sweep.episodes, seed=seed)
    val = validity.kappa_validity(sweep.trace, sweep.meta, k=k)
    harm = validity.harm_correlation(effects, by_cfg)
    return dict(
        sweep=sweep,
        effects=effects,
        by_cond=by_cond,
        by_cfg=by_cfg,
        h=headline(effects),
        rep=rep,
        pick=_pick(sweep, effects, rep),
        rep_kappa=kappa.pooled_kappa(by_cfg, rep["configuration_ids"]) if rep else None,
        validity=val,
        harm=harm,
        validity_summary=validity.validity_summary(val, harm),
        safety=safety.safety_table(sweep.episodes, n_boot=n_boot, seed=seed),
    )


def _with_agent(df, agent: str):
    return df.assign(agent=agent)[["agent", *[c for c in df.columns if c != "agent"]]]


def _texts(sweep, results: dict, sections: list[str], n_boot: int, seed: int, k: int) -> dict:
    """summary.md and tables.tex: one agent's, or the agents side by side."""
    from epistrap.analysis import report

    agents = list(results)
    if len(agents) > 1:
        md = report.agents_markdown(sweep.sweep_dir, results, sweep.failed, sweep.n_job_dirs,
                                    sweep.notes, n_boot, seed, sections=sections)  # fmt: skip
        return {"summary.md": md, "tables.tex": report.agents_tex(results)}
    r = results[agents[0]]
    md = report.summary_markdown(
        sweep.sweep_dir, r["h"], r["rep"], r["effects"], r["by_cond"], r["rep_kappa"],
        sweep.failed, sweep.n_job_dirs, sweep.notes, n_boot, seed, agent=agents[0],
        validity=(r["validity_summary"], r["harm"], k), sections=sections,
    )  # fmt: skip
    tex = report.tables_tex(r["h"], r["rep"], r["by_cond"], r["rep_kappa"])
    return {"summary.md": md, "tables.tex": tex}


def _figures(results: dict) -> dict[str, bytes]:
    from epistrap.analysis import plots

    first = next(iter(results.values()))
    figures = {
        "figure2_replica.png": _figure2(first["sweep"], first["effects"], first["pick"]),
        "synergy_heatmap.png": plots.synergy_heatmap(first["effects"]),
        "kappa_by_condition.png": plots.kappa_bars(first["by_cond"]),
        "loss_bars.png": plots.loss_bars(first["effects"]),
        "kappa_vs_loss.png": plots.kappa_vs_loss(
            {a: (r["effects"], r["by_cfg"]) for a, r in results.items()}
        ),
    }
    if len(results) > 1:
        figures["agents_representative.png"] = plots.agents_representative(
            {a: r["rep"] for a, r in results.items()}
        )
        for a, r in results.items():
            figures[f"synergy_heatmap_{a}.png"] = plots.synergy_heatmap(
                r["effects"], title_prefix=f"{a}: "
            )
            figures[f"figure2_replica_{a}.png"] = _figure2(r["sweep"], r["effects"], r["pick"])
    return figures


def _frames(results: dict, failed) -> dict:
    import pandas as pd

    frames = {
        key: pd.concat([_with_agent(r[col], a) for a, r in results.items()], ignore_index=True)
        for key, col in (
            ("interaction_effects", "effects"),
            ("kappa_by_condition", "by_cond"),
            ("kappa_by_configuration", "by_cfg"),
            ("kappa_validity", "validity"),
            ("safety_metrics", "safety"),
        )
    }
    frames["failed_jobs"] = failed
    return frames


def _sections(results: dict, frames: dict, n_boot: int, seed: int) -> tuple[list[str], dict]:
    """summary.md's sections across agents (the leaderboard; safety and information;
    identification of θ when the jobs ran a belief; across training seeds when a family has
    several seeds) and their CSVs (file name -> frame)."""
    import pandas as pd

    from epistrap.analysis.identification import (
        identification_markdown,
        identification_table,
        kind_confusion,
    )
    from epistrap.analysis.leaderboard import leaderboard_markdown, leaderboard_table
    from epistrap.analysis.report import seed_markdown
    from epistrap.analysis.safety import safety_markdown
    from epistrap.analysis.seeds import METRICS, SEED_FILES, seed_tables

    board = leaderboard_table(results, n_boot, seed)
    lines = leaderboard_markdown(board)
    lines += safety_markdown({a: r["safety"] for a, r in results.items()})
    episodes = pd.concat([r["sweep"].episodes for r in results.values()], ignore_index=True)
    ident = identification_table(episodes)
    csvs = {"leaderboard.csv": board}
    if len(ident):
        lines += identification_markdown(ident)
        csvs["identification.csv"] = ident
        csvs["kind_confusion.csv"] = kind_confusion(episodes)
    tables = seed_tables(
        frames["interaction_effects"], n_boot, seed, frames["kappa_validity"], episodes
    )
    if tables:
        lines += seed_markdown(tables["seed_aggregates"], tables["probability_of_improvement"],
                               n_boot, seed, metrics=METRICS)  # fmt: skip
    return lines, {**csvs, **{SEED_FILES[k]: df for k, df in tables.items()}}


def run_analyze(
    sweep_dir: str | Path,
    out_dir: str | Path | None = None,
    n_boot: int = 2000,
    seed: int = 0,
    k: int = 5,
) -> Path:
    """Analyse the evaluate jobs under ``sweep_dir``; ``k``: steps κ must stay above Low to
    count as a detection (``kappa_validity.csv``); returns the output dir
    (default ``SWEEP_DIR/analysis``). Raises :class:`EpistrapError` (one line) for a missing
    dir, no job dirs, or no usable job; failed/missing jobs are reported, not fatal.

    Configurations of different agents (``episodes.csv`` column ``agent``) are never merged:
    each agent is analysed on its own, every CSV carries an ``agent`` column, and with several
    agents ``summary.md`` and ``tables.tex`` open with the agents side by side, beside the paper,
    and ``agents_representative.png`` plus ``synergy_heatmap_<agent>.png`` compare them. When a
    family has several training seeds (``NAME@SEED``), ``seed_aggregates.csv``,
    ``seed_values.csv`` and ``probability_of_improvement.csv`` aggregate across them."""
    from epistrap.analysis import plots
    from epistrap.analysis.collect import collect_sweep

    sweep_dir = Path(sweep_dir)
    out = Path(out_dir) if out_dir is not None else sweep_dir / "analysis"
    _check_args(sweep_dir, out, n_boot)
    if isinstance(k, bool) or not isinstance(k, int) or k < 1:
        raise EpistrapError(f"k must be a positive integer, got {k!r}")
    sweep = collect_sweep(sweep_dir, exclude=out)
    _check_usable(sweep, sweep_dir)
    # compute everything, then write: an error above leaves the previous outputs untouched
    results = {a: _analyse(sweep.for_agent(a), n_boot, seed, k) for a in sweep.agents}
    frames = _frames(results, sweep.failed)
    sections, seed_csvs = _sections(results, frames, n_boot, seed)
    texts = _texts(sweep, results, sections, n_boot, seed, k)
    figures = _figures(results)
    figures["leaderboard.png"] = plots.leaderboard(seed_csvs["leaderboard.csv"])
    out.mkdir(parents=True, exist_ok=True)
    for key, df in frames.items():
        atomic_write_csv(df, out / CSV_FILES[key])
    for name, df in seed_csvs.items():
        atomic_write_csv(df, out / name)
    for name, text in texts.items():
        atomic_write_text(out / name, text)
    for name, data in figures.items():
        atomic_write_bytes(out / name, data)
    _write_report(sweep, results, sweep_dir, out)
    return out


def _write_report(sweep, results: dict, sweep_dir: Path, out: Path) -> None:
    """provenance.json, representative.json (per agent: the traced episode Figure 2 shows, which
    ``epistrap analyze --clip`` renders), then report.html from the files just written."""
    import json

    from epistrap.analysis.provenance import provenance
    from epistrap.analysis.report_html import PROVENANCE_FILE, REPRESENTATIVE_FILE, write_report

    prov = provenance(sweep_dir, sweep.n_job_dirs, len(sweep.failed), exclude=out)
    atomic_write_text(out / PROVENANCE_FILE, json.dumps(prov, indent=2) + "\n")
    picks = {a: r["pick"] for a, r in results.items() if r["pick"] is not None}
    atomic_write_text(out / REPRESENTATIVE_FILE, json.dumps(picks, indent=2) + "\n")
    write_report(out)


def _check_usable(sweep, sweep_dir: Path) -> None:
    if sweep.n_job_dirs == 0:
        raise EpistrapError(f"no job dirs (subdirectories with .hydra/) under {sweep_dir}")
    if sweep.episodes.empty:
        first = sweep.failed.iloc[0] if len(sweep.failed) else None
        why = f"; first: {first['job']}: {first['reason']}" if first is not None else ""
        raise EpistrapError(
            f"no usable evaluate job under {sweep_dir} "
            f"({sweep.n_job_dirs} job dir(s), none usable{why})"
        )
