"""Comparisons with an independent reference that allow for the problem's conditioning.

Two correct solvers of an ill-conditioned equation differ by up to their own
forward errors, which can exceed a fixed tolerance (issue 25: a DARE with
cond(S) = 1.9e6 where python-control's S is off by 4e-9 relative). Each
solution's forward error is estimated from its residual through the
equation's linearisation (one Newton step); a comparison then allows
``RTOL`` plus ``FACTOR`` times the reference's estimate, which stays ``RTOL``
on well-conditioned cases. Only the reference's own estimate widens it, so a
wrong answer (whose residual is large) cannot loosen its own check. The estimate is first-order: against 40-digit
Newton refinement (mpmath) it was within a factor 2 of the true error on the
worst seeded cases, hence ``FACTOR`` 10.
"""

import numpy as np
import scipy.linalg as sla

RTOL = 1e-9
FACTOR = 10.0


def rel(a, b):
    """Relative Frobenius distance of a from b."""
    return np.linalg.norm(np.asarray(a) - np.asarray(b)) / max(np.linalg.norm(b), 1e-300)


def agree(ours, ref, err_ref=0.0):
    """ours equals ref within RTOL, widened by the reference's estimated forward error err_ref (a norm)."""
    tol = RTOL + FACTOR * err_ref / max(np.linalg.norm(ref), 1e-300)
    return rel(ours, ref) <= tol


def riccati_residual(G, H, Q, R, S):
    """G' S G - S - G' S H (R + H' S H)^-1 H' S G + Q."""
    return G.T @ S @ G - S - G.T @ S @ H @ np.linalg.solve(R + H.T @ S @ H, H.T @ S @ G) + Q


def dare_errors(G, H, Q, R, S):
    """Estimated forward errors (Frobenius norms) of S as a DARE solution and of its gain K(S).

    The Newton correction d solves Acl' d Acl - d + res = 0 (the DARE linearised
    at S); the gain K = (R + H'SH)^-1 H'SG then moves by (R + H'SH)^-1 H' d Acl.
    """
    M = R + H.T @ S @ H
    acl = G - H @ np.linalg.solve(M, H.T @ S @ G)
    d = sla.solve_discrete_lyapunov(acl.T, riccati_residual(G, H, Q, R, S))
    return np.linalg.norm(d), np.linalg.norm(np.linalg.solve(M, H.T @ d @ acl))


def dlqr_cross_errors(G, H, Q, R, N, S):
    """dare_errors of the DARE with a cross weight N: the plain one of G - H R^-1 N', Q - N R^-1 N' (same S, gain error)."""
    rint = np.linalg.solve(R, N.T)
    return dare_errors(G - H @ rint, H, Q - N @ rint, R, S)


def lyap_error(A, Q, X):
    """Forward error of X in A X + X A' + Q = 0: the correction d with A d + d A' = -residual."""
    return np.linalg.norm(sla.solve_continuous_lyapunov(A, -(A @ X + X @ A.T + Q)))


def dlyap_error(G, Q, X):
    """Forward error of X in G X G' - X + Q = 0: the correction d with G d G' - d + residual = 0."""
    return np.linalg.norm(sla.solve_discrete_lyapunov(G, G @ X @ G.T - X + Q))
