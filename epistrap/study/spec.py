"""A study file (``conf/study/NAME.yaml`` or a path) read against its schema
(:class:`epistrap.config.study.StudyConfig`) and expanded into its stage graph.

Stages, each a list of :class:`Job` with the keys of what it depends on:

- ``train``: one ``epistrap train`` per recipe × seed (``train/<recipe>_s<seed>/``);
- ``select``: which checkpoint of that run is evaluated (``select/<recipe>_s<seed>/``);
- ``sweep``: one ``epistrap multirun`` per sweep × agent (``sweeps/<sweep>/<label>/``);
- ``analyse``: one ``epistrap analyze`` per sweep over all its agents (``analysis/<sweep>/``).

A job's **key** hashes its own resolved inputs and its dependencies' keys, so a changed
override changes the key of that job and of everything downstream of it, and nothing else: a
rerun redoes exactly those (:mod:`epistrap.study.runner`).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
from dataclasses import dataclass, field
from pathlib import Path

import yaml
from omegaconf import OmegaConf
from omegaconf.errors import ConfigKeyError, OmegaConfBaseException, ValidationError

from epistrap.config.study import StudyConfig
from epistrap.utils import EpistrapError

STAGES = ("train", "select", "sweep", "analyse")
SELECT_RULES = ("last", "rule", "halves")
LAUNCHERS = ("local", "submitit_local", "submitit_slurm")


@dataclass
class Job:
    stage: str
    name: str
    dir: Path
    #: the command's argv after ``epistrap`` (None: done in-process, the select stage)
    argv: list[str] | None
    inputs: dict
    deps: list[Job] = field(default_factory=list)
    #: select: the recipe's rule; sweep: the agent's checkpoint= / agent_source= value (or the
    #: select job's output when it comes from a recipe)
    extra: dict = field(default_factory=dict)

    @property
    def id(self) -> str:
        return f"{self.stage}/{self.name}"

    @property
    def key(self) -> str:
        blob = json.dumps({"inputs": self.inputs, "deps": [d.key for d in self.deps]},
                          sort_keys=True, default=str)  # fmt: skip
        return hashlib.sha256(blob.encode()).hexdigest()[:16]


def study_path(name_or_path: str) -> Path:
    """``NAME`` -> ``conf/study/NAME.yaml``; a path to a .yaml as given."""
    from epistrap.paths import conf_dir

    p = Path(name_or_path)
    if p.suffix in (".yaml", ".yml"):
        if not p.is_file():
            raise EpistrapError(f"study file {p} does not exist")
        return p
    cand = conf_dir() / "study" / f"{name_or_path}.yaml"
    if not cand.is_file():
        known = sorted(q.stem for q in (conf_dir() / "study").glob("*.yaml"))
        raise EpistrapError(
            f"study {name_or_path!r}: no conf/study/{name_or_path}.yaml "
            f"(studies: {', '.join(known)}; or give a path to a .yaml)"
        )
    return cand


def load_study(name_or_path: str, overrides: list[str] = ()) -> StudyConfig:
    """The study file merged over its schema, then ``overrides`` (``key=value`` dotlist); an
    unknown key or a wrong type at any depth is one line naming it."""
    path = study_path(name_or_path)
    try:
        raw = OmegaConf.load(path)
        raw.pop("defaults", None)
        cfg = OmegaConf.merge(OmegaConf.structured(StudyConfig), raw)
        for item in overrides:  # KEY=VALUE, VALUE in YAML; a list index as recipes.0.seeds
            key, _, value = item.partition("=")
            if OmegaConf.select(cfg, key, default="__missing__") == "__missing__":
                raise ConfigKeyError(f"no key {key!r} in the study")
            OmegaConf.update(cfg, key, yaml.safe_load(value), merge=False)
        OmegaConf.resolve(cfg)
        study = OmegaConf.to_object(cfg)
    except (ConfigKeyError, ValidationError) as e:
        key = getattr(e, "full_key", None)
        msg = str(e).splitlines()[0]
        schema = getattr(e, "object_type", None)
        if dataclasses.is_dataclass(schema):  # the keys that are there
            msg += f" (valid: {', '.join(f.name for f in dataclasses.fields(schema))})"
        raise EpistrapError(f"study {path}: " + (f"key {key!r}: " if key else "") + msg) from None
    except yaml.YAMLError as e:
        raise EpistrapError(f"study {path}: an override's value is not YAML: {e}") from None
    except OmegaConfBaseException as e:
        raise EpistrapError(f"study {path}: {str(e).splitlines()[0]}") from None
    _validate(study, path)
    return study


def _validate(s: StudyConfig, path: Path) -> None:
    def bad(msg: str):
        raise EpistrapError(f"study {path}: {msg}")

    if s.name == "???" or not s.name:
        bad("name: missing")
    if s.launcher not in LAUNCHERS:
        bad(f"launcher={s.launcher!r}: expected one of {', '.join(LAUNCHERS)}")
    names = [r.name for r in s.recipes]
    for i, r in enumerate(s.recipes):
        if r.name == "???" or not r.name or "@" in r.name or "/" in r.name:
            bad(f"recipes.{i}.name={r.name!r}: a name without '@' or '/'")
        if r.select not in SELECT_RULES:
            bad(f"recipes.{i}.select={r.select!r}: expected one of {', '.join(SELECT_RULES)}")
        if r.min_r_c1 is not None and r.select == "last":
            bad(f"recipes.{i}.min_r_c1={r.min_r_c1:g}: only with select: rule or halves")
        if not r.seeds or len(set(r.seeds)) != len(r.seeds) or min(r.seeds) < 0:
            bad(f"recipes.{i}.seeds={r.seeds}: distinct non-negative seeds")
        _validate_after(s, i, bad)
    if len(set(names)) != len(names):
        bad(f"recipes: a name twice ({', '.join(names)})")
    for i, w in enumerate(s.sweeps):
        if w.name == "???" or not w.name or "/" in w.name:
            bad(f"sweeps.{i}.name={w.name!r}: a name without '/'")
    if not s.sweeps and not s.recipes:
        bad("nothing to do: no recipes and no sweeps")
    if s.sweeps and not (s.shipped or s.recipes or s.sources or s.checkpoints):
        bad("sweeps but no agents (shipped, recipes, sources or checkpoints)")


def _validate_after(s: StudyConfig, i: int, bad) -> None:
    """recipes.i.after names an earlier recipe with every seed of this one."""
    r = s.recipes[i]
    if not r.after:
        if any("{after}" in o for o in r.overrides):
            bad(f"recipes.{i}.overrides: {{after}} without recipes.{i}.after")
        return
    parent = next((q for q in s.recipes[:i] if q.name == r.after), None)
    if parent is None:
        earlier = ", ".join(q.name for q in s.recipes[:i]) or "none before it"
        bad(f"recipes.{i}.after={r.after!r}: not an earlier recipe ({earlier})")
    missing = sorted(set(r.seeds) - set(parent.seeds))
    if missing:
        bad(f"recipes.{i}.after={r.after!r}: it has no seed {missing[0]}")


def shipped_agents(refs: list[str]) -> list[str]:
    """``NAME``, ``NAME@SEED`` or ``NAME@*`` (every shipped seed) -> shipped agent ids."""
    from epistrap import paths

    out = []
    for ref in refs:
        name, _, seed = str(ref).partition("@")
        if name not in paths.AGENTS:
            raise EpistrapError(f"study shipped: {ref!r} is not a shipped agent "
                                f"(shipped: {', '.join(paths.shipped_agents())})")  # fmt: skip
        if seed == "*":
            out += [paths.agent_id(name, s) for s in paths.family_seeds(name)]
        else:
            paths.resolve_checkpoint(ref)  # an unshipped seed: one line listing the shipped ones
            out.append(paths.agent_id(*paths.family_of(ref)) if seed else name)
    return list(dict.fromkeys(out))


def _family_seed(label: str, arg: dict) -> tuple[str, int | None]:
    """(family, training seed) of an agent: a shipped id's (its default seed when plain)."""
    from epistrap.paths import family_of, split_agent

    return family_of(label) if arg.get("checkpoint") == label else split_agent(label)


