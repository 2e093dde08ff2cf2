"""The compare answer's 'differs' rule: numbers by their relative spread, phase lags modulo
360 deg (a phase of 359 deg and one of 1 deg are 2 deg apart, not 358)."""

from __future__ import annotations

from app.routes.analysis import _differs


def test_numbers_differ_beyond_the_relative_tolerance():
    assert not _differs([1.0, 1.005], rtol=0.01, atol=0.0)
    assert _differs([1.0, 1.02], rtol=0.01, atol=0.0)
    assert _differs(["partial", "full_annular"], rtol=0.01, atol=0.0)


def test_phase_lags_differ_by_their_difference_modulo_360():
    assert not _differs([359.5, 0.5], rtol=0.01, atol=0.0, period=360.0)       # 1 deg apart, within 1.8
    assert _differs([359.0, 1.0, 3.0], rtol=0.01, atol=0.0, period=360.0)      # 4 deg apart
    assert _differs([10.0, 190.0], rtol=0.01, atol=0.0, period=360.0)
    assert not _differs([10.0, 190.0], rtol=1.0, atol=0.0, period=360.0)       # at most 180 apart
