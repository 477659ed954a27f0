"""Nothing lost: the f3/f4 validation sweep keeps each finished cell and resumes to the same result."""

import json

import numpy as np
import pytest

pytest.importorskip("qpsolvers")

from zmpmpc.preview import preview_gains  # noqa: E402
from zmpmpc.validation.sensitivities import mpc_sweep  # noqa: E402


class Stop(Exception):
    pass


def test_interrupted_mpc_sweep_resumes_to_the_same_result(tmp_path):
    g = preview_gains()
    kw = dict(ms=(30,), deltas=np.array([1e-3, 1e-2]))
    ck = tmp_path / "mpc_sweep.partial.jsonl"
    n = [0]

    def stop_after_three(k):
        n[0] += k
        if n[0] == 3:
            raise Stop

    with pytest.raises(Stop):
        mpc_sweep(g, progress=stop_after_three, checkpoint=ck, **kw)
    assert len(ck.read_text().splitlines()) == 3
    resumed = mpc_sweep(g, checkpoint=ck, **kw)
    full = mpc_sweep(g, **kw)
    assert len(ck.read_text().splitlines()) == 6
    assert json.dumps(resumed, sort_keys=True, default=float) == json.dumps(full, sort_keys=True, default=float)
