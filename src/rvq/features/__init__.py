"""Input representations: the fuzzy CMAC (FCMAC) of Section III.A."""

from rvq.features.fcmac import FCMAC

__all__ = ["FCMAC"]
