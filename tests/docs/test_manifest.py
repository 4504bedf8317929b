"""validation/manifest.toml indexes every committed data file and every file under validation/."""

from __future__ import annotations

import re
import shlex
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
MANIFEST = ROOT / "validation" / "manifest.toml"
DATA_SUFFIXES = {".h5", ".hdf5", ".json", ".csv", ".parquet", ".npz", ".npy", ".txt", ".patch"}
# where data lives; elsewhere only the binary/tabular suffixes count (a .txt or .json
# under src/ or docs/ is text, not data)
DATA_DIRS = ("benchmarks/results/", "validation/", "src/rodfall/sweep/data/")
ANYWHERE = {".h5", ".hdf5", ".csv", ".parquet", ".npz", ".npy"}
SKIP = ("tests/", "docs/_build/", ".venv/", "runs/", "rodfall-demo/")
# kinds of entry: data (the default), and the campaign files, report scripts, generated
# reports and hand-written pages of validation/
KINDS = {"data", "campaign", "script", "report", "page"}


def _tree_files() -> list[str]:
    try:
        out = subprocess.run(["git", "ls-files", "--cached", "--others", "--exclude-standard"],
                             cwd=ROOT, capture_output=True, text=True, check=True).stdout
        files = [f for f in out.splitlines() if (ROOT / f).is_file()]
    except (OSError, subprocess.CalledProcessError):  # not a git checkout: walk it
        files = [str(p.relative_to(ROOT)) for p in ROOT.rglob("*")
                 if p.is_file() and not any(part.startswith(".") for part in p.parts)]
    return sorted(files)


def data_files() -> set[str]:
    found = set()
    for f in _tree_files():
        if f.startswith(SKIP):
            continue
        suffix = Path(f).suffix
        if suffix in ANYWHERE or (f.startswith(DATA_DIRS) and suffix in DATA_SUFFIXES):
            found.add(f)
    return found


@pytest.fixture(scope="module")
def manifest() -> dict:
    return tomllib.loads(MANIFEST.read_text())


def test_every_data_file_in_the_tree_has_one_entry(manifest):
    paths = [e["path"] for e in manifest["file"]]
    assert len(paths) == len(set(paths)), "a path listed twice"
    missing = sorted(data_files() - set(paths))
    assert not missing, f"data files without an entry in validation/manifest.toml: {missing}"


def validation_files() -> set[str]:
    """Every file under validation/ (campaign files, report scripts, pages, data) but the
    manifest itself."""
    return {f for f in _tree_files() if f.startswith("validation/")} - {"validation/manifest.toml"}


def test_every_file_under_validation_has_one_entry(manifest):
    missing = sorted(validation_files() - {e["path"] for e in manifest["file"]})
    assert not missing, f"files under validation/ without an entry in its manifest.toml: {missing}"


def test_every_entry_names_a_file_that_exists_and_says_what_made_it_and_what_reads_it(manifest):
    for e in manifest["file"]:
        assert (ROOT / e["path"]).is_file(), e["path"]
        assert e["made_by"].strip(), e["path"]
        assert e["backs"], e["path"]
        assert e["status"] == "current" or e["status"].startswith("superseded by "), e["path"]
        assert isinstance(e["algorithm_versions"], dict), e["path"]
        kind = e.get("kind", "data")
        assert kind in KINDS, f"{e['path']}: kind {kind!r} is none of {sorted(KINDS)}"
        if kind in ("data", "campaign") and not e["algorithm_versions"]:
            assert "installed_at" in e, f"{e['path']}: no versions recorded and no commit named"


def unlisted_products(manifest: dict) -> list[str]:
    """``campaign: data`` for each data entry whose made_by names a campaign file of
    validation/ that does not list it in its backs."""
    campaigns = {e["path"]: e for e in manifest["file"] if e.get("kind") == "campaign"}
    bad = []
    for e in manifest["file"]:
        if e.get("kind", "data") != "data":
            continue
        for path, c in campaigns.items():
            if re.search(rf"(?<![\w./-]){re.escape(path)}(?![\w.-])", e["made_by"]) \
                    and e["path"] not in c["backs"]:
                bad.append(f"{path}: {e['path']}")
    return bad


def test_a_campaign_backs_every_data_file_it_made(manifest):
    """The entry of a campaign file lists in its backs every data file made by it."""
    bad = unlisted_products(manifest)
    assert not bad, f"campaign entries whose backs leave out a data file that names them: {bad}"


