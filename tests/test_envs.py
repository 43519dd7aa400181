"""fuzzyship.envs: the gymnasium speed-tracking environments.

The bounds in ``info`` are checked against the exact ship, ``m du/dt = T_k - R(u)``
with ``R = model.curve`` solved by ``solve_ivp`` (DOP853, rtol 1e-10) over the same
piecewise-constant actions; the vector environment against ``n`` single ones.
"""

from __future__ import annotations

import importlib
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")

from scipy.integrate import solve_ivp  # noqa: E402

from fuzzyship.errors import ParameterError  # noqa: E402
from fuzzyship.propulsion import rpm_to_rev_per_s  # noqa: E402

envs = pytest.importorskip("fuzzyship.envs")

CONTAINER = str(Path(__file__).resolve().parents[1] / "configs" / "container_ship.yaml")

# Slack of the enclosure check [m/s]: the engine's tolerance (rtol 1e-9) and the
# reference's, at a scale of max(1, |u|), as in benchmarks/stress.py.
SLACK = 1e-8


def _slack(u):
    return SLACK * np.maximum(1.0, np.abs(u))


@pytest.fixture(scope="module")
def container(ship):
    return ship


def _check(env):
    from gymnasium.utils.env_checker import check_env

    with warnings.catch_warnings():
        # physical units: the action box is not [-1, 1]; no spec outside gym.make
        warnings.simplefilter("ignore", UserWarning)
        check_env(env, skip_render_check=True)


# -- gymnasium's own checks --------------------------------------------------------------


@pytest.mark.parametrize("action", ["thrust", "shaft_speed"])
def test_check_env_container(container, action):
    _check(envs.SurgeSpeedEnv(container, action=action, dt=5.0))


def test_check_env_boat(boat):
    assert boat.propeller is None  # the boat has no propeller: thrust only
    _check(envs.SurgeSpeedEnv(boat, dt=0.5))


def test_spaces(container):
    env = envs.SurgeSpeedEnv(container, action="shaft_speed")
    assert env.observation_space.shape == (2,)
    np.testing.assert_array_equal(env.observation_space.low, [0.0, 0.0])
    np.testing.assert_array_equal(env.observation_space.high, [17.0, 17.0])
    # max_shaft_speed, 160 rpm [rev/s]
    np.testing.assert_array_equal(env.action_space.high, [container.propeller.max_shaft_speed])
    np.testing.assert_array_equal(env.action_space.low, [0.0])  # no astern range
    low, high = envs.default_action_bounds(container, "thrust")
    # no action in the box takes a line out of the range: at the bottom every line's
    # resistance is at most the box's low end, at the top at least its high end
    ends = np.array([0.0, 17.0])
    for line in ("nominal", "lower_bound", "upper_bound"):
        r_lo, r_hi = container.thrust_for_speed(ends, line)
        assert r_lo <= low and high <= r_hi
    assert low < float(container.thrust_for_speed(1.0)) < high  # a slow speed is held
    env = envs.SurgeSpeedEnv(container, action_bounds=(0.0, 1e6))
    np.testing.assert_array_equal(env.action_space.high, [1e6])


# -- registration ----------------------------------------------------------------------------


def test_make_registered_id(container):
    env = gym.make(envs.ENV_ID, model=container, reference=8.0)
    obs, info = env.reset(seed=3)
    np.testing.assert_array_equal(obs, [0.0, 8.0])
    obs, reward, terminated, truncated, info = env.step(np.array([1e6]))
    assert info["speed_lower"] <= obs[0] <= info["speed_upper"]
    assert reward == pytest.approx(-(obs[0] - 8.0) ** 2)


def test_make_module_prefixed_id_and_path():
    env = gym.make("fuzzyship.envs:fuzzyship/SurgeSpeed-v0", model=CONTAINER,
                   action="shaft_speed")
    obs, _ = env.reset(seed=0)
    assert env.observation_space.contains(obs)


def test_make_vec_entry_point(container):
    venv = gym.make_vec(envs.ENV_ID, num_envs=4, vectorization_mode="vector_entry_point",
                        model=container, max_episode_steps=3)
    assert isinstance(venv.unwrapped, envs.SurgeSpeedVectorEnv)
    obs, _ = venv.reset(seed=1)
    assert obs.shape == (4, 2)
    assert venv.unwrapped.max_episode_steps == 3


