"""Shared fixtures: paper runs are computed once per test session (compiled code is cached on
disk, so only the first session on a machine pays for compilation)."""

from __future__ import annotations

import functools

import pytest

import usvtrack


@functools.cache
def _paper_run(which: str, quantizer: str = "hlq"):
    return usvtrack.simulate(usvtrack.paper_scenario(which, quantizer=quantizer))


@pytest.fixture(scope="session")
def paper_run():
    """``paper_run("I")`` → the Result of the paper preset (cached for the session)."""
    return _paper_run
