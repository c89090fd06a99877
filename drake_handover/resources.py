"""Where the package's data lives: our models and the packaged scenarios.

    from drake_handover import resources
    resources.models_dir()              # folder registered as package://drake_handover
    resources.package_xml()             # its package.xml (for Drake's PackageMap)
    resources.scenario_path("handover") # the packaged scenarios/handover.yaml
    resources.scenario_path("my.yaml")  # an existing path is returned as is

The repository's top-level `models/` and `scenarios/` folders are installed
as the subpackages `drake_handover.models` and `drake_handover.scenarios`
(pyproject's `[tool.setuptools] package-dir`), so an installed wheel, a
`pip install .` and an editable install all find them through
`importlib.resources`, from any working directory.  When the package itself
is imported from a source tree (its folder beside pyproject.toml: a checkout
on PYTHONPATH or an editable install), that tree's own folders are used, so
a checkout never picks up another installed copy's models; an installed
package has no pyproject.toml beside it and always uses importlib.resources.

Layer: bottom (imports errors only).
"""

from __future__ import annotations

import importlib.resources
from pathlib import Path

from drake_handover.errors import ScenarioError, did_you_mean

#: The data subpackages -> a file each holds (their folders in the source
#: tree have the same names).
_MARKERS = {"models": "package.xml", "scenarios": "handover.yaml"}


def _data_dir(name: str) -> Path:
    marker = _MARKERS[name]
    # Imported from a source tree (a checkout on PYTHONPATH, or an editable
    # install): the folder of that same tree, never another installed copy.
    source = Path(__file__).resolve().parent.parent / name
    if (source / marker).is_file() and (source.parent
                                        / "pyproject.toml").is_file():
        return source
    try:
        file = importlib.resources.files(f"drake_handover.{name}") / marker
    except ModuleNotFoundError:
        file = None
    if file is not None and file.is_file():
        return Path(str(file)).parent
    raise FileNotFoundError(
        f"drake_handover.{name} is not installed with the package "
        "(reinstall it: pip install drake_handover)")


def models_dir() -> Path:
    """The folder of our models, registered as `package://drake_handover`."""
    return _data_dir("models")


def package_xml() -> Path:
    """models/package.xml, for `PackageMap.AddPackageXml`."""
    return models_dir() / "package.xml"


def scenarios_dir() -> Path:
    """The folder of the packaged scenario files."""
    return _data_dir("scenarios")


def scenario_names() -> list[str]:
    """The packaged scenarios' names (file stems), sorted."""
    return sorted(p.stem for p in scenarios_dir().glob("*.yaml"))


def scenario_path(name_or_path: str | Path) -> Path:
    """`name_or_path` if such a path exists, else the packaged scenario of
    that name ("handover" or "handover.yaml" -> scenarios/handover.yaml).
    Raises ScenarioError listing the packaged names otherwise."""
    path = Path(name_or_path)
    if path.exists():
        return path
    text = str(name_or_path)
    if "/" not in text and "\\" not in text:
        stem = text[:-len(".yaml")] if text.endswith(".yaml") else text
        packaged = scenarios_dir() / f"{stem}.yaml"
        if stem and packaged.is_file():
            return packaged
    names = scenario_names()
    raise ScenarioError(
        f"scenario file {text!r} does not exist and is not a packaged "
        f"scenario's name{did_you_mean(Path(text).stem, names)}; allowed: "
        "a path to a YAML file or one of " + ", ".join(names))
