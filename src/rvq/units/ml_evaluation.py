"""The maximum-likelihood action evaluation unit, eqs. (9)-(15) of the paper.

The reinforcement is modelled as r ~ N(mu_r, sigma_r^2): a y-unit predicts the mean
(eq. 9) and a v-unit the variance through an exponential (eq. 10), so the variance stays
positive. Both learn by descending the negative log-likelihood (eqs. 12-14) with a step
size proportional to sigma_r (eq. 15).
"""

from __future__ import annotations

import math

import numpy as np

from rvq.rule import rule
from rvq.units.numerics import weighted_sum, weighted_sum_n


def ml_mean(u: np.ndarray, x: np.ndarray) -> float:
    """mu_r = sum_i u_i x_i, eq. (9)."""
    return float(weighted_sum(x, u))


def ml_variance(v: np.ndarray, x: np.ndarray, v_th: float) -> float:
    """sigma_r^2 = exp(sum_i v_i x_i + v_th), eq. (10).

    The exponent is clamped to [-50, 50] so a wild input cannot overflow to inf or
    underflow to a zero variance that eq. (15) would divide by.
    """
    return math.exp(min(50.0, max(-50.0, float(weighted_sum(x, v)) + v_th)))


@rule(reach="called")
def ml_steps(x, u, v, n, r, v_th, eta, beta, products):
    """The scalar steps of eq. (15) for inputs ``x[:n]``: ``(step_u, step_v)``.

    u <- u + step_u x with step_u = eta (1 / sigma_r) (r - mu_r);
    v <- v + step_v x with step_v = beta (1 / sigma_r^2) ((r - mu_r)^2 - sigma_r^2).
    The second is the gradient of the negative log-likelihood (eq. 12) with respect to the
    exponent of eq. (10), up to a factor 1/2 absorbed in beta. ``products`` is scratch.
    """
    mu_r = weighted_sum_n(x, u, n, products)
    var_r = math.exp(min(50.0, max(-50.0, weighted_sum_n(x, v, n, products) + v_th)))
    error = r - mu_r
    return eta * (error / math.sqrt(var_r)), beta * ((error * error - var_r) / var_r)


def ml_update(
    u: np.ndarray, v: np.ndarray, x: np.ndarray, r: float, v_th: float, eta: float, beta: float
) -> tuple[np.ndarray, np.ndarray]:
    """One step of eq. (15) and its companion for the v-unit (:func:`ml_steps`); returns the new (u, v)."""
    step_u, step_v = ml_steps(x, u, v, x.shape[0], r, v_th, eta, beta, np.empty(x.shape[0]))
    return u + step_u * x, v + step_v * x
