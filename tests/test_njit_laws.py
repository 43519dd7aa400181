"""``numba.njit`` thrust laws reach the engine as one first-class function type.

A new law compiles only itself, not the engine (``programme.first_class_law``), and an
exception inside a compiled law is reported, never turned into a silent number.
"""

from __future__ import annotations

import numba
import numpy as np
import pytest
from numpy.testing import assert_allclose

from fuzzyship import ParameterError, engine
from fuzzyship.programme import first_class_law

T = np.linspace(0.0, 200.0, 21)


def _feedback(gain):
    @numba.njit
    def law(t, u):
        return min(max(gain * (10.0 - u), 0.0), 1.5e6)

    return law


def compiled_batch_signatures():
    """Signatures of the engine's batch kernels, serial and parallel."""
    return len(engine.integrate_batch.signatures) + len(engine.integrate_serial.signatures)


def test_a_new_law_does_not_recompile_the_engine(ship):
    many = np.linspace(4.0, 8.0, engine.PARALLEL_BATCH_MIN)  # the parallel kernel too
    for u0 in (5.0, many):
        ship.simulate(_feedback(2e6), T, u0)
    before = compiled_batch_signatures()
    assert len(engine.integrate_serial.signatures) and len(engine.integrate_batch.signatures)
    for gain in (1e6, 3e6):
        for u0 in (5.0, many):
            res = ship.simulate(_feedback(gain), T, u0)
            assert res.ok and np.all(res.lower <= res.nominal)
            assert np.all(res.nominal <= res.upper)
    assert compiled_batch_signatures() == before


def test_the_callback_gives_the_same_speeds_as_the_python_law(ship):
    gain = 2e6
    law = _feedback(gain)
    res = ship.simulate(law, T, np.array([4.0, 8.0]))
    python = ship.simulate(lambda t, u: np.clip(gain * (10.0 - u), 0.0, 1.5e6), T,
                           np.array([4.0, 8.0]))
    assert_allclose(res.nominal, python.nominal, rtol=0, atol=1e-7)
    assert_allclose(res.upper, python.upper, rtol=0, atol=1e-7)


def test_the_compiled_and_the_python_paths_agree_to_the_bit_across_stops_and_holds(ship):
    """The same law compiled (one trajectory at a time) and in Python (all trajectories in
    lockstep): with a declared jump and exits held at the range's top, the two engines
    take the same steps. They used to differ after a stop, where only the compiled one
    aimed the next step at a kink (up to 2.6e-5 m/s in the bounds)."""

    @numba.njit
    def law(t, u):
        return (2.5e6 if t < 150.0 else 4e5) - 1e4 * u

    def twin(t, u):
        return np.where(t < 150.0, 2.5e6, 4e5) - 1e4 * u

    t = np.linspace(0.0, 600.0, 121)
    u0 = np.linspace(0.5, 16.5, 33)
    compiled = ship.simulate(law, t, u0, breakpoints=[150.0], on_exit="clip")
    python = ship.simulate(twin, t, u0, breakpoints=[150.0], on_exit="clip")
    assert compiled.exits and compiled.exits == python.exits  # some are held at the top
    for name in ("nominal", "lower", "upper", "numerical_margin"):
        np.testing.assert_array_equal(getattr(compiled, name), getattr(python, name))


def test_an_exception_inside_the_engine_is_named_with_the_time(ship):
    @numba.njit
    def law(t, u):
        if t > 50.0:
            raise ValueError("boom")
        return 1e6

    with pytest.raises(ParameterError, match=r"non-finite at t = [\d.]+ s .*'law' gave a "
                                             r"non-finite force \[N\] \(or raised an exception"):
        ship.simulate(law, T, 5.0)


def test_a_law_that_does_not_type_as_a_callback_keeps_the_dispatcher():
    @numba.njit
    def law(t, u):
        return "x"

    assert first_class_law(law) is law
    assert first_class_law(_feedback(1.0)) is not None


def test_the_callback_is_built_once_per_law():
    law = _feedback(5e5)
    assert first_class_law(law) is first_class_law(law)
