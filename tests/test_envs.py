"""The learning environments (swarmnav.envs): the PettingZoo and Gymnasium API checks, the batched
worlds' determinism and independence, the engine underneath, the reward terms and bad input."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("gymnasium")
pytest.importorskip("pettingzoo")

from gymnasium.utils.env_checker import check_env  # noqa: E402
from pettingzoo.test import parallel_api_test, parallel_seed_test, render_test  # noqa: E402
from pettingzoo.utils.conversions import parallel_to_aec  # noqa: E402

from swarmnav.controllers.registry import make_controller  # noqa: E402
from swarmnav.core.engine import simulate  # noqa: E402
from swarmnav.core.recording import dense_frames  # noqa: E402
from swarmnav.envs import TERMS, BatchedEnv, DroneEnv, DroneVectorEnv, parallel_env  # noqa: E402
from swarmnav.envs.rewards import ARRIVAL, CONTACT, PROGRESS  # noqa: E402
from swarmnav.errors import ScenarioError  # noqa: E402
from swarmnav.scenarios.load import load_scenario  # noqa: E402


def field(env: BatchedEnv, name: str) -> slice:
    f = next(f for f in env.fields if f.name == name)
    return slice(f.start, f.start + f.size)


def test_pettingzoo_parallel_api():
    parallel_api_test(parallel_env("open", duration=10), num_cycles=300)


def test_pettingzoo_seeds():
    parallel_seed_test(lambda: parallel_env("open", duration=10))


def test_pettingzoo_render():
    def make(render_mode=None):  # the test builds a "human" env first only to read its metadata
        return parallel_to_aec(parallel_env("open", render_mode=None if render_mode == "human" else render_mode,
                                            duration=5))  # fmt: skip

    render_test(make)


@pytest.mark.parametrize("options", [{}, {"observation": "dict", "modes": True}])
def test_gymnasium_env_checker(options):
    env = DroneEnv("open", drone=2, duration=10, render_mode="rgb_array", controller="direct", **options)
    check_env(env, skip_render_check=False)


def test_vector_env_resets_in_the_same_step():
    env = DroneVectorEnv("open", num_envs=3, drone=1, duration=1.0, controller="direct")
    obs, info = env.reset(seed=4)
    assert obs.shape == (3, env.single_observation_space.shape[0]) and list(info["seed"]) == [4, 5, 6]
    for _ in range(19):
        obs, reward, terminated, truncated, infos = env.step(np.zeros((3, 2)))
        assert "final_obs" not in infos and not truncated.any()
    obs, reward, terminated, truncated, infos = env.step(np.zeros((3, 2)))
    assert truncated.all() and infos["_final_obs"].all()
    assert list(env.batched.seeds) == [7, 8, 9]  # episode 1 of world b flies seed + b + B
    assert not np.array_equal(obs, infos["final_obs"])


def test_same_seeds_same_worlds_whatever_the_batch():
    """Worlds are independent: world b of a batch of 8 (stepped on every thread) is, bit for bit,
    the world of seed + b stepped alone; and a second batch with the same seeds repeats the first."""
    rng = np.random.default_rng(3)
    actions = rng.uniform(-10, 10, (60, 8, 5, 2))
    batch, again = BatchedEnv("open", 8, duration=30), BatchedEnv("open", 8, duration=30)
    alone = [BatchedEnv("open", 1, duration=30) for _ in range(8)]
    first = [batch.reset(seed=11)[0], again.reset(seed=11)[0]]
    solo = [env.reset(seed=11 + b)[0] for b, env in enumerate(alone)]
    for a in actions:
        out, out2 = batch.step(a)[0], again.step(a)[0]
        assert np.array_equal(out, out2)
        for b, env in enumerate(alone):
            solo[b] = env.step(a[b : b + 1])[0]
            assert np.array_equal(out[b], solo[b][0]), b
    assert not np.array_equal(first[0][0], first[0][1])


def test_pettingzoo_is_the_batched_view():
    pz, batched = parallel_env("open", duration=10), BatchedEnv("open", 1, duration=10)
    obs, _ = pz.reset(seed=2)
    rows, _ = batched.reset(seed=2)
    action = np.array([4.0, 1.0], np.float32)
    for _ in range(30):
        obs, rewards, *_ = pz.step({a: action for a in pz.agents})
        rows, reward, *_ = batched.step(np.tile(action, (1, 5, 1)))
    for i, agent in enumerate(pz.possible_agents):
        assert np.array_equal(obs[agent], rows[0, i]) and rewards[agent] == reward[0, i]


def test_nobody_learning_is_the_engine():
    """With every drone flown by a built-in controller, a world is the run `simulate` flies, step for
    step (direct: coaware's kernel would cost the suite two minutes more to compile)."""
    scn = load_scenario("paper")
    wanted = make_controller("direct", {}).wanted_neighbours
    env = BatchedEnv(scn, 1, learners=[], controller="direct", neighbours=wanted)
    env.reset(seed=5)
    steps = 400
    for _ in range(steps):
        env.step(np.zeros((1, 5, 2)))
    run = simulate(scn.model_copy(update={"duration": steps * scn.dt}), "direct", seed=5)
    frames = dense_frames(run.trajectory)
    assert frames.t[-1] == pytest.approx(steps * scn.dt)
    assert np.array_equal(env.world(0).state.swarm.position[:, 0], frames.x[-1])
    assert np.array_equal(env.world(0).state.swarm.position[:, 1], frames.y[-1])


def test_learner_beside_a_builtin():
    env = BatchedEnv("paper", 1, learners=[3], controller="direct", duration=20)
    obs, _ = env.reset(seed=1)
    start = env.world(0).state.swarm.position.copy()
    for _ in range(100):
        obs, *_ = env.step(np.zeros((1, 5, 2)))  # the learner hovers; direct flies the rest
    moved = np.linalg.norm(env.world(0).state.swarm.position - start, axis=1)
    assert moved[2] < 1.0 and (np.delete(moved, 2) > 20.0).all()
    assert env.agents == ["drone_3"]
    # the built-in's advice for the learner (a DAgger label) is to fly on; what it was commanded is to hover
    assert np.linalg.norm(env.advised[0, 2]) > 1.0 and not env.commanded[0, 2].any()


def test_progress_is_the_move_toward_the_target():
    """Drone 1 leads itself: its progress is how much nearer its destination a step took it."""
    env = BatchedEnv("open", 1, duration=10)
    obs, _ = env.reset(seed=0)
    pos, to_dest = field(env, "position"), field(env, "to_destination")
    for _ in range(40):
        before = obs[0, 0, to_dest].astype(np.float64)
        heading = before / np.linalg.norm(before)
        obs, reward, *_ = env.step(np.tile(heading * 8.0, (1, 5, 1)))
        after = obs[0, 0, to_dest].astype(np.float64)
        gain = np.linalg.norm(before) - np.linalg.norm(after)
        assert env.reward_terms[0, 0, PROGRESS] == pytest.approx(gain, abs=1e-3)
    assert env.reward_terms[0, 0, PROGRESS] > 0.3  # 8 m/s for 0.05 s, once up to speed
    assert obs[0, 0, pos][0] > 0


def two_drones(**more) -> BatchedEnv:
    scn = load_scenario("open", ["swarm.count=2", "swarm.positions=[[300, 250], [320, 250]]",
                                 "destination=[420, 250]"])  # fmt: skip
    return BatchedEnv(scn, 1, duration=20, **more)


def test_a_contact_costs_and_a_crash_ends_the_agent():
    env = two_drones()
    env.reset(seed=0)
    into = np.array([[[10.0, 0.0], [0.0, 0.0]]])  # drone 1 flies into drone 2 hovering ahead
    for _ in range(100):
        obs, reward, terminated, truncated, info = env.step(into)
        if terminated.any():
            break
    assert terminated[0].all() and info["reset"][0]  # both crashed: the episode is over
    assert (env.reward_terms[0, :, CONTACT] == -1.0).all()
    assert (reward[0] < -9.0).all()


def test_arrival_pays_once():
    env = two_drones()
    env.reset(seed=0)
    paid = np.zeros(2)
    for _ in range(400):
        obs, reward, terminated, truncated, info = env.step(np.array([[[8.0, 0.0], [8.0, 0.0]]]))
        paid += env.reward_terms[0, :, ARRIVAL]
        if info["reset"][0]:
            break
    assert paid[0] == 1.0 and terminated[0, 0]  # once, though the episode went on


def test_bad_input_names_the_field():
    with pytest.raises(ScenarioError, match="rewards.progres"):
        BatchedEnv("open", 1, rewards={"progres": 1.0})
    with pytest.raises(ScenarioError, match="learners"):
        BatchedEnv("open", 1, learners=[9])
    env = BatchedEnv("open", 2, duration=5)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="actions: expected shape"):
        env.step(np.zeros((2, 5)))
    with pytest.raises(ValueError, match="finite"):
        env.step(np.full((2, 5, 2), np.nan))
    moded = BatchedEnv("open", 1, modes=True, duration=5)
    moded.reset(seed=0)
    with pytest.raises(ValueError, match="modes"):
        moded.step(np.zeros((1, 5, 2)), np.full((1, 5), 7))


