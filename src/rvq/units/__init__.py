"""The paper's learning units as small pure functions over numpy arrays.

A "unit" here is a row of a table addressed by index (for example every (cell, command)
pair of an agent); these functions read and write gathered values, never per-unit objects.
"""

from rvq.units.ml_evaluation import ml_mean, ml_update, ml_variance
from rvq.units.qlearning import policy_probabilities, q_update, state_value
from rvq.units.srrv import SRRVState, srrv_sigma, srrv_update
from rvq.units.srv import (
    map_reward,
    srv_critic_update,
    srv_mean,
    srv_mean_update,
    srv_predicted_reinforcement,
    srv_sample,
    srv_sigma,
)

__all__ = [
    "SRRVState",
    "map_reward",
    "ml_mean",
    "ml_update",
    "ml_variance",
    "policy_probabilities",
    "q_update",
    "srrv_sigma",
    "srrv_update",
    "srv_critic_update",
    "srv_mean",
    "srv_mean_update",
    "srv_predicted_reinforcement",
    "srv_sample",
    "srv_sigma",
    "state_value",
]
