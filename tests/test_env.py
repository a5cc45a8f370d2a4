"""swarm2d.env: the PettingZoo ParallelEnv, the vectorised env, genome policies (docs/env.md)."""

from __future__ import annotations

import json

import numpy as np
import pytest

pytest.importorskip("pettingzoo")
pytest.importorskip("gymnasium")

from gymnasium import spaces  # noqa: E402
from pettingzoo.test import parallel_api_test, parallel_seed_test  # noqa: E402

from neuro import init_params  # noqa: E402
from swarm2d.cli import main  # noqa: E402
from swarm2d.commands.common import EVAL_GENERATION  # noqa: E402
from swarm2d.config import load_experiment  # noqa: E402
from swarm2d.env import (  # noqa: E402
    GenomePolicy,
    SwarmParallelEnv,
    SwarmVecEnv,
    braitenberg_policy,
    follower_policy,
    messenger_policy,
)
from swarm2d.episode import EpisodeRunner  # noqa: E402
from swarm2d.runfiles import load_genome  # noqa: E402
from swarm2d.seeding import SeedTree  # noqa: E402

T = 120


@pytest.fixture(scope="module")
def comm():
    return load_experiment("quick_communication").with_schedule(steps=T)


@pytest.fixture(scope="module")
def ts():
    return load_experiment("quick_task_switching").with_schedule(steps=T)


def _play(env, policy, seed):
    obs, _info = env.reset(seed=seed)
    if isinstance(policy, GenomePolicy):
        policy.reset(env.core.seeds)
    rewards, infos = [], None
    while env.agents:
        acts = policy(env, obs)
        obs, rew, term, trunc, infos = env.step(acts)
        assert len(set(rew.values())) == 1 and not any(term.values())
        rewards.append(rew["robot_0"])
    assert all(trunc.values())
    return np.array(rewards), infos["robot_0"]


def test_parallel_api_and_seed_tests_pass(comm, ts):
    parallel_api_test(SwarmParallelEnv(comm, "kinematic"), num_cycles=2 * T)
    parallel_api_test(SwarmParallelEnv(ts, "kinematic"), num_cycles=2 * T)
    parallel_seed_test(lambda: SwarmParallelEnv(ts, "kinematic"))


def test_spaces_follow_the_layout_and_the_actuators(comm, ts):
    env = SwarmParallelEnv(comm, "kinematic")
    assert env.possible_agents == ["robot_0", "robot_1", "robot_2", "robot_3"]
    obs_space = env.observation_space("robot_2")
    assert list(obs_space.spaces) == [s.sensor for s in comm.topology.stimuli]  # layout order
    assert obs_space["IR_receiver:msg"].shape == (4,) and obs_space["red_light_sensor"].shape == (4,)
    ts_box = obs_space["task_sensor"]
    assert (ts_box.low[0], ts_box.high[0]) == (-1.0, 1.0)  # the uninformed robots read -1
    act = env.action_space("robot_0")
    assert list(act.spaces) == ["joint_velocity_actuator", "wireless_transmitter"]
    assert act["joint_velocity_actuator"] == spaces.Box(-1, 1, (2,), dtype=np.float64)
    grasp = SwarmParallelEnv(ts, "kinematic").action_space("robot_0")["grasp_actuator"]
    assert grasp == spaces.Discrete(3)
    obs, _ = env.reset(seed=5)
    flat = env.flat_observation(obs)
    assert flat.shape == (4, comm.topology.n_inputs)
    assert flat[1:, 12].tolist() == [-1.0, -1.0, -1.0] and flat[0, 12] in (0.0, 1.0)  # task input column
    with pytest.raises(KeyError, match="no actuator \\['grasp_actuator'\\]"):
        env.step({"robot_0": {"grasp_actuator": 1}})  # experiment 2's robots cannot grasp


