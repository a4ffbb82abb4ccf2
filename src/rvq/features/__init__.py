"""Input representations: the fuzzy CMAC (FCMAC) of Section III.A, and tile coding over the same tables."""

from rvq.features.fcmac import FCMAC

__all__ = ["FCMAC"]
