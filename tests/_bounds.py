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

import math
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


def solve(a, b) -> np.ndarray:
    """The exact solution of a x = b (object arrays of Fractions, ``a`` square and nonsingular) by Gaussian
    elimination in rational arithmetic: no rounding, so an exact similarity or residual can be built on it."""
    a = np.array(a, dtype=object)
    b = np.array(b, dtype=object)
    vec = b.ndim == 1
    if vec:
        b = b[:, None]
    n = a.shape[0]
    aug = np.concatenate([a, b], axis=1)
    for i in range(n):
        piv = next((r for r in range(i, n) if aug[r, i] != 0), None)
        if piv is None:
            raise ValueError("a: singular")
        if piv != i:
            aug[[i, piv]] = aug[[piv, i]]
        aug[i] = aug[i] / aug[i, i]
        for r in range(n):
            if r != i and aug[r, i] != 0:
                aug[r] = aug[r] - aug[r, i] * aug[i]
    x = aug[:, n:]
    return x[:, 0] if vec else x


def up(a) -> np.ndarray:
    """An object array of non-negative Fractions as doubles rounded up: the nearest double times (1 + 2 u) is at
    least the exact value (round to nearest is within u relative)."""
    return to_float(a) * (1.0 + 2.0 * U)


def real_eigenbasis(m, poles):
    """A real basis for the requested ``poles`` of the double matrix ``m``: for a real pole the eigenvector of
    ``numpy.linalg.eig`` nearest to it, for a pair a +/- ib (listed with the +ib member first, its conjugate
    next) the columns (Re v, Im v) of the eigenvector of a + ib, with the real block [[a, b], [-b, a]].

    Any nonsingular basis gives a rigorous result in :func:`eigen_enclosure` and the bounds (the
    similarity is formed exactly); a good one only makes the bound tight.

    Returns
    -------
    x : ndarray, shape (n, n)
        The basis (doubles).
    lam : object ndarray of Fraction, shape (n, n)
        The exact block diagonal matrix of the requested poles (the doubles of ``poles`` taken exactly).
    """
    m = np.asarray(m, dtype=float)
    poles = np.asarray(poles, dtype=complex)
    w, v = np.linalg.eig(m)
    n = m.shape[0]
    x = np.zeros((n, n))
    lam = exact(np.zeros((n, n)))
    i = 0
    while i < n:
        p = poles[i]
        j = int(np.argmin(np.abs(w - p)))
        if p.imag == 0.0:
            x[:, i] = v[:, j].real
            lam[i, i] = Fraction(float(p.real))
            i += 1
        else:
            if poles[i + 1] != np.conj(p) or p.imag < 0.0:
                raise ValueError("poles: a complex pair must be listed as a + ib, then a - ib")
            x[:, i], x[:, i + 1] = v[:, j].real, v[:, j].imag
            a, b = Fraction(float(p.real)), Fraction(float(p.imag))
            lam[i, i], lam[i, i + 1], lam[i + 1, i], lam[i + 1, i + 1] = a, b, -b, a
            i += 2
    return x, lam


def eigen_enclosure(m, poles) -> tuple[float, float]:
    """A radius r such that every eigenvalue of the exact matrix ``m`` lies within r of a requested pole, and an
    upper bound kappa of ||X||_F ||X^-1||_F for the basis X used, so that ||M^p||_2 <= kappa (max |pole| + r)^p
    (M^p = X (Lambda + F)^p X^-1 and ||Lambda + F||_2 <= ||Lambda||_2 + ||F||_2, Lambda normal).

    With a real basis X of the poles (:func:`real_eigenbasis`) and its block diagonal Lambda, the residual
    R = M X - X Lambda and F = X^-1 R are formed exactly, so M = X (Lambda + F) X^-1 is an exact similarity.
    Lambda is normal (its 2 x 2 blocks [[a, b], [-b, a]] are unitarily diagonalised by [[1, 1], [i, -i]] / sqrt 2),
    so by the Bauer-Fike theorem (Bauer & Fike 1960; Golub & Van Loan 2013, Thm. 7.2.2, with a normal matrix:
    condition number 1) every eigenvalue of Lambda + F, that is of M, lies within ||F||_2 <= ||F||_F of an
    eigenvalue of Lambda. When the discs of radius r about distinct poles are disjoint, each holds exactly as many
    eigenvalues of M as the pole's multiplicity among ``poles`` (the discs of Lambda + t F, t in [0, 1], move
    continuously and never meet): the enclosure is then a one-to-one matching.

    Parameters
    ----------
    m : object ndarray of Fraction, shape (n, n)
        The exact matrix (e.g. ``exact(A) - exact(B) @ exact(K)``).
    poles : array_like of complex, shape (n,)
        The requested poles, complex pairs as a + ib followed by a - ib.
    """
    m = np.asarray(m, dtype=object)
    n = m.shape[0]
    x, lam = real_eigenbasis(to_float(m), poles)
    ex = exact(x)
    sol = solve(ex, np.concatenate([m @ ex - ex @ lam, exact(np.eye(n))], axis=1))
    f, x_inv = sol[:, :n], sol[:, n:]
    return frobenius_up(f), frobenius_up(ex) * frobenius_up(x_inv)