# -- determinism ----------------------------------------------------------------------------


def _rollout(env, seed, actions):
    obs, info = env.reset(seed=seed)
    out = [obs]
    for a in actions:
        obs, reward, terminated, truncated, info = env.step(a)
        out.append(np.r_[obs, reward, info["speed_lower"], info["speed_upper"]])
        if terminated or truncated:
            break
    return out


def test_seeded_episodes_repeat(container):
    actions = np.random.default_rng(0).uniform(2e5, 1.5e6, (8, 1))
    kw = dict(reference=(2.0, 15.0), u0=(0.0, 10.0), dt=10.0)
    a = _rollout(envs.SurgeSpeedEnv(container, **kw), 42, actions)
    b = _rollout(envs.SurgeSpeedEnv(container, **kw), 42, actions)
    c = _rollout(envs.SurgeSpeedEnv(container, **kw), 43, actions)
    for x, y in zip(a, b, strict=True):
        np.testing.assert_array_equal(x, y)
    assert not np.array_equal(a[0], c[0])  # another seed draws another scenario


# -- the guarantee --------------------------------------------------------------------------


def _exact(model, u0, forces, dt):
    """The true ship's speed after each step: solve_ivp per step, tight tolerances."""
    return _member(model.curve, model.total_mass, 1.0, 0.0, forces, dt, float(u0))


def _member(curve, mass, factor, current, forces, dt, u0=0.0):
    """A member of the family: R scaled by ``factor``, on the speed through the water."""
    u = u0
    out = []
    for force in forces:
        sol = solve_ivp(lambda t, y, f=force: [(f(y[0]) - factor * float(curve(y[0] - current)))
                                              / mass], (0.0, dt), [u], method="DOP853",
                        rtol=1e-10, atol=1e-12)
        assert sol.success
        u = float(sol.y[0, -1])
        out.append(u)
    return np.array(out)


def _episode_bounds(env, commands):
    """The bounds in ``info`` after each of ``commands``, none of which may leave."""
    lower, upper = [], []
    for c in commands:
        _, _, terminated, _, info = env.step([c])
        assert not terminated and info["status"] == "inside"
        lower.append(info["speed_lower"])
        upper.append(info["speed_upper"])
    return np.array(lower), np.array(upper)


@pytest.mark.parametrize("action", ["thrust", "shaft_speed"])
def test_bounds_enclose_exact_ship(container, action):
    dt = 20.0
    env = envs.SurgeSpeedEnv(container, action=action, dt=dt, u0=(0.0, 12.0), reference=9.0)
    rng = np.random.default_rng(7)
    if action == "thrust":
        commands = rng.uniform(0.0, 0.7 * env.action_space.high[0], 40)
        forces = [lambda u, c=c: c for c in commands]
    else:
        commands = rpm_to_rev_per_s(rng.uniform(0.0, 140.0, 40))  # [rev/s]
        prop = container.propeller

        def shaft(n):
            return lambda u: float(prop.net_thrust(u, n))

        forces = [shaft(c) for c in commands]
    obs, info = env.reset(seed=5)
    u0 = obs[0]
    lower, upper = _episode_bounds(env, commands)
    exact = _exact(container, u0, forces, dt)
    assert np.all(lower - _slack(exact) <= exact), np.max(lower - exact)
    assert np.all(exact <= upper + _slack(exact)), np.max(exact - upper)
    assert np.all(upper - lower < 0.2)  # and they are tight


def test_bounds_enclose_exact_boat(boat):
    dt = 0.5
    env = envs.SurgeSpeedEnv(boat, dt=dt, u0=0.0, reference=2.0)
    commands = np.random.default_rng(11).uniform(-100.0, 1200.0, 40)
    env.reset(seed=0)
    lo, hi = _episode_bounds(env, commands)
    exact = _exact(boat, 0.0, [lambda u, c=c: c for c in commands], dt)
    assert np.all(lo - _slack(exact) <= exact)
    assert np.all(exact <= hi + _slack(exact))