BACKENDS = ["kinematic", "pymunk2d", pytest.param("pybullet3d", marks=pytest.mark.bullet)]


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("which", ["comm", "ts"])
def test_a_genome_driven_through_the_env_scores_what_the_episode_runner_scores(which, backend, request):
    if backend == "pybullet3d":
        pytest.importorskip("pybullet")
    ex = request.getfixturevalue(which)
    params = init_params(ex.topology, np.random.default_rng(11))
    env = SwarmParallelEnv(ex, backend)
    rewards, last = _play(env, GenomePolicy(ex, params=params), seed=(4, 2))
    runner = EpisodeRunner(ex, backend)
    ref = runner.run(params=params, seed=(4, 2))
    runner.close()
    assert last["score"] == ref.scores.total  # the running score at the end is the episode's score
    assert abs(rewards.sum() - ref.scores.total) < 1e-12
    assert last["t"] == T and len(rewards) == T
    # the increments telescope: the running score after every tick is the fitness of the episode so far
    core = env.core
    running = np.cumsum(rewards)
    for t in range(1, T + 1):
        assert running[t - 1] == pytest.approx(core.fitness(core.arrays(0, t)).total, abs=1e-12)
    env.close()


def test_reset_is_reproducible_and_reset_without_seed_continues_the_stream(comm):
    env = SwarmParallelEnv(comm, "pymunk2d")
    a, _ = env.reset(seed=9)
    b, _ = env.reset(seed=9)
    assert all(np.array_equal(a[k][s], b[k][s]) for k in a for s in a[k])
    c, _ = env.reset()  # continues: the episode of seed (9, 1)
    d, _ = env.reset(seed=(9, 1))
    assert all(np.array_equal(c[k][s], d[k][s]) for k in c for s in c[k])
    assert not np.array_equal(a["robot_0"]["distance_sensor3D"], c["robot_0"]["distance_sensor3D"])


def test_final_reward_mode_gives_the_score_at_the_last_step_only(ts):
    params = init_params(ts.topology, np.random.default_rng(2))
    env = SwarmParallelEnv(ts, "kinematic", reward="final")
    rewards, last = _play(env, GenomePolicy(ts, params=params), seed=3)
    ref = EpisodeRunner(ts, "kinematic").run(params=params, seed=3).scores.total
    assert np.all(rewards[:-1] == 0.0) and rewards[-1] == ref == last["score"]


def test_vectorised_env_equals_the_runner_world_by_world(comm):
    B = 3
    nets = [init_params(comm.topology, np.random.default_rng(20 + b)) for b in range(B)]
    env = SwarmVecEnv(comm, B, "pymunk2d")
    pol = GenomePolicy(comm, params=nets, num_envs=B)
    obs = env.reset(seed=(6,))
    assert obs.shape == (B, 4, comm.topology.n_inputs)
    pol.reset(env.core.seeds)
    total, done = np.zeros((B, 4)), False
    while not done:
        acts = pol.act(obs)
        obs, rew, done, info = env.step({k: v.reshape(B, 4, -1) for k, v in acts.items()})
        total += rew
    runner = EpisodeRunner(comm, "pymunk2d")
    ref = [runner.run(params=nets[b], seed=(6, b)).scores.total for b in range(B)]
    np.testing.assert_array_equal(info["score"], ref)
    np.testing.assert_allclose(total, np.repeat(np.array(ref)[:, None], 4, axis=1), rtol=0, atol=1e-12)


def test_random_and_braitenberg_policies_run_and_the_vehicle_finds_the_red_light():
    ex = load_experiment("quick_task_switching").with_schedule(steps=600)
    env = SwarmParallelEnv(ex, "pymunk2d")
    _rew, _ = _play(env, lambda e, obs: braitenberg_policy(e, obs), seed=3)
    red = env.core.light_colors.index("red")
    dist = np.linalg.norm(env.core.poses[0, :, :, :2] - env.core.light_xy[0, :, red][:, None], axis=2)
    brait = env.core.fitness(env.core.arrays(0, 600)).per_task[0]
    env.action_space("robot_0").seed(0)
    _play(env, lambda e, obs: {a: e.action_space(a).sample() for a in e.agents}, seed=3)
    rand = env.core.fitness(env.core.arrays(0, 600)).per_task[0]
    assert dist[-100:].mean() < 0.5 < 2.0 < dist[0].mean()  # from ~2.5 away to within 0.5 of the light
    assert brait > 0.5 > 0.1 > rand  # Eq. 4.3 light pursuit: the vehicle scores, random wheels do not


