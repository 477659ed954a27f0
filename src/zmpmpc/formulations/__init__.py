"""Readable QP formulations of the balance problem of Nishiwaki & Kagami (ICRA 2010).

f1_preview_qp  the preview law (Eq. 8) as an unconstrained finite-horizon QP
f2_zmp_mpc     ZMP MPC with support-polygon constraints (Wieber 2006)
f3_footsteps   + next footstep offset with the landing area (Herdt et al. 2010)
f4_duration    + current step's duration extension: linearised / enumerated / NLP
f5_adjustment  the small adjustment QP over (d, nu) through alpha and beta (Fig. 9 as one QP)
common         condensed cart-table maps, the preview-law closed loop, MPCInput from a plan
mpc            the f2/f3/f4 builder, unpacker and Opti oracle
base           the Formulation interface the QP adjuster uses (f3, f4, f5 implement it)

Each fN module: the math in its docstring, a CasADi Opti oracle (``solve_opti``, CasADi imported
inside it) and a fast numpy builder (``build_problem``) returning a :class:`zmpmpc.qp.Problem`.
Importing this package needs numpy only. See README.md beside this file.
"""

from zmpmpc.formulations.base import Formulation, Posed, decision_to_adjustment

__all__ = ["Formulation", "Posed", "decision_to_adjustment"]
