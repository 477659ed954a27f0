"""Readable QP formulations of the balance problem of Nishiwaki & Kagami (ICRA 2010).

f1_preview_qp  the preview law (Eq. 8) as an unconstrained finite-horizon QP
f2_zmp_mpc     ZMP MPC with support-polygon constraints (Wieber 2006)
f3_footsteps   + next footstep offset with the landing area (Herdt et al. 2010)
f4_duration    + current step's duration extension: linearised / enumerated / NLP
f5_adjustment  the small adjustment QP over (d, nu) through alpha and beta (Fig. 9 as one QP)

Each module: the math in its docstring, a CasADi Opti oracle (``solve_opti``) and a fast numpy
builder (``build_problem``) returning a :class:`zmpmpc.qp.Problem`. See README.md.
"""
