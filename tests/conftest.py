import os

import numpy as np
import pytest
from hypothesis import settings

# Property tests draw the same examples on every run (CI must not be flaky); explore more
# with HYPOTHESIS_PROFILE=explore.
settings.register_profile("ci", derandomize=True)
settings.register_profile("explore", derandomize=False)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))

from robopt.model import Arm, Link, thesis_arm


@pytest.fixture
def arm():
    return thesis_arm()


def random_arm(rng, n, gravity=False, load=False):
    links = []
    for _ in range(n):
        L = rng.uniform(0.3, 2.0)
        links.append(Link(length=L, mass=rng.uniform(0.1, 2.0), inertia=rng.uniform(0.01, 0.5),
                          cg=rng.uniform(0.0, L)))
    return Arm(links=tuple(links),
               gravity=tuple(rng.uniform(-10, 10, 2)) if gravity else (0.0, 0.0),
               load_force=tuple(rng.uniform(-5, 5, 2)) if load else (0.0, 0.0),
               load_torque=float(rng.uniform(-2, 2)) if load else 0.0)


@pytest.fixture
def rng():
    return np.random.default_rng(20261214)
