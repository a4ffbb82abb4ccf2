"""How often a Pendulum-v1 policy pushes at full torque away from the top, beside value iteration on the task's
own dynamics: each seed's saved agent of an `rvq train gym:Pendulum-v1` run, greedy on the same N starts (reset seeds
20 000 + k), and a near-optimal policy from value iteration over a (theta, theta-dot) grid, bilinear between nodes.

Away from the top means |theta| > 1; full torque |u| >= 1.95 of the task's 2. A swing-up with a torque this bounded
pumps at full torque; a policy that seldom does needs more swings.

Usage: python tools/pendulum_torque.py RUN_FOLDER [N]     (N starts, 100 unless given; the first 5 seeds' agents)
"""
import json
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np

import rvq  # noqa: F401  (the agent files' environments)
from rvq.agents import load_agent

G, MASS, LENGTH, DT, MAX_SPEED, MAX_TORQUE = 10.0, 1.0, 1.0, 0.05, 8.0, 2.0  # Pendulum-v1's defaults
THETAS, SPEEDS, TORQUES, GAMMA = np.linspace(-np.pi, np.pi, 181), np.linspace(-MAX_SPEED, MAX_SPEED, 161), \
    np.linspace(-MAX_TORQUE, MAX_TORQUE, 41), 0.995


def wrap(theta):
    return (theta + np.pi) % (2 * np.pi) - np.pi


def step(theta, speed, u):
    """Pendulum-v1's step: the next angle and speed, and the step's cost."""
    cost = wrap(theta) ** 2 + 0.1 * speed ** 2 + 0.001 * u ** 2
    speed = np.clip(speed + (3 * G / (2 * LENGTH) * np.sin(theta) + 3.0 / (MASS * LENGTH ** 2) * u) * DT,
                    -MAX_SPEED, MAX_SPEED)
    return theta + speed * DT, speed, cost


def interpolate(values, theta, speed):
    fi = (wrap(theta) + np.pi) / (2 * np.pi) * (THETAS.size - 1)
    fj = (speed + MAX_SPEED) / (2 * MAX_SPEED) * (SPEEDS.size - 1)
    i, j = np.clip(np.floor(fi).astype(int), 0, THETAS.size - 2), np.clip(np.floor(fj).astype(int), 0, SPEEDS.size - 2)
    a, b = fi - i, fj - j
    return (values[i, j] * (1 - a) * (1 - b) + values[i + 1, j] * a * (1 - b)
            + values[i, j + 1] * (1 - a) * b + values[i + 1, j + 1] * a * b)


def value_iteration():
    theta, speed = np.meshgrid(THETAS, SPEEDS, indexing="ij")
    after = [step(theta, speed, u) for u in TORQUES]
    values = np.zeros_like(theta)
    for _ in range(2000):
        new = np.min([c + GAMMA * interpolate(values, t, s) for t, s, c in after], axis=0)
        if np.max(np.abs(new - values)) < 1e-4:
            return new
        values = new
    return values


def play(env, policy, starts):
    """The policy's mean return over the starts, and its share of full-torque steps away from the top."""
    returns, far, full = [], 0, 0
    for seed in starts:
        obs, _ = env.reset(seed=seed)
        total, done = 0.0, False
        while not done:
            u = float(policy(obs))
            if abs(np.arctan2(obs[1], obs[0])) > 1.0:
                far, full = far + 1, full + (abs(u) >= 0.975 * MAX_TORQUE)
            obs, reward, terminated, truncated, _ = env.step(np.array([u], dtype=np.float32))
            total, done = total + reward, terminated or truncated
        returns.append(total)
    return float(np.mean(returns)), full / max(far, 1)


run, n = Path(sys.argv[1]), int(sys.argv[2]) if len(sys.argv) > 2 else 100
env, starts = gym.make("Pendulum-v1"), [20_000 + k for k in range(n)]
values = value_iteration()


def optimal(obs):
    theta, speed = np.arctan2(obs[1], obs[0]), obs[2]
    return TORQUES[int(np.argmin([c + GAMMA * interpolate(values, t, s) for t, s, c in
                                  (step(theta, speed, u) for u in TORQUES)]))]


mean, share = play(env, optimal, starts)
print(f"value iteration: mean return {mean:8.1f}, full torque on {share:.0%} of the steps away from the top")
for seed in range(min(5, json.loads((run / "summary.json").read_text())["seeds"])):
    agent = load_agent(run / "agents" / f"seed_{seed:03d}.npz", env)
    agent.reset()
    mean, share = play(env, lambda obs: agent.greedy(obs)[0], starts)
    print(f"seed {seed}:          mean return {mean:8.1f}, full torque on {share:.0%} of the steps away from the top")
