"""Readable QP formulations of the balance problem of Nishiwaki & Kagami (ICRA 2010).

f1_preview_qp  the preview law (Eq. 8) as an unconstrained finite-horizon QP
f2_zmp_mpc     ZMP MPC with support-polygon constraints (Wieber 2006)
f3_footsteps   + next footstep offset with the landing area (Herdt et al. 2010)
f4_duration    + current step's duration extension: linearised / enumerated / NLP
f5_adjustment  the small adjustment QP over (d, nu) through alpha and beta (Fig. 9 as one QP)
common         condensed cart-table maps, the preview-law closed loop, MPCInput from a plan
mpc            the f2/f3/f4 builder and unpacker
base           the Formulation interface the QP adjuster uses (f3, f4, f5 implement it)

Each fN module: the math in its docstring and a fast numpy builder (``build_problem``) returning a
:class:`zmpmpc.qp.Problem`. The readable CasADi Opti references of the same problems (``solve_opti``,
f4's ``solve_nlp``) are the repository's top-level ``formulations/`` folder, which the validation
tests hold these against; the 0.1 names ``zmpmpc.formulations.fN_*.solve_opti`` still resolve there
for one release (a DeprecationWarning). Importing this package needs numpy only. See README.md
beside this file.
"""

from zmpmpc.formulations.base import Formulation, Posed, decision_to_adjustment

__all__ = ["Formulation", "Posed", "decision_to_adjustment"]
