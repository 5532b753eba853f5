"""Shared fixtures: quiet Warp, the list of devices to test on."""

import numpy as np
import pytest
import warp as wp

wp.config.log_level = wp.LOG_WARNING
wp.init()


def _devices():
    devices = ["cpu"]
    if wp.is_cuda_available():
        devices.append("cuda:0")
    return devices


@pytest.fixture(params=_devices())
def device(request):
    """Every test using this fixture runs on the CPU and, where present, on the GPU."""
    return request.param


@pytest.fixture
def rng():
    return np.random.default_rng(20241212)
