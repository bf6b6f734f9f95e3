"""Seeded random test systems of order 1-6 with known spectra.

Each system is built from a chosen spectrum (so its class is known, not
inferred): stable, lightly damped, marginally stable, or unstable, in
continuous time; discrete versions come from exact ZOH.
"""

import numpy as np

KINDS = ("stable", "lightly_damped", "marginal", "unstable")


def spectrum(rng, n, kind):
    """n eigenvalues (conjugate pairs kept together) of the given class."""
    lam = []
    while len(lam) < n:
        pair = n - len(lam) >= 2 and rng.random() < 0.6
        w = rng.uniform(0.5, 20.0)
        if kind == "stable":
            re = -rng.uniform(0.2, 10.0)
        elif kind == "lightly_damped":
            re = -rng.uniform(0.005, 0.05) * w
            pair = pair or True
        elif kind == "marginal":
            re = 0.0
        else:
            re = rng.uniform(0.1, 5.0) if rng.random() < 0.5 or not lam else -rng.uniform(0.2, 5.0)
        if pair and n - len(lam) >= 2:
            lam += [complex(re, w), complex(re, -w)]
        elif kind == "marginal" and any(v == 0 for v in lam):
            lam.append(complex(-rng.uniform(0.5, 5.0), 0))  # one integrator only
        else:
            lam.append(complex(re, 0))
    return lam[:n]


def real_block(lam):
    """Real block-diagonal matrix with spectrum lam."""
    n = len(lam)
    d = np.zeros((n, n))
    i = 0
    while i < n:
        z = lam[i]
        if z.imag != 0:
            d[i : i + 2, i : i + 2] = [[z.real, z.imag], [-z.imag, z.real]]
            i += 2
        else:
            d[i, i] = z.real
            i += 1
    return d


def system(seed, n, kind, m=1):
    """(A, B) with spectrum of the given kind, a well-conditioned random basis."""
    rng = np.random.default_rng(seed)
    lam = spectrum(rng, n, kind)
    q, _ = np.linalg.qr(rng.standard_normal((n, n)))
    s = q @ np.diag(rng.uniform(0.5, 2.0, n))
    A = s @ real_block(lam) @ np.linalg.inv(s)
    B = rng.standard_normal((n, m))
    return A, B, lam


def cases(count=60):
    """`count` seeded (seed, n, kind) triples covering orders 1-6 and every kind."""
    out = []
    for i in range(count):
        out.append((1000 + i, 1 + i % 6, KINDS[(i // 6) % len(KINDS)]))
    return out
