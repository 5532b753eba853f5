"""A normal (non-editable) install carries the kernels: build a wheel, install it, simulate."""

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.slow
def test_wheel_installs_kernels_and_runs(tmp_path):
    wheels = tmp_path / "wheels"
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w",
                    str(wheels), str(ROOT)], check=True)
    wheel = next(wheels.glob("warpdem-*.whl"))
    venv = tmp_path / "venv"
    # system site packages provide warp/numpy/scipy; the venv's own warpdem shadows any editable one
    subprocess.run([sys.executable, "-m", "venv", "--system-site-packages", str(venv)], check=True)
    python = venv / "bin" / "python"
    subprocess.run([str(python), "-m", "pip", "install", "-q", "--no-deps", "--no-index", str(wheel)], check=True)
    script = textwrap.dedent(
        """
        import warp as wp
        wp.config.log_level = wp.LOG_WARNING
        import warpdem, warpdem.kernels.forces as kf
        assert "site-packages" in warpdem.__file__ and "site-packages" in kf.__file__, warpdem.__file__
        sim = warpdem.Simulation.from_particles(
            {"gravity": 0.0, "container": {"size": [1e-3, 1e-3, 1e-3]}},
            positions=[[5e-4, 5e-4, 1.0e-4]], diameters=[1.6e-4], velocities=[[0, 0, -0.1]], device="cpu")
        sim.step(5000)
        vz = sim.state()["velocity"][0, 2]
        assert abs(vz / 0.1 - 0.9) < 0.005, vz
        print("wheel ok", warpdem.__file__, vz)
        """
    )
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    out = subprocess.run([str(python), "-c", script], cwd=tmp_path, env=env, capture_output=True, text=True)
    assert out.returncode == 0, out.stderr[-2000:]
    assert "wheel ok" in out.stdout