def test_render_is_the_2d_frame_as_an_rgb_array(comm):
    env = SwarmParallelEnv(comm, "kinematic", render_mode="rgb_array")
    env.reset(seed=1)
    img0 = env.render()
    assert img0.shape == (400, 400, 3) and img0.dtype == np.uint8

    def pixels(rgb):
        return int((np.abs(img0.astype(int) - np.array(rgb)).sum(axis=2) < 30).sum())

    # the frame of swarm2d.plots: robot 0 (informed) forestgreen, robots 1-3 lightgreen, the red and yellow
    # lights; a disc of radius 0.16 (robot) or 0.14 (light) in the 10 x 10 arena covers ~25-60 pixels here
    assert 3 * 25 < pixels((144, 238, 144)) < 3 * 80 and 25 < pixels((34, 139, 34)) < 80
    assert 25 < pixels((255, 0, 0)) < 80 and 25 < pixels((255, 255, 0)) < 80
    for _ in range(30):
        env.step({a: {"joint_velocity_actuator": np.array([1.0, 1.0])} for a in env.agents})
    assert not np.array_equal(env.render(), img0)
    assert SwarmParallelEnv(comm, "kinematic").render() is None


def test_an_evolved_genome_through_the_env_scores_what_swarm2d_eval_reports(tmp_path, capsys):
    tiny = ["--set", "algorithm.generations=1", "--set", "algorithm.population_size=4", "--set",
            "algorithm.num_evaluations=1", "--set", "algorithm.evaluation_steps=60", "--set",
            "world.objects.task_scheduler.params.total_timesteps=60"]
    run = tmp_path / "run"
    assert main(["evolve", "quick_communication", *tiny, "--backend", "kinematic", "--out", str(run)]) == 0
    assert main(["eval", str(run), "--trials", "2", "--seed", "5", "--csv", str(tmp_path / "e.csv")]) == 0
    capsys.readouterr()
    rows = (tmp_path / "e.csv").read_text().splitlines()[1:]
    eval_scores = [float(r.split(",")[-1]) for r in rows]
    experiment, genome, _info = load_genome(str(run))
    assert json.loads((run / "config.json").read_text())["experiment"]["world"]["engine"] == "kinematic"
    assert experiment.world.engine == "kinematic"
    env = SwarmParallelEnv(experiment)
    policy = GenomePolicy(experiment, genome)
    for seed, expected in zip(SeedTree(5).trial_seeds(EVAL_GENERATION, 2), eval_scores, strict=True):
        rewards, last = _play(env, policy, seed=seed)
        assert f"{last['score']:.6g}" == f"{expected:.6g}"  # the CSV's 6 significant digits
        ref = EpisodeRunner(experiment).run(genome, seed).scores.total
        assert last["score"] == ref and abs(rewards.sum() - ref) < 1e-12


