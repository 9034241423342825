"""The docs say what the code does (README.md and docs/*.md).

- every ``epistrap ...`` command in a fenced code block parses: the Hydra commands (train,
  evaluate, calibrate, multirun) compose their config in-process with Hydra's compose API, the
  others (``analyze``, anything argparse) parse their arguments with their own parser;
- every repository path they name in backticks or links exists (and every ``path.py::name``
  defines that name, every link's ``#anchor`` is a heading of its target);
- the import table of docs/architecture.md is the package's real imports, both directions;
- the README keeps the setup and test commands CI runs, and links every docs page.

A failure names the file and line of the doc that drifted.
"""

from __future__ import annotations

import argparse
import ast
import contextlib
import io
import re
import shlex
import subprocess
from collections import OrderedDict
from pathlib import Path

import pytest
from hydra import compose, initialize_config_dir
from hydra.core.global_hydra import GlobalHydra
from omegaconf import OmegaConf

import epistrap.config
import epistrap.paths

ROOT = Path(__file__).resolve().parents[1]
PKG = ROOT / "epistrap"
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
HYDRA_COMMANDS = {
    "train": "train",
    "evaluate": "evaluate",
    "calibrate": "calibrate",
    "train-belief": "train_belief",
}

#: placeholders a command needs replaced before it can be composed, and with what
PLACEHOLDERS = {
    # `epistrap evaluate -cd DIR regime=calibrated`: DIR is where `epistrap calibrate` wrote
    # regime/calibrated.yaml; the shipped agent's folder holds one
    "DIR": str(epistrap.paths.agent_dir(epistrap.paths.DEFAULT_AGENT)),
}
#: what is not checked, and why (everything else in a fenced block is)
SKIPPED = {
    "hydra.* and hydra/... overrides": "Hydra's run/sweep/launcher settings, not the task config "
    "(hydra.run.dir, hydra.sweep.dir=DIR, hydra/launcher=submitit_slurm, hydra.launcher.*)",
    "multirun comma lists": "a sweep axis: its first value is composed, as for the first job",
    "lines that are comments": "e.g. `# = per variant: epistrap multirun [sweep=mild] ...`, "
    "a description, not a command line",
    "console output": "in ```console blocks only the `$ ` lines are commands",
    "elided commands": "an inline `epistrap ...` with … or ... in it (e.g. `epistrap train … "
    "resume=PATH/checkpoint.pt`), or a usage line such as `epistrap analyze SWEEP_DIR`'s "
    "`[overrides]`",
    "output paths": "the value of --out, hydra.run.dir=, hydra.sweep.dir= in a code span is where "
    "a command writes (benchmarks/results/lc_fused_32x64 was a run dir, not committed)",
    "elided paths": "a path with … or ... in it",
}
#: the value of these is where a command writes, not a path it reads
OUTPUT_FLAGS = ("--out", "-o", "hydra.run.dir", "hydra.sweep.dir")
#: a repository path in backticks starts with one of these
REPO_PREFIXES = ("epistrap/", "conf/", "benchmarks/", "tests/", "docs/", "notebooks/")
#: `agents/x.py` etc. (the docs' shorthand inside the package) resolve under epistrap/
SHORTHAND = re.compile(
    r"^(agents|analysis|commands|envs|evaluation|kappa|regime|sweep|utils)/[\w/]+\.py$"
)


# ------------------------------------------------------------------ markdown, read plainly
def _blocks(path: Path):
    """(info string, first line number, lines) of every fenced block; and the lines outside."""
    blocks, outside, cur = [], [], None
    for n, line in enumerate(path.read_text().splitlines(), 1):
        if line.lstrip().startswith("```"):
            if cur is None:
                cur = (line.strip()[3:].strip(), n + 1, [])
            else:
                blocks.append(cur)
                cur = None
            continue
        if cur is None:
            outside.append((n, line))
        else:
            cur[2].append(line)
    assert cur is None, f"{path.name}: unclosed code fence"
    return blocks, outside


