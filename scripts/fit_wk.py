"""Fit the 4-state design filter of ISO 2631-1 Wk (``WK_FIT`` in laws/ride.rs).

Minimises the largest relative error against ISO 2631-1:1997 Table 3 over
its 23 one-third-octave centres, 0.5-80 Hz, of the gain

    k (s^2 + 2 pi a s + (2 pi)^2 b) / ((s^2 + 2 pi c s + (2 pi)^2 d) (s^2 + 2 pi e s + (2 pi)^2 g))

from seeded random starts (least squares on the log gain, then the
minimax by SLSQP). Run: ``python scripts/fit_wk.py`` (numpy, scipy; about a minute).
"""

import numpy as np
import scipy.optimize as so

TABLE = np.array([
    (0.5, 418), (0.63, 459), (0.8, 477), (1.0, 482), (1.25, 484), (1.6, 494), (2.0, 531), (2.5, 631),
    (3.15, 804), (4.0, 967), (5.0, 1039), (6.3, 1054), (8.0, 1036), (10.0, 988), (12.5, 902), (16.0, 768),
    (20.0, 636), (25.0, 513), (31.5, 405), (40.0, 314), (50.0, 246), (63.0, 186), (80.0, 132),
], dtype=float)
F, WK = TABLE[:, 0], TABLE[:, 1] / 1000
TAU = 2 * np.pi


def gain(p, f):
    a, b, c, d, e, g, k = np.exp(p)
    s = 1j * TAU * f
    quad = lambda x, y: s**2 + TAU * x * s + TAU**2 * y  # noqa: E731
    return k * np.abs(quad(a, b) / (quad(c, d) * quad(e, g)))


def log_error(p):
    return np.log(gain(p, F) / WK)


def minimax(p0):
    x0 = np.r_[p0, np.abs(log_error(p0)).max()]
    cons = [{"type": "ineq", "fun": lambda x: x[-1] - log_error(x[:-1])}, {"type": "ineq", "fun": lambda x: x[-1] + log_error(x[:-1])}]
    return so.minimize(lambda x: x[-1], x0, constraints=cons, method="SLSQP", options={"maxiter": 3000, "ftol": 1e-15}).x[:-1]


def main():
    rng = np.random.default_rng(2026)
    best = None
    for _ in range(200):
        p0 = np.log([rng.uniform(0.5, 10), rng.uniform(1, 50), rng.uniform(1, 10), rng.uniform(5, 50), rng.uniform(5, 100), rng.uniform(50, 1500), 1.0])
        p0[-1] = -np.mean(np.log(gain(p0, F) / WK))
        with np.errstate(all="ignore"):
            try:
                p = minimax(so.least_squares(log_error, p0).x)
            except (ValueError, np.linalg.LinAlgError):
                continue
            worst = np.abs(gain(p, F) / WK - 1).max()
        if np.isfinite(worst) and (best is None or worst < best[0]):
            best = (worst, p)
    worst, p = best
    print(f"largest relative error over 0.5-80 Hz: {worst:.4f}")
    print("WK_FIT = [" + ", ".join(f"{v:.9g}" for v in np.exp(p)) + "]")
    print("errors at the centres:", np.round(gain(p, F) / WK - 1, 4).tolist())


if __name__ == "__main__":
    main()
