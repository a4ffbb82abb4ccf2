"""Gullapalli's stochastic real-valued (SRV) unit, eqs. (3)-(8) of the paper.

The unit keeps two weight vectors over its input x: ``w`` for the mean action and ``v``
for the predicted reinforcement. Inputs are arrays over the active features (for a lone
unit, ``x = [1.0]``); weights are the matching gathered entries of a table.
"""

from __future__ import annotations

import numpy as np


def srv_mean(w: np.ndarray, x: np.ndarray) -> float:
    """Mean action mu = sum_i w_i x_i, eq. (3)."""
    return float(np.dot(w, x))


def srv_predicted_reinforcement(v: np.ndarray, x: np.ndarray) -> float:
    """Predicted reinforcement r_hat = v . x, kept in [0, 1] so that s(r_hat) is a valid spread."""
    return min(1.0, max(0.0, float(np.dot(v, x))))


def srv_sigma(r_hat: float, sigma_min: float = 0.0) -> float:
    """Exploration sigma = s(r_hat) = 1 - r_hat, eq. (4), floored at ``sigma_min``.

    The floor keeps eq. (7) finite: its perturbation is divided by sigma.
    """
    return max(1.0 - r_hat, sigma_min)


def srv_sample(rng: np.random.Generator, mu: float, sigma: float, scale: float, low: float, high: float) -> float:
    """Activation a ~ N(mu, (sigma * scale)^2), eq. (5), clipped to the action range [low, high].

    ``scale`` converts the unit-free sigma of eq. (4) into action units (half the range).
    """
    a = mu + sigma * scale * float(rng.standard_normal())
    return min(high, max(low, a))


def srv_mean_update(
    w: np.ndarray, x: np.ndarray, r: float, r_hat: float, a: float, mu: float, sigma: float, scale: float, alpha: float
) -> np.ndarray:
    """Eqs. (6)-(7): w <- w + alpha (r - r_hat) ((a - mu) / (sigma * scale)) x.

    The normalised perturbation (a - mu) / sigma of eq. (7) is measured in the same
    units as sigma, hence the division by ``sigma * scale`` when actions are scaled.
    Returns the new weights.
    """
    delta_w = (r - r_hat) * ((a - mu) / (sigma * scale))
    return w + alpha * delta_w * x


def srv_critic_update(v: np.ndarray, x: np.ndarray, r: float, r_hat: float, beta: float) -> np.ndarray:
    """Eq. (8): the delta rule v <- v + beta (r - r_hat) x. Returns the new weights."""
    return v + beta * (r - r_hat) * x


def map_reward(r: float, low: float, high: float) -> float:
    """Map a reward from [low, high] affinely onto [0, 1], clipping outside values.

    The SRV unit needs r in [0, 1] (sigma = 1 - r_hat must stay in [0, 1]); tasks whose
    rewards live elsewhere declare their range and pass through this map.
    """
    return min(1.0, max(0.0, (r - low) / (high - low)))
