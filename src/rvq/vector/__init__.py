"""Native vector environments: ``gymnasium.make_vec(id, num_envs=N, vectorization_mode="vector_entry_point")``.

Each steps ``N`` copies of an rvq environment with the environment's own rules
(rvq.envs): in one compiled call per step when numba is importable (rvq.compiled), in plain
Python over the same functions otherwise. Sub-environment ``i`` has its own Generator,
seeded as ``gymnasium.vector.SyncVectorEnv`` seeds it, so that observations, rewards,
terminations, truncations and infos equal ``vectorization_mode="sync"``'s bit for bit,
autoreset included (Gymnasium 1.x's default next-step mode).
"""

from rvq.vector.bar import BarJointVectorEnv
from rvq.vector.navigation import NavigationVectorEnv

__all__ = ["BarJointVectorEnv", "NavigationVectorEnv"]
