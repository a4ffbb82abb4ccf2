import gymnasium as gym

import rvq  # registers rvq's environments: rvq/PointMass-v0, rvq/Navigation-v0, ...
from rvq.agents import load_agent, make_agent

env = gym.make("rvq/PointMass-v0")
agent = make_agent("rvq", env, seed=0)  # the defaults `rvq train gym:` derives for env
agent.learn(100_000)  # environment steps; alpha and epsilon fall over them
agent.save("point-mass.npz")

agent = load_agent("point-mass.npz", env)  # tables, step count and schedule come back
reached = 0
for episode in range(20):
    obs, info = env.reset(seed=1000 + episode)
    done = False
    while not done:
        action, _ = agent.predict(obs, deterministic=True)
        obs, reward, terminated, truncated, info = env.step(action)
        done = terminated or truncated
    reached += info["is_success"]
print(f"reached the goal in {reached} of 20 episodes")
