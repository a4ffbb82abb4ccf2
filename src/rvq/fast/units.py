"""The refinement units as numba kernels: SRRV (rvq.agents.rvq_agent) and SRV (rvq.agents.srv_q).

``explore_offset`` / ``mean_offset`` / ``learn_units`` dispatch on the agent kind, so the
episode loop is the same for Q (offset 0, nothing to learn), SRV-Q and RVQ.
"""

from __future__ import annotations

import math

from rvq.fast.agent import ADVANTAGE, PAPER, RVQ, SRV, TD, interpolated_value
from rvq.fast.jit import helper, leaf
from rvq.fast.numerics import copy_into, weighted_rows_gathered, weighted_sum, weighted_sum_gathered


@leaf
def _srrv_sigma(v):
    # rvq.units.srrv.srrv_sigma. Below -40, exp(v) < 2**-54 and 1 + exp(v) rounds to 1.0,
    # so the answer is 1.0 to the bit; skipping exp there also skips libm's slow path for
    # results that underflow, which a converged unit's large v hits every step.
    if v < -40.0:
        return 1.0
    return 1.0 / (1.0 + math.exp(min(700.0, v)))


@helper
def _srv_inputs(p, home, indices, weights, ws):
    """SRVQAgent._inputs: one-hot on the home cell, or the FCMAC memberships."""
    if p.q_on_cells:
        ws.unit_rows[0], ws.unit_weights[0] = home, 1.0
        return ws.unit_rows[:1], ws.unit_weights[:1]
    return indices, weights


@helper
def _srv_mean(p, tables, rows, weights, command, ws):
    weighted_rows_gathered(weights, tables.srv_w[:, command, :], rows, rows.shape[0], ws.mean, ws.products)
    return ws.mean


@helper
def _srv_r_hat(p, tables, rows, weights, command, ws):
    table = tables.ml_u if p.ml_critic else tables.srv_v
    return min(1.0, max(0.0, weighted_sum_gathered(weights, table[:, command], rows, rows.shape[0], ws.products)))


@helper
def _srv_sigma(p, r_hat):
    return max(1.0 - r_hat, p.srv_sigma_min)  # rvq.units.srv.srv_sigma


@helper
def explore_offset(p, tables, rng, home, indices, weights, command, ws):
    """The exploring offset inside ``command`` (the subclasses' _explore_offset), into ws.offset."""
    offset = ws.offset
    if p.kind == RVQ:
        mu, v = tables.srrv_mu[home, command], tables.srrv_v[home, command]
        for j in range(offset.shape[0]):
            sigma = max(_srrv_sigma(v[j]), p.srrv_sigma_min)  # eq. (18)
            offset[j] = min(max(mu[j] + sigma * rng.standard_normal(), -1.0), 1.0)  # eq. (19)
    elif p.kind == SRV:
        rows, xw = _srv_inputs(p, home, indices, weights, ws)
        mu = _srv_mean(p, tables, rows, xw, command, ws)
        sigma = _srv_sigma(p, _srv_r_hat(p, tables, rows, xw, command, ws))
        for j in range(offset.shape[0]):
            offset[j] = min(max(mu[j] + sigma * rng.standard_normal(), -1.0), 1.0)
    else:
        offset[:] = 0.0
    return offset


@helper
def mean_offset(p, tables, home, indices, weights, command, ws):
    """The greedy offset inside ``command`` (the subclasses' _mean_offset), into ws.offset."""
    offset = ws.offset
    if p.kind == RVQ:
        copy_into(offset, tables.srrv_mu[home, command], offset.shape[0])  # eq. (17)
    elif p.kind == SRV:
        rows, xw = _srv_inputs(p, home, indices, weights, ws)
        mu = _srv_mean(p, tables, rows, xw, command, ws)
        for j in range(offset.shape[0]):
            offset[j] = min(max(mu[j], -1.0), 1.0)
    else:
        offset[:] = 0.0
    return offset


@helper
def _unit_reinforcement(p, reward, v_next, v_here, terminated):
    """rvq.agents.reinforcement.unit_reinforcement."""
    if p.reinforcement == PAPER:
        return reward if terminated else v_next
    td = reward + (0.0 if terminated else p.gamma * v_next)
    if p.reinforcement == TD:
        return td
    return td - v_here


