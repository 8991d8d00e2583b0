"""Outward-rounded interval arithmetic on numpy arrays of doubles (whole arrays of intervals per operation).

IEEE 754 doubles round +, -, *, / and sqrt to nearest, so the exact result of each operation on
the end points lies within half an ulp of the float one; stepping every computed lower end at
least one float down and every upper end at least one float up (step_down, step_up: a proven
multiply-add, 15 to 25 times cheaper than np.nextafter) therefore encloses the exact interval
result. No other function (sin, cos) is evaluated here: those come from arb.
"""

from __future__ import annotations

import numpy as np

#: Unit roundoff of doubles.
_UNIT = np.finfo(float).eps / 2
#: 2^-52 (the spacing of doubles in [1, 2)) and the smallest subnormal, 2^-1074.
_ULP_FACTOR, _TINY = 2.0**-52, 2.0**-1074


def _step(x) -> np.ndarray:
    """fl(fl(|x| 2^-52) + 2^-1074) per entry: a float >= the gap from x to each of its neighbours.

    Proof (rounding to nearest, which is monotone: a <= b gives fl(a) <= fl(b), and a float is its
    own rounding). Let e be this value. (i) x normal, 2^k <= |x| < 2^(k+1), k >= -1022: the doubles
    next to x are at most 2^(k-52) away on either side, and |x| 2^-52 >= 2^(k-52), itself a double
    (k - 52 >= -1074), so e >= fl(|x| 2^-52) >= 2^(k-52). (ii) x subnormal or 0: its neighbours are
    2^-1074 away and e >= fl(0 + 2^-1074) = 2^-1074. Hence x + e >= succ(x) exactly, a double, so
    fl(x + e) >= succ(x); likewise fl(x - e) <= pred(x). Overflow rounds to +-inf, still outward;
    an infinite or nan x stays so. fl(x +- e) is at most four doubles from x (tests check both
    sides against np.nextafter on random and edge values)."""
    e = np.abs(x)
    e *= _ULP_FACTOR
    e += _TINY
    return e


def step_up(x) -> np.ndarray:
    """A float array >= np.nextafter(x, inf) entrywise (x a float array or scalar); see _step."""
    return x + _step(x)


def step_down(x) -> np.ndarray:
    """A float array <= np.nextafter(x, -inf) entrywise; see _step."""
    return x - _step(x)


_down, _up = step_down, step_up


def _outward(lo, hi):
    """Intervals [step_down(lo), step_up(hi)] of fresh float arrays, stepped in place (no copies)."""
    lo -= _step(lo)
    hi += _step(hi)
    return _make(lo, hi)


def _make(lo, hi):
    """Intervals from two float arrays, unchecked (the operators' fast path)."""
    out = object.__new__(Intervals)
    out.lo, out.hi = lo, hi
    return out


