"""Gullapalli's stochastic real-valued (SRV) unit, eqs. (3)-(8) of the paper.

The unit keeps two weight vectors over its input x: ``w`` for the mean action and ``v``
for the predicted reinforcement. Inputs are arrays over the active features (for a lone
unit, ``x = [1.0]``); weights are the matching gathered entries of a table.
"""

from __future__ import annotations

from typing import Literal

import numpy as np

from rvq.rule import rule
from rvq.units.ml_evaluation import ml_steps
from rvq.units.numerics import copy_into, weighted_rows_gathered, weighted_sum_gathered
from rvq.units.qlearning import CELL

Critic = Literal["lms", "ml"]
LMS, ML = 0, 1
CRITIC_CODES = {"lms": LMS, "ml": ML}
"""p.critic: the SRV-Q agent's predicted reinforcement, by the delta rule or the ML unit."""


def srv_mean(w: np.ndarray, x: np.ndarray) -> float:
    """Mean action mu = sum_i w_i x_i, eq. (3)."""
    return float(np.dot(w, x))


def srv_predicted_reinforcement(v: np.ndarray, x: np.ndarray) -> float:
    """Predicted reinforcement r_hat = v . x, kept in [0, 1] so that s(r_hat) is a valid spread."""
    return min(1.0, max(0.0, float(np.dot(v, x))))


@rule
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


@rule(reach="called")
def srv_delta_w(r: float, r_hat: float, a: float, mu: float, sigma: float) -> float:
    """Delta w = (r - r_hat) (a - mu) / sigma, eq. (7): the normalised perturbation, signed by the surprise."""
    return (r - r_hat) * (a - mu) / sigma


def srv_mean_update(
    w: np.ndarray, x: np.ndarray, r: float, r_hat: float, a: float, mu: float, sigma: float, scale: float, alpha: float
) -> np.ndarray:
    """Eqs. (6)-(7): w <- w + alpha Delta w x, for a lone unit. Returns the new weights.

    The normalised perturbation (a - mu) / sigma of eq. (7) is measured in the same
    units as sigma, hence ``sigma * scale`` when actions are scaled.
    """
    return w + (alpha * x) * srv_delta_w(r, r_hat, a, mu, sigma * scale)


def srv_critic_update(v: np.ndarray, x: np.ndarray, r: float, r_hat: float, beta: float) -> np.ndarray:
    """Eq. (8): the delta rule v <- v + beta (r - r_hat) x. Returns the new weights."""
    return v + (beta * (r - r_hat)) * x


@rule(reach="called")
def map_reward(r: float, low: float, high: float) -> float:
    """Map a reward from [low, high] affinely onto [0, 1], clipping outside values.

    The SRV unit needs r in [0, 1] (sigma = 1 - r_hat must stay in [0, 1]); tasks whose
    rewards live elsewhere declare their range and pass through this map.
    """
    return min(1.0, max(0.0, (r - low) / (high - low)))


# --- the SRV-Q agent's units: one per (cell, command), inputs the FCMAC memberships ---------


@rule
def srv_inputs(p, home, indices, weights, ws):
    """The unit's input vector into ws.unit_rows / ws.unit_weights: one-hot on the home
    cell, or the FCMAC memberships. Returns its length."""
    if p.q_features == CELL:
        ws.unit_rows[0], ws.unit_weights[0] = home, 1.0
        return 1
    copy_into(ws.unit_rows, indices, indices.shape[0])
    copy_into(ws.unit_weights, weights, weights.shape[0])
    return indices.shape[0]


@rule
def srv_unit_mean(tables, n, command, ws):
    """mu = sum_i w_i x_i, eq. (3), over the n inputs of srv_inputs, per action dimension, into ws.mean."""
    weighted_rows_gathered(ws.unit_weights, tables.srv_w[:, command, :], ws.unit_rows, n, ws.mean, ws.products)


@rule
def srv_unit_r_hat(p, tables, n, command, ws):
    """The predicted reinforcement in [0, 1]: the LMS critic's v . x, or the ML critic's mu_r (eq. 9)."""
    table = tables.ml_u if p.critic == ML else tables.srv_v
    return min(1.0, max(0.0, weighted_sum_gathered(ws.unit_weights, table[:, command], ws.unit_rows, n,
                                                   ws.products)))


# inlined, though only the srv agents run it: left a call inside their episode loop, it cost about half their step
@rule
def srv_learn(p, tables, home, indices, weights, command, offset, r_s, ws):
    """Eqs. (6)-(8), or the ML critic of eqs. (9)-(15), on the unit of (x, command).

    ``r_s`` is mapped onto [0, 1] by p.reward_low / p.reward_high. Every new weight is
    computed from the old ones (gathered into ws first): of repeated rows the last write
    wins, as numpy's fancy-indexed assignment does.
    """
    n = srv_inputs(p, home, indices, weights, ws)
    rows, xw = ws.unit_rows, ws.unit_weights
    d = offset.shape[0]
    r = map_reward(r_s, p.reward_low, p.reward_high)
    r_hat = srv_unit_r_hat(p, tables, n, command, ws)
    srv_unit_mean(tables, n, command, ws)
    mu = ws.mean
    sigma = srv_sigma(r_hat, p.sigma_min)
    srv_w = tables.srv_w
    old_w = ws.gathered
    for i in range(n):
        for j in range(d):
            old_w[i, j] = srv_w[rows[i], command, j]
    for i in range(n):
        scale = p.srv_alpha * xw[i]
        for j in range(d):
            srv_w[rows[i], command, j] = old_w[i, j] + scale * srv_delta_w(r, r_hat, offset[j], mu[j], sigma)
    old_u, old_v = ws.gathered_v[0], ws.gathered_v[1]
    if p.critic != ML:
        step = p.srv_beta * (r - r_hat)  # eq. (8)
        for i in range(n):
            old_u[i] = tables.srv_v[rows[i], command]
        for i in range(n):
            tables.srv_v[rows[i], command] = old_u[i] + step * xw[i]
        return
    for i in range(n):
        old_u[i] = tables.ml_u[rows[i], command]
        old_v[i] = tables.ml_v[rows[i], command]
    step_u, step_v = ml_steps(xw, old_u, old_v, n, r, p.ml_v_th, p.srv_beta, p.ml_beta, ws.products)
    for i in range(n):
        tables.ml_u[rows[i], command] = old_u[i] + step_u * xw[i]
        tables.ml_v[rows[i], command] = old_v[i] + step_v * xw[i]