def _commands(path: Path):
    """(line, argv) of every `epistrap ...` command line in a fenced shell block."""
    out = []
    for info, start, lines in _blocks(path)[0]:
        if info not in ("bash", "sh", "shell", "console", ""):
            continue
        joined, first = [], None  # backslash continuations joined
        for i, line in enumerate(lines):
            if first is None:
                first = start + i
            if line.rstrip().endswith("\\"):
                joined.append(line.rstrip()[:-1])
                continue
            joined.append(line)
            text, n = " ".join(joined).strip(), first
            joined, first = [], None
            if info == "console":
                if not text.startswith("$ "):
                    continue
                text = text[2:]
            if text.startswith("epistrap ") or text == "epistrap":
                out.append((n, shlex.split(text, comments=True)[1:]))
    return out


def _inline_commands(path: Path):
    """(line, argv) of `epistrap CMD ...` in inline code spans (prose), elided ones left out."""
    from epistrap.commands import COMMANDS

    out = []
    for n, span in _spans_and_links(path)[0]:
        words = span.split()
        if len(words) > 2 and words[0] == "epistrap" and words[1] in COMMANDS:  # not a mention
            usage = any(re.match(r"^\[[-\w ]+\]$", w) for w in words)  # `[overrides]`
            if "…" not in span and "..." not in span and not usage:
                out.append((n, shlex.split(span)[1:]))
    return out


def _all_commands():
    cmds = [(p, n, argv) for p in DOCS for n, argv in [*_commands(p), *_inline_commands(p)]]
    assert len(cmds) >= 30, f"only {len(cmds)} epistrap commands found in the docs"
    return cmds


# ------------------------------------------------------------------ (a) commands parse
@pytest.fixture(scope="module")
def hydra_ctx():
    epistrap.config.register_configs()
    GlobalHydra.instance().clear()
    with initialize_config_dir(config_dir=str(epistrap.paths.conf_dir()), version_base="1.3"):
        yield
    GlobalHydra.instance().clear()


def _first_of_list(value: str) -> str:
    if "," in value and not re.search(r"[\[\]{}()'\"]", value):
        return value.split(",")[0]
    return value


def _hydra_overrides(cmd: str, argv: list[str]) -> tuple[str, list[str]]:
    """config name and task overrides of `epistrap CMD ARGV`, hydra.* left out, placeholders
    replaced, multirun's grid reduced to its first job."""
    overrides, i = [], 0
    while i < len(argv):
        a = argv[i]
        if a in ("-cd", "--config-dir"):
            d = PLACEHOLDERS.get(argv[i + 1], argv[i + 1])
            overrides.append(f"hydra.searchpath=[file://{Path(d).resolve()}]")
            i += 2
            continue
        if cmd == "multirun" and a == "--no-analyze":  # multirun's own flag, not Hydra's
            i += 1
            continue
        assert not a.startswith("-"), f"unexpected flag {a!r}"
        if not (a.startswith("hydra.") or a.startswith("hydra/")):
            overrides.append(a)
        i += 1
    if cmd != "multirun":
        return HYDRA_COMMANDS[cmd], overrides
    # multirun = the evaluate task over the sweep's grid (conf/sweep/NAME.yaml), which
    # command-line overrides of the same key replace (as epistrap.sweep.plan does)
    name = "paper"
    rest = []
    for o in overrides:
        m = re.match(r"^\+{0,2}sweep=(.*)$", o)
        if m:
            name = m.group(1)
        else:
            rest.append(o)
    sweep = OmegaConf.load(epistrap.paths.conf_dir() / "sweep" / f"{name}.yaml")
    params = OmegaConf.to_container(sweep.hydra.sweeper.params) or {}
    grid: OrderedDict[str, str] = OrderedDict(
        (str(k).lstrip("+~"), f"{k}={_first_of_list(str(v))}") for k, v in params.items()
    )
    grid["sweep"] = f"+sweep={name}"
    for o in rest:
        if o.startswith("hydra.searchpath="):
            grid[o] = o
            continue
        key, _, value = o.partition("=")
        bare = key.lstrip("+~")
        prefix = grid[bare].split("=", 1)[0] if bare in grid else key
        grid[bare] = f"{prefix}={_first_of_list(value)}"
    return "evaluate", list(grid.values())


class _Parsed(Exception):
    pass