def _recipe_jobs(s: StudyConfig, root: Path) -> list[tuple[str, dict, list[Job]]]:
    """(agent label, sweep argument, [train, select]) of every recipe seed, seed by seed: each
    seed's recipes in file order (a chained stage right after its parent), so a long study has a
    complete first seed of every recipe before any second seed starts."""
    units: dict[tuple[str, int], tuple[str, dict, list[Job]]] = {}
    for r in s.recipes:
        for seed in r.seeds:
            name = f"{r.name}_s{seed}"
            argv = ["train", *r.overrides, f"seed={seed}", "progress=false"]
            if r.select != "last":  # the rules choose among the checkpoints it keeps
                argv.append("agent.keep_checkpoints=true")
            inputs = {"overrides": list(r.overrides), "seed": seed, "select": r.select}
            parent = units[(r.after, seed)][2][0] if r.after else None
            if parent is not None:  # a continued stage: keyed by its parent's run too
                inputs["after"] = r.after
            train = Job("train", name, root / "train" / name, argv, inputs,
                        [parent] if parent else [],
                        {"after": str(parent.dir / "checkpoint.pt")} if parent else {})  # fmt: skip
            rule = {"rule": r.select}
            if r.min_r_c1 is not None:  # keyed only when set: the default keeps existing keys
                rule["min_r_c1"] = float(r.min_r_c1)
            select = Job("select", name, root / "select" / name, None, rule, [train],
                         {**rule, "run_dir": str(train.dir)})  # fmt: skip
            units[(r.name, seed)] = (f"{r.name}@{seed}", {"select": select}, [train, select])
    seeds = list(dict.fromkeys(seed for r in s.recipes for seed in r.seeds))
    return [units[(r.name, seed)] for seed in seeds for r in s.recipes if (r.name, seed) in units]