# -- leaving the range ----------------------------------------------------------------------


def test_leaving_the_top_terminates(container):
    env = envs.SurgeSpeedEnv(container, dt=50.0, u0=16.5, reference=10.0,
                             action_bounds=(0.0, 3e6))  # beyond R(17): past the top
    env.reset(seed=0)
    top = env.action_space.high
    for _ in range(20):
        obs, reward, terminated, truncated, info = env.step(top)
        if terminated:
            break
    assert terminated and not truncated
    assert info["status"] == "left range"
    assert "upper" in info["exit"]
    assert env.observation_space.contains(obs)
    assert info["speed_upper"] == 17.0  # held at the end, never continued outside
    assert reward < -(17.0**2)  # the default exit penalty
    with pytest.raises(gym.error.ResetNeeded, match="reset"):
        env.step(top)


def test_leaving_never_pays_without_a_horizon(container):
    # a control engineer's review: with max_episode_steps=None the default penalty was
    # one step's worst tracking (289 m^2/s^2), so full thrust out of the range in 11
    # steps (-2631 in all) beat tracking (-7641 after 50 steps): an agent learns to leave
    rewards = {}
    for horizon in (None, 1000):
        env = envs.SurgeSpeedEnv(container, max_episode_steps=horizon, u0=16.0,
                                 reference=2.0, action_bounds=(0.0, 4e6))
        env.reset(seed=0)
        total, terminated, steps = 0.0, False, 0
        while not terminated:
            _, reward, terminated, _, _ = env.step(env.action_space.high)
            total, steps = total + reward, steps + 1
        rewards[horizon] = total
        # what leaving costs: at least the worst tracking over the steps left of 1000
        assert total < -(17.0**2) * (1000 - steps), (horizon, steps, total)
    assert rewards[None] == rewards[1000]


def test_leaving_the_bottom_terminates(container):
    env = envs.SurgeSpeedEnv(container, u0=0.0, reference=5.0, exit_penalty=0.0,
                             action_bounds=(-1e3, 1e6))
    env.reset(seed=0)
    obs, reward, terminated, _, info = env.step(env.action_space.low)  # astern at rest
    assert terminated and info["status"] == "left range" and "lower" in info["exit"]
    assert info["speed_lower"] == 0.0
    assert reward == pytest.approx(-(obs[0] - 5.0) ** 2)


def test_ship_at_rest_at_the_bottom_stays_inside(container):
    # zero thrust at u = 0: the lower bound stays at the range's end, which is no exit
    env = envs.SurgeSpeedEnv(container, u0=0.0, reference=5.0)
    env.reset(seed=0)
    _, _, terminated, _, info = env.step([0.0])
    assert not terminated and info["status"] == "inside" and info["speed_lower"] == 0.0


def test_truncation_at_the_horizon(container):
    env = envs.SurgeSpeedEnv(container, max_episode_steps=3, reference=5.0)
    env.reset(seed=0)
    flags = [env.step([5e5])[3] for _ in range(3)]
    assert flags == [False, False, True]


def test_reward_callable_and_reference_callable(container):
    seen = []

    def reward(u, u_ref, action, info):
        seen.append((u, u_ref, action, info["status"]))
        return 1.0

    env = envs.SurgeSpeedEnv(container, reward=reward, reference=lambda t: 5.0 + 0.01 * t,
                             dt=10.0)
    obs, _ = env.reset(seed=0)
    assert obs[1] == 5.0
    obs, r, *_ = env.step([3e6])  # clipped to the box
    assert r == 1.0 and obs[1] == pytest.approx(5.1)
    assert seen[0][2] == env.action_space.high[0]


# -- the vector environment -------------------------------------------------------------------


