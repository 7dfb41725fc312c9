"""The package installs as a wheel, not only editable: the build prints no warning, and in a fresh
virtual environment (the dev environment's dependencies reached through a .pth file, the checkout
itself not) every module found by walking the installed package imports and the demo's first
experiment runs."""

import os
import shutil
import subprocess
import sys
import sysconfig
import venv
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
#: what the build reads: the rest of the checkout (tests, docs, .venv) must not matter
SOURCES = ["pyproject.toml", "setup.py", "README.md", "wbc", "tasks", "robots"]

CHECK = r"""
import importlib, pkgutil, sys
import numpy as np
import wbc
site = sys.argv[1]
assert wbc.__file__.startswith(site), f"wbc from {wbc.__file__}, not from the fresh environment {site}"
names = [m.name for m in pkgutil.walk_packages(wbc.__path__, "wbc.", onerror=lambda name: sys.exit(f"{name}"))]
for name in names:
    importlib.import_module(name)
    assert sys.modules[name].__file__.startswith(site), name
assert {"wbc.kinematic.controller", "wbc.tasks.skeleton_avoidance", "wbc.robots.justin"} <= set(names), names
log = wbc.scenarios.experiment1("sum")
print(len(names), "modules; min clearance", float(np.min(log.clearance)))
assert np.min(log.clearance) > 0
"""


def run(*args: str, cwd: Path, env: dict | None = None) -> str:
    """stdout and stderr of a command, which must succeed."""
    done = subprocess.run(args, cwd=cwd, env=env, capture_output=True, text=True, timeout=300)
    out = done.stdout + done.stderr
    assert done.returncode == 0, out
    return out


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    """The wheel built from a copy of the sources (the build writes into its source folder)."""
    tmp = tmp_path_factory.mktemp("build")
    for name in SOURCES:
        if (ROOT / name).is_dir():
            shutil.copytree(ROOT / name, tmp / "src" / name, ignore=shutil.ignore_patterns("__pycache__"))
        else:
            (tmp / "src").mkdir(exist_ok=True)
            shutil.copy2(ROOT / name, tmp / "src" / name)
    out = run(sys.executable, "-m", "pip", "wheel", str(tmp / "src"), "--no-deps", "-w", str(tmp / "dist"), cwd=tmp)
    assert "warning" not in out.lower(), out
    (whl,) = (tmp / "dist").glob("wbc-*.whl")
    return whl


def test_the_wheel_installs_and_runs_in_a_fresh_environment(wheel, tmp_path):
    env_dir = tmp_path / "env"
    venv.create(env_dir, with_pip=False)
    python = env_dir / "bin" / "python"
    site = Path(run(str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])",
                    cwd=tmp_path).strip())
    # the dev environment's site folders (not its .pth hooks, so not the editable finder of the checkout)
    dev_site = sysconfig.get_paths()["purelib"]
    (site / "dev_environment.pth").write_text("".join(f"{p}\n" for p in sys.path if p.startswith(dev_site)))
    run(sys.executable, "-m", "pip", "--python", str(python), "install", "--no-deps", "--no-index", str(wheel),
        cwd=tmp_path)
    cwd = tmp_path / "elsewhere"
    cwd.mkdir()
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    out = run(str(python), "-c", CHECK, str(site), cwd=cwd, env=env)
    assert "min clearance" in out, out
