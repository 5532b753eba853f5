"""Package discovery only; all metadata is in pyproject.toml.

`kernels/` sits at the top of the repository (the project's layout) but installs as
`warpdem.kernels`. pyproject.toml cannot combine automatic discovery with that remapping, so the
list is computed here: every package under warpdem/ and under kernels/, found automatically.
"""

from setuptools import find_packages, setup

packages = find_packages(include=["warpdem", "warpdem.*"])
kernel_packages = ["warpdem.kernels"] + [f"warpdem.kernels.{name}" for name in find_packages("kernels")]
setup(
    packages=packages + kernel_packages,
    package_dir={name: name.replace("warpdem.kernels", "kernels", 1) for name in kernel_packages},
)
