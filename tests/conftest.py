"""Fixtures shared by the test modules: two ships most tests can start from."""

from __future__ import annotations

from pathlib import Path

import pytest

import fuzzyship as fs
from fuzzyship.config import load_model

CONFIGS = Path(__file__).resolve().parents[1] / "configs"


@pytest.fixture(scope="session")
def ship():
    """The Son & Nomoto container ship of ``configs/container_ship.yaml``, with its
    propeller; its speed range has no astern part."""
    return load_model(CONFIGS / "container_ship.yaml")


@pytest.fixture(scope="session")
def boat():
    """A small boat with an astern range, so that a current of either sign is allowed:
    R = 20 u|u| N, 1100 kg, three trapezoid regimes on [-3, 10] m/s."""
    return fs.SurgeModel(
        mass=1000.0, added_mass=100.0, curve=fs.PowerLaw(20.0, 2.0), speed_range=(-3.0, 10.0),
        tolerance=0.2,
        regimes=[fs.Regime("astern", fs.Membership("trapmf", (-3, -3, -1, 0.5))),
                 fs.Regime("slow", fs.Membership("trapmf", (-1, 0.5, 3, 5))),
                 fs.Regime("fast", fs.Membership("trapmf", (3, 5, 10, 10)))])
