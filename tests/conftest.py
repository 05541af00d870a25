"""Shared fixtures: small seeded drawings generated in code."""

from __future__ import annotations

import numpy as np
import pytest

from robodraw_env.corpus import SyntheticSpec, synthetic_drawing


@pytest.fixture(scope="session")
def small_drawing():
    return synthetic_drawing(np.random.default_rng(3), SyntheticSpec(size=192, min_strokes=4, max_strokes=6))