class Intervals:
    """An array of intervals [lo, hi] (two float arrays of one shape); operators broadcast like numpy.

    Operands may be Intervals or exact float arrays/scalars (taken as degenerate intervals)."""

    __slots__ = ("lo", "hi")

    def __init__(self, lo, hi=None):
        self.lo = np.asarray(lo, dtype=float)
        self.hi = self.lo if hi is None else np.asarray(hi, dtype=float)

    @property
    def shape(self):
        return np.broadcast_shapes(self.lo.shape, self.hi.shape)

    def __getitem__(self, key):
        return _make(self.lo[key], self.hi[key])

    def __neg__(self):
        return _make(-self.hi, -self.lo)

    def __add__(self, other):
        if isinstance(other, Intervals):
            return _outward(self.lo + other.lo, self.hi + other.hi)
        return _outward(self.lo + other, self.hi + other)

    __radd__ = __add__

    def __sub__(self, other):
        if isinstance(other, Intervals):
            return _outward(self.lo - other.hi, self.hi - other.lo)
        return _outward(self.lo - other, self.hi - other)

    def __rsub__(self, other):
        return _outward(other - self.hi, other - self.lo)

    def __mul__(self, other):
        if not isinstance(other, Intervals):
            a, b = self.lo * other, self.hi * other
            return _outward(np.minimum(a, b), np.maximum(a, b))
        a, b = self.lo * other.lo, self.lo * other.hi
        c, d = self.hi * other.lo, self.hi * other.hi
        if not a.shape == b.shape == c.shape == d.shape:  # ends of different shapes
            return _outward(
                np.minimum(np.minimum(a, b), np.minimum(c, d)), np.maximum(np.maximum(a, b), np.maximum(c, d))
            )
        # in place: the four products are fresh arrays of the result's shape
        hi = np.maximum(a, b)
        np.maximum(hi, c, out=hi)
        np.maximum(hi, d, out=hi)
        np.minimum(a, b, out=a)
        np.minimum(a, c, out=a)
        np.minimum(a, d, out=a)
        return _outward(a, hi)

    __rmul__ = __mul__

    def __truediv__(self, other):
        """Division by positive intervals (leg lengths); where a divisor reaches 0 (a leg of zero
        length, where its unit vector is undefined) the quotient is unbounded, [-inf, inf]."""
        if not isinstance(other, Intervals):
            other = Intervals(other)
        positive = other.lo > 0
        divisor_lo, divisor_hi = np.where(positive, other.lo, 1.0), np.where(positive, other.hi, 1.0)
        a, b = self.lo / divisor_lo, self.lo / divisor_hi
        c, d = self.hi / divisor_lo, self.hi / divisor_hi
        lo = np.where(positive, _down(np.minimum(np.minimum(a, b), np.minimum(c, d))), -np.inf)
        hi = np.where(positive, _up(np.maximum(np.maximum(a, b), np.maximum(c, d))), np.inf)
        return _make(lo, hi)

    def square(self):
        """x^2 (not x * x: the dependency-free range, [0, ...] where the interval holds 0)."""
        a, b = self.lo * self.lo, self.hi * self.hi
        lo = np.where((self.lo <= 0) & (self.hi >= 0), 0.0, _down(np.minimum(a, b)))
        return _make(np.maximum(lo, 0.0), _up(np.maximum(a, b)))

    def sqrt(self):
        """sqrt of non-negative intervals (IEEE sqrt is correctly rounded)."""
        return _make(np.maximum(_down(np.sqrt(np.maximum(self.lo, 0.0))), 0.0), _up(np.sqrt(self.hi)))

    def intersect(self, other: Intervals) -> Intervals:
        """The meet of two enclosures of the same values (never empty when both are valid); an end
        that is nan (an enclosure undefined there, as at a leg of zero length) yields the other's."""
        return _make(np.fmax(self.lo, other.lo), np.fmin(self.hi, other.hi))

    def magnitude(self) -> np.ndarray:
        """max |x| over each interval (exact)."""
        return np.maximum(np.abs(self.lo), np.abs(self.hi))

    def sum(self, axis) -> Intervals:
        """Sum along an axis: numpy's float sum of each end, moved outward by a bound of its rounding.

        Any order of summing m terms errs by at most gamma_(m-1) sum |x_i| (Higham, Thm 4.3);
        2 (m + 1) u times the float sum of |x_i| exceeds that, its own rounding included."""
        count = self.lo.shape[axis]
        if count == 1:
            return _make(np.take(self.lo, 0, axis), np.take(self.hi, 0, axis))
        factor = 2 * (count + 1) * _UNIT
        lo_sum, hi_sum = self.lo.sum(axis=axis), self.hi.sum(axis=axis)
        # one bound for both ends: sum max(|lo_i|, |hi_i|) is at least either's sum of |x_i|
        error = np.maximum(np.abs(self.lo), np.abs(self.hi)).sum(axis=axis) * factor
        return _make(_down(lo_sum - error), _up(hi_sum + error))

    def mid_rad(self) -> tuple[np.ndarray, np.ndarray]:
        """(mid, rad) float arrays with [lo, hi] inside [mid - rad, mid + rad] exactly."""
        lo, hi = np.broadcast_arrays(self.lo, self.hi)
        mid = 0.5 * lo + 0.5 * hi  # no overflow; rounding is covered by the radius below
        rad = _up(np.maximum(_up(hi - mid), _up(mid - lo)))
        return mid, rad


def stack(parts, axis=0) -> Intervals:
    """np.stack of Intervals (or exact float arrays)."""
    parts = [p if isinstance(p, Intervals) else Intervals(p) for p in parts]
    los = np.broadcast_arrays(*[p.lo for p in parts])
    his = np.broadcast_arrays(*[p.hi for p in parts])
    return _make(np.stack(los, axis=axis), np.stack(his, axis=axis))


def matmul(a: Intervals, b) -> Intervals:
    """Interval (.., n, m) times interval or exact float (.., m, p): outward-rounded products and sums."""
    terms = _make(a.lo[..., :, :, None], a.hi[..., :, :, None]) * (
        _make(b.lo[..., None, :, :], b.hi[..., None, :, :]) if isinstance(b, Intervals) else b[..., None, :, :]
    )
    return terms.sum(axis=-2)