@pytest.mark.parametrize("action", ["thrust", "shaft_speed"])
def test_vector_env_matches_single_envs(container, action):
    n, steps = 4, 9
    kw = dict(action=action, dt=20.0, reference=(3.0, 14.0), u0=(0.0, 12.0),
              max_episode_steps=4)
    venv = envs.SurgeSpeedVectorEnv(container, n, **kw)
    singles = [envs.SurgeSpeedEnv(container, **kw) for _ in range(n)]
    assert venv.single_observation_space == singles[0].observation_space
    assert venv.single_action_space == singles[0].action_space
    assert venv.metadata["autoreset_mode"] == gym.vector.AutoresetMode.NEXT_STEP
    hi = venv.single_action_space.high[0]
    actions = np.random.default_rng(2).uniform(0.0, 0.8 * hi, (steps, n, 1))
    obs, _ = venv.reset(seed=10)
    done = np.zeros(n, dtype=bool)
    for i, env in enumerate(singles):
        o, _ = env.reset(seed=10 + i)
        np.testing.assert_array_equal(obs[i], o)
    for k in range(steps):
        obs, rew, term, trunc, info = venv.step(actions[k])
        for i, env in enumerate(singles):
            if done[i]:  # next-step autoreset: the vector env reset it, reward 0
                o, _ = env.reset()
                np.testing.assert_array_equal(obs[i], o)
                assert rew[i] == 0.0 and not term[i] and not trunc[i]
                done[i] = False
                continue
            o, r, te, tr, inf = env.step(actions[k, i])
            np.testing.assert_array_equal(obs[i], o)
            assert rew[i] == r and term[i] == te and trunc[i] == tr
            for key in ("speed_lower", "speed_upper", "time", "thrust"):
                assert info[key][i] == inf[key], key
            assert info["status"][i] == inf["status"]
            done[i] = te or tr
    assert venv.observation_space.contains(obs)


def test_vector_same_step_autoreset(container):
    venv = envs.SurgeSpeedVectorEnv(container, 3, max_episode_steps=2, reference=5.0,
                                    autoreset_mode="SameStep")
    venv.reset(seed=0)
    venv.step(np.full((3, 1), 5e5))
    obs, rew, term, trunc, info = venv.step(np.full((3, 1), 5e5))
    assert trunc.all() and info["_final_obs"].all()
    assert np.all(obs[:, 0] == 0.0)  # already reset
    assert info["final_obs"][0][0] > 0.0 and info["final_info"]["time"][0] == 2.0


def test_vector_disabled_autoreset_needs_reset_mask(container):
    venv = envs.SurgeSpeedVectorEnv(container, 2, u0=np.array([16.9, 0.0]), reference=5.0,
                                    dt=100.0, autoreset_mode=gym.vector.AutoresetMode.DISABLED,
                                    action_bounds=(0.0, 3e6))
    venv.reset(seed=0)
    hi = venv.single_action_space.high[0]
    for _ in range(20):
        _, _, term, _, info = venv.step(np.array([[hi], [0.0]]))
        if term.any():
            break
    assert term.tolist() == [True, False] and info["status"][0] == "left range"
    with pytest.raises(gym.error.ResetNeeded, match="reset_mask"):
        venv.step(np.zeros((2, 1)))
    obs, _ = venv.reset(options={"reset_mask": np.array([True, False])})
    assert obs[0, 0] == 16.9
    venv.step(np.zeros((2, 1)))


# -- bad arguments ------------------------------------------------------------------------------


@pytest.mark.parametrize("kwargs, match", [
    (dict(action="torque"), r"action must be 'thrust' or 'shaft_speed', got 'torque'"),
    (dict(dt=0.0), r"dt must be a finite time step > 0 \[s\], got 0.0"),
    (dict(dt=-1.0), r"dt must be .* got -1.0"),
    (dict(reference=20.0), r"reference = 20.0 m/s is outside .* \[0.0, 17.0\]"),
    (dict(reference=(1.0, 18.0)), r"reference\[1\] = 18.0 m/s is outside"),
    (dict(u0=-1.0), r"u0 = -1.0 m/s is outside"),
    (dict(max_episode_steps=0), r"max_episode_steps must be an integer >= 1 or None, got 0"),
    (dict(action="shaft_speed", action_bounds=(0, 3.0)),
     r"exceed the propeller's max_shaft_speed = 2.66"),
    (dict(reward=3.0), r"reward must be None .* or a callable"),
    (dict(render_mode="human"), r"render_mode must be None or one of 'rgb_array', got 'human'"),
])
def test_bad_arguments(container, kwargs, match):
    with pytest.raises(ParameterError, match=match):
        envs.SurgeSpeedEnv(container, **kwargs)