def frobenius_up(a) -> float:
    """An upper bound of the Frobenius norm of an exact (Fraction) matrix: the sum of squares is exact, float()
    rounds it within u, the square root within u, each covered by a factor (1 + 2 u)."""
    ss = sum(v * v for v in np.asarray(a, dtype=object).ravel())
    return math.sqrt(float(ss) * (1.0 + 2.0 * U)) * (1.0 + 2.0 * U)


def eigvals_first_order_bound(m_float, m_error) -> np.ndarray:
    """Per eigenvalue of the double matrix ``m_float``, a first-order bound on the error of
    ``numpy.linalg.eigvals`` (LAPACK xGEEV, backward stable) as an eigenvalue of the exact matrix it was rounded
    from: (p(n) u ||M||_F + ||E||_F) / s_i, with ||E||_F the error of forming the double matrix (``m_error``, an
    entrywise bound), s_i = |y_i^H x_i| / (||y_i|| ||x_i||) the reciprocal condition number of eigenvalue i
    (left and right eigenvectors y_i, x_i), and p(n) = n^2 for the backward error of the Hessenberg QR algorithm
    (LAPACK Users' Guide, 3rd ed., 1999, sec. 4.8: "EERRBD = EPSMCH * ABNRM / RCONDE"; Golub & Van Loan 2013,
    sec. 7.5.6, backward error a modest multiple of u ||A||).

    Returns the bounds in the order of ``numpy.linalg.eig(m_float)[0]``, with those eigenvalues.
    """
    m_float = np.asarray(m_float, dtype=float)
    n = m_float.shape[0]
    w, vr = np.linalg.eig(m_float)
    with np.errstate(over="ignore", invalid="ignore"):  # a defective pair makes V^-1 huge: its s_i is then ~0
        vl = np.linalg.inv(vr).conj().T  # left eigenvectors: the rows of V^-1 (first order)
        s = np.abs(np.sum(vl.conj() * vr, axis=0)) / (np.linalg.norm(vl, axis=0) * np.linalg.norm(vr, axis=0))
    eta = n * n * U * np.linalg.norm(m_float) + np.linalg.norm(np.asarray(m_error, dtype=float))
    with np.errstate(divide="ignore", invalid="ignore"):  # a defective eigenvalue has no such bound (inf or nan)
        return w, eta / s


