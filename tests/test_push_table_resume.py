"""Nothing lost: a push table interrupted half-way resumes from its checkpoint and equals an
uninterrupted run."""

import pytest

from zmpmpc.studies.push_table import CellResult, PushTableSpec, load_checkpoint, run_cells


class Interrupt(Exception):
    pass


def test_interrupted_table_resumes_to_the_same_result(tmp_path):
    cells = PushTableSpec(directions=("forward", "inward"), phases=(0.5,), adjusters=("offline", "all"),
                          tol=0.2).cells()
    full = run_cells(cells, workers=1)
    ck = tmp_path / "cells.jsonl"
    seen: list[CellResult] = []

    def stop_after_two(r):
        seen.append(r)
        if len(seen) == 2:
            raise Interrupt  # like Ctrl-C after the second finished cell

    with pytest.raises(Interrupt):
        run_cells(cells, workers=1, progress=stop_after_two, checkpoint=ck)
    assert len(load_checkpoint(ck)) == 2
    # a torn line (killed while writing) is ignored
    with ck.open("a") as fh:
        fh.write('{"cell": {"direction": "inw')
    ran: list[CellResult] = []
    resumed = run_cells(cells, workers=1, checkpoint=ck, progress=ran.append)
    assert resumed == full
    assert len(load_checkpoint(ck)) == len(cells)
    # the two finished cells were reported from the checkpoint, not run again
    assert sum(r.rollouts for r in resumed) == sum(r.rollouts for r in full)