@helper
def learn_units(p, tables, home, indices, weights, command, offset, reward, next_indices, next_weights,
                terminated, ws):
    """The subclasses' _learn_units, after the Q update (the values see the new Q)."""
    if p.kind != RVQ and p.kind != SRV:
        return
    v_next = interpolated_value(p, tables, next_indices, next_weights, ws)
    v_here = interpolated_value(p, tables, indices, weights, ws) if p.reinforcement == ADVANTAGE else 0.0
    r_s = _unit_reinforcement(p, reward, v_next, v_here, terminated)
    if p.kind == RVQ:
        _learn_srrv(p, tables, home, command, offset, r_s)
    else:
        _learn_srv(p, tables, home, indices, weights, command, offset, r_s, ws)


@helper
def _learn_srrv(p, tables, cell, command, offset, r_s):
    """Eq. (22) with the r_max remedies (RVQAgent._learn_units)."""
    r_max = tables.srrv_r_max[cell, command]
    mu, v = tables.srrv_mu[cell, command], tables.srrv_v[cell, command]
    d = offset.shape[0]
    if r_max == -math.inf:
        copy_into(mu, offset, d)
        tables.srrv_r_max[cell, command] = r_s
        return
    gap = abs(r_s - r_max)
    if r_s > r_max:
        for j in range(d):
            v[j] += p.srrv_alpha * gap - p.srrv_beta * abs(offset[j] - mu[j])
        copy_into(mu, offset, d)
        tables.srrv_r_max[cell, command] = r_s
        return
    for j in range(d):
        v[j] += p.srrv_alpha * gap
    distance = 0.0
    for j in range(d):
        distance = max(distance, abs(offset[j] - mu[j]))
    if p.r_max_refresh > 0.0 and distance <= p.r_max_refresh:
        tables.srrv_r_max[cell, command] = r_s
    else:
        tables.srrv_r_max[cell, command] = r_max - p.r_max_decay * (r_max - r_s)


@helper
def _learn_srv(p, tables, home, indices, weights, command, offset, r_s, ws):
    """Eqs. (6)-(8), or the ML critic of eqs. (9)-(15) (SRVQAgent._learn_units).

    The reference writes gathered rows back with fancy indexing (``a[rows] += ...``): every
    new value comes from the old ones, and of repeated rows the last write wins. Hence
    the gather into ws.gathered before any write.
    """
    rows, xw = _srv_inputs(p, home, indices, weights, ws)
    n = rows.shape[0]
    d = offset.shape[0]
    r = min(1.0, max(0.0, (r_s - p.reward_low) / (p.reward_high - p.reward_low)))  # map_reward
    r_hat = _srv_r_hat(p, tables, rows, xw, command, ws)
    mu = _srv_mean(p, tables, rows, xw, command, ws)
    sigma = _srv_sigma(p, r_hat)
    srv_w = tables.srv_w
    old_w = ws.gathered
    for i in range(n):
        for j in range(d):
            old_w[i, j] = srv_w[rows[i], command, j]
    for i in range(n):
        scale = p.srv_alpha * xw[i]
        for j in range(d):
            srv_w[rows[i], command, j] = old_w[i, j] + scale * ((r - r_hat) * (offset[j] - mu[j]) / sigma)
    old_u, old_v = ws.gathered_v[0], ws.gathered_v[1]
    if not p.ml_critic:
        step = p.srv_beta * (r - r_hat)  # eq. (8)
        for i in range(n):
            old_u[i] = tables.srv_v[rows[i], command]
        for i in range(n):
            tables.srv_v[rows[i], command] = old_u[i] + step * xw[i]
        return
    for i in range(n):
        old_u[i] = tables.ml_u[rows[i], command]
        old_v[i] = tables.ml_v[rows[i], command]
    # rvq.units.ml_evaluation.ml_update on the gathered rows
    mu_r = weighted_sum(xw, old_u, n, ws.products)
    exponent = weighted_sum(xw, old_v, n, ws.products) + p.ml_v_th
    var_r = math.exp(min(50.0, max(-50.0, exponent)))
    error = r - mu_r
    step_u = p.srv_beta * (error / math.sqrt(var_r))
    step_v = p.ml_beta * ((error * error - var_r) / var_r)
    for i in range(n):
        tables.ml_u[rows[i], command] = old_u[i] + step_u * xw[i]
        tables.ml_v[rows[i], command] = old_v[i] + step_v * xw[i]