class SchurRecursion:
    """The bound (B) on a computed linear recursion z(k+1) = M z(k) + r(k) for long runs, without exact powers.

    An exact similarity M = T N T^-1 (T the double orthogonal factor of the real Schur form of fl(M), from
    ``scipy.linalg.schur``; T^-1 and N formed exactly, so T need not be exactly orthogonal) gives
    |M^p| = |T N^p T^-1| <= |T| |N|^p |T^-1| entrywise, so

        sum_{j<k} |M^(k-1-j)| rho(j) <= |T| S(k),  S(k) = |N| S(k-1) + |T^-1| rho(k-1),  S(0) = 0,

    a recursion of non-negative terms evaluated in double: each step is a sum of at most 2 n non-negative
    products per component, within gamma(2 n) of its exact value (Higham 2002, sec. 3.1), so every step is
    inflated by (1 + gamma(2 n)) and the result is an upper bound of the exact expression. N is quasi upper
    triangular up to an exact residual of size u ||M||: the transient of a non-normal M stays in its
    off-diagonal part (where it belongs), |T| and |T^-1| have entries of order 1 (T orthogonal to working
    accuracy), and |N|^p decays when every diagonal block has |N|'s spectral radius below 1 (|a| + |Im lambda|
    for a standardised 2 x 2 block [[a, b], [c, a]], Golub & Van Loan 2013, sec. 7.4.1). The cost is O(n^2) per
    step, whatever k.

    Parameters
    ----------
    m : object ndarray of Fraction, shape (n, n)
        The exact iteration matrix.
    """

    def __init__(self, m):
        import scipy.linalg

        m = np.asarray(m, dtype=object)
        n = m.shape[0]
        _, t = scipy.linalg.schur(to_float(m), output="real")
        et = exact(t)
        t_inv = solve(et, exact(np.eye(n)))
        self.n = n
        self.abs_t = np.abs(t)
        self.abs_t_inv = up(np.abs(t_inv))
        self.abs_n = up(np.abs(t_inv @ m @ et))
        if np.max(np.abs(np.linalg.eigvals(self.abs_n))) >= 1.0:
            raise ValueError("m: |N| does not decay (a spectral radius of |N| at or above 1)")
        self._s = np.zeros(n)
        self._grow = 1.0 + gamma(2 * n)

    def step(self, rho) -> np.ndarray:
        """Advance by one step whose local error is bounded by ``rho``; return the bound on |z(k) - M^k z(0)|."""
        self._s = (self.abs_n @ self._s + self.abs_t_inv @ np.asarray(rho, dtype=float)) * self._grow
        return (self.abs_t @ self._s) * (1.0 + gamma(self.n))


def solve_error_bound(a, x_hat, a_error=0.0, b_error=0.0) -> float:
    """A bound on ||x_hat - x||_2 (x_hat a vector, or the 2-norm of a matrix of columns), x the exact solution of
    A x = b with A the test's exact matrix and x_hat ``numpy.linalg.solve(a, b)`` for the double ``a``
    (LAPACK xGESV: LU with partial pivoting); ``a_error`` and ``b_error`` bound the 2-norms of a - A and of the
    double b minus the exact one (0 when the doubles are the exact data).

    Higham (2002), Thm. 9.4: the computed solution satisfies (a + da) x_hat = b with |da| <= gamma(3 n) |L||U| for
    the computed factors; so A (x_hat - x) = (b - B) - (da + a - A) x_hat exactly and
    ||x_hat - x|| <= ||A^-1|| (||da + a - A|| ||x_hat|| + ||b - B||) (the normwise perturbation bound, Higham 2002,
    Thm. 7.2, in this form). First order: ||a^-1||_2 and |L||U| are evaluated from the computed quantities (an
    O(u kappa) relative change), and ||A^-1|| <= ||a^-1|| / (1 - ||a^-1|| ||a - A||) covers the model's inverse.
    """
    import scipy.linalg

    a = np.asarray(a, dtype=float)
    n = a.shape[0]
    _, l, uu = scipy.linalg.lu(a)
    da = gamma(3 * n) * np.linalg.norm(np.abs(l) @ np.abs(uu)) + float(a_error)
    inv_norm = np.linalg.norm(np.linalg.inv(a), 2)
    if inv_norm * a_error >= 0.5:
        raise ValueError("a: too ill-conditioned for a first-order bound")
    inv_norm /= 1.0 - inv_norm * a_error
    rhs = da * np.linalg.norm(np.asarray(x_hat, dtype=float), 2) + float(b_error)
    return float(inflate(inv_norm * rhs, 4 * n))


def expm_exact(y, terms: int = 40):
    """exp(Y) for an exact (Fraction) matrix Y by its Taylor series to ``terms`` terms, in rational arithmetic,
    and a bound on the remainder in the Frobenius norm (a consistent norm, ||Y^k||_F <= ||Y||_F^k):
    ||sum_{k > K} Y^k / k!||_F <= t^(K+1) / (K+1)! / (1 - t / (K+2)), t = ||Y||_F (a geometric tail)."""
    y = np.asarray(y, dtype=object)
    n = y.shape[0]
    term = exact(np.eye(n))
    total = term.copy()
    for k in range(1, terms + 1):
        term = (term @ y) / k
        total = total + term
    t = frobenius_up(y)
    if t >= terms + 2:
        raise ValueError("terms: too few for ||Y||_F")
    rem = t ** (terms + 1) / math.factorial(terms + 1) / (1.0 - t / (terms + 2))
    return total, rem * (1.0 + gamma(terms + 4))