def test_shaft_speed_without_propeller(boat):
    with pytest.raises(ParameterError,
                       match=r"action='shaft_speed' needs a propeller.*has none"):
        envs.SurgeSpeedEnv(boat, action="shaft_speed")
    with pytest.raises(ParameterError, match=r"action='shaft_speed' needs a propeller"):
        envs.SurgeSpeedVectorEnv(boat, 2, action="shaft_speed")


def test_bad_vector_arguments(container):
    with pytest.raises(ParameterError, match=r"num_envs must be an integer >= 1, got 0"):
        envs.SurgeSpeedVectorEnv(container, 0)
    with pytest.raises(ParameterError, match=r"autoreset_mode must be .* got 'later'"):
        envs.SurgeSpeedVectorEnv(container, 2, autoreset_mode="later")
    with pytest.raises(ParameterError, match=r"shape \(2,\), got \(3,\)"):
        envs.SurgeSpeedVectorEnv(container, 2, u0=np.zeros(3))
    with pytest.raises(ParameterError, match=r"model must be a fuzzyship.SurgeModel"):
        envs.SurgeSpeedEnv(42)


def test_missing_gymnasium_says_how_to_install(monkeypatch):
    monkeypatch.setitem(sys.modules, "gymnasium", None)
    monkeypatch.delitem(sys.modules, "fuzzyship.envs")
    with pytest.raises(ImportError, match=r"pip install \"fuzzyship\[rl\]\" \(from a clone"):
        importlib.import_module("fuzzyship.envs")


def test_no_action_of_the_default_box_ends_an_episode(container):
    # an RL user's report: the default box's low end was -16.6 N (a line's R(0)), so a
    # saturated-low action at rest ended one in five early episodes at step 1, and its
    # high end R(17) took the upper bound out through the top
    env = envs.SurgeSpeedEnv(container, dt=20.0, u0=0.0, reference=5.0)
    env.reset(seed=0)
    for _ in range(5):
        _, _, terminated, _, info = env.step(env.action_space.low)
        assert not terminated and info["status"] == "inside"
    env = envs.SurgeSpeedEnv(container, dt=50.0, u0=16.5, reference=10.0)
    env.reset(seed=0)
    for _ in range(200):  # 10,000 s at the top of the box
        _, _, terminated, _, info = env.step(env.action_space.high)
        assert not terminated, info
    assert 16.9 < info["speed_upper"] <= 17.0


def test_gymnasium_make_sets_the_horizon(container):
    # an RL user's report: gymnasium.make keeps max_episode_steps for its TimeLimit and
    # never passes it on, so the env truncated at its own 1,000 steps anyway and counted
    # the exit penalty against them
    env = gym.make(envs.ENV_ID, model=container, max_episode_steps=1500, dt=1.0, u0=5.0,
                   reference=5.0)
    env.reset(seed=0)
    hold = [float(container.thrust_for_speed(5.0))]
    for step in range(1, 1501):
        if step == 1001:  # the default exit penalty's count ends at 1000: said, once
            with pytest.warns(UserWarning, match=r"past step 1000 with the default exit "
                              r"penalty.* exit_penalty=\(high - low\)\*\*2 \* \(horizon"):
                _, _, terminated, truncated, _ = env.step(hold)
        else:
            with warnings.catch_warnings():
                warnings.simplefilter("error")
                _, _, terminated, truncated, _ = env.step(hold)
        assert not terminated and truncated == (step == 1500), step
    assert env.unwrapped.max_episode_steps is None  # gymnasium's TimeLimit holds it
    assert env.spec.max_episode_steps == 1500
    # the default is the registered 1,000
    env = gym.make(envs.ENV_ID, model=container)
    env.reset(seed=0)
    assert env.spec.max_episode_steps == 1000
    # made directly, the env keeps its own horizon
    direct = envs.SurgeSpeedEnv(container)
    direct.reset(seed=0)
    assert direct.max_episode_steps == 1000