def test_observation_fields_are_documented():
    env = BatchedEnv("open", 1, neighbours=3)
    assert env.fields[-1].start + env.fields[-1].size == env.row_size == 17 + 31 + 15
    text = open("docs/envs.md").read()
    for f in env.fields:
        assert f"`{f.name}`" in text, f.name
    for term in TERMS:
        assert f"`{term}`" in text, term


def test_the_learning_example_runs(tmp_path):
    """examples/learn_formation.py, a few updates: it records its expert, clones it and flies the clone
    (direct as the expert, which compiles in a fraction of coaware's time)."""
    import importlib.util
    from pathlib import Path

    pytest.importorskip("sklearn")
    path = Path(__file__).parent.parent / "examples" / "learn_formation.py"
    spec = importlib.util.spec_from_file_location("learn_formation", path)
    example = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(example)
    out = tmp_path / "curve.png"
    history = example.main(["--worlds", "4", "--steps", "80", "--epochs", "2", "--eval-worlds", "2", "--out", str(out),
                            "--expert", "direct"])  # fmt: skip
    assert out.stat().st_size > 0
    assert len(history["reward"]) == 3 and np.isfinite(history["reward"]).all()
    assert history["loss"][-1] < history["loss"][0]


INTERPRETED = """
import sys
import numpy as np
from swarmnav.envs import BatchedEnv
env = BatchedEnv("open", 2, duration=5)
obs, _ = env.reset(seed=3)
rng = np.random.default_rng(0)
for _ in range(10):
    obs, reward, *_ = env.step(rng.uniform(-8, 8, (2, 5, 2)))
np.save(sys.argv[1], np.concatenate([obs.ravel(), reward.ravel(), env.reward_terms.ravel()]))
"""


def test_interpreted_equals_compiled(tmp_path):
    """The batched step with numba's JIT off (a new process) gives the compiled step's observations,
    rewards and terms bit for bit."""
    import os
    import subprocess
    import sys

    out = tmp_path / "interpreted.npy"
    subprocess.run([sys.executable, "-c", INTERPRETED, str(out)], check=True, timeout=600,
                   env={**os.environ, "NUMBA_DISABLE_JIT": "1"})  # fmt: skip
    env = BatchedEnv("open", 2, duration=5)
    obs, _ = env.reset(seed=3)
    rng = np.random.default_rng(0)
    for _ in range(10):
        obs, reward, *_ = env.step(rng.uniform(-8, 8, (2, 5, 2)))
    assert np.array_equal(np.load(out), np.concatenate([obs.ravel(), reward.ravel(), env.reward_terms.ravel()]))
