"""The README is a front door (issue 21, item 6): short, its two commands
are the ones CI runs, and every module, scenario and linked page can be
reached from it or from docs/."""

import re
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
README = (REPO / "README.md").read_text()
DOCS = {p.name: p.read_text() for p in (REPO / "docs").glob("*.md")}
EVERYTHING = "\n".join([README, *DOCS.values()])


def test_readme_is_at_most_250_lines_and_starts_with_the_two_commands():
    assert len(README.splitlines()) <= 250
    blocks = re.findall(r"```bash\n(.*?)```", README, flags=re.S)
    install, tests = blocks[0].strip(), blocks[1].strip()
    assert 'pip install -e ".[test]"' in install
    assert install.endswith("drake-handover run handover")
    assert tests == "python -m pytest -q"
    ci = (REPO / ".ci" / "run").read_text()
    assert 'pip install -e ".[test]"' in ci and "python -m pytest -q" in ci


def test_the_readme_reads_as_results_not_a_log():
    for text in (README, *DOCS.values()):
        assert not re.search(r"\b(this|last|previous) round\b", text)
    # No commit hashes in the README or the results pages.
    for text in (README, DOCS["jobs.md"], DOCS["results_handover.md"],
                 DOCS["speed.md"], DOCS["outputs.md"]):
        assert not re.search(r"\b[0-9a-f]{7,40}\b(?<![0-9]{7})", text), \
            re.search(r"\b[0-9a-f]{7,40}\b", text)


def _mentioned(rel: str) -> bool:
    """`rel` ("systems/mocap.py", "cli.py") named in the README or docs/:
    by its path, or by its name on a line that names its folder."""
    if rel in EVERYTHING:
        return True
    folder, _, name = rel.rpartition("/")
    return any(f"`{name}`" in line and f"{folder}/" in line
               for line in EVERYTHING.splitlines()) if folder else \
        f"`{name}`" in EVERYTHING


def test_every_module_is_reachable_from_the_readme_or_docs():
    package = REPO / "drake_handover"
    missing = []
    for path in sorted(package.rglob("*.py")):
        rel = path.relative_to(package).as_posix()
        if rel.endswith("/__init__.py"):
            rel = rel[:-len("__init__.py")]        # the package itself
            if f"{rel}" not in EVERYTHING:
                missing.append(rel)
        elif not _mentioned(rel):
            missing.append(rel)
    assert not missing, missing


def test_every_scenario_and_sweep_is_in_the_readme():
    for path in [*(REPO / "scenarios").glob("*.yaml"),
                 *(REPO / "sweeps").glob("*.yaml")]:
        name = path.stem if path.parent.name == "scenarios" else \
            f"sweeps/{path.name}"
        assert f"`{name}`" in README, name


def test_the_readme_and_docs_links_exist():
    for page, text in [("README.md", README),
                       *((f"docs/{k}", v) for k, v in DOCS.items())]:
        base = (REPO / page).parent
        for target in re.findall(r"\]\(([^)#]+)\)", text):
            if target.startswith("http"):
                continue
            assert (base / target).exists(), f"{page}: {target}"


def test_the_overview_names_only_systems_of_the_diagram():
    import sys
    sys.path.insert(0, str(REPO / "docs"))
    try:
        import make_overview
    finally:
        sys.path.pop(0)
    make_overview.check_names()