def _argparse_only(main, argv: list[str] | None) -> bool:
    """Run a command's ``main(["--help"])``, then ``main(argv)`` up to its argparse parse only
    (``argv`` None: --help only). True if argparse parsed, False if the command parsed nothing
    with argparse (then only its --help is checked)."""
    seen = []
    original = argparse.ArgumentParser.parse_args

    def parse(self, args=None, namespace=None):
        seen.append(self)
        raise _Parsed(original(self, args, namespace))  # argparse's own errors exit first

    argparse.ArgumentParser.parse_args = parse
    try:
        with contextlib.redirect_stdout(io.StringIO()):
            try:
                main(["--help"])
            except SystemExit as e:
                assert e.code in (0, None), f"--help exits with {e.code}"
            except _Parsed:
                pass
        if not seen or argv is None:
            return bool(seen)
        try:
            main(argv)
        except _Parsed:
            return True
        except SystemExit as e:  # argparse's own error exit
            raise AssertionError(f"argparse rejected {argv}: exit {e.code}") from None
        raise AssertionError("the command ran without parsing its arguments")
    finally:
        argparse.ArgumentParser.parse_args = original


def test_every_epistrap_command_in_the_docs_parses(hydra_ctx):
    import importlib

    from epistrap.commands import COMMANDS

    failures, checked = [], {"hydra": 0, "argparse": 0, "help only": 0}
    for path, n, argv in _all_commands():
        where = f"{path.relative_to(ROOT)}:{n}: epistrap {' '.join(argv)}"
        if not argv or argv[0] in ("-h", "--help", "-V", "--version"):
            from epistrap.cli import main as cli

            with contextlib.redirect_stdout(io.StringIO()), pytest.raises(SystemExit) as e:
                cli(argv or ["--help"])
                raise SystemExit(0)  # --version returns
            assert e.value.code in (0, None), where
            continue
        cmd, rest = argv[0], argv[1:]
        if cmd not in COMMANDS:
            failures.append(f"{where}\n    unknown command {cmd!r}")
            continue
        try:
            if cmd in HYDRA_COMMANDS or cmd == "multirun":
                if any(a in ("-h", "--help") for a in rest):
                    continue
                name, overrides = _hydra_overrides(cmd, rest)
                compose(config_name=name, overrides=overrides)
                checked["hydra"] += 1
            else:
                main = importlib.import_module(f"epistrap.commands.{cmd}").main
                if any(a in ("-h", "--help") for a in rest):
                    rest = None  # its --help only
                checked["argparse" if _argparse_only(main, rest) else "help only"] += 1
        except Exception as e:  # noqa: BLE001 - every failure is reported with its doc line
            failures.append(f"{where}\n    {type(e).__name__}: {str(e).splitlines()[0]}")
    assert not failures, "doc commands that do not parse:\n" + "\n".join(failures)
    assert checked["hydra"] >= 40 and checked["argparse"] >= 5, checked


def test_the_command_extraction_sees_continuations_and_console_prompts(tmp_path):
    doc = tmp_path / "x.md"
    doc.write_text(
        "```bash\nepistrap train a=1 \\\n    b=2   # comment\npip install x\n```\n"
        "```console\n$ epistrap evaluate c=3\nepistrap evaluate: output line\n```\n"
        "```python\nepistrap = 1\n```\n"
    )
    assert _commands(doc) == [(2, ["train", "a=1", "b=2"]), (7, ["evaluate", "c=3"])]


def test_multirun_grids_reduce_to_their_first_job():
    name, ovs = _hydra_overrides(
        "multirun", ["+observation=mask1,mask2", "seed=0,1", "hydra.launcher.n_jobs=2"]
    )
    assert name == "evaluate"
    assert ovs == [
        "+stressor=combined",
        "+observation=mask1",
        "+dynamics=delay1",
        "seed=0",
        "+sweep=paper",
    ]


# ------------------------------------------------------------------ (b) paths exist
def _spans_and_links(path: Path):
    """(line, text) of inline code spans, (line, target) of links, outside fenced blocks."""
    spans, links = [], []
    for n, line in _blocks(path)[1]:
        for m in re.finditer(r"(`+)(.+?)\1", line):
            spans.append((n, m.group(2).strip()))
        bare = re.sub(r"(`+).+?\1", "", line)
        for m in re.finditer(r"\]\(([^)\s]+)\)", bare):
            links.append((n, m.group(1)))
    return spans, links


def _expand_braces(token: str) -> list[str]:
    m = re.search(r"\{([^{}]*)\}", token)
    if not m:
        return [token]
    return [
        t
        for alt in m.group(1).split(",")
        for t in _expand_braces(token[: m.start()] + alt + token[m.end() :])
    ]


