"""Strouhal frequency and loop lengths (thesis Eqs 5.2-5.5, physics notes section 5)."""

import numpy as np
import pytest

from sbopt.physics.wind.aeolian import (loop_length_string_m, loop_length_taut_beam_m,
                                        strouhal_frequency_hz, wind_speed_m_s)
from sbopt.physics.span_model.conductor import bare_span_frequencies_hz
from tests.conftest import DRAKE

D, M, EI = DRAKE.diameter_m, DRAKE.mass_per_length_kg_m, DRAKE.bending_stiffness_n_m2


def test_strouhal_frequency():
    assert strouhal_frequency_hz(7.0, D) == pytest.approx(0.2 * 7.0 / 0.028143)
    assert wind_speed_m_s(strouhal_frequency_hz(3.3, D, 0.185), D, 0.185) == pytest.approx(3.3)


def test_loop_lengths_of_chapter_5():
    """T = 28.024 kN, 2/4/7 m/s: string 4.616/2.308/1.319 m (the thesis's 4.6/2.3/1.32),
    taut beam 4.675/2.417/1.479 m (physics notes section 5)."""
    f = strouhal_frequency_hz(np.array([2.0, 4.0, 7.0]), D)
    assert np.allclose(loop_length_string_m(f, 28024.0, M), [4.616, 2.308, 1.319], atol=6e-4)
    assert np.allclose(loop_length_taut_beam_m(f, 28024.0, M, EI), [4.675, 2.417, 1.479],
                       atol=6e-4)


def test_taut_beam_loop_is_the_bare_span_mode_spacing():
    """A span n loops long has its n-th mode exactly at f: Eq 5.1 inverted (Eq 5.4)."""
    f = 23.7
    loop = loop_length_taut_beam_m(f, 27840.0, M, EI)
    for n in (1, 5, 40):
        assert bare_span_frequencies_hz(DRAKE, n * loop, 27840.0, n) == pytest.approx(f, rel=1e-12)