def test_messenger_policy_decodes_the_informed_robots_message():
    class Env:
        agents = ["robot_0", "robot_1", "robot_2"]
    red, yellow = np.array([0.9, 0.0, 0.0, 0.0]), np.array([0.0, 0.8, 0.0, 0.0])
    obs = {  # robot 0 reads task 1 (yellow); robot 1 hears it in sector 1 (and a neutral robot, and
        # silence); robot 2 hears only neutral robots and silence
        "robot_0": {"task_sensor": [1.0], "IR_receiver:msg": [0.0, 0.5, 0.0, 0.0],
                    "red_light_sensor": red, "yellow_light_sensor": yellow},
        "robot_1": {"task_sensor": [-1.0], "IR_receiver:msg": [0.03, 0.74, 0.52, 0.0],
                    "red_light_sensor": red, "yellow_light_sensor": yellow},
        "robot_2": {"task_sensor": [-1.0], "IR_receiver:msg": [0.05, 0.0, 0.47, 0.55],
                    "red_light_sensor": red, "yellow_light_sensor": yellow},
    }
    act = messenger_policy(Env(), obs)
    assert [float(act[a]["wireless_transmitter"][0]) for a in Env.agents] == [0.75, 0.5, 0.5]
    to_yellow = np.clip(0.0 + 0.3 + np.array([0.8, -0.8]), -1, 1)      # left sector lit: turn left
    to_both = np.clip(0.9 + 0.3 + np.array([0.8, -0.8]), -1, 1)        # the two colours summed
    np.testing.assert_allclose(act["robot_0"]["joint_velocity_actuator"], to_yellow)
    np.testing.assert_allclose(act["robot_1"]["joint_velocity_actuator"], to_yellow)
    np.testing.assert_allclose(act["robot_2"]["joint_velocity_actuator"], to_both)
    obs["robot_0"]["task_sensor"] = [0.0]
    obs["robot_1"]["IR_receiver:msg"] = [0.27, 0.0, 0.5, 0.0]
    act = messenger_policy(Env(), obs)
    assert float(act["robot_0"]["wireless_transmitter"][0]) == 0.25
    np.testing.assert_allclose(act["robot_1"]["joint_velocity_actuator"],
                               np.clip(0.9 + 0.3 + np.array([0.0, 0.0]), -1, 1))  # red ahead: straight


def test_follower_policy_steers_toward_the_sector_that_hears_the_beacon():
    class Env:
        agents = ["robot_0", "robot_1", "robot_2"]
    red, yellow = np.array([0.9, 0.0, 0.0, 0.0]), np.array([0.0, 0.8, 0.0, 0.0])
    obs = {  # robot 1 hears the informed robot's beacon on its right (sector 3), robot 2 hears nobody
        "robot_0": {"task_sensor": [1.0], "IR_receiver:msg": [0.0, 0.0, 0.0, 0.0],
                    "red_light_sensor": red, "yellow_light_sensor": yellow},
        "robot_1": {"task_sensor": [-1.0], "IR_receiver:msg": [0.02, 0.1, 0.0, 0.93],
                    "red_light_sensor": red, "yellow_light_sensor": yellow},
        "robot_2": {"task_sensor": [-1.0], "IR_receiver:msg": [0.05, 0.0, 0.03, 0.0],
                    "red_light_sensor": red, "yellow_light_sensor": yellow},
    }
    act = follower_policy(Env(), obs)
    assert [float(act[a]["wireless_transmitter"][0]) for a in Env.agents] == [1.0, 0.0, 0.0]
    np.testing.assert_allclose(act["robot_0"]["joint_velocity_actuator"],
                               np.clip(0.3 + np.array([0.8, -0.8]), -1, 1))      # its task: yellow, left
    np.testing.assert_allclose(act["robot_1"]["joint_velocity_actuator"],
                               np.clip(0.3 + np.array([-1.0, 1.0]), -1, 1))      # the beacon: right
    np.testing.assert_allclose(act["robot_2"]["joint_velocity_actuator"],
                               np.clip(0.9 + 0.3 + np.array([0.8, -0.8]), -1, 1))  # any light


def test_the_messenger_swarm_reaches_the_task_light_that_only_robot_0_knows():
    """On experiment 2 (robots start near the yellow light) the uninformed robots find the red light in
    A2 only with the messages: muting the receivers leaves them at yellow."""
    ex = load_experiment("communication").with_schedule(steps=1200)
    env = SwarmParallelEnv(ex, "numba2d")

    def muted(e, obs):
        for a in obs:
            obs[a]["IR_receiver:msg"] = np.zeros(4)
        return messenger_policy(e, obs)

    got = {}
    for name, pol in (("messenger", messenger_policy), ("muted", muted)):
        per = [_play(env, pol, seed=(7, s))[1]["per_task"] for s in range(3)]
        got[name] = np.array(per)[:, 0]  # A2, the red light: where the uninformed robots must go
    assert np.all(got["messenger"] > 1.4 * got["muted"]), got  # measured: 1.9-2.8x
