"""Kajita's ZMP feedback for the LIPM plant: the law and its gains live in the core, :mod:`zmpmpc.zmp_feedback`
(one statement of the law for every plant); this module names them where the LIPM plant's users look."""

from __future__ import annotations

from zmpmpc.zmp_feedback import feedback_gains, zmp_demand

__all__ = ["feedback_gains", "zmp_demand"]