def _repo_paths(span: str):
    """Repository paths named in one code span (a path, or a command line naming some)."""
    prev = ""
    for tok in span.split():
        prev, flag = tok, prev
        if flag in OUTPUT_FLAGS or tok.split("=", 1)[0] in OUTPUT_FLAGS:
            continue  # where a command writes: need not exist before it runs
        tok = tok.split("=", 1)[1] if re.match(r"^[\w.+~-]+=", tok) else tok
        tok = tok.strip("()[],;:\"'")
        if SHORTHAND.match(tok.split("::")[0]):
            tok = "epistrap/" + tok
        if not tok.startswith(REPO_PREFIXES) or re.match(r"^epistrap/[A-Z<]", tok):
            continue  # not a path, or a gymnasium id (epistrap/Walker2d-C4-v0)
        if "…" in tok or "..." in tok:
            continue  # an elided path
        yield tok


def _defines(py: Path, dotted: str) -> bool:
    """``name`` or ``Class.name`` is defined (def, class or assignment) in ``py``."""
    body = ast.parse(py.read_text()).body
    for part in dotted.split("."):
        found = None
        for node in body:
            names = []
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
                names = [node.name]
            elif isinstance(node, ast.Assign):
                names = [t.id for t in node.targets if isinstance(t, ast.Name)]
            elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
                names = [node.target.id]
            if part in names:
                found = node
        if found is None:
            return False
        body = getattr(found, "body", [])
    return True


def _slug(heading: str) -> str:
    """GitHub's anchor of a heading: lower case, punctuation dropped, spaces -> hyphens."""
    text = re.sub(r"`", "", heading.strip().lower())
    return re.sub(r"[^\w\- ]", "", text).replace(" ", "-")


def _anchors(path: Path) -> set[str]:
    return {_slug(line.lstrip("#")) for _, line in _blocks(path)[1] if re.match(r"^#{1,6} ", line)}


def _check_path(tok: str) -> str | None:
    """None if ``tok`` names something that exists, else why not."""
    path, _, symbol = tok.partition("::")
    path = re.sub(r"<[^>]*>", "*", path)
    for p in _expand_braces(path):
        if "*" in p:
            if not list(ROOT.glob(p.rstrip("/"))):
                return f"no file matches {p}"
            continue
        f = ROOT / p
        if not (f.exists() or f.is_symlink()):
            return f"{p} does not exist"
        if symbol and f.suffix == ".py" and not _defines(f, symbol.split("[")[0]):
            return f"{p} defines no {symbol}"
    return None


