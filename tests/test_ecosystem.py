"""Issue 8: exports (.mat, .csv, .parquet, .npz, pandas), animation, Gymnasium env,
Python policies on the compiled plant."""

import json
import subprocess
import sys

import numpy as np
import pytest

import quadbench as qb
from quadbench.store.export import REF_NAMES, UNITS, X_NAMES, load_npz


@pytest.fixture(scope="module")
def run():
    return qb.simulate("bsc", "paper-ramp", disturbance_scale=0.05, duration=8.0, log_every=1)


def test_mat_file_from_save_loads_with_the_documented_names(tmp_path):
    from scipy.io import loadmat

    path = tmp_path / "r.mat"
    proc = subprocess.run([sys.executable, "-m", "quadbench", "run", "-c", "bsc", "-s",
                           "paper-ramp", "--disturbance-scale", "0.05", "--duration", "8",
                           "--save", str(path), "--json"], capture_output=True, text=True,
                          timeout=300, check=True)
    printed = json.loads(proc.stdout)
    m = loadmat(path)
    n = 8000  # control instants 0, 1 ms, ..., 7.999 s (the end state is not logged)
    assert m["t"].shape == (n, 1) and m["x"].shape == (n, 12) and m["u"].shape == (n, 4)
    assert m["ref"].shape == (n, 21) and m["aux"].shape == (n, 8)
    direct = qb.simulate("bsc", "paper-ramp", disturbance_scale=0.05, duration=8.0)
    np.testing.assert_array_equal(m["t"][:, 0], direct.t)
    np.testing.assert_array_equal(m["x"], direct.x)
    np.testing.assert_array_equal(m["u"], direct.u)
    np.testing.assert_array_equal(m["ref"], direct.ref)
    units = m["units"][0, 0]
    assert set(units.dtype.names) == {"t", "x", "u", "ref", "aux"}
    assert str(units["t"][0]) == "s" and str(units["x"][0]).startswith("phi [rad], dphi [rad/s]")
    names = m["names"][0, 0]
    assert [str(v[0]) for v in names["x"].ravel()] == list(X_NAMES)
    metrics = m["metrics"][0, 0]
    assert float(metrics["rmse_pos"][0, 0]) == printed["metrics"]["rmse_pos"]
    assert str(m["info"][0, 0]["status"][0]) == "ok"


def test_csv_parquet_npz_and_pandas_hold_the_same_numbers(tmp_path, run):
    import pandas as pd

    df = run.to_pandas()
    assert list(df.columns[:13]) == ["t", *X_NAMES]
    np.testing.assert_array_equal(df["x"].to_numpy(), run.x[:, 8])
    np.testing.assert_array_equal(df[f"ref_{REF_NAMES[0]}"].to_numpy(), run.ref[:, 0])
    run.save(tmp_path / "r.csv")
    back = pd.read_csv(tmp_path / "r.csv", comment="#", skiprows=[2])
    assert list(back.columns) == list(df.columns)
    np.testing.assert_array_equal(back.to_numpy(), df.to_numpy())  # %.17g round-trips
    run.save(tmp_path / "r.parquet")
    pq = pd.read_parquet(tmp_path / "r.parquet")
    np.testing.assert_array_equal(pq.to_numpy(), df.to_numpy())
    run.save(tmp_path / "r.npz")
    z = load_npz(tmp_path / "r.npz")
    np.testing.assert_array_equal(z["x"], run.x)
    # NaN metrics (no recovery time: the 8 s run ends before the onset) compare equal here
    np.testing.assert_equal(z["metrics"], run.metrics)
    assert z["info"]["status"] == "ok"
    assert json.loads(json.dumps(UNITS)) == UNITS
    with pytest.raises(qb.QuadbenchError, match="suffix"):
        run.save(tmp_path / "r.xlsx")


def test_animate_writes_a_gif_whose_frames_show_the_vehicle_moving(tmp_path):
    from PIL import Image

    out = tmp_path / "a.gif"
    subprocess.run([sys.executable, "-m", "quadbench", "animate", "paper-nominal", "-c", "bsc",
                    "--duration", "20", "--frames", "24", "--out", str(out)], check=True,
                   capture_output=True, timeout=300)
    im = Image.open(out)
    assert im.n_frames == 24
    frames = []
    for k in range(im.n_frames):
        im.seek(k)
        frames.append(np.asarray(im.convert("RGB"), dtype=np.int16))
    diffs = [np.abs(frames[k + 1] - frames[k]).sum() for k in range(len(frames) - 1)]
    assert min(diffs) > 0, "every frame differs from the previous one"
    # the vehicle moves: the changed pixels between the first and last frames are many
    assert np.count_nonzero(np.abs(frames[-1] - frames[0]).sum(axis=2)) > 500


