"""Shared test configuration: seeded, reproducible hypothesis runs."""

from hypothesis import HealthCheck, settings

# Seeded and reproducible: the same examples on every run and machine.
settings.register_profile("twodof", derandomize=True, deadline=None, max_examples=200,
                          suppress_health_check=[HealthCheck.too_slow])
settings.load_profile("twodof")


import pytest  # noqa: E402


@pytest.fixture(autouse=True)
def _run_in_tmp(tmp_path, monkeypatch):
    """Every test runs in its own directory: default outputs (results/, report/) never
    land in the checkout."""
    monkeypatch.chdir(tmp_path)
