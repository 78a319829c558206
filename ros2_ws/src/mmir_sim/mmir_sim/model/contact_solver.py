"""Exact solution of one time step's stick-slip problem.

Each time step of the integrator asks for the generalized velocity u (n
values) that minimises the convex, piecewise-quadratic function

    1/2 u'Hu + g'u + sum_j h * D_j(w_j),     w_j = a_j'u + d_j,

where w_j is the sliding speed of friction contact j, and D_j its dissipation
rate: Fp_j * w + c_j w^2 / 2 for w > 0, -Fn_j * w + c_j w^2 / 2 for w < 0
(Fp, Fn the friction force levels for sliding each way, c a viscous
coefficient). This is the implicit (Moreau) step of a rigid-body system with
set-valued Coulomb friction: a contact sticks with w = 0 exactly while the
force it needs lies in [-Fn, Fp], and slides otherwise. There is no
regularisation, so a stuck module does not creep.

A contact may instead be compliant (stiffness k_j > 0, the skin's bristles):
while it sticks it behaves as a spring of deflection z_j, its force
-k (z_j + h w_j) (implicit), and it slides once that force reaches its limit.
This adds k h^2 (w_j + z_j / h)^2 / 2 to the function in place of w_j = 0.

The minimiser is found by its active set: each contact is STICK, SLIDE_POS or
SLIDE_NEG. For a given set the optimality conditions are linear; they are
solved, and the set is accepted when every sliding contact slides the way it
was assumed to and every stuck contact's force is within its limits. The
previous step's set is tried first (it is almost always right), then a few
corrections of the violated contacts, then every set in turn. Because the
function is strictly convex the accepted set gives the unique minimiser.
"""

import math

import numpy as np
from numba import njit

from .layout import SLIDE_NEG, SLIDE_POS, STICK

MAX_CORRECTIONS = 8
SPEED_TOL = 1e-10      # m/s: a stuck contact's residual speed, a slide's sign margin
FORCE_TOL = 1e-9       # relative to the force limit


@njit(cache=True, inline="always")
def _cholesky(a, n, out):
    """Lower Cholesky factor of the leading n x n block of a; False if not SPD."""
    for i in range(n):
        for j in range(i + 1):
            s = a[i, j]
            for k in range(j):
                s -= out[i, k] * out[j, k]
            if i == j:
                if s <= 0.0:
                    return False
                out[i, i] = math.sqrt(s)
            else:
                out[i, j] = s / out[j, j]
    return True


@njit(cache=True, inline="always")
def _cholesky_solve(chol, n, b, x):
    """Solve (L L') x = b for the leading n values."""
    for i in range(n):
        s = b[i]
        for k in range(i):
            s -= chol[i, k] * x[k]
        x[i] = s / chol[i, i]
    for i in range(n - 1, -1, -1):
        s = x[i]
        for k in range(i + 1, n):
            s -= chol[k, i] * x[k]
        x[i] = s / chol[i, i]


@njit(cache=True, inline="always")
def _gauss_solve(a, b, k, x):
    """Solve the k x k system a x = b in place by elimination with pivoting."""
    for col in range(k):
        pivot = col
        for row in range(col + 1, k):
            if abs(a[row, col]) > abs(a[pivot, col]):
                pivot = row
        if pivot != col:
            for c in range(k):
                a[col, c], a[pivot, c] = a[pivot, c], a[col, c]
            b[col], b[pivot] = b[pivot], b[col]
        diag = a[col, col]
        for row in range(col + 1, k):
            f = a[row, col] / diag
            for c in range(col, k):
                a[row, c] -= f * a[col, c]
            b[row] -= f * b[col]
    for row in range(k - 1, -1, -1):
        s = b[row]
        for c in range(row + 1, k):
            s -= a[row, c] * x[c]
        x[row] = s / a[row, row]


@njit(cache=True)
def make_workspace(n, m):
    """Scratch arrays for :func:`solve` with n velocities and m contacts."""
    return (np.empty((n, n)), np.empty((n, n)), np.empty(n), np.empty(n),
            np.empty((m, n)), np.empty((m, m)), np.empty(m), np.empty(m),
            np.empty(m, np.int64), np.empty(m, np.int8))


