"""rvq: real-valued Q-learning and cooperative robot learning.

Implements Hwang, Lo and Chen, "Real-Valued Q-learning in Multi-agent Cooperation": the
SRV and SRRV learning units, the maximum-likelihood action evaluation unit, the FCMAC
input representation, the RVQ agent and the paper's experiments, plus Gymnasium and
PettingZoo environments for them.
"""

__version__ = "0.1.0"


def _register_envs() -> None:
    # Registration only records entry-point strings, so importing rvq stays cheap.
    from gymnasium.envs.registration import register, registry

    if "rvq/Navigation-v0" not in registry:
        register(
            id="rvq/Navigation-v0",
            entry_point="rvq.envs.navigation:NavigationEnv",
            vector_entry_point="rvq.vector.navigation:NavigationVectorEnv",
            max_episode_steps=500,
        )
    if "rvq/NavigationMovingGoal-v0" not in registry:
        register(id="rvq/NavigationMovingGoal-v0", entry_point="rvq.envs.moving_goal:MovingGoalEnv",
                 max_episode_steps=500)
    if "rvq/BarCarryJoint-v0" not in registry:
        # no max_episode_steps: the environment itself truncates at max_cycles
        register(id="rvq/BarCarryJoint-v0", entry_point="rvq.envs.bar_joint:BarCarryJointEnv",
                 vector_entry_point="rvq.vector.bar:BarJointVectorEnv")
    # small continuous-control tasks (rvq.envs.control): (id, entry point, time limit, reward threshold)
    for env_id, entry_point, steps, threshold in (
        ("rvq/CartPoleContinuous-v0", "rvq.envs.cartpole_continuous:CartPoleContinuousEnv", 500, 475.0),
        ("rvq/AcrobotContinuous-v0", "rvq.envs.acrobot_continuous:AcrobotContinuousEnv", 500, -100.0),
        ("rvq/PointMass-v0", "rvq.envs.point_mass:PointMassEnv", 200, 1.0),
        ("rvq/PlanarReacher-v0", "rvq.envs.reacher:PlanarReacherEnv", 100, None),
        ("rvq/PointMassObstacle-v0", "rvq.envs.point_mass_obstacle:PointMassObstacleEnv", 300, 1.0),
    ):
        if env_id not in registry:
            register(id=env_id, entry_point=entry_point, max_episode_steps=steps, reward_threshold=threshold)


_register_envs()
