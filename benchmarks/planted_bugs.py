"""Bugs planted on purpose (issue #13's list): each must make at least one test fail.

    python benchmarks/planted_bugs.py       # every bug -> benchmarks/results/planted_bugs.json
    python benchmarks/planted_bugs.py gravity_restore_noop

Each bug is a text replacement in one source file, applied to a scratch copy of the working tree
(``mutation._copy_tree``); the bug's test files run there with ``pytest -x``. A bug "is caught"
when pytest fails; the first failing test is recorded. Not part of CI (about 2 minutes on the 2
cores).
"""

from __future__ import annotations

import argparse
import json
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from mutation import ROOT, _copy_tree  # beside this script

E, ST, FX, SS = (
    "epistrap/kappa/estimator.py",
    "epistrap/analysis/stats.py",
    "epistrap/analysis/effects.py",
    "epistrap/envs/stressors.py",
)
TR, EB, DR, NO, RO = (
    "epistrap/rl/trainer.py",
    "epistrap/evaluation/envbatch.py",
    "epistrap/evaluation/driver.py",
    "epistrap/policy/normalizers.py",
    "epistrap/policy/runner.py",
)
RESUME_TESTS = ["tests/test_structure.py", "-k", "resume"]
#: name -> (file, [(old, new), ...], test args)
BUGS = {
    "sigma_theta_constant_baseline": (
        E,
        [
            ("mu0 = w @ self.err_mean", "mu0 = 0.0 * (w @ self.err_mean)"),
            (
                "sigma0 = np.sqrt(np.maximum(((w @ self.err_cov) * w).sum(1), 0.0))",
                "sigma0 = np.full(len(w), 1e-3)",
            ),
        ],
        ["tests/test_estimator.py", "tests/test_expectations.py"],
    ),
    "ci_50_percent_basic": (
        ST,
        [
            ("confidence_level=confidence,", "confidence_level=0.5,"),
            ("method=method,", 'method="basic",'),
        ],
        ["tests/test_stats.py", "tests/test_expectations.py"],
    ),
    "representative_sign_flip_p_constant": (
        FX,
        [
            (
                'out["p_value"] = sign_flip_pvalue(s_all, rng=config_rng(seed, "representative"))',
                'out["p_value"] = 1e-5',
            )
        ],
        ["tests/test_effects.py"],
    ),
    "representative_blocked_anova_p_constant": (
        FX,
        [
            (
                'out["p_value_anova"] = anova_interaction_p('
                'pd.concat(longs), block="configuration_id")',
                'out["p_value_anova"] = 1e-5',
            )
        ],
        ["tests/test_effects.py"],
    ),
    "configuration_anova_p_constant": (
        FX,
        [("p_value_anova=anova_interaction_p(long),", "p_value_anova=0.01,")],
        ["tests/test_effects.py"],
    ),
    "gravity_restore_noop": (
        SS,
        [
            (
                "    def restore(self):\n        self.model.opt.gravity[:] = self._g0",
                "    def restore(self):\n        pass",
            )
        ],
        ["tests/test_stressors.py"],
    ),
    "friction_cumulative": (
        SS,
        [
            (
                "self.model.geom_friction[:, 0] = self._friction0 * self.scale",
                "self.model.geom_friction[:, 0] *= self.scale",
            ),
            (
                "    def restore(self):\n        self.model.geom_friction[:, 0] = self._friction0",
                "    def restore(self):\n        pass",
            ),
        ],
        ["tests/test_stressors.py"],
    ),
    "gear_cumulative": (
        SS,
        [
            (
                "self.model.actuator_gear[self.idx, 0] = self._gear0 * self.scale",
                "self.model.actuator_gear[self.idx, 0] *= self.scale",
            ),
            (
                "    def restore(self):\n"
                "        self.model.actuator_gear[self.idx, 0] = self._gear0",
                "    def restore(self):\n        pass",
            ),
        ],
        ["tests/test_stressors.py"],
    ),
    "resume_without_weights": (
        TR,
        [
            ('self.agent.actor.load_state_dict(state["actor"])', "pass"),
            ('self.agent.critic.load_state_dict(state["critic"])', "pass"),
        ],
        RESUME_TESTS,
    ),
    "resume_without_optimizer": (
        TR,
        [('self.optim.load_state_dict(state["optim"])', "pass")],
        RESUME_TESTS,
    ),
    "resume_without_reward_scaler": (
        TR,
        [('self.reward_scaler.load_state_dict(state["reward_scaler"])', "pass")],
        RESUME_TESTS,
    ),
    "resume_without_rng": (
        TR,
        [
            ('self.generator.set_state(state["generator"])', "pass"),
            ('torch.set_rng_state(state["torch_rng"])', "pass"),
        ],
        RESUME_TESTS,
    ),
    "evaluate_every_env_is_c1": (
        EB,
        [
            (
                "self.envs = [make_env(cfg.env, st, c) for c, _ in self.jobs]",
                'self.envs = [make_env(cfg.env, st, "C1") for c, _ in self.jobs]',
            )
        ],
        ["tests/test_evaluate.py", "-k", "diverges_from_c1"],
    ),
    "stochastic_evaluation_unpaired_noise": (
        DR,
        [("seeds=b.seeds())", "seeds=None)")],
        ["tests/test_evaluate.py", "-k", "stochastic_evaluation"],
    ),
    "obs_norm_merge_drops_the_mean_shift": (
        NO,
        [("+ delta**2 * count * b_count / tot", "")],
        ["tests/test_normalizers.py"],
    ),
    "policy_runner_drops_recurrent_state": (
        RO,
        [
            (
                "action, self.state = self.fast(obs_t, self.is_init, self.state)",
                "action, _ = self.fast(obs_t, self.is_init, self.state)",
            ),
            ('self.state = {k: td["next", k] for k in self.state}', "pass"),
        ],
        ["tests/test_rollout.py"],
    ),
    "policy_runner_ignores_reset": (
        RO,
        [("self.is_init[torch.as_tensor(envs)] = True", "pass")],
        ["tests/test_rollout.py"],
    ),
}