@njit(cache=True, inline="always")
def try_active_set(modes, H, g, A, d, Fp, Fn, visc, stiff, defl, h, n, m, u, eta, w, work):
    """Solve the optimality conditions for one active set.

    Fills u, eta (stick impulses) and w (contact speeds). Returns the largest
    violation of the set's assumptions (0 when the set is the right one) and
    leaves in work[9] the mode each violated contact should change to.
    """
    Hp, chol, gp, y, Z, S, rhs, sol, stuck, proposal = work
    for i in range(n):
        gp[i] = g[i]
        for k in range(n):
            Hp[i, k] = H[i, k]
    for j in range(m):
        if modes[j] == STICK:
            if stiff[j] > 0.0:
                # compliant stick: an implicit spring on the contact speed
                weight = h * h * stiff[j]
                for i in range(n):
                    gp[i] += (h * stiff[j] * defl[j] + weight * d[j]) * A[j, i]
                    for k in range(n):
                        Hp[i, k] += weight * A[j, i] * A[j, k]
            continue
        level = Fp[j] if modes[j] == SLIDE_POS else -Fn[j]
        for i in range(n):
            gp[i] += h * (level + visc[j] * d[j]) * A[j, i]
            if visc[j] > 0.0:
                for k in range(n):
                    Hp[i, k] += h * visc[j] * A[j, i] * A[j, k]
    if not _cholesky(Hp, n, chol):
        return math.inf
    for i in range(n):
        gp[i] = -gp[i]
    _cholesky_solve(chol, n, gp, y)
    n_stuck = 0
    for j in range(m):
        if modes[j] == STICK and stiff[j] <= 0.0:
            stuck[n_stuck] = j
            n_stuck += 1
    for s in range(n_stuck):
        _cholesky_solve(chol, n, A[stuck[s]], Z[s])
    if n_stuck > 0:
        largest = 0.0
        for s in range(n_stuck):
            js = stuck[s]
            r = d[js]
            for i in range(n):
                r += A[js, i] * y[i]
            rhs[s] = r
            for t in range(n_stuck):
                v = 0.0
                for i in range(n):
                    v += A[js, i] * Z[t, i]
                S[s, t] = v
            largest = max(largest, S[s, s])
        # A tiny ridge keeps redundant stick constraints (both modules stuck
        # while the crank rests) solvable; inconsistent ones show up below as
        # a residual speed.
        for s in range(n_stuck):
            S[s, s] += 1e-12 * largest + 1e-300
        _gauss_solve(S, rhs, n_stuck, sol)
    for i in range(n):
        u[i] = y[i]
        for s in range(n_stuck):
            u[i] -= Z[s, i] * sol[s]
    for j in range(m):
        eta[j] = 0.0
        proposal[j] = modes[j]
    for s in range(n_stuck):
        eta[stuck[s]] = sol[s]
    violation = 0.0
    for j in range(m):
        v = d[j]
        for i in range(n):
            v += A[j, i] * u[i]
        w[j] = v
        if modes[j] == STICK and stiff[j] > 0.0:
            eta[j] = h * stiff[j] * (defl[j] + h * v)
        if modes[j] == STICK:
            upper = h * Fp[j]
            lower = -h * Fn[j]
            scale = h * max(Fp[j], Fn[j]) + 1e-300
            excess = max(eta[j] - upper, lower - eta[j]) / scale
            if excess > FORCE_TOL:
                proposal[j] = SLIDE_POS if eta[j] > upper else SLIDE_NEG
                violation = max(violation, excess)
            if abs(v) > SPEED_TOL and stiff[j] <= 0.0:
                violation = max(violation, abs(v) / SPEED_TOL * FORCE_TOL)
        elif modes[j] == SLIDE_POS and v < -SPEED_TOL:
            proposal[j] = STICK
            violation = max(violation, -v / SPEED_TOL * FORCE_TOL)
        elif modes[j] == SLIDE_NEG and v > SPEED_TOL:
            proposal[j] = STICK
            violation = max(violation, v / SPEED_TOL * FORCE_TOL)
    return violation


@njit(cache=True)
def solve(modes, H, g, A, d, Fp, Fn, visc, stiff, defl, h, n, m, u, eta, w, work):
    """Find the stick-slip state and velocity of one step; see the module doc.

    modes (int8[m]) holds the previous step's modes on entry and the solution
    on exit. Returns the number of active sets tried.
    """
    proposal = work[9]
    tries = 0
    for _ in range(MAX_CORRECTIONS):
        tries += 1
        if try_active_set(modes, H, g, A, d, Fp, Fn, visc, stiff, defl, h, n, m, u, eta, w,
                          work) <= FORCE_TOL:
            return tries
        for j in range(m):
            modes[j] = proposal[j]
    best = math.inf
    best_code = 0
    trial = np.empty(m, np.int8)
    for code in range(3 ** m):
        c = code
        for j in range(m):
            trial[j] = c % 3
            c //= 3
        tries += 1
        violation = try_active_set(trial, H, g, A, d, Fp, Fn, visc, stiff, defl, h, n, m, u,
                                   eta, w, work)
        if violation <= FORCE_TOL:
            for j in range(m):
                modes[j] = trial[j]
            return tries
        if violation < best:
            best = violation
            best_code = code
    for j in range(m):
        modes[j] = best_code % 3
        best_code //= 3
    try_active_set(modes, H, g, A, d, Fp, Fn, visc, stiff, defl, h, n, m, u, eta, w, work)
    return tries
