"""The paper's learning rules as small pure functions over numbers and numpy arrays.

A "unit" here is a row of a table addressed by index (for example every (cell, command)
pair of an agent); these functions read and write table entries, never per-unit objects.
Each is written once, in the subset of Python that numba compiles: the agents call them
as they are, and the compiled engine (rvq.compiled) compiles these same functions.
"""

from rvq.units.ml_evaluation import ml_mean, ml_steps, ml_update, ml_variance
from rvq.units.qlearning import q_update, row_value
from rvq.units.reinforcement import unit_reinforcement
from rvq.units.srrv import SRRVState, srrv_learn, srrv_sigma, srrv_update
from rvq.units.srv import (
    map_reward,
    srv_critic_update,
    srv_delta_w,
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
    "ml_steps",
    "ml_update",
    "ml_variance",
    "q_update",
    "row_value",
    "srrv_learn",
    "srrv_sigma",
    "srrv_update",
    "srv_critic_update",
    "srv_delta_w",
    "srv_mean",
    "srv_mean_update",
    "srv_predicted_reinforcement",
    "srv_sample",
    "srv_sigma",
    "unit_reinforcement",
]
