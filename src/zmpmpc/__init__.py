"""zmpmpc: keep a walking humanoid in balance by adjusting its future reference ZMP.

Implements Nishiwaki & Kagami, "Strategies for Adjusting the ZMP Reference Trajectory for
Maintaining Balance in Humanoid Walking", ICRA 2010: preview control of the cart-table model
(Eqs. 1-8), the designed reference ZMP (Eqs. 12-14) and the sensitivities alpha (Eqs. 18/19) and
beta (Eqs. 24/25). The core needs only numpy and scipy; the simulation, whole-body and QP parts
import their packages only when used.

Example::

    import zmpmpc
    gains = zmpmpc.preview_gains(T=0.01, h=0.8, R1=1e6, R2=1.0, N=160)
    plan = zmpmpc.walk_forward(n_walking_steps=6, step_length=0.25)
    gen = zmpmpc.PreviewGenerator(gains)
    p_ref = plan.sample(0.0, 600 + gains.N, gains.T)
    traj = gen.generate(zmpmpc.CoMState.at_rest(p_ref[0]), p_ref, 600)
    zmpmpc.alpha(gains, m=30)   # d p_gen(k_s+1) / d x_f^{n+1}, step ends 0.3 s ahead
"""

from zmpmpc import _moved
from zmpmpc.cart_table import CartTable
from zmpmpc.footsteps import (
    FootstepPlan,
    GaitTiming,
    Sole,
    plan_from_body_path,
    step_in_place,
    walk_forward,
    walk_sideways,
    walk_turning,
)
from zmpmpc.generator import CoMState, PreviewGenerator, Trajectory
from zmpmpc.preview import PreviewGains, preview_gains
from zmpmpc.sensitivity import alpha, beta, extension_for, footstep_change

__version__ = "0.2.0"


def compiled_kernels() -> dict:
    """Each optional compiled kernel (``gi``, ``phase_cycle``, ``active_set``, ``lipm_block``) and whether it is
    loaded: name -> :class:`zmpmpc._ckernel.KernelStatus` (``loaded``, ``path``, ``origin``: ``"package"``,
    ``"cache"`` or ``"ZMPMPC_KERNEL_DIR"``, else ``reason``), as :func:`numpy.show_config` tells how numpy was
    built. Loads the libraries on the first call (not at ``import zmpmpc``); ``zmpmpc --version`` prints it."""
    from zmpmpc import _ckernel

    return _ckernel.status()


_moved.install()  # the 0.1 module paths (zmpmpc.online.*, zmpmpc.wholebody.*, ...), deprecated

__all__ = [
    "CartTable",
    "CoMState",
    "FootstepPlan",
    "GaitTiming",
    "PreviewGains",
    "PreviewGenerator",
    "Sole",
    "Trajectory",
    "alpha",
    "beta",
    "compiled_kernels",
    "extension_for",
    "footstep_change",
    "plan_from_body_path",
    "preview_gains",
    "step_in_place",
    "walk_forward",
    "walk_sideways",
    "walk_turning",
]
