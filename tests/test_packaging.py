"""The wheel's package list is complete and the assets are found where the package is installed."""

import tomllib
from pathlib import Path

import lfd_env
from lfd_env.paths import asset_path

ROOT = Path(__file__).resolve().parent.parent


def test_every_package_is_listed_in_pyproject():
    listed = set(tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"])
    found = set()
    for top in ("lfd_env", "policies", "benchmarks"):
        for init in (ROOT / top).rglob("__init__.py"):
            found.add(".".join(init.parent.relative_to(ROOT).parts))
    found.add("lfd_env.assets")
    assert found == listed, f"missing from pyproject: {found - listed}; stale: {listed - found}"


def test_assets_ship_with_the_package():
    path = asset_path("pr2", "pr2.xml")
    assert path.is_file()
    # Installed (non-editable) the assets live inside the lfd_env package; in a checkout, in assets/.
    assert "lfd_env" in str(path) or path.parent.parent.name == "assets"
    assert lfd_env.__version__


def test_ci_tests_the_installed_wheel():
    """In CI the tests import the non-editable install from .venv, not the checkout."""
    import os

    if not os.environ.get("CI"):
        return
    assert "site-packages" in lfd_env.__file__, lfd_env.__file__
    assert "site-packages" in str(asset_path("pr2", "pr2.xml"))


def test_code_cites_only_docs_in_the_repo():
    """Modules and assets cite docs/*.md that exist, never notes outside the repository."""
    import re

    outside = re.compile(r"\b(DESIGN\.md|PR2\.md|PAPER_FACTS(\.md)?|shared/)")
    cited = re.compile(r"docs/([\w.-]+\.md)")
    for top in ("lfd_env", "policies", "benchmarks", "assets"):
        for path in (ROOT / top).rglob("*"):
            if path.suffix not in (".py", ".xml") or "results" in path.parts:
                continue
            text = path.read_text()
            assert not outside.search(text), f"{path.relative_to(ROOT)} cites a note outside the repository"
            for name in cited.findall(text):
                assert (ROOT / "docs" / name).is_file(), f"{path.relative_to(ROOT)} cites docs/{name}, which does not exist"