#: scipy.linalg.expm's largest Pade degree and its theta (Al-Mohy & Higham 2009, Table 3.1, m = 13).
_THETA_13 = 5.371920351148152


def expm_error_bound(x) -> float:
    """A first-order bound on ||expm(X) - exp(X)||_2 for scipy.linalg.expm of the double matrix X, the scaling and
    squaring method with a [m/m] Pade approximant r_m = q_m^-1 p_m, m <= 13 (Al-Mohy & Higham, SIAM J. Matrix
    Anal. Appl. 31, 2009; Higham, "Functions of Matrices", 2008, sec. 10.3), in the spectral norm (consistent,
    ||I||_2 = 1; an entry's modulus is at most the norm):

    * truncation: m and s are chosen so that r_m(2^-s X)^(2^s) = exp(X + dX) with ||dX|| <= u ||X|| (the theta_m of
      the paper, for the unit roundoff u), and ||exp(X + dX) - exp(X)|| <= ||dX|| e^(||X|| + ||dX||) (Higham 2008,
      Lemma 10.15, from the integral form of exp(A + E) - exp(A));
    * evaluation of p_m(Y) and q_m(Y) = p_m(-Y), Y = 2^-s X: their coefficients have modulus <= 2^-k / k!, so any
      scheme of products and sums (at most 2 m (n + 1) roundings per term) is within gamma(2 m (n + 1)) p_m(|Y|)
      entrywise (Higham 2002, sec. 3.1 and 3.5), of 2-norm <= gamma(2 m (n + 1)) e^(|| |Y| ||_2 / 2);
    * the solve q r = p: r_hat - r = q^-1 (dp - (dq + dQ) r_hat) with dQ the LU backward error gamma(3 n) |L||U|
      (Higham 2002, Thm. 9.4), so ||r_hat - r|| <= ||q^-1|| (||dp|| + (||dq|| + ||dQ||) ||r_hat||);
    * s squarings R <- R^2: each rounds within gamma(n) |R|^2 entrywise and maps an inherited error e to at most
      2 ||R|| e + e^2: e <- 2 ||R|| e + e^2 + gamma(n) || |R| ||^2.

    First order: q, its inverse and factors, r and the squares R are the computed doubles (O(u) relative changes of
    terms that are already O(u)). m and s are not part of scipy's interface: the bound is the largest over
    m = 13 (whose rounding count covers every lower degree) and s = s0, s0 + 1, s0 = max(0, ceil(log2(||X||_1 /
    theta_13))) (the paper's ell-correction adds at most a squaring for matrices of this size and normality).
    """
    import scipy.linalg

    x = np.asarray(x, dtype=float)
    n = x.shape[0]
    m = 13
    nx = float(np.linalg.norm(x, 2))
    s0 = max(0, math.ceil(math.log2(max(np.linalg.norm(x, 1), 1e-300) / _THETA_13)))
    c = [math.factorial(2 * m - k) * math.factorial(m) / (math.factorial(2 * m) * math.factorial(k)
                                                          * math.factorial(m - k)) for k in range(m + 1)]
    worst = 0.0
    for s in (s0, s0 + 1):
        y = x / 2.0 ** s
        pw = [np.eye(n)]
        for _ in range(m):
            pw.append(pw[-1] @ y)
        p = sum(ck * yk for ck, yk in zip(c, pw))
        q = sum(ck * (-1) ** k * yk for k, (ck, yk) in enumerate(zip(c, pw)))
        r = np.linalg.solve(q, p)
        _, l, uu = scipy.linalg.lu(q)
        dpq = gamma(2 * m * (n + 1)) * math.exp(np.linalg.norm(np.abs(y), 2) / 2.0)
        dlu = gamma(3 * n) * np.linalg.norm(np.abs(l) @ np.abs(uu), 2)
        e = np.linalg.norm(np.linalg.inv(q), 2) * (dpq + (dpq + dlu) * np.linalg.norm(r, 2))
        for _ in range(s):
            e = 2.0 * np.linalg.norm(r, 2) * e + e * e + gamma(n) * np.linalg.norm(np.abs(r), 2) ** 2
            r = r @ r
        worst = max(worst, e)
    trunc = U * nx * math.exp(nx * (1.0 + U))
    return float(inflate(worst + trunc, 8 * n))


