"""A normal (non-editable) install carries the whole package: build the wheel, check it, run it.

Works inside a virtual environment and outside one: the wheel is installed with
``pip install --target`` into a folder of its own (no inner venv, whose base interpreter would
lack warp), and a fresh interpreter imports warpdem from that folder only.
"""

import os
import subprocess
import sys
import textwrap
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def source_modules():
    """Every module the source tree holds, as installed names (kernels/ is warpdem.kernels)."""
    names = set()
    for top, prefix in (("warpdem", "warpdem"), ("kernels", "warpdem/kernels")):
        for path in (ROOT / top).rglob("*.py"):
            names.add(f"{prefix}/{path.relative_to(ROOT / top).as_posix()}")
    return names


@pytest.fixture(scope="module")
def wheel(tmp_path_factory):
    out = tmp_path_factory.mktemp("wheels")
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(out),
                    str(ROOT)], check=True)
    return next(out.glob("warpdem-*.whl"))


def test_wheel_holds_every_module_of_the_source_tree(wheel):
    with zipfile.ZipFile(wheel) as z:
        inside = {n for n in z.namelist() if n.endswith(".py")}
    missing = source_modules() - inside
    assert not missing, f"the wheel lacks {sorted(missing)}"
    assert "warpdem/analysis/run.py" in inside and "warpdem/kernels/forces.py" in inside
    assert not any(n.startswith(("kernels/", "tests/", "tools/")) for n in inside), "stray top-level packages"


@pytest.mark.slow
def test_installed_wheel_runs_cli_and_simulation(wheel, tmp_path):
    target = tmp_path / "site"
    subprocess.run([sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--no-index", "--target",
                    str(target), str(wheel)], check=True)
    script = textwrap.dedent(
        f"""
        import sys
        sys.path.insert(0, {str(target)!r})
        import warp as wp
        wp.config.log_level = wp.LOG_WARNING
        import warpdem, warpdem.kernels.forces as kf, warpdem.analysis.run, warpdem.cli
        assert warpdem.__file__.startswith({str(target)!r}) and kf.__file__.startswith({str(target)!r}), warpdem.__file__
        sim = warpdem.Simulation.from_particles(
            {{"gravity": 0.0, "container": {{"size": [1e-3, 1e-3, 1e-3]}}}},
            positions=[[5e-4, 5e-4, 1.0e-4]], diameters=[1.6e-4], velocities=[[0, 0, -0.1]], device="cpu")
        sim.step(5000)
        vz = sim.state()["velocity"][0, 2]
        assert abs(vz / 0.1 - 0.9) < 0.005, vz
        assert warpdem.cli.main(["check", {str(ROOT / "configs" / "quickstart.yaml")!r}]) == 0
        print("wheel ok", warpdem.__file__, vz)
        """
    )
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    out = subprocess.run([sys.executable, "-c", script], cwd=tmp_path, env=env, capture_output=True, text=True)
    assert out.returncode == 0, out.stderr[-2000:]
    assert "wheel ok" in out.stdout and "config" in out.stdout


def test_a_checkout_on_pythonpath_uses_its_own_kernels(tmp_path):
    """A source tree on PYTHONPATH (beside an installed warpdem) imports its own kernels/, never another's."""
    import shutil

    for top in ("warpdem", "kernels"):
        shutil.copytree(ROOT / top, tmp_path / "tree" / top, ignore=shutil.ignore_patterns("__pycache__"))
    script = ("import warpdem, warpdem.kernels.forces as kf, warpdem.kernels.contacts as kc; "
              "print(warpdem.__file__); print(kf.__file__); print(kc.__file__)")
    env = {**os.environ, "PYTHONPATH": str(tmp_path / "tree")}
    out = subprocess.run([sys.executable, "-c", script], cwd=tmp_path, env=env, capture_output=True, text=True)
    assert out.returncode == 0, out.stderr[-2000:]
    paths = out.stdout.split()
    assert len(paths) == 3 and all(p.startswith(str(tmp_path / "tree")) for p in paths), paths
