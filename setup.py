"""The packages and their data, found rather than listed: every folder under the roots that
pyproject.toml's ``package-dir`` maps (``wbc`` from wbc/, ``wbc.tasks`` from tasks/, ``wbc.robots``
from robots/) is a package, and every file in it that is not Python source is its data (URDFs,
specs, meshes, tables)."""

import tomllib
from pathlib import Path

from setuptools import find_namespace_packages, setup

HERE = Path(__file__).parent
ROOTS = tomllib.loads((HERE / "pyproject.toml").read_text())["tool"]["setuptools"]["package-dir"]
SOURCE = {".py", ".pyc"}


def found(root: str, folder: str) -> dict[str, list[str]]:
    """{package: its data files} for root and every folder below folder."""
    names = [root, *(f"{root}.{p}" for p in find_namespace_packages(str(HERE / folder), exclude=["*__pycache__*"]))]
    out = {}
    for name in names:
        where = HERE / folder / Path(*name.split(".")[root.count(".") + 1:])
        out[name] = sorted(f.name for f in where.iterdir() if f.is_file() and f.suffix not in SOURCE)
    return out


packages = {}
for root, folder in ROOTS.items():
    packages |= found(root, folder)
setup(packages=sorted(packages), package_data={name: data for name, data in packages.items() if data})
