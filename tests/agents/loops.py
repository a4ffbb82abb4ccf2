"""The learning loop the agent tests drive an agent through, as a user writes it."""


def drive(agent, env, steps: int, seed: int, trace: list) -> None:
    """act / update for ``steps`` steps with a greedy step now and then; each action goes into ``trace``."""
    obs, _ = env.reset(seed=seed)
    for t in range(steps):
        action = agent.greedy(obs) if t % 7 == 3 else agent.act(obs)
        next_obs, reward, terminated, truncated, _ = env.step(action)
        agent.update(obs, action, reward, next_obs, terminated, truncated)
        trace.append(action.copy())
        obs = next_obs
        if terminated or truncated:
            obs, _ = env.reset()
            agent.reset()