@pytest.mark.parametrize("name", ["disabled", "Disabled", "DISABLED", "next_step", "same-step"])
def test_autoreset_mode_names_in_any_case(container, name):
    venv = envs.SurgeSpeedVectorEnv(container, 2, autoreset_mode=name)
    assert venv.autoreset_mode.value.lower() == name.lower().replace("_", "").replace("-", "")


def test_vector_reset_takes_start_speeds_and_references(container):
    # an RL user's report: only reset_mask was accepted, so curricula and replays needed
    # a new env; u0 and reference now go per scenario, as the single env takes them
    venv = envs.SurgeSpeedVectorEnv(container, 3, reference=(4.0, 12.0))
    obs, _ = venv.reset(seed=1, options={"u0": np.array([1.0, 5.0, 9.0]), "reference": 7.0})
    np.testing.assert_array_equal(obs, [[1.0, 7.0], [5.0, 7.0], [9.0, 7.0]])
    venv.step(np.zeros((3, 1)))
    obs, _ = venv.reset(options={"reset_mask": np.array([False, True, False]),
                                 "u0": np.array([0.0, 3.0, 0.0])})
    assert obs[1, 0] == 3.0 and obs[0, 0] != 0.0  # only the reset scenario moved
    assert 4.0 <= obs[1, 1] <= 12.0  # its reference drawn again
    with pytest.raises(ParameterError, match=r"options\['u0'\]\[2\] = 20.0 m/s is outside"):
        venv.reset(options={"u0": np.array([1.0, 2.0, 20.0])})
    # entries of scenarios not reset are not used, so not checked
    obs, _ = venv.reset(options={"reset_mask": np.array([True, False, False]),
                                 "u0": np.array([2.0, np.nan, 99.0])})
    assert obs[0, 0] == 2.0
    with pytest.raises(ParameterError, match=r"shape \(3,\), got shape \(2,\)"):
        venv.reset(options={"reference": np.array([1.0, 2.0])})
    with pytest.raises(ParameterError, match="may hold 'reset_mask', 'u0' and 'reference'"):
        venv.reset(options={"speed": 1.0})


def test_a_registration_without_a_horizon_keeps_the_envs_own(container):
    # a last review: through gymnasium.make of a registration without max_episode_steps
    # there is no TimeLimit, and the env must keep its own 1,000 steps
    gym.register("fuzzyship-test/NoHorizon-v0", entry_point="fuzzyship.envs:SurgeSpeedEnv")
    try:
        env = gym.make("fuzzyship-test/NoHorizon-v0", model=container, u0=5.0, reference=5.0)
        env.reset(seed=0)
        assert env.unwrapped.max_episode_steps == 1000
    finally:
        gym.registry.pop("fuzzyship-test/NoHorizon-v0", None)


# -- rendering ----------------------------------------------------------------------------


def test_rgb_array_frames_draw_the_episode(container):
    # an RL user's review: the env had no rendering, so RecordVideo had nothing to record
    from gymnasium.utils.env_checker import check_env

    env = envs.SurgeSpeedEnv(container, dt=5.0, reference=10.0, render_mode="rgb_array")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        check_env(env)  # gymnasium's render checks included
    env.reset(seed=0)
    first = env.render()
    for _ in range(20):
        env.step([1.2e6])
    frame = env.render()
    assert frame.shape == (480, 640, 3) and frame.dtype == np.uint8
    # the episode's curves changed the picture: the nominal's blue is in it
    assert not np.array_equal(frame, first)
    blue = np.all(np.abs(frame.astype(int) - [31, 119, 180]) < 12, axis=-1)
    assert blue.sum() > 500
    # a new episode starts a new picture: the same start draws the same frame
    env.reset(seed=0)
    assert np.array_equal(env.render(), first)


def test_render_without_a_mode_warns_and_returns_none(container):
    env = envs.SurgeSpeedEnv(container)
    env.reset(seed=0)
    with pytest.warns(UserWarning, match="render_mode='rgb_array'"):
        assert env.render() is None
    with pytest.raises(gym.error.ResetNeeded):
        envs.SurgeSpeedEnv(container, render_mode="rgb_array").render()


def test_made_env_renders(container):
    env = gym.make(envs.ENV_ID, model=CONTAINER, render_mode="rgb_array")
    env.reset(seed=0)
    env.step(env.action_space.sample())
    assert env.render().shape == (480, 640, 3)