def plant(work: Path, file: str, edits) -> None:
    path = work / file
    text = path.read_text()
    for old, new in edits:
        if text.count(old) != 1:
            raise SystemExit(
                f"planted_bugs.py: error: {file} holds {text.count(old)} copies of {old!r} "
                "(expected 1)"
            )
        text = text.replace(old, new)
    path.write_text(text)


def run_bug(name: str) -> dict:
    """``name`` planted and its tests run; ``control`` = the same tests with nothing planted."""
    file, edits, tests = BUGS[name] if name != "control" else (None, [], _all_tests())
    with tempfile.TemporaryDirectory(prefix="epistrap_bug_") as tmp:
        work = Path(tmp)
        _copy_tree(work)
        if file:
            plant(work, file, edits)
        t0 = time.time()
        res = subprocess.run(
            [sys.executable, "-m", "pytest", "-x", "-q", "-rfE", "-p", "no:cacheprovider", *tests],
            cwd=work,
            capture_output=True,
            text=True,
        )
    failed = re.findall(r"^(?:FAILED|ERROR) (\S+)", res.stdout, flags=re.M)
    return {
        "file": file,
        "tests": tests,
        "returncode": res.returncode,
        "caught": res.returncode != 0 and bool(failed),
        "failing_test": failed[0] if failed else None,
        "seconds": round(time.time() - t0, 1),
    }


def _all_tests() -> list:
    return sorted({t for _, _, tests in BUGS.values() for t in tests if t.startswith("tests/")})


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("bugs", nargs="*", help="bug names (default: all)")
    p.add_argument(
        "--out", type=Path, default=ROOT / "benchmarks" / "results" / "planted_bugs.json"
    )
    a = p.parse_args(argv)
    bad = [b for b in a.bugs if b not in BUGS]
    if bad:
        print(
            f"planted_bugs.py: error: unknown bug {bad[0]!r}; expected one of {', '.join(BUGS)}",
            file=sys.stderr,
        )
        return 2
    results = json.loads(a.out.read_text()) if a.out.is_file() and a.bugs else {}
    control = run_bug("control")  # the unmodified copy must pass, or a "caught" bug means nothing
    if control["returncode"] != 0:
        print(
            f"planted_bugs.py: error: the unmodified tests fail ({control['failing_test']})",
            file=sys.stderr,
        )
        return 1
    print(
        f"control (nothing planted): {len(_all_tests())} test files pass "
        f"({control['seconds']:.0f} s)"
    )
    for name in a.bugs or list(BUGS):
        r = results[name] = run_bug(name)
        print(
            f"{name}: {'caught by ' + r['failing_test'] if r['caught'] else 'NOT CAUGHT'} "
            f"({r['seconds']:.0f} s)"
        )
    a.out.parent.mkdir(parents=True, exist_ok=True)
    a.out.write_text(json.dumps(results, indent=2))
    return 0 if all(r["caught"] for r in results.values()) else 1


if __name__ == "__main__":
    sys.exit(main())
