"""Cloning coaware's formation keeping, on batched worlds (DAgger: behaviour cloning that also
learns from the states its own mistakes lead to).

1. A ``BatchedEnv`` in which nobody learns records what coaware's followers observe, and what it
   commands them.
2. A small network (scikit-learn's ``MLPRegressor``) learns to map one to the other, an epoch at
   a time.
3. After every epoch the network flies the followers of new worlds, coaware their leader. It
   earns the environment's reward (docs/envs.md). What coaware would have commanded its followers
   (``BatchedEnv.advised``) labels the states it went through, for the next epoch.

The figure shows the loss and that reward per epoch, beside coaware's own on the same worlds.

    pip install 'swarmnav[examples]'
    python examples/learn_formation.py            # a few minutes; writes learn_formation.png
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
from sklearn.neural_network import MLPRegressor
from sklearn.preprocessing import StandardScaler

from swarmnav.envs import BatchedEnv

SCENARIO = "open"  # five drones form a queue and cross an empty arena
FOLLOWERS = [2, 3, 4, 5]
EXPERT = "coaware"  # the controller cloned (--expert)


def fly(policy, scaler: StandardScaler | None, worlds: int, steps: int, seed: int):
    """The followers' mean reward per drone per step in ``worlds`` worlds flown by ``policy`` (None:
    coaware), with what they observed and what coaware advised them, ``(samples, ...)``."""
    learners = [] if policy is None else FOLLOWERS
    env = BatchedEnv(SCENARIO, worlds, learners=learners, controller=EXPERT, duration=steps * 0.05)
    obs, _ = env.reset(seed=seed)
    followers = np.array(FOLLOWERS) - 1
    total, count = 0.0, 0
    actions = np.zeros((worlds, env.n_drones, 2))
    alive = np.ones(worlds, bool)
    rows, advice = [], []
    for _ in range(steps - 1):
        seen = obs[:, followers]
        if policy is not None:
            x = features(seen.reshape(-1, env.row_size))
            actions[:, followers] = policy.predict(scaler.transform(x)).reshape(worlds, len(FOLLOWERS), 2)
        obs, reward, terminated, truncated, info = env.step(actions)
        rows.append(seen[alive])
        advice.append(env.advised[alive][:, followers])
        total += float(reward[alive][:, followers].sum())
        count += int(alive.sum()) * len(FOLLOWERS)
        alive &= ~info["reset"]  # a world's first episode only
        if not alive.any():
            break
    x = features(np.concatenate(rows).reshape(-1, env.row_size))
    return total / max(count, 1), x, np.concatenate(advice).reshape(-1, 2)


def features(rows: np.ndarray) -> np.ndarray:
    """What the network sees of a row: all but the absolute position (a policy should not
    depend on where in the arena it is)."""
    return rows[:, 2:]


def train(worlds: int, steps: int, epochs: int, eval_worlds: int, seed: int = 0) -> dict[str, list[float]]:
    """Record coaware, then ``epochs`` epochs of cloning, each flying the network on new worlds and
    adding what it saw, labelled by coaware; returns the curves."""
    tick = time.perf_counter()
    coaware, x, y = fly(None, None, worlds, steps, seed)
    print(f"recorded {len(x):,} samples of coaware's followers in {time.perf_counter() - tick:.1f} s")
    scaler = StandardScaler().fit(x)
    policy = MLPRegressor(hidden_layer_sizes=(64, 64), learning_rate_init=1e-3, batch_size=256, random_state=seed)
    rng = np.random.default_rng(seed)
    held_out = seed + 10_000  # worlds the network never trains on
    history: dict[str, list[float]] = {"epoch": [], "loss": [], "reward": [], "samples": []}
    history["coaware"] = [fly(None, None, eval_worlds, steps, held_out)[0]]
    for epoch in range(epochs + 1):
        xs = scaler.transform(x)
        if epoch == 0:
            policy.partial_fit(xs[:256], y[:256])  # the untrained network: one small update
        else:
            for _ in range(3):
                order = rng.permutation(len(xs))
                for start in range(0, len(order), 4096):
                    part = order[start : start + 4096]
                    policy.partial_fit(xs[part], y[part])
        loss = float(np.mean((policy.predict(xs) - y) ** 2))
        reward = fly(policy, scaler, eval_worlds, steps, held_out)[0]
        history["epoch"].append(epoch)
        history["loss"].append(loss)
        history["reward"].append(reward)
        history["samples"].append(len(x))
        print(f"epoch {epoch}: {len(x):,} samples, loss {loss:.3f} (m/s)², reward {reward:+.4f} a step "
              f"(coaware {history['coaware'][0]:+.4f})")  # fmt: skip
        if epoch < epochs:  # the states the network flies into, labelled by coaware
            _, seen, advised = fly(policy, scaler, worlds, steps, seed + 1 + epoch)
            x, y = np.concatenate([x, seen]), np.concatenate([y, advised])
    return history


def plot(history: dict[str, list[float]], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (left, right) = plt.subplots(1, 2, figsize=(10, 4))
    left.plot(history["epoch"], history["loss"], "o-")
    left.set_xlabel("epoch")
    left.set_ylabel("mean squared error, (m/s)²")
    left.set_yscale("log")
    left.set_title("Cloning coaware's commands (all samples so far)")
    right.plot(history["epoch"], history["reward"], "o-", label="cloned policy")
    right.axhline(history["coaware"][0], color="k", ls="--", label="coaware")
    right.set_xlabel("epoch")
    right.set_ylabel("followers' reward a step")
    right.set_title("Flying the followers of new worlds")
    right.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv: list[str] | None = None) -> dict[str, list[float]]:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--worlds", type=int, default=64, help="worlds recorded")
    parser.add_argument("--steps", type=int, default=600, help="steps of each world (0.05 s each)")
    parser.add_argument("--epochs", type=int, default=8)
    parser.add_argument("--eval-worlds", type=int, default=32, help="new worlds the policy flies after each epoch")
    parser.add_argument("--out", type=Path, default=Path("learn_formation.png"))
    parser.add_argument("--expert", default="coaware", help="the built-in controller cloned")
    args = parser.parse_args(argv)
    global EXPERT
    EXPERT = args.expert
    history = train(args.worlds, args.steps, args.epochs, args.eval_worlds)
    plot(history, args.out)
    print(f"wrote {args.out}")
    return history


if __name__ == "__main__":
    main()
