"""The paper's HRP-2 experiments (Sec. VII, Figs. 11, 13, 15) as reproduced figures: the MuJoCo
HRP-2-class model walks each terrain with ``offline``, ``shift``, ``all`` and ``qp``
(:mod:`zmpmpc.studies.experiments`, which carries the method). Needs mujoco, placo, matplotlib;
imported only when a robot figure is asked for."""

from __future__ import annotations

import pathlib
from typing import Any, Sequence


def make_robot(name: str, out_dir: pathlib.Path, video: bool = True, short: bool = False,
               configurations: Sequence[str] | None = None, progress: bool = True,
               terrain: Any = None, walk_config: dict[str, Any] | None = None, **options: Any) -> dict[str, Any]:
    """Run experiment ``name`` into ``out_dir`` (``<name>_hrp2.png``, ``<name>_hrp2_top.png``,
    ``<name>_hrp2.mp4`` unless ``video=False``); return its numbers (written as ``<name>.json``
    by the caller). ``terrain``: another terrain preset (or a Terrain) under the experiment's plan; ``walk_config``:
    :class:`~zmpmpc.plants.hrp2.adapter.WalkConfig` fields set for every configuration (non-default loops);
    ``options``: further :class:`~zmpmpc.studies.experiments.ExperimentRun` fields (``start_offset``: the
    perturbed start)."""
    from zmpmpc.studies.experiments import CONFIGURATIONS, ExperimentRun, run_experiment

    run = ExperimentRun(name, CONFIGURATIONS if configurations is None else configurations, short=short,
                        terrain=terrain, walk_config=walk_config, **options)
    return run_experiment(run, out_dir, video=video, progress=progress)
