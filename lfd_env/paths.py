"""Where the shipped assets live (inside the installed package ``lfd_env.assets``)."""

from __future__ import annotations

from importlib import resources
from pathlib import Path


def asset_path(*parts: str) -> Path:
    """Path of a shipped asset, e.g. ``asset_path("pr2", "pr2.xml")``.

    Raises:
        FileNotFoundError: if the asset is not shipped.
    """
    try:
        root = Path(str(resources.files("lfd_env.assets")))
    except ModuleNotFoundError:  # a source checkout on sys.path without an install
        root = Path(__file__).resolve().parent.parent / "assets"
    path = root.joinpath(*parts)
    if not path.exists():
        raise FileNotFoundError(f"lfd-env asset not found: {path} (is the package installed with its assets?)")
    return path
