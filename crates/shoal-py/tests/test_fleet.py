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
    entry = 2 * 2 + 4
    assert obs["follower_1"].shape == (2 * 2 + 2 * entry,)
    s = env.fleet.state
    assert np.array_equal(obs["follower_3"][:2], s[3, 2])
    # Nothing is heard before the first sample.
    assert not obs["follower_1"][4:].any()
    for k in range(5):
        obs, rewards, terms, truncs, infos = env.step({a: np.zeros(2) for a in env.agents})
        e = env.fleet.errors
        assert rewards["follower_1"] == -np.hypot(e[1, 0], e[1, 1])
        # Follower 1 hears the leader and followers 2 and 5 (ring): the two
        # nearest of them, present, age 0, nearest first.
        o = obs["follower_1"][4:].reshape(2, entry)
        assert np.array_equal(o[:, 0], [1.0, 1.0]) and np.array_equal(o[:, 1], [0.0, 0.0])
        d = np.hypot(o[:, -2], o[:, -1])
        assert d[0] <= d[1]
        h = env.fleet.heard
        mine = h.receiver == 1
        assert set(h.sender[mine]) == {0, 2, 5}
        assert d[1] <= np.hypot(*h.offset[mine].T).max()
    assert all(truncs.values()) and not any(terms.values()) and env.agents == []


def test_heard_is_what_the_law_used():
    # Perfect channel: after the step that takes sample k, each follower
    # holds its neighbours' sample-k broadcasts: relative formation-shifted
    # states are differences of tracking errors taken at that instant.
    fleet = shoal.Fleet("paper/fig5")
    h = fleet.heard
    assert h.receiver.size == 0
    fleet.step(40)
    e = fleet.errors.copy()  # the state sample 40 will see
    ve = fleet.state[:, 3, :].copy()
    x = fleet.positions.copy()
    fleet.step(1)
    h = fleet.heard
    # Ring of five plus the five leader links: two neighbours and the leader each.
    assert h.receiver.size == 15 and np.all(h.age == 0.0)
    assert np.array_equal(h.receiver, np.repeat(np.arange(1, 6), 3))
    ej = np.where(h.sender[:, None] == 0, 0.0, e[h.sender])
    assert np.allclose(h.position, ej - e[h.receiver], rtol=0, atol=1e-9)
    vj = np.where(h.sender[:, None] == 0, 0.0, ve[h.sender])
    assert np.allclose(h.velocity, vj - ve[h.receiver], rtol=0, atol=1e-9)
    assert np.allclose(h.offset, x[h.sender] - x[h.receiver], rtol=0, atol=1e-9)
    assert not h.position.flags.writeable


def test_heard_through_a_lossy_delayed_channel_is_stale():
    fleet = shoal.Fleet("paper/fig5", set={"channel.loss": 0.5, "channel.latency": 0.6})
    fleet.step(2)
    # A 0.6 s latency is two samples at h = 0.3 s: nothing has landed yet.
    assert fleet.heard.receiver.size == 0
    ages = []
    for _ in range(100):
        fleet.step(1)
        h = fleet.heard
        assert h.receiver.size <= 15 and np.all(np.isin(h.sender, [0, 1, 2, 3, 4, 5]))
        ages.append(h.age)
    ages = np.concatenate(ages)
    # Never fresher than the latency; half the packets lost, so older too.
    assert ages.min() == pytest.approx(0.6) and ages.max() >= 1.2 - 1e-9
    assert np.allclose(ages / 0.3, np.round(ages / 0.3), rtol=0, atol=1e-9)
