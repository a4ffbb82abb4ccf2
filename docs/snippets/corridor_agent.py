import gymnasium as gym

import corridor  # corridor.py in this folder: registers Corridor-v0
from rvq.agents import make_agent
from rvq.agents.callbacks import evaluate

agent = make_agent("rvq", gym.make("Corridor-v0"), seed=0)
agent.learn(10_000)
agent.save("corridor.npz")

test_env = gym.make("Corridor-v0")
test_env.reset(seed=100)  # seeds the test episodes' starts
returns, lengths = evaluate(agent, test_env, n_episodes=10)
print(f"greedy over 10 episodes: mean return {sum(returns) / 10:.2f}, "
      f"mean length {sum(lengths) / 10:.0f} steps")