@pytest.mark.parametrize("doc", DOCS, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_repository_path_and_link_in_the_docs_exists(doc):
    spans, links = _spans_and_links(doc)
    failures, checked = [], 0
    for n, span in spans:
        for tok in _repo_paths(span):
            checked += 1
            why = _check_path(tok)
            if why:
                failures.append(f"{doc.relative_to(ROOT)}:{n}: `{span}`: {why}")
    for n, target in links:
        if re.match(r"^[a-z]+:", target):
            continue  # http(s), mailto
        checked += 1
        file, _, anchor = target.partition("#")
        f = (doc.parent / file).resolve() if file else doc
        if ROOT not in f.parents and f != ROOT:
            failures.append(f"{doc.relative_to(ROOT)}:{n}: ({target}) leaves the repository")
        elif not f.exists():
            failures.append(f"{doc.relative_to(ROOT)}:{n}: ({target}): {f} does not exist")
        elif anchor and f.suffix == ".md" and anchor not in _anchors(f):
            failures.append(f"{doc.relative_to(ROOT)}:{n}: ({target}): no heading #{anchor}")
    assert not failures, "\n".join(failures)
    if doc.name in ("README.md", "architecture.md"):
        assert checked >= 10


def test_the_path_check_fails_on_what_is_missing():
    assert _check_path("epistrap/rl/fused.py::FusedPPOLoss") is None
    assert _check_path("epistrap/rl/fused.py::ClipPPOLoss") is not None
    assert _check_path("conf/env/*.yaml") is None
    assert _check_path("conf/env/*.yml") is not None
    assert _check_path("benchmarks/nope.py") is not None
    assert list(
        _repo_paths("python benchmarks/x.py --out benchmarks/y tests/z.py epistrap/Walker2d-C4-v0")
    ) == ["benchmarks/x.py", "tests/z.py"]
    assert _slug("Cost of κ") == "cost-of-κ"
    assert _slug("Reference agents (`checkpoint=a|b`)") == "reference-agents-checkpointab"


# ------------------------------------------------------------------ (c) the import table
def _package_files() -> list[Path]:
    """The package's tracked .py files (the committed package, not someone's scratch file);
    every .py file when this is not a git checkout."""
    try:
        out = subprocess.run(
            ["git", "ls-files", "-z", "--", "epistrap"],
            cwd=ROOT,
            capture_output=True,
            text=True,
            timeout=30,
            check=True,
        ).stdout
        files = [ROOT / f for f in out.split("\0") if f.endswith(".py")]
    except (OSError, subprocess.SubprocessError):
        files = []
    return sorted(f for f in files if f.is_file()) or sorted(PKG.rglob("*.py"))


def _unit(parts: list[str], units: set[str]) -> str | None:
    """``epistrap.a.b`` -> the top-level unit ``a`` (``__init__`` for the package itself)."""
    if not parts or parts[0] != "epistrap":
        return None
    return parts[1] if len(parts) > 1 and parts[1] in units else "__init__"


def code_imports() -> dict[str, set[str]]:
    """top-level subpackage / module of epistrap -> the others it imports (any of its files,
    module level or inside a function, absolute or relative imports)."""
    files = _package_files()
    units = {f.relative_to(PKG).parts[0].removesuffix(".py") for f in files}
    graph: dict[str, set[str]] = {u: set() for u in units}
    for f in files:
        rel = f.relative_to(PKG)
        me = rel.parts[0].removesuffix(".py")
        package = ["epistrap", *rel.parts[:-1]]
        for node in ast.walk(ast.parse(f.read_text())):
            targets = []
            if isinstance(node, ast.Import):
                targets = [a.name.split(".") for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = package[: len(package) - node.level + 1] if node.level else []
                mod = base + (node.module.split(".") if node.module else [])
                if mod == ["epistrap"]:  # from epistrap import sweep / __version__
                    targets = [["epistrap", a.name] for a in node.names]
                else:
                    targets = [mod]
            for t in targets:
                u = _unit(t, units)
                if u is not None and u != me:
                    graph[me].add(u)
    return graph


def doc_imports(path: Path = ROOT / "docs" / "architecture.md") -> dict[str, set[str]]:
    """The `| module | imports |` table of docs/architecture.md."""
    rows, in_table = {}, False
    for _, line in _blocks(path)[1]:
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if [c.lower() for c in cells] == ["module", "imports"]:
            in_table = True
            continue
        if in_table:
            if not line.strip().startswith("|"):
                break
            if set(cells[0]) <= set("-: "):
                continue
            mod = cells[0].strip("`")
            assert mod not in rows, f"two rows for {mod}"
            items = [c.strip().strip("`") for c in cells[1].split(",")]
            rows[mod] = {c for c in items if c and c not in ("—", "-", "nothing")}
    assert rows, "docs/architecture.md has no | module | imports | table"
    return rows


def _diff(code: dict, doc: dict) -> list[str]:
    out = []
    for m in sorted(set(code) | set(doc)):
        if m not in doc:
            out.append(f"missing row: | `{m}` | {', '.join(f'`{x}`' for x in sorted(code[m]))} |")
        elif m not in code:
            out.append(f"row {m}: no such subpackage or module in epistrap/")
        elif code[m] != doc[m]:
            extra, missing = sorted(doc[m] - code[m]), sorted(code[m] - doc[m])
            out.append(
                f"row {m}: the code also imports {missing or 'nothing more'}; "
                f"the table lists {extra or 'nothing else'} that the code does not import"
            )
    return out


def test_the_import_table_of_architecture_md_is_the_code():
    code, doc = code_imports(), doc_imports()
    assert {"policy", "rl", "envs", "kappa", "analysis", "commands"} <= set(code)
    problems = _diff(code, doc)
    assert not problems, "docs/architecture.md, 'Imports between subpackages':\n" + "\n".join(
        problems
    )


def package_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """A cycle of the subpackage graph (its path), or None: the allowed direction is the
    table's, which must be a partial order (a package never imports one that imports it)."""
    state: dict[str, int] = {}

    def visit(m, path):
        state[m] = 1
        for t in sorted(graph.get(m, ())):
            if state.get(t) == 1:
                return [*path[path.index(t) :], t] if t in path else [m, t]
            if t not in state and (found := visit(t, [*path, t])):
                return found
        state[m] = 2
        return None

    for m in sorted(graph):
        if m not in state and (found := visit(m, [m])):
            return found
    return None


def test_no_subpackage_imports_one_that_imports_it_back():
    code = code_imports()
    assert {"policy", "rl", "belief", "sweep", "commands"} <= set(code)
    cycle = package_cycle(code)
    assert cycle is None, " -> ".join(cycle)
    assert "rl" not in code["policy"] and "policy" not in code["belief"]  # the direction itself
    planted = {k: set(v) for k, v in code.items()}
    planted["belief"].add("policy")  # belief -> policy -> belief
    assert package_cycle(planted) is not None


def test_the_import_comparison_fails_both_ways():
    code = code_imports()
    doc = {k: set(v) for k, v in code.items()}
    doc["rl"].discard("kappa")
    doc["analysis"].add("policy")
    del doc["utils"]
    problems = _diff(code, doc)
    assert len(problems) == 3 and "utils" in problems[-1]


# ------------------------------------------------------------------ the README's contract
def test_readme_keeps_the_ci_commands_and_links_every_docs_page():
    text = (ROOT / "README.md").read_text()
    setup = '```bash\npython3 -m venv .venv && . .venv/bin/activate && pip install -e ".[dev]"\n```'
    assert re.search(r"^## Setup \(one command\)\n\n" + re.escape(setup), text, re.M)
    assert re.search(r"^## Tests\n\n" + re.escape("```bash\npython -m pytest -q\n```"), text, re.M)
    linked = {
        (ROOT / t.partition("#")[0]).resolve() for _, t in _spans_and_links(ROOT / "README.md")[1]
    }
    pages = sorted((ROOT / "docs").glob("*.md"))
    assert len(pages) >= 8
    assert [p.name for p in pages if p.resolve() not in linked] == []
    assert len(text.splitlines()) <= 320


def _table_rows(path: Path, heading: str) -> list[list[str]]:
    """The cells of the first table under the heading that starts with ``heading``."""
    rows, seen = [], False
    for _, line in _blocks(path)[1]:
        if line.startswith("#"):
            if seen and rows:
                break
            seen = line.lstrip("#").strip().startswith(heading)
        elif seen and line.startswith("|"):
            cells = [c.strip() for c in line.strip().strip("|").split("|")]
            if not set(cells[0]) <= set("-: "):
                rows.append(cells)
        elif seen and rows:
            break
    return rows[1:]  # without the header


def test_readme_lists_every_command_and_every_config_group_option():
    from epistrap.commands import COMMANDS

    readme = ROOT / "README.md"
    commands = [
        re.match(r"`epistrap ([\w-]+)", r[0]).group(1) for r in _table_rows(readme, "Commands")
    ]
    assert sorted(commands) == sorted(COMMANDS), "README 'Commands' table vs epistrap.commands"
    groups = {}
    for cells in _table_rows(readme, "Config groups"):
        group = cells[0].strip("`")
        groups[group] = {t for t in re.findall(r"`([^`]+)`", cells[1]) if not t.startswith("-")}
    conf = epistrap.paths.conf_dir()
    on_disk = {  # nested groups (suite/graded/easy.yaml) by their path in the group
        d.name: {p.relative_to(d).with_suffix("").as_posix() for p in d.rglob("*.yaml")}
        for d in conf.iterdir()
        if d.is_dir()
    }
    assert set(groups) == set(on_disk), "README 'Config groups' rows vs the folders of conf/"
    for g in sorted(groups):
        assert groups[g] == on_disk[g], f"README 'Config groups', {g}: {groups[g] ^ on_disk[g]}"


@pytest.mark.parametrize("page", sorted((ROOT / "docs").glob("*.md")), ids=lambda p: p.name)
def test_every_docs_page_opens_with_a_title_and_a_summary_paragraph(page):
    lines = page.read_text().splitlines()
    assert lines[0].startswith("# ")
    body = [ln for ln in lines[1:] if ln.strip()]
    assert body and not body[0].startswith(("#", "|", "```", "-", "!")), body[:1]