def expand(s: StudyConfig, root: Path) -> list[Job]:
    """The stage graph of study ``s`` writing under ``root``, in execution order: the sweeps of
    agents that need no training first, then seed by seed each recipe's train, select and its
    sweeps (a result per agent as soon as it is trained), the analyses last."""
    fixed: list[tuple[str, dict, list[Job]]] = []  # (label, sweep argument, deps)
    for aid in shipped_agents(s.shipped):
        fixed.append((aid, {"checkpoint": aid}, []))
    for label, path in s.checkpoints.items():
        fixed.append((label, {"checkpoint": path}, []))
    for src in s.sources:
        label = "src-" + hashlib.sha1(src.encode()).hexdigest()[:8]
        fixed.append((label, {"agent_source": src}, []))
    jobs: list[Job] = []
    groups: dict[str, list[Job]] = {}
    for label, arg, deps in fixed:
        jobs += _sweep_jobs(s, root, label, arg, deps, groups)
    for label, arg, own in _recipe_jobs(s, root):
        jobs += own + _sweep_jobs(s, root, label, arg, own[-1:], groups)
    for group, sweeps in groups.items():
        sweeps = sorted(sweeps, key=_listing_order(s, fixed))
        out = root / "analysis" / group
        argv = ["analyze", str(root / "sweeps" / group), "--out", str(out), "--n-boot",
                str(s.n_boot)]  # fmt: skip
        jobs.append(Job("analyse", group, out, argv, {"n_boot": s.n_boot}, sweeps))
    return jobs


def _listing_order(s: StudyConfig, fixed: list):
    """Sort key of an analysis's sweeps: by sweep, then recipe by recipe and seed by seed, then
    the fixed agents — the order they were run in before studies ran seed by seed, kept so an
    analysis done then keeps its key (the key lists its deps in order)."""
    agents = [f"{r.name}@{seed}" for r in s.recipes for seed in r.seeds] + [f[0] for f in fixed]
    rank = {label: i for i, label in enumerate(agents)}
    return lambda job: (job.extra["listed"][0], rank[job.extra["listed"][1]])


def _sweep_jobs(s: StudyConfig, root: Path, label: str, arg: dict, deps: list[Job],
                groups: dict[str, list[Job]]) -> list[Job]:  # fmt: skip
    """One agent's sweep jobs, one per sweep it is in; each also joins its analysis group."""
    out = []
    family, seed = _family_seed(label, arg)
    for i, w in enumerate(s.sweeps):
        group = w.analysis or w.name
        if w.agents and label not in w.agents and family not in w.agents:
            continue
        shown = label
        if w.label_suffix:  # adaptive (seed 0) -> adaptive.dis@0, a family of its own
            shown = f"{family}{w.label_suffix}" + (f"@{seed}" if seed is not None else "")
        inputs = {"overrides": list(w.overrides), "agent": {k: v for k, v in arg.items()
                  if k != "select"}, "label": shown, "launcher": s.launcher,
                  "launcher_overrides": list(s.launcher_overrides)}  # fmt: skip
        job = Job("sweep", f"{w.name}/{shown}", root / "sweeps" / group / shown, None,
                  inputs, list(deps), {**arg, "label": shown, "listed": (i, label)})  # fmt: skip
        if any(j.dir == job.dir for j in groups.get(group, [])):
            raise EpistrapError(f"study: agent {shown!r} twice in analysis {group!r} "
                                "(give the sweeps different label_suffix)")  # fmt: skip
        groups.setdefault(group, []).append(job)
        out.append(job)
    return out
