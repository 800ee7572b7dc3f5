"""Pytest configuration shared by every test: the fixtures and the marker
rules.  Helpers (paths, model builders) live in testkit.py; import them
from there (``from testkit import ROOT``)."""
from __future__ import annotations

import os

import numpy as np
import pytest

import testkit
# Kept for test files written before testkit.py; test_test_habits.py asks for ``from testkit``.
from testkit import ROOT, assert_jacobians_match_fd, cantilever, straight_beam, without_air  # noqa: F401

os.environ.setdefault("ROS_PYTHON_CHECK_FIELDS", "1")


@pytest.hookimpl(tryfirst=True)
def pytest_runtest_setup(item):
    """Tell testkit which test runs, before its fixtures start anything
    (``testkit.require_marker``: a node started by an unmarked test fails it)."""
    testkit.current_test = item


@pytest.fixture
def rng():
    return np.random.default_rng(12345)
