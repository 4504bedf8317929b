"""The documentation's text against the code and the tree: algorithm versions, CLI flags,
file paths, relative links, the `rodfall.*` names they give and generated tables.

Every check is a function of a page's text, so each is also tried on a made-up page that
must fail it (a check that cannot fail checks nothing). The pages: README.md,
docs/**/*.md, the tutorials, validation/README.md, benchmarks/README.md (CHANGELOG.md is
history: it may name flags and files that no longer exist).
"""

from __future__ import annotations

import glob
import importlib
import itertools
import re
import sys
from pathlib import Path

import click
import pytest

import rodfall
from rodfall.cli import main as cli_main

ROOT = Path(__file__).resolve().parents[2]
PAGE_GLOBS = ("README.md", "docs/**/*.md", "docs/tutorials/*.py", "validation/**/*.md",
              "benchmarks/README.md")
SKIP = ("docs/_build/", "docs/api/generated/", "docs/changelog.md")


def pages() -> list[Path]:
    found = {Path(p) for g in PAGE_GLOBS for p in glob.glob(str(ROOT / g), recursive=True)}
    return sorted(p for p in found if not str(p.relative_to(ROOT)).startswith(SKIP))


def rel(path: Path) -> str:
    return str(path.relative_to(ROOT))


# --- algorithm versions ------------------------------------------------------------------

CURRENT_WORDS = re.compile(r"\b(today|current(ly)?|now|installed|ALGORITHM_VERSIONS)\b", re.I)
METHOD_VERSION = re.compile(r"\b(exact|verlet|fast)(?: version|\s*=|:)?\s+(\d+)\b")


def wrong_versions(text: str, versions: dict[str, int]) -> list[str]:
    """Sentences that call a method version current and name another number."""
    bad = []
    for sentence in re.split(r"(?<=[.;])\s+|\n\s*\n", text):
        if not CURRENT_WORDS.search(sentence):
            continue
        for method, number in METHOD_VERSION.findall(sentence):
            if int(number) != versions[method]:
                bad.append(f"{method} {number} (current {versions[method]}): "
                           f"{' '.join(sentence.split())[:120]}")
        # "algorithm versions 1/1/8" (exact/verlet/fast)
        for triple in re.findall(r"versions?\D{0,20}?(\d+)/(\d+)/(\d+)", sentence):
            if tuple(map(int, triple)) != tuple(versions[m] for m in ("exact", "verlet",
                                                                       "fast")):
                bad.append(f"{'/'.join(triple)}: {' '.join(sentence.split())[:120]}")
    return bad


def test_the_version_check_catches_an_old_version():
    v = {"exact": 2, "verlet": 2, "fast": 9}
    assert wrong_versions("The fast method (today fast 8) is validated.", v)
    assert wrong_versions("Current algorithm versions 1/1/8.", v)
    assert not wrong_versions("Today: exact 2, verlet 2, fast 9.", v)
    assert not wrong_versions("The exact-1 campaign (exact 1) is kept for comparison.", v)


def test_no_page_calls_an_old_algorithm_version_current():
    bad = {rel(p): b for p in pages()
           if (b := wrong_versions(p.read_text(), dict(rodfall.ALGORITHM_VERSIONS)))}
    assert not bad, bad


# --- CLI flags ---------------------------------------------------------------------------

def commands(group: click.Command = cli_main, path: tuple[str, ...] = ()
             ) -> dict[tuple[str, ...], click.Command]:
    out = {path: group}
    if isinstance(group, click.Group):
        for name, cmd in group.commands.items():
            out.update(commands(cmd, (*path, name)))
    return out


def flags(cmd: click.Command) -> set[str]:
    names = {"--help"}
    for p in cmd.params:
        if isinstance(p, click.Option):
            names.update(o for o in (*p.opts, *p.secondary_opts) if o.startswith("--"))
    return names


COMMANDS = commands()
# flags of the repository's scripts (scripts/*.sh, benchmarks/*.py, docs/_ext/*.py)
SCRIPT_FLAGS = {f for g in ("scripts/*.sh", "benchmarks/*.py", "docs/_ext/*.py")
                for p in ROOT.glob(g) for f in re.findall(r"--[a-z][a-z0-9-]*", p.read_text())}
ALL_FLAGS = set().union(*(flags(c) for c in COMMANDS.values()))
CODE = re.compile(r"```[^\n]*\n(.*?)```|`([^`\n]+)`", re.S)
FLAG = re.compile(r"(?<![\w-])--[a-zA-Z][a-zA-Z0-9-]*")


def command_lines(text: str) -> list[str]:
    """Every ``rodfall ...`` invocation in the page's code (blocks and spans), one line
    each (continued lines joined)."""
    out = []
    for block, span in CODE.findall(text):
        code = (block or span).replace("\\\n", " ")
        for line in code.splitlines():
            line = line.split("#", 1)[0] if block else line
            for m in re.finditer(r"\brodfall\s+([a-z].*?)(?=$|;|&&|\|)", line):
                out.append(m.group(1))
    return out