@pytest.mark.parametrize("action", ["thrust", "shaft_speed"])
def test_bounds_cover_the_models_interval_parameters(action):
    # a hostile review: the env stepped the model alone and dropped its uncertainty, so
    # a member of the family (k = 1.15, the heaviest mass) ran 0.78 m/s below the env's
    # lower bound; now every line runs at its worst case, as simulate's do
    import dataclasses
    import itertools

    from fuzzyship.config import load_model

    model = load_model(Path(CONTAINER).with_name("container_ship_uncertain.yaml"))
    unc = model.uncertainty
    dt = 25.0
    rng = np.random.default_rng(3)
    commands = (rng.uniform(3e5, 1.2e6, 24) if action == "thrust"
                else rpm_to_rev_per_s(rng.uniform(40.0, 120.0, 24)))

    def episode(ship):
        env = envs.SurgeSpeedEnv(ship, action=action, dt=dt, reference=9.0, u0=0.0)
        env.reset(seed=1)
        return _episode_bounds(env, commands)

    lower, upper = episode(model)
    # every corner of the box (the propeller's factors act on a shaft speed only)
    propeller_corners = (itertools.product(unc.wake_fraction, unc.thrust_deduction)
                         if action == "shaft_speed" else [(None, None)])
    corners = itertools.product(unc.resistance_factor, unc.mass, unc.current,
                                list(propeller_corners))
    for factor, mass, current, (wake, deduction) in corners:
        if action == "thrust":
            forces = [lambda u, c=c: c for c in commands]
        else:
            prop = dataclasses.replace(model.propeller, wake_fraction=float(wake),
                                       thrust_deduction=float(deduction))
            forces = [lambda u, n=n, p=prop, cc=float(current): float(p.net_thrust(u - cc, n))
                      for n in commands]
        exact = _member(model.curve, float(mass), float(factor), float(current), forces, dt)
        assert np.all(lower - _slack(exact) <= exact), np.max(lower - exact)
        assert np.all(exact <= upper + _slack(exact)), np.max(exact - upper)
    # the family is far wider than the model alone
    alone_lower, alone_upper = episode(dataclasses.replace(model, uncertainty=None))
    assert upper[-1] - lower[-1] > 5 * (alone_upper[-1] - alone_lower[-1])


def test_the_default_box_keeps_every_worst_case_line_in_the_range():
    # a maintainer's review: with the bounds stepped at their worst cases, the box from
    # the model alone ended an episode at full thrust after 7 steps
    from fuzzyship.config import load_model

    model = load_model(Path(CONTAINER).with_name("container_ship_uncertain.yaml"))
    for end in ("low", "high"):
        env = envs.SurgeSpeedEnv(model, dt=30.0, max_episode_steps=100)
        env.reset(seed=0)
        action = getattr(env.action_space, end)
        for _ in range(100):
            _, _, terminated, truncated, info = env.step(action)
            assert not terminated, (end, info)
        assert truncated


def test_the_vector_env_refuses_a_render_mode_clearly(container):
    # a maintainer's review: gym.make_vec(..., render_mode="rgb_array") was a TypeError
    with pytest.raises(ParameterError, match="the vector environment does not render"):
        gym.make_vec(envs.ENV_ID, num_envs=2, vectorization_mode="vector_entry_point",
                     model=CONTAINER, render_mode="rgb_array")
    assert envs.SurgeSpeedVectorEnv(container, 2, render_mode=None).render_mode is None


def test_per_scenario_intervals_are_refused_up_front(container):
    # a hostile review: accepted at construction, they failed at the first step (or at
    # the first autoreset) with a message about u0
    import dataclasses

    from fuzzyship.uncertainty import Uncertainty

    m = container.total_mass
    family = dataclasses.replace(container, uncertainty=Uncertainty(
        mass=(np.full(4, 0.95 * m), np.full(4, 1.05 * m))))
    for make in (lambda: envs.SurgeSpeedEnv(family),
                 lambda: envs.SurgeSpeedVectorEnv(family, 4)):
        with pytest.raises(ParameterError, match="one interval per parameter for all "
                           "scenarios; the model's uncertainty gives 4 per-scenario rows"):
            make()