def test_the_products_check_catches_an_unlisted_export():
    c = {"path": "validation/x/c.toml", "kind": "campaign", "backs": ["docs/x.md"]}
    d = {"path": "validation/x/c.h5", "made_by": "rodfall sweep run validation/x/c.toml --out D"}
    other = {"path": "validation/x/d.h5", "made_by": "rodfall sweep run validation/x/c.toml2"}
    assert unlisted_products({"file": [c, d, other]}) == ["validation/x/c.toml: validation/x/c.h5"]
    c["backs"].append("validation/x/c.h5")
    assert not unlisted_products({"file": [c, d, other]})


def test_the_campaign_files_and_scripts_an_entry_names_exist(manifest):
    for e in manifest["file"]:
        # PATH@COMMIT and COMMIT:PATH name a file of an earlier commit
        for m in re.finditer(r"(?<![\w./:<-])[\w./-]+\.(?:toml|py)\b(?!@)", e["made_by"]):
            assert (ROOT / m.group(0)).is_file(), f"{e['path']}: made_by names {m.group(0)}"


def test_removed_files_are_gone_and_name_the_commit_that_holds_them(manifest):
    gone = [(p, e["replaced_at"]) for e in manifest["file"] for p in e.get("replaces", [])]
    gone += [(p, r["at"]) for r in manifest.get("removed", []) for p in r["paths"]]
    assert gone
    for path, commit in gone:
        assert not (ROOT / path).exists(), f"{path} is listed as removed but is in the tree"
        assert re.fullmatch(r"[0-9a-f]{7,40}", commit), (path, commit)


def test_a_data_file_outside_the_manifest_is_found(monkeypatch):
    """The check itself: a new export under validation/ is data, a test fixture is not."""
    monkeypatch.setattr(sys.modules[__name__], "_tree_files", lambda: [
        "validation/new/x.h5", "tests/data/fixture.h5", "docs/index.md", "src/rodfall/a.py",
        "benchmarks/results/t.txt", "validation/README.md"])
    assert data_files() == {"validation/new/x.h5", "benchmarks/results/t.txt"}


def test_a_campaign_file_outside_the_manifest_is_found(monkeypatch):
    """The check itself: a campaign file or page under validation/ needs an entry too."""
    monkeypatch.setattr(sys.modules[__name__], "_tree_files", lambda: [
        "validation/new/c.toml", "validation/new/report.md", "validation/manifest.toml",
        "docs/index.md"])
    assert validation_files() == {"validation/new/c.toml", "validation/new/report.md"}


def sweep_runs(made_by: str) -> list[tuple[str, list[str]]]:
    """``(campaign, [--where ...])`` of each ``rodfall sweep run`` in a made_by text."""
    found = []
    for part in re.split(r";|\bthen\b", made_by):
        words = shlex.split(part)
        if words[:3] != ["rodfall", "sweep", "run"] or len(words) < 4:
            continue
        found.append((words[3], [words[i + 1] for i, w in enumerate(words[:-1])
                                 if w == "--where"]))
    return found


def test_sweep_runs_reads_the_selections_of_a_made_by():
    text = ("rodfall sweep run paper --where 'l<=300' --out a; rodfall sweep run c.toml --out b;"
            " then rodfall sweep export a b x.h5")
    assert sweep_runs(text) == [("paper", ["l<=300"]), ("c.toml", [])]


def export_runs(path: Path) -> set[tuple[str, int]]:
    """``(run_id, seed)`` of every run an export holds."""
    import h5py

    with h5py.File(path, "r") as f:
        ids = [x.decode() if isinstance(x, bytes) else str(x) for x in f["runs/run_id"][:]]
        return set(zip(ids, (int(s) for s in f["runs/seed"][:]), strict=True))


def test_the_parts_an_export_was_run_in_are_selections_with_its_run_ids(manifest):
    """An export made in parts selected with ``--where`` (no copy of the campaign's
    conditions): its made_by's ``rodfall sweep run`` commands plan together exactly the
    runs (run ids and seeds) the export holds, and each selection only runs of it."""
    from rodfall.sweep import load_spec
    from rodfall.sweep.plan import plan_tasks
    from rodfall.sweep.select import Selection, select_tasks

    entries = [e for e in manifest["file"]
               if e["path"].endswith(".h5") and "--where" in e["made_by"]]
    assert entries
    for e in entries:
        held = export_runs(ROOT / e["path"])
        planned: set[tuple[str, int]] = set()
        for campaign, where in sweep_runs(e["made_by"]):
            source = ROOT / campaign if campaign.endswith(".toml") else campaign
            spec = load_spec(source)
            tasks = select_tasks(spec, Selection.parse(where), plan_tasks(spec, ROOT / "runs"))
            runs = {(t.run_id, t.seed) for t in tasks}
            assert runs <= held, f"{e['path']}: {campaign} {where} plans runs it does not hold"
            planned |= runs
        assert planned == held, f"{e['path']}: its parts plan {len(planned)} of {len(held)} runs"
