"""What stepping many model variants in lock-step would gain on this CPU.

    python bench/bench_lockstep.py

The batch target (20,000 simulated s per wall s for 64 variants)
is far beyond one variant at a time (bench_model.py). The usual way out is
to lay the variants side by side and let the compiler step them with SIMD
instructions. This measures that gain on the half of a model step that
suits it best: the kinematics, mass matrix and its Cholesky factor, the
free velocity, the contact rows and the Delassus matrix (3 velocities, 4
friction contacts, as in kernel._step), for 64 variants in one loop,
compiled with numba's loop vectorizer on and off. The libm sine and cosine
calls are not vectorized by a PyPI numba (no SVML), so they run in a loop
of their own, timed apart.
"""

import math
import os
import subprocess
import sys
import time

import numpy as np
from numba import njit

VARIANTS = 64
REPEATS = 4000
TRIG_ROWS = 8  # sin and cos of the crank angle, phi1, phi2 and theta


@njit(error_model='numpy', cache=False)
def trigonometry(psi, phi2, theta, trig):
    """trig[:, v] = sin and cos of variant v's angles (a scalar libm loop)."""
    for v in range(psi.shape[0]):
        phi1 = phi2[v] + theta[v]
        trig[0, v] = math.sin(psi[v])
        trig[1, v] = math.cos(psi[v])
        trig[2, v] = math.sin(phi1)
        trig[3, v] = math.cos(phi1)
        trig[4, v] = math.sin(phi2[v])
        trig[5, v] = math.cos(phi2[v])
        trig[6, v] = math.sin(theta[v])
        trig[7, v] = math.cos(theta[v])


@njit(error_model='numpy', cache=False)
def assemble(trig, rate, velocity, mass, inertia, radius, coupler, out):
    """One step's assembly for every variant; out[v] sums W and w0 so no work is dropped.

    rate: crank rate (rad/s), velocity: (3, V) body 2's velocity (m/s, rad/s),
    mass, inertia: per module (kg, kg m^2), radius, coupler: crank and coupler (m).
    """
    for v in range(out.shape[0]):
        sp, cp, s1, c1, s2, c2, st, ct = (
            trig[0, v],
            trig[1, v],
            trig[2, v],
            trig[3, v],
            trig[4, v],
            trig[5, v],
            trig[6, v],
            trig[7, v],
        )
        r = radius[v]
        root = math.sqrt(coupler[v] ** 2 - r * r * sp * sp)
        ext = r * cp + root
        drive = (-r * sp - r * r * sp * cp / root) * rate[v]
        t02 = -ext * s2
        t12 = ext * c2
        m1 = mass[v]
        m2 = mass[v]
        j12 = 2.0 * inertia[v]
        # H = T' M T and g = T' M (c - V) for u = (vx2, vy2, omega2)
        h00 = m1 + m2
        h02 = m1 * t02
        h12 = m1 * t12
        h22 = m1 * (t02 * t02 + t12 * t12) + j12
        e0 = drive * c2 - velocity[0, v]
        e1 = drive * s2 - velocity[1, v]
        g0 = m1 * e0 - m2 * velocity[0, v]
        g1 = m1 * e1 - m2 * velocity[1, v]
        g2 = m1 * (t02 * e0 + t12 * e1) - j12 * velocity[2, v]
        l00 = math.sqrt(h00)
        l11 = math.sqrt(h00)
        l20 = h02 / l00
        l21 = h12 / l11
        l22 = math.sqrt(h22 - l20 * l20 - l21 * l21)
        # contact rows: each module's forward and transverse speed
        rows = (
            c1,
            s1,
            c1 * t02 + s1 * t12,
            -s1,
            c1,
            -s1 * t02 + c1 * t12,
            c2,
            s2,
            0.0,
            -s2,
            c2,
            0.0,
        )
        free = (drive * ct, -drive * st, 0.0, 0.0)
        y0 = -g0 / l00
        y1 = -g1 / l11
        y2 = (-g2 - l20 * y0 - l21 * y1) / l22
        u2 = y2 / l22
        u1 = (y1 - l21 * u2) / l11
        u0 = (y0 - l20 * u2) / l00
        total = 0.0
        for j in range(4):
            a0, a1, a2 = rows[3 * j], rows[3 * j + 1], rows[3 * j + 2]
            q0 = a0 / l00
            q1 = a1 / l11
            q2 = (a2 - l20 * q0 - l21 * q1) / l22
            z2 = q2 / l22
            z1 = (q1 - l21 * z2) / l11
            z0 = (q0 - l20 * z2) / l00
            for k in range(4):
                total += rows[3 * k] * z0 + rows[3 * k + 1] * z1 + rows[3 * k + 2] * z2
            total += a0 * u0 + a1 * u1 + a2 * u2 + free[j]
        out[v] = total


def per_variant_ns(function, *args):
    """Smallest time of REPEATS calls over several tries, per variant and call (ns)."""
    function(*args)
    best = math.inf
    for _ in range(5):
        start = time.perf_counter()
        for _ in range(REPEATS):
            function(*args)
        best = min(best, time.perf_counter() - start)
    return best / (REPEATS * VARIANTS) * 1e9


def measure():
    """Time per variant (ns) of the trigonometry and the assembly, as compiled here."""
    rng = np.random.default_rng(1)
    psi, phi2, theta = (rng.uniform(-3.0, 3.0, VARIANTS) for _ in range(3))
    trig = np.empty((TRIG_ROWS, VARIANTS))
    trigonometry(psi, phi2, theta, trig)
    velocity = rng.uniform(-0.3, 0.3, (3, VARIANTS))
    mass = rng.uniform(0.17, 0.22, VARIANTS)
    inertia = mass * (0.1**2 + 0.076**2) / 12.0
    out = np.empty(VARIANTS)
    assembly = per_variant_ns(
        assemble,
        trig,
        np.full(VARIANTS, 37.7),
        velocity,
        mass,
        inertia,
        np.full(VARIANTS, 0.012),
        np.full(VARIANTS, 0.04),
        out,
    )
    return per_variant_ns(trigonometry, psi, phi2, theta, trig), assembly


def main():
    """Print both figures with the vectorizer on, then off (in a child process)."""
    if os.environ.get('NUMBA_LOOP_VECTORIZE') == '0':
        print('%.2f %.2f' % measure())
        return
    trig_ns, simd_ns = measure()
    child = subprocess.run(
        [sys.executable, __file__],
        capture_output=True,
        text=True,
        check=True,
        env=dict(os.environ, NUMBA_LOOP_VECTORIZE='0'),
    )
    _, scalar_ns = (float(x) for x in child.stdout.split())
    print(f"one step's assembly, {VARIANTS} variants in one loop (ns per variant):")
    print(f'  without SIMD {scalar_ns:6.1f}')
    print(f'  with SIMD    {simd_ns:6.1f}   ({scalar_ns / simd_ns:.1f}x)')
    print(
        f'  plus its sines and cosines, scalar libm: {trig_ns:.1f}; assembly with them '
        f'{(scalar_ns + trig_ns) / (simd_ns + trig_ns):.1f}x faster in lock-step'
    )


if __name__ == '__main__':
    main()