def test_starts_are_refused_where_a_current_would_end_the_episode_at_once(container):
    # the previous session's note: with a current in [-0.5, 0] m/s a start above
    # 16.5 m/s put the lower bound's water speed beyond 17 m/s, and the first step
    # ended the episode with an exit
    import dataclasses

    family = dataclasses.replace(container, uncertainty={"current": (-0.5, 0.0)})
    lo, hi = container.speed_range
    single = envs.SurgeSpeedEnv(family, dt=1.0, reference=10.0, u0=hi - 0.5)
    single.reset(seed=0)
    assert not single.step(np.array([1e5]))[2]  # the edge itself holds
    refused = "outside \\[0.0, 16.5\\] m/s, the speeds over the ground whose speed through"
    for u0 in (hi - 0.4, (10.0, hi)):
        with pytest.raises(ParameterError, match=refused):
            envs.SurgeSpeedEnv(family, dt=1.0, u0=u0)
    with pytest.raises(ParameterError, match="options\\['u0'\\] = 16.9 m/s is " + refused[:8]):
        single.reset(options={"u0": 16.9})
    vector = envs.SurgeSpeedVectorEnv(family, 3, dt=1.0)
    assert np.all(vector.reset(seed=1)[0][:, 0] == lo)  # the default start is at rest
    starts = np.array([1.0, 16.9, 2.0])
    with pytest.raises(ParameterError, match="options\\['u0'\\]\\[1\\] = 16.9"):
        vector.reset(options={"u0": starts})
    kept = vector.reset(options={"u0": starts, "reset_mask": np.array([True, False, True])})
    assert kept[0][[0, 2], 0].tolist() == [1.0, 2.0]  # the unused entry is not checked
    with pytest.raises(ParameterError, match="u0\\[1\\] = 16.9"):
        envs.SurgeSpeedVectorEnv(family, 3, dt=1.0, u0=starts)
    # a maintainer's review: a current wider than the range gave 'u0 = -1.0 m/s is
    # outside [0.0, -1.0] m/s' to a user who never gave u0
    # (now refused with the model itself, for every use: Uncertainty.check)
    with pytest.raises(ParameterError, match=r"current = \[-18.0, 0.0\] m/s is 18 m/s wide, "
                                             r"wider than the speed_range"):
        dataclasses.replace(container, uncertainty={"current": (-18.0, 0.0)})


def test_an_action_ten_times_beyond_the_box_is_warned_of_once(container):
    # a new user's review: 120 (rpm) given as a shaft speed in rev/s was clipped to the
    # 2.67 rev/s top without a word
    env = envs.SurgeSpeedEnv(container, action="shaft_speed", dt=1.0)
    env.reset(seed=0)
    with pytest.warns(UserWarning, match=r"action 120.0 rev/s is more than 10 times the "
                                         r"action box .* rpm given as rev/s\? divide by 60"):
        info = env.step(np.array([120.0]))[-1]
    assert info["action"] == env.action_space.high[0]  # clipped, as before
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        env.step(np.array([120.0]))  # said once
        envs.SurgeSpeedEnv(container, dt=1.0).reset(seed=0)
    vector = envs.SurgeSpeedVectorEnv(container, 2, action="shaft_speed", dt=1.0)
    vector.reset(seed=0)
    with pytest.warns(UserWarning, match=r"action -150.0 rev/s is more than 10 times"):
        vector.step(np.array([1.0, -150.0]))


def test_step_speeds_and_an_astern_action_say_what_is_wrong(container):
    # a final new-user pass: 1-D speeds ended in an IndexError deep in step_speeds, and
    # "divide by 60" was the hint for -100 rev/s in a box with no astern part
    with pytest.raises(ParameterError, match=r"speeds must have shape \(3, n\)"):
        envs.step_speeds(container, (10.0, 10.0, 10.0), 2.0, 20.0, action="shaft_speed")
    env = envs.SurgeSpeedEnv(container, action="shaft_speed", dt=1.0)
    env.reset(seed=0)
    with pytest.warns(UserWarning, match="the box has no astern part"):
        env.step(np.array([-100.0]))