def test_animate_bad_inputs_exit_2(tmp_path):
    for args in (["paper-nominal", "--out", str(tmp_path / "a.gif")],
                 ["paper-nominal", "-c", "bsc", "--out", str(tmp_path / "a.avi")],
                 [str(tmp_path / "missing.npz"), "--out", str(tmp_path / "a.gif")]):
        proc = subprocess.run([sys.executable, "-m", "quadbench", "animate", *args],
                              capture_output=True, text=True, timeout=300)
        assert proc.returncode == 2 and len(proc.stderr.strip().splitlines()) == 1


def test_gymnasium_env_passes_check_env_and_is_reproducible():
    import gymnasium as gym
    from gymnasium.utils.env_checker import check_env

    import quadbench.envs  # noqa: F401  (registers the id)

    for mode in ("u", "attitude"):
        env = gym.make("quadbench/Tracking-v0", action_mode=mode)
        check_env(env.unwrapped, skip_render_check=True)

    def rollout(seed):
        env = gym.make("quadbench/Tracking-v0", scenario="helix-noise", action_mode="attitude")
        obs, _ = env.reset(seed=seed)
        env.action_space.seed(seed)
        out = [obs]
        rewards = []
        for _ in range(1000):
            obs, r, term, trunc, _ = env.step(env.action_space.sample())
            out.append(obs)
            rewards.append(r)
            if term or trunc:
                obs, _ = env.reset()
        return np.array(out), np.array(rewards)

    a, ra = rollout(7)
    b, rb = rollout(7)
    c, _ = rollout(8)
    np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(ra, rb)
    assert not np.array_equal(a, c)


def test_env_hover_action_holds_hover_and_options_switch_the_scenario():
    from quadbench.envs import TrackingEnv

    env = TrackingEnv(scenario="hover", initial_offset=0.0)
    obs, _ = env.reset(seed=0)
    for _ in range(100):  # zero action = hover thrust, level: the vehicle stays put
        obs, r, term, trunc, _ = env.step(np.zeros(4, dtype=np.float32))
    assert not term and np.max(np.abs(obs[:6])) < 1e-9 and r == pytest.approx(0.0, abs=1e-12)
    obs, _ = env.reset(seed=0, options={"scenario": "hover-gust", "disturbance_scale": 2.0})
    assert env.scenario == "hover-gust"
    with pytest.raises(qb.QuadbenchError, match="reset option"):
        env.reset(options={"wind": 1})


@pytest.mark.parametrize(("ctrl", "scn", "kw"), [
    ("pd-hover", "hover-gust", {}),
    ("bsc", "paper-ramp", {"disturbance_scale": 0.05, "duration": 15.0}),
    ("bsc", "paper-ramp", {"disturbance_scale": 0.05, "duration": 15.0, "plant": "full",
                           "actuators": "physical"}),
])
def test_python_policy_on_the_compiled_plant_matches_the_engine(ctrl, scn, kw):
    """A Python policy that calls a built-in law reproduces the compiled run."""
    from quadbench.control.contract import NMEM, NWORK
    from quadbench.layout import NAUX
    from quadbench.sim import prepare
    from quadbench.sim.stepper import simulate_policy

    s = prepare(ctrl, scn, **kw)
    mem, aux, work, u = np.zeros(NMEM), np.zeros(NAUX), np.zeros(NWORK), np.zeros(4)

    def policy(t, x, r):
        s.spec.law(t, x, r, s.gains, s.p_ctrl, mem, s.dt * s.ctrl_every, u, aux, work)
        return u.copy()

    a = simulate_policy(policy, scn, **kw)
    b = qb.simulate(ctrl, scn, **kw)
    assert a.status == b.status
    np.testing.assert_array_equal(a.x[-1], b.x[-1])  # same state, bit for bit
    for k in ("rmse_x", "rmse_pos", "itae_z", "effort_u1", "tv_u2", "sse_h", "sse_along",
              "sse_cross", "max_err_pos_settled", "effort_u1_hover"):
        assert a.metrics[k] == pytest.approx(b.metrics[k], rel=1e-9), k
