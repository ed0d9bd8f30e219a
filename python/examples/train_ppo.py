"""Train a PPO agent (Stable-Baselines3) to move the mesh along +y, one gait cycle a step,
for a few minutes; then roll the policy out. Not run in CI.
Run: python python/examples/train_ppo.py [TIMESTEPS]"""

import sys

import gymnasium as gym
from stable_baselines3 import PPO

import wormesh.gym  # registers wormesh/Mesh-v0

steps = int(sys.argv[1]) if len(sys.argv) > 1 else 20_000
kwargs = dict(gait="fig9a", reward="speed", direction_deg=90.0, max_cycles=40)
envs = wormesh.gym.make_vec(2, vectorization_mode="async", **kwargs)
model = PPO("MlpPolicy", envs, n_steps=256, batch_size=128, seed=1, verbose=1)
model.learn(total_timesteps=steps)
model.save("ppo_wormesh")

env = gym.make("wormesh/Mesh-v0", **kwargs)
obs, _ = env.reset(seed=0)
total = 0.0
for _ in range(40):
    action, _ = model.predict(obs, deterministic=True)
    obs, reward, terminated, truncated, _ = env.step(action)
    total += reward
    if terminated or truncated:
        break
print(f"mean speed along +y over the rollout: {total / 40:.3f} mm/s")
