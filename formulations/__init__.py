"""The readable reference formulations of the balance problem of Nishiwaki & Kagami (ICRA 2010).

Written in CasADi ``Opti`` with the states, the dynamics and the decision as they are stated (the
math in each module's docstring); the package :mod:`zmpmpc.formulations` holds the fast forms of the
same problems (condensed numpy QPs, cached, compiled), and the validation tests
(tests/test_formulations_mpc.py, tests/test_f6_two_steps.py) hold those against these.

f1_preview_qp  the preview law (Eq. 8) as an unconstrained finite-horizon QP (Katayama et al. 1985)
f2_zmp_mpc     ZMP MPC with support-polygon constraints (Wieber 2006)
f3_footsteps   + the next footstep offset with the landing area (Herdt et al. 2010)
f4_duration    + the current step's duration extension: (a) linearised, (c) the continuous-timing NLP
f5_adjustment  the small adjustment QP over (d, nu) through alpha and beta (Fig. 9 as one QP)
f6_two_steps   the next two footsteps and their timing on the capture point (the bilinear original)
mpc            the one Opti problem behind f2, f3 and f4 (the preview law as pre-stabilisation)

Each module also re-exports the fast names of its package module (``build_problem``, ``unpack``, ...),
so code written against the 0.1 layout (``from formulations import f3_footsteps``) keeps working.
Importing this package needs numpy only; CasADi is imported inside the ``solve_*`` functions. The
package ``zmpmpc`` never imports it (tests/test_layers.py).
"""
