"""Comparisons with an independent reference that allow for the problem's conditioning.

Two correct solvers of an ill-conditioned equation differ by up to their own
forward errors, which can exceed a fixed tolerance (a DARE with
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


#: Slack within which a state counts as on a region's boundary, where two rules may pick either side.
BOUNDARY = 1e-9


def switching_law(ctrl, x, u_max):
    """The paper's on-line rule of an OGS or dVSC design from its own regions and gains, in numpy:
    the highest-index region holding ``x``, its gain ``u = -k x`` saturated; outside every region
    region 1's (the outermost) gain, region 0. Returns ``(u, region, near)``, ``near`` when ``x``
    lies within ``BOUNDARY`` of a region's boundary (either answer is right there)."""
    x = np.asarray(x, dtype=float)
    if hasattr(ctrl, "regions"):  # OGS: polytopes A x <= b
        slack = [b - A @ x for A, b in ctrl.regions]
        inside = [i for i, s in enumerate(slack) if np.all(s >= 0)]
        near = any(np.min(np.abs(s)) <= BOUNDARY * (1 + np.abs(x).max()) for s in slack)
    else:  # dVSC: ellipsoids x' R x <= c
        level = [(x @ R @ x, c) for R, c in zip(ctrl.shapes, ctrl.levels)]
        inside = [p for p, (v, c) in enumerate(level) if v <= c]
        near = any(abs(v - c) <= BOUNDARY * c for v, c in level)
    i = max(inside) if inside else None
    k = np.asarray(ctrl.gains)[0 if i is None else i]
    return float(np.clip(-k @ x, -u_max, u_max)), 0 if i is None else i + 1, near


def empc_law(ctrl, x, u_max):
    """An explicit MPC's first move at ``x`` from its own partition, in numpy: the first region
    ``A x <= b`` holding ``x``, ``u = c - k x`` of its first move, saturated. Returns ``(u, inside,
    near)``: ``u`` None outside the feasible set, ``near`` within ``BOUNDARY`` of a facet."""
    x = np.asarray(x, dtype=float)
    near, found = False, None
    for r, move in zip(ctrl.regions, ctrl.first_moves):
        s = np.asarray(r.b) - r.A @ x
        near |= bool(np.min(np.abs(s)) <= BOUNDARY * (1 + np.abs(x).max()))
        if found is None and np.all(s >= 0):
            found = float(np.clip(move[-1] - move[:-1] @ x, -u_max, u_max))
    return found, found is not None, near