def bad_flags(text: str) -> list[str]:
    """Flags given to a ``rodfall`` command that the command does not have, and flags
    named anywhere in the page's code that no command has."""
    bad = []
    for line in command_lines(text):
        words = line.split()
        path: tuple[str, ...] = ()
        for w in words:
            if (*path, w) in COMMANDS:
                path = (*path, w)
            elif not w.startswith("-"):
                break
        if not path:
            continue
        own = flags(COMMANDS[path])
        for f in FLAG.findall(line):
            if f not in own:
                bad.append(f"rodfall {' '.join(path)} {f}")
    # flags the page's code gives other programs (`dask worker --nthreads 1`)
    other = {f for block, _ in CODE.findall(text) for line in block.splitlines()
             if not re.search(r"\brodfall\s", line) for f in FLAG.findall(line)}
    for _, span in CODE.findall(text):  # a flag on its own: `--lanes`, `--workers N`
        if span.startswith("--") and (f := FLAG.match(span)) and f.group(0) not in (
                ALL_FLAGS | SCRIPT_FLAGS | other):
            bad.append(f.group(0))
    return bad


def test_the_flag_check_catches_a_flag_that_does_not_exist():
    assert bad_flags("run `rodfall sweep run paper --out d --no-such-flag`")
    assert bad_flags("```bash\nrodfall figure 3 DIR --lanes\n```")  # a flag of another command
    assert bad_flags("with `--no-such-flag` set")
    assert not bad_flags("`rodfall sweep run paper --out runs/paper --workers 2`")


def test_every_flag_the_pages_give_a_command_exists():
    bad = {rel(p): b for p in pages() if (b := bad_flags(p.read_text()))}
    assert not bad, bad


def test_every_flag_of_every_command_is_documented():
    text = "\n".join(p.read_text() for p in pages())
    documented = set(FLAG.findall(text))
    # `rodfall run` takes every Params field as an option, documented as such
    assert "every Params field is an option" in (ROOT / "README.md").read_text()
    fields = set(rodfall.Params.__dataclass_fields__)
    missing = []
    for path, cmd in COMMANDS.items():
        for p in cmd.params:
            if not isinstance(p, click.Option) or p.hidden:
                continue
            if path == ("run",) and p.name in fields:
                continue
            names = [o for o in (*p.opts, *p.secondary_opts) if o.startswith("--")]
            if names and not documented.intersection(names) and "--version" not in names:
                missing.append(f"rodfall {' '.join(path)} {'/'.join(names)}")
    assert not missing, f"flags named on no page: {missing}"


# --- file paths --------------------------------------------------------------------------

TOP = ("src/", "tests/", "docs/", "benchmarks/", "validation/", "scripts/", "campaigns/",
       ".ci/")
PATH = re.compile(r"(?<![\w./:-])((?:" + "|".join(map(re.escape, TOP)) + r")[\w./*{},@-]*[\w*}])")


DOTTED = re.compile(r"(?<![\w./-])rodfall(?:\.[A-Za-z_]\w*)+")


def _resolves(name: str) -> bool:
    parts = name.split(".")
    for k in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:k]))
        except ImportError:
            continue
        for attr in parts[k:]:
            if not hasattr(obj, attr):
                return False
            obj = getattr(obj, attr)
        return True
    return False


def unresolved_names(text: str) -> list[str]:
    """Dotted ``rodfall.module.name`` references of a page that do not import: a module
    moved or a function renamed."""
    return sorted({m.group(0) for m in DOTTED.finditer(text) if not _resolves(m.group(0))})


def test_the_name_check_catches_a_moved_function():
    assert unresolved_names("`rodfall.engine.run_obstacles(params, seed)`") == [
        "rodfall.engine.run_obstacles"]
    assert not unresolved_names("`rodfall.start.run_obstacles(p, seed)`, rodfall-demo/")


def test_every_rodfall_name_the_pages_give_resolves():
    bad = {rel(p): names for p in pages() if (names := unresolved_names(p.read_text()))}
    assert not bad, f"names that do not import: {bad}"


def expand(pattern: str) -> list[str]:
    """``a{b,c}d`` -> ``abd``, ``acd``."""
    m = re.search(r"\{([^{}]*)\}", pattern)
    if not m:
        return [pattern]
    return list(itertools.chain.from_iterable(
        expand(pattern[:m.start()] + alt + pattern[m.end():]) for alt in m.group(1).split(",")))


