"""The outward step of the numpy intervals (float_intervals.step_up / step_down) against np.nextafter."""

import numpy as np

from stewart_opt.certify.float_intervals import step_down, step_up

TINY = 2.0**-1074
MIN_NORMAL = 2.0**-1022
MAX = np.finfo(float).max


def _edge_values() -> np.ndarray:
    powers = np.ldexp(1.0, np.arange(-1074, 1024))  # every power of two, subnormal ones included
    around = np.concatenate([powers, np.nextafter(powers, 0.0), np.nextafter(powers, np.inf)])
    special = np.array([0.0, -0.0, TINY, 3 * TINY, MIN_NORMAL, MIN_NORMAL - TINY, MAX, 1.0, 1.5, 2 - 2**-52])
    values = np.concatenate([around, special])
    values = values[np.isfinite(values)]
    return np.concatenate([values, -values])


def _random_values(rng) -> np.ndarray:
    mantissas = rng.uniform(-2, 2, 200_000)
    exponents = rng.integers(-1074, 1024, 200_000)
    values = np.ldexp(mantissas, exponents)
    return values[np.isfinite(values)]


def _steps_between(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """How many doubles up from a to b (a <= b, both finite): difference of their ordered bit patterns."""

    def ordered(x):
        bits = x.view(np.int64)
        return np.where(bits < 0, np.int64(-(2**63)) - bits, bits)  # -0.0 and 0.0 map to the same place

    return ordered(b) - ordered(a)


def test_steps_are_at_least_one_float_outward_and_at_most_four():
    values = np.concatenate([_edge_values(), _random_values(np.random.default_rng(0))])
    up, down = step_up(values), step_down(values)
    assert np.all(up >= np.nextafter(values, np.inf))
    assert np.all(down <= np.nextafter(values, -np.inf))
    finite = np.isfinite(up) & np.isfinite(down)
    assert finite.mean() > 0.999  # only values next to the largest double overflow
    assert np.all(_steps_between(values[finite], up[finite]) <= 4)
    assert np.all(_steps_between(down[finite], values[finite]) <= 4)


def test_overflow_and_non_finite_values_stay_outward():
    assert step_up(MAX) == np.inf and step_down(-MAX) == -np.inf
    assert step_up(np.inf) == np.inf and step_down(-np.inf) == -np.inf
    assert np.isnan(step_up(np.nan)) and np.isnan(step_down(np.nan))
    assert step_up(0.0) == TINY and step_down(0.0) == -TINY


def test_a_plain_multiply_without_the_subnormal_term_is_caught():
    """The check above fails for the step without its 2^-1074 (subnormals and 0 would not move)."""
    values = _edge_values()
    plain = values + np.abs(values) * 2.0**-52
    assert not np.all(plain >= np.nextafter(values, np.inf))
