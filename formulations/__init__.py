"""QP formulations of the balance problem, one per module (readable CasADi oracle + fast matrices)."""
