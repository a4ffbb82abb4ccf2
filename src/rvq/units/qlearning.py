"""Q-learning over aggregated states, eq. (20), and the policy-weighted state value.

Rows of Q are aggregated states (FCMAC cells), columns are commands.
"""

from __future__ import annotations

import numpy as np


def q_update(q_sa: float, r: float, v_next: float, alpha: float, gamma: float) -> float:
    """Q(X, a) <- (1 - alpha) Q(X, a) + alpha (r + gamma V(X')), eq. (20)."""
    return (1.0 - alpha) * q_sa + alpha * (r + gamma * v_next)


def policy_probabilities(
    q_row: np.ndarray, exploration: str, epsilon: float = 0.0, temperature: float = 1.0
) -> np.ndarray:
    """pi(X, .) for one state: ``greedy``, ``epsilon``-greedy or ``boltzmann``.

    Ties in the greedy choice share the greedy mass equally, so the value of a state whose
    commands are all untried is their common value.
    """
    n = q_row.shape[0]
    if exploration == "boltzmann":
        z = (q_row - q_row.max()) / temperature
        p = np.exp(z)
        return p / p.sum()
    best = q_row == q_row.max()
    greedy = best / best.sum()
    if exploration == "greedy":
        return greedy
    if exploration == "epsilon":
        return (1.0 - epsilon) * greedy + epsilon / n
    raise ValueError(f"unknown exploration {exploration!r}")


def state_value(q_row: np.ndarray, probabilities: np.ndarray) -> float:
    """V(X) = sum_a pi(X, a) Q(X, a), the value used in eqs. (20) and (21)."""
    return float(np.dot(probabilities, q_row))
