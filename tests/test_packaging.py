"""The package ships its models and scenarios (issue 12, item 2).

Resources resolve to existing files; pyproject lists every package of the
source tree (a new subpackage missing there would be missing from every
wheel); and a wheel built from this tree holds models/ and scenarios/ and,
unpacked on its own, finds them inside itself from another directory."""

import importlib.metadata
import os
import subprocess
import sys
import tomllib
import zipfile
from pathlib import Path

import pytest

from drake_handover import resources
from drake_handover.errors import ScenarioError

REPO = Path(__file__).resolve().parents[1]
PYPROJECT = tomllib.loads((REPO / "pyproject.toml").read_text())


def test_models_dir_holds_the_models():
    models = resources.models_dir()
    assert (models / "iiwa14" / "iiwa14.urdf").is_file()
    assert (models / "handover_scene.dmd.yaml").is_file()
    assert resources.package_xml() == models / "package.xml"
    assert "<name>drake_handover</name>" in resources.package_xml().read_text()


def test_package_xml_registers_the_package_for_drake():
    from pydrake.multibody.parsing import PackageMap
    package_map = PackageMap.MakeEmpty()
    package_map.AddPackageXml(str(resources.package_xml()))
    assert Path(package_map.GetPath("drake_handover")) == \
        resources.models_dir()


def test_scenario_by_name_path_and_unknown():
    packaged = resources.scenario_path("handover")
    assert packaged == resources.scenarios_dir() / "handover.yaml"
    assert packaged.is_file()
    assert resources.scenario_path("hold.yaml").name == "hold.yaml"
    # A path that exists is returned as given, even when a name would match.
    here = REPO / "scenarios" / "reach.yaml"
    assert resources.scenario_path(str(here)) == here
    with pytest.raises(ScenarioError) as err:
        resources.scenario_path("no_such_scenario")
    message = str(err.value)
    assert "'no_such_scenario'" in message
    for name in ("handover", "hold", "paper_1d", "reach", "world"):
        assert name in message
    # A path (not a bare name) that does not exist is not looked up.
    with pytest.raises(ScenarioError):
        resources.scenario_path("elsewhere/handover.yaml")


def test_every_scenario_file_is_packaged_by_name():
    files = sorted(p.stem for p in (REPO / "scenarios").glob("*.yaml"))
    assert resources.scenario_names() == files


def _source_packages() -> set[str]:
    found = set()
    for init in (REPO / "drake_handover").rglob("__init__.py"):
        rel = init.parent.relative_to(REPO)
        found.add(".".join(rel.parts))
    for folder in ("models", "scenarios"):
        root = REPO / folder
        for sub in [root, *(p for p in root.rglob("*") if p.is_dir()
                            and p.name != "__pycache__")]:
            rel = sub.relative_to(root)
            found.add(".".join(("drake_handover", folder, *rel.parts)))
    return found


def test_pyproject_lists_every_package_and_maps_the_data():
    config = PYPROJECT["tool"]["setuptools"]
    assert set(config["packages"]) == _source_packages()
    assert config["package-dir"] == {"drake_handover.models": "models",
                                     "drake_handover.scenarios": "scenarios"}
    data = config["package-data"]
    assert "*.yaml" in data["drake_handover.scenarios"]
    for pattern in ("*.xml", "*.sdf", "*.yaml"):
        assert pattern in data["drake_handover.models"]
    assert "*.urdf" in data["drake_handover.models.iiwa14"]


def test_no_module_shadows_a_data_package():
    # In a wheel, drake_handover/models/ (the data) and a module
    # drake_handover/models.py would be one import name: the package wins
    # and the module's names vanish (a wheel once failed that way).
    mapped = PYPROJECT["tool"]["setuptools"]["package-dir"]
    for package in mapped:
        parent, _, leaf = package.rpartition(".")
        module = REPO.joinpath(*parent.split("."), f"{leaf}.py")
        assert not module.exists(), f"{module} shadows package {package}"


def _setuptools_builds_this() -> str | None:
    """None when the installed build backend satisfies build-system.requires
    (so the wheel builds without downloading anything); else why not."""
    for spec in PYPROJECT["build-system"]["requires"]:
        name, _, least = spec.partition(">=")
        try:
            have = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            return f"{name} is not installed"
        if _version(have) < _version(least or "0"):
            return (f"{name} {have} does not satisfy {spec} (the 'test' "
                    "extra installs it)")
    return None


def _version(text: str) -> tuple:
    return tuple(int(p) for p in text.split(".")[:3] if p.isdigit())


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    why = _setuptools_builds_this()
    if why is not None:
        pytest.skip(f"cannot build the wheel offline: {why}")
    out = tmp_path_factory.mktemp("wheel")
    build = tmp_path_factory.mktemp("build")
    subprocess.run(
        [sys.executable, "-m", "pip", "wheel", str(REPO), "--no-deps",
         "--no-build-isolation", "--no-index", "-q", "-w", str(out)],
        # The build compiles the C++ kernels (~10 s of CPU; minutes on a
        # loaded 2-core machine).
        check=True, timeout=600, cwd=build,
        env={**os.environ, "PIP_NO_CACHE_DIR": "1"})
    (found,) = out.glob("drake_handover-*.whl")
    return found


def test_wheel_holds_models_and_scenarios(wheel):
    names = set(zipfile.ZipFile(wheel).namelist())
    for f in (REPO / "models").rglob("*"):
        if f.is_file() and "__pycache__" not in f.parts:
            rel = f.relative_to(REPO / "models").as_posix()
            assert f"drake_handover/models/{rel}" in names
    for f in (REPO / "scenarios").glob("*.yaml"):
        assert f"drake_handover/scenarios/{f.name}" in names
    assert not any(n.startswith(("models/", "scenarios/")) for n in names)


def test_unpacked_wheel_finds_its_own_data(wheel, tmp_path):
    site = tmp_path / "site"
    zipfile.ZipFile(wheel).extractall(site)
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    code = ("from drake_handover import resources as r; "
            "print(r.package_xml()); print(r.scenario_path('handover'))")
    out = subprocess.run(
        [sys.executable, "-c", code], cwd=elsewhere, check=True,
        capture_output=True, text=True, timeout=60,
        env={**os.environ, "PYTHONPATH": str(site)}).stdout.split()
    assert out == [str(site / "drake_handover" / "models" / "package.xml"),
                   str(site / "drake_handover" / "scenarios" / "handover.yaml")]
