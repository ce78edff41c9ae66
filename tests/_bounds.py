"""Rounding-error bounds for the tests: a tolerance is derived from the operations and the matrices of the test,
never read off what one machine prints.

The model is the standard one of Higham, "Accuracy and Stability of Numerical Algorithms" (2nd ed., 2002), sec.
2.2 and 3.1: every basic operation is exact then rounded, fl(a op b) = (a op b)(1 + d), |d| <= u with the unit
roundoff u = 2^-53 of IEEE double (round to nearest). A fused multiply-add rounds once where the separate
multiply and add round twice, so a bound that counts two roundings per product-and-add covers both. With
gamma(n) = n u / (1 - n u) (Higham eq. 3.8):

* a sum of N products s = sum_t a_t b_t evaluated in ANY order, each product rounded or fused into an addition,
  satisfies |fl(s) - s| <= gamma(N) sum_t |a_t| |b_t| (Higham sec. 3.1, eq. 3.5, which holds for every order
  of evaluation). A matrix-vector product with inner dimension n is n such
  products per row: |fl(A x) - A x| <= gamma(n) |A| |x| componentwise, whatever BLAS kernel, vector width or
  FMA a machine uses;
* a linear recursion z(k+1) = M z(k) computed with local errors r(j) (z(k+1) = M z(k) + r(j) exactly, where
  |r(j)| <= rho(j) componentwise) from an exact start z(0) equals M^k z(0) + sum_{j<k} M^(k-1-j) r(j), so

      |z(k) - M^k z(0)| <= sum_{j<k} |M^(k-1-j)| rho(j)                                        (B)

  componentwise, with |M^p| the entrywise modulus of the p-th power of the exact M. The condition growth of the
  recursion is in |M^p| (for a non-normal M, |M^p| can exceed |M|^p's spectral decay for small p by orders of
  magnitude, and |M|^p can grow while M^p decays: the bound uses the exact powers, not |M|^p).

(B) is first order: the rho(j) are evaluated from the computed vectors instead of the exact ones, a relative
change O(u) of a term that is already O(u); the neglected terms are O(u^2) relative to the bound. The bound
itself is evaluated in double from non-negative terms, a relative error below gamma(number of terms) (Higham
Lemma 3.1 and sec. 4.2), included by ``inflate``.

The reference M^k z(0) is computed exactly with rational arithmetic (every double is a dyadic rational), so
the reference contributes no error of its own: rounding M = A - L C to double and powering it in double (as
``np.linalg.matrix_power`` does) is itself an error of the size being tested.
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np

#: Unit roundoff of IEEE double, round to nearest (Higham 2002, Table 2.1).
U = 2.0 ** -53


def gamma(n: int) -> float:
    """gamma(n) = n u / (1 - n u) (Higham 2002, eq. 3.8): the bound on |prod (1 + d_i)^(+/-1) - 1| for n
    roundings."""
    if n * U >= 1.0:
        raise ValueError("n: n u must be below 1")
    return n * U / (1.0 - n * U)


def inflate(bound, terms: int):
    """The bound evaluated in double times (1 + gamma(terms)): a sum of ``terms`` non-negative doubles is within
    gamma(terms - 1) of its exact value (Higham 2002, Lemma 3.1 and sec. 4.2), so the result is an upper bound of
    the exact bound."""
    return np.asarray(bound, dtype=float) * (1.0 + gamma(max(int(terms), 1)))


def exact(a) -> np.ndarray:
    """A float array as an object array of Fractions, exactly (every double is a dyadic rational)."""
    a = np.asarray(a, dtype=float)
    out = np.empty(a.shape, dtype=object)
    for idx, v in np.ndenumerate(a):
        out[idx] = Fraction(float(v))
    return out


def to_float(a) -> np.ndarray:
    """An object array of Fractions rounded to the nearest doubles."""
    a = np.asarray(a, dtype=object)
    return np.array([float(v) for v in a.ravel()], dtype=float).reshape(a.shape)


def abs_diff(computed, reference) -> np.ndarray:
    """|computed - reference| entrywise, the difference formed exactly (computed doubles, reference Fractions) and
    then rounded to double (a relative change <= u of the difference, far below any bound it is compared to)."""
    return np.abs(to_float(exact(computed) - np.asarray(reference, dtype=object)))


def sum_of_products(*pairs) -> np.ndarray:
    """sum_t |A_t| |v_t| for the pairs (A_t, v_t) (matrices and vectors, or vectors and scalars): times gamma(N)
    with N the number of products per component, the rounding bound of that expression in any order."""
    total = 0.0
    for a, v in pairs:
        a, v = np.abs(np.asarray(a, dtype=float)), np.abs(np.asarray(v, dtype=float))
        total = total + (a @ v if a.ndim == 2 else a * v)
    return np.asarray(total, dtype=float)


class LinearRecursion:
    """The exact trajectory M^k z(0) and the bound (B) on a computed z(k), step by step.

    Parameters
    ----------
    m : object ndarray of Fraction, shape (n, n)
        The exact iteration matrix (built with :func:`exact` from the test's double matrices, e.g.
        ``exact(A) - exact(L) @ exact(C)``).
    z0 : array_like, shape (n,)
        The exact start (doubles, taken exactly).

    Call :meth:`step` once per computed step with the componentwise bound rho(j) on that step's local error; it
    returns the exact z(k) (Fractions) and the bound on |z(k) - M^k z(0)| accumulated so far.
    """

    def __init__(self, m, z0):
        self.m = np.asarray(m, dtype=object)
        n = self.m.shape[0]
        self.z = exact(z0)
        self._abs_powers = [np.eye(n)]  # |M^p| rounded to double, p = 0, 1, ...
        self._power = exact(np.eye(n))
        self._rhos: list[np.ndarray] = []

    def step(self, rho) -> tuple[np.ndarray, np.ndarray]:
        """Advance by one step whose local error is bounded by ``rho`` (componentwise); return (exact z(k), bound)."""
        self._rhos.append(np.asarray(rho, dtype=float))
        self.z = self.m @ self.z
        k = len(self._rhos)
        while len(self._abs_powers) < k:
            self._power = self._power @ self.m
            # |M^p| rounded up: the nearest double times (1 + u) is >= the exact modulus
            self._abs_powers.append(np.abs(to_float(self._power)) * (1.0 + U))
        bound = sum(self._abs_powers[k - 1 - j] @ self._rhos[j] for j in range(k))
        return self.z, inflate(bound, k * self.m.shape[0])
