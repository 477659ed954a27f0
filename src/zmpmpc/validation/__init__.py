"""Validation sweeps (alpha/beta by finite differences and against the QP formulations)."""