def zoh_exact_and_bound(a, b, dt):
    """The exact zero-order hold of the double (a, b) at the double dt, exp([[a, b], [0, 0]] dt) as Fractions (its
    Taylor series, :func:`expm_exact`, whose Frobenius-norm remainder bounds the 2-norm), and a bound on the 2-norm
    (so on every entry) of the error of ``flexctl.papers.plants._lti.zoh`` (scipy.signal.cont2discrete, method "zoh":
    scipy.linalg.expm of the double X = fl(dt [[a, b], [0, 0]])) against it: the rounding of X (|dX| <= u |X|,
    ||dX||_2 <= u || |X| ||_2, propagated by
    ||exp(X + dX) - exp(X)|| <= ||dX|| e^(||X|| + ||dX||), Higham 2008, Lemma 10.15), :func:`expm_error_bound`,
    and the Taylor remainder. Returns (ad, bd, bound) with ad, bd the blocks of the exact reference."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    n, m = b.shape
    em = np.zeros((n + m, n + m))
    em[:n, :n], em[:n, n:] = a, b
    x = dt * em
    ref, rem = expm_exact(exact(em) * Fraction(float(dt)))
    nx = float(np.linalg.norm(x, 2))
    dx = U * float(np.linalg.norm(np.abs(x), 2))
    bound = dx * math.exp(nx + dx) + expm_error_bound(x) + rem
    return ref[:n, :n], ref[:n, n:], float(inflate(bound, 4))


def match(computed, targets) -> np.ndarray:
    """For each target the index of the nearest computed value; a ValueError unless that is one-to-one."""
    computed, targets = np.asarray(computed, dtype=complex), np.asarray(targets, dtype=complex)
    idx = np.array([int(np.argmin(np.abs(computed - t))) for t in targets])
    if sorted(idx.tolist()) != list(range(computed.size)):
        raise ValueError("computed: not one-to-one with the targets")
    return idx


def eigvals_at_poles(m_float, model_error, poles, pole_error):
    """The eigenvalues of the double matrix ``m_float`` at the requested ``poles``, with a derived bound each.

    The double matrix is within ``model_error`` (a bound on the Frobenius norm of m_float - M*) of a model matrix
    M* whose eigenvalues are within ``pole_error`` (per pole) of the double ``poles`` (e.g. the closed form of a
    realisation, rounded). Then:

    * the exact Bauer-Fike radius r of :func:`eigen_enclosure` (every eigenvalue of the double matrix, taken
      exactly, within r of its pole) is, to first order, at most kappa (n^2 u ||M||_F + model_error) +
      max pole_error: the residual of the computed basis (a backward-stable eigensolver, LAPACK Users' Guide,
      sec. 4.8) and the model's perturbation (Bauer & Fike 1960, kappa = ||X||_F ||X^-1||_F of the basis), plus
      the poles' own rounding; the enclosure is asserted to be within that, and one-to-one (disjoint discs);
    * each computed eigenvalue is within r plus its first-order error (:func:`eigvals_first_order_bound`, as an
      eigenvalue of the double matrix taken exactly) of its pole.

    Returns (w, bound, r, r_bound): the computed eigenvalues in the order of ``poles``, their bounds, the radius
    and its a priori bound.
    """
    m_float = np.asarray(m_float, dtype=float)
    poles = np.asarray(poles, dtype=complex)
    n = m_float.shape[0]
    r, kappa = eigen_enclosure(exact(m_float), poles)
    r_bound = float(inflate(kappa * (n * n * U * np.linalg.norm(m_float) + model_error)
                            + np.max(pole_error), 4))
    assert r <= r_bound, (r, r_bound)
    gaps = [abs(p - q) for i, p in enumerate(poles) for q in poles[i + 1:]]
    assert not gaps or 2.0 * r < min(gaps), "poles: the enclosure discs overlap"
    w, fb = eigvals_first_order_bound(m_float, np.zeros((n, n)))
    idx = match(w, poles)
    return w[idx], r + fb[idx], r, r_bound
