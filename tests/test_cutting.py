"""Directional coefficients: closed forms of Altintas & Budak (1995) against the numerical
time average of the time-varying matrix (docs/theory.md §5)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from lobes.cutting import (
    average_directional_matrix,
    immersion_angles,
    time_varying_directional_matrix,
)


def _time_average(teeth: int, phi_st: float, phi_ex: float, kr: float) -> np.ndarray:
    # Midpoint rule over one revolution; the integrand is piecewise smooth, so the error
    # is O(h) at entry/exit and 1e-4 relative with 2e5 points.
    n = 200_000
    theta = (np.arange(n) + 0.5) * 2 * np.pi / n
    phi = theta[:, None] + 2 * np.pi * np.arange(teeth) / teeth
    return time_varying_directional_matrix(phi, phi_st, phi_ex, kr).sum(axis=1).mean(axis=0)


@pytest.mark.slow
@settings(max_examples=25, deadline=None)
@given(
    ae=st.floats(0.02, 1.0),
    kr=st.floats(0.0, 1.0),
    teeth=st.integers(1, 6),
    milling=st.sampled_from(["down", "up"]),
)
def test_average_matches_time_average(ae: float, kr: float, teeth: int, milling: str) -> None:
    st_, ex = immersion_angles(ae, milling)  # type: ignore[arg-type]
    expected = teeth / (2 * np.pi) * average_directional_matrix(st_, ex, kr)
    got = _time_average(teeth, st_, ex, kr)
    assert np.allclose(got, expected, atol=1e-4 * max(1.0, np.abs(expected).max()))


def test_slotting_closed_form() -> None:
    # Slotting, φ from 0 to π: [α] = π·[[−Kr, −1], [1, −Kr]] (docs/theory.md §5, isotropic case).
    kr = 0.3
    alpha = average_directional_matrix(*immersion_angles(1.0, "down"), kr)
    assert np.allclose(alpha, np.pi * np.array([[-kr, -1.0], [1.0, -kr]]))


def test_immersion_angles() -> None:
    assert immersion_angles(0.5, "down") == pytest.approx((np.pi / 2, np.pi))
    assert immersion_angles(0.5, "up") == pytest.approx((0.0, np.pi / 2))
    assert immersion_angles(1.0, "up") == pytest.approx((0.0, np.pi))
    with pytest.raises(ValueError, match="radial_immersion"):
        immersion_angles(1.2, "down")
