"""`shoal.Fleet` (stepping, commands from Python) and the PettingZoo
environment on it."""

import numpy as np
import pytest

import shoal


@pytest.mark.parametrize("name", ["paper/fig5", "infante/survey-law-b"])
def test_stepping_to_the_end_is_the_run(name):
    r = shoal.run(name)
    fleet = shoal.Fleet(name)
    assert fleet.t == 0.0
    assert np.array_equal(fleet.positions, r.positions[0])
    while fleet.step(50):
        pass
    assert fleet.t == r.t[-1]
    s = fleet.state
    assert np.array_equal(s[:, 0, :], r.positions[-1])
    assert np.array_equal(s[:, 1, :], r.velocities[-1])
    assert np.array_equal(s[1:, 2, :], r.errors[-1, 1:])
    assert np.array_equal(s[1:, 3, :], r.velocity_errors[-1, 1:])
    assert np.array_equal(s[1:, 4, :], r.commands[-1, 1:])
    assert not fleet.diverged and not fleet.step(1)


def test_a_follower_flown_from_python_keeps_its_command():
    fleet = shoal.Fleet("paper/fig5")
    fleet.step(20)
    before = fleet.state
    # Zero acceleration: follower 2 coasts; the others keep law B.
    fleet.command(2, [0.0, 0.0])
    fleet.step(10)
    after = fleet.state
    assert np.array_equal(after[2, 4], [0.0, 0.0])
    assert np.allclose(after[2, 1], before[2, 1], rtol=0, atol=1e-12)
    coasted = before[2, 0] + 10 * 0.3 * before[2, 1]  # h = 0.3 s
    assert np.allclose(after[2, 0], coasted, rtol=0, atol=1e-9)
    assert not np.array_equal(after[1, 4], [0.0, 0.0])
    # Back to its law.
    fleet.release(2)
    fleet.step(1)
    assert not np.array_equal(fleet.state[2, 4], [0.0, 0.0])


def test_commands_for_many_followers_at_once_and_mistakes():
    fleet = shoal.Fleet("swarm/law-s-1000", set={"time.duration": 2.0})
    n = fleet.followers
    ids = np.arange(1, n + 1)
    fleet.command(ids, np.zeros((n, fleet.width)))
    fleet.step(1)
    assert np.all(fleet.state[1:, 4] == 0.0)
    with pytest.raises(ValueError, match="numbered 1 to"):
        fleet.command(0, [0.0, 0.0])
    with pytest.raises(ValueError, match="numbered 1 to"):
        fleet.command(n + 1, [0.0, 0.0])
    with pytest.raises(ValueError, match="coordinates"):
        fleet.command(1, [0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="finite"):
        fleet.command(1, [np.nan, 0.0])
    with pytest.raises(ValueError, match="numbered 1 to"):
        fleet.release(0)


def test_reset_with_a_seed_repeats_exactly():
    a = shoal.Fleet("paper/fig5")
    a.step(30)
    first = a.state
    a.reset()
    assert a.t == 0.0
    a.step(30)
    assert np.array_equal(a.state, first)
    b = shoal.Fleet("paper/fig5", seed=7)
    c = shoal.Fleet("paper/fig5")
    c.reset(seed=7)
    b.step(5)
    c.step(5)
    assert np.array_equal(b.state, c.state)


def test_pettingzoo_conformance():
    pytest.importorskip("pettingzoo")
    from pettingzoo.test import parallel_api_test, parallel_seed_test

    from shoal.env import FormationEnv

    parallel_api_test(FormationEnv("paper/fig5", set={"time.duration": 30.0}), num_cycles=200)
    parallel_seed_test(lambda: FormationEnv("paper/fig5", set={"time.duration": 30.0}))


def test_environment_rewards_and_observations():
    pytest.importorskip("pettingzoo")
    from shoal.env import FormationEnv

    env = FormationEnv("paper/fig5", followers=[1, 3], neighbours=2, max_steps=5)
    obs, infos = env.reset(seed=1)
    assert env.agents == ["follower_1", "follower_3"]
    assert obs["follower_1"].shape == (2 * 2 + 2 * 2 * 2,)
    s = env.fleet.state
    assert np.array_equal(obs["follower_3"][:2], s[3, 2])
    for k in range(5):
        obs, rewards, terms, truncs, infos = env.step({a: np.zeros(2) for a in env.agents})
        e = env.fleet.errors
        assert rewards["follower_1"] == -np.hypot(e[1, 0], e[1, 1])
    assert all(truncs.values()) and not any(terms.values()) and env.agents == []
