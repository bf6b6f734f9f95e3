"""search_r1: verified independently when built with `sdp`, a clear error otherwise."""

import os

import numpy as np
import pytest
import suspctl

BUILT_WITH_SDP = os.environ.get("SUSPCTL_EXPECT_SDP") == "1"


@pytest.mark.parametrize("model", [suspctl.QuarterCar2(), suspctl.QuarterCar4()], ids=["order2", "order4"])
def test_search_r1(model):
    if not BUILT_WITH_SDP:
        with pytest.raises(NotImplementedError, match="sdp"):
            suspctl.search_r1(model, [model.x0])
        return
    out = suspctl.search_r1(model, [model.x0])
    assert out["reason"] is None, out["reason"]
    R1 = out["R1"]
    d = suspctl.design_dvsc(model, R1=R1)
    # Re-check with numpy alone: Q_1 > 0, x0 in G_1, nesting (22).
    A, B = model.A, model.B
    K1 = d.gains[0][None, :]
    Q1 = -((A - B @ K1).T @ R1 + R1 @ (A - B @ K1))
    assert np.linalg.eigvalsh((Q1 + Q1.T) / 2).min() > 0
    x0 = np.array(model.x0)
    assert x0 @ d.shapes[0] @ x0 <= d.levels[0]
    for p in range(len(d.levels) - 1):
        M = d.shapes[p + 1] / d.levels[p + 1] - d.shapes[p] / d.levels[p]
        assert np.linalg.eigvalsh((M + M.T) / 2).min() > 0