def missing_paths(text: str, root: Path = ROOT) -> list[str]:
    """Repository paths named in the page's code that are not in the tree (globs must
    match something)."""
    bad = []
    # what a command on the page writes need not exist yet: the target of an output
    # option, and the last argument of `rodfall sweep export`
    code_all = "\n".join(block or span for block, span in CODE.findall(text))
    outputs = set(re.findall(r"(?:--out|--json|--write|--figure|-o)[ =](\S+)", code_all))
    outputs |= {m.split()[-1] for m in re.findall(r"sweep export [^\n#`]+", code_all)}
    for block, span in CODE.findall(text):
        code = block or span
        for token in PATH.findall(code):
            if token in outputs:
                continue
            token = token.rstrip(".,")
            if "@" in token or "<" in token or token.startswith("docs/_build"):
                continue
            for one in expand(token):
                if not (glob.glob(str(root / one)) or (root / one).exists()):
                    bad.append(one)
    return bad


def test_the_path_check_catches_a_missing_file():
    assert missing_paths("see `benchmarks/results/nothing-here.json`")
    assert missing_paths("```\nrodfall figure 3 validation/paper/{paper-exact2,gone}.h5\n```")
    assert not missing_paths("see `validation/paper/paper-{exact2,fast}.h5` and `src/rodfall/`")
    assert not missing_paths("```\nrodfall sweep export DIR validation/new.h5\n"
                             "python benchmarks/convergence.py X --json validation/new.json\n```")


def test_every_repository_path_the_pages_name_exists():
    bad = {rel(p): b for p in pages() if (b := missing_paths(p.read_text()))}
    assert not bad, bad


# --- relative links ----------------------------------------------------------------------

LINK = re.compile(r"(?<!!)\[[^\]]*\]\(([^)\s]+)\)|!\[[^\]]*\]\(([^)\s]+)\)")


def github_anchor(heading: str) -> str:
    """The id GitHub gives a Markdown heading."""
    text = re.sub(r"[`*_]", "", heading.strip().lower())
    return re.sub(r"[^\w\- ]", "", text).replace(" ", "-")


def anchors(path: Path) -> set[str]:
    text = re.sub(r"```.*?```", "", path.read_text(), flags=re.S)
    return ({github_anchor(h) for h in re.findall(r"^#{1,6}\s+(.*)$", text, re.M)}
            | set(re.findall(r"^\(([\w-]+)\)=\s*$", text, re.M)))  # MyST targets


def broken_links(page: Path) -> list[str]:
    """Relative links of a Markdown page that do not resolve in the repository as GitHub
    resolves them (relative to the page; anchors must be headings of the target)."""
    bad = []
    text = re.sub(r"```.*?```", "", page.read_text(), flags=re.S)
    for target in (a or b for a, b in LINK.findall(text)):
        if re.match(r"[a-z]+:", target) or target.startswith("{"):
            continue
        file, _, anchor = target.partition("#")
        dest = (page.parent / file).resolve() if file else page
        if not dest.exists() or (anchor and dest.suffix == ".md"
                                 and anchor not in anchors(dest)):
            bad.append(target)
    return bad


def test_the_link_check_catches_a_broken_link(tmp_path):
    page = tmp_path / "p.md"
    (tmp_path / "there.md").write_text("# Title\n\n## A section\n")
    page.write_text("[ok](there.md) [ok](there.md#a-section) [bad](gone.md) "
                    "[bad](there.md#no-such) [web](https://example.org)")
    assert broken_links(page) == ["gone.md", "there.md#no-such"]


def test_every_relative_link_resolves_on_github():
    bad = {rel(p): b for p in pages() if p.suffix == ".md" and (b := broken_links(p))}
    assert not bad, bad


# --- generated tables --------------------------------------------------------------------

def test_every_generated_table_matches_the_committed_data():
    sys.path.insert(0, str(ROOT / "docs" / "_ext"))
    try:
        import generated
    finally:
        sys.path.pop(0)
    assert any(generated.BLOCK.search(p.read_text()) for p in generated.pages())
    assert not generated.stale(), "run python docs/_ext/generated.py"


@pytest.mark.parametrize("page", ["README.md"])
def test_the_readme_is_short_and_has_no_dates(page):
    text = (ROOT / page).read_text()
    assert len(text.splitlines()) <= 160
    assert not re.search(r"\b20\d\d-\d\d-\d\d\b", text)


def unindexed_scripts(readme: str, scripts: list[str]) -> list[str]:
    """The benchmark scripts a README does not link (``[`name.py`](name.py)``)."""
    return [s for s in scripts if f"]({s})" not in readme]


def test_the_index_check_catches_a_script_left_out():
    assert unindexed_scripts("[`a.py`](a.py)", ["a.py", "b.py"]) == ["b.py"]


def test_every_benchmark_script_is_in_the_benchmarks_index():
    scripts = sorted(p.name for p in (ROOT / "benchmarks").glob("*.py"))
    assert scripts
    readme = (ROOT / "benchmarks" / "README.md").read_text()
    assert not unindexed_scripts(readme, scripts), "name it in benchmarks/README.md"
