"""Controllers and protocols: PID and PPO from Python, evaluate on Rust and Python policies
against the Rust side's records and tables, training from Python."""

import dataclasses
import os
from typing import Any

import numpy as np
import pytest

import aerotrack

from conftest import TINY

SMALL: dict[str, Any] = dict(episodes=1, runs=1, steps=130, threads=1)


def test_evaluate_by_name_and_by_object_give_the_same_records(tmp_path):
    by_name = aerotrack.evaluate("pid", "all", out=tmp_path / "a", **SMALL)
    by_object = aerotrack.evaluate(aerotrack.PID(), "all", out=tmp_path / "b", **SMALL)
    assert by_name.stability == by_object.stability
    assert by_name.robustness == by_object.robustness
    assert by_name.markdown == by_object.markdown
    assert "## Stability: pid" in by_name.markdown
    assert len(by_name.stability[0]) == 7, "one episode of each stability scenario"
    assert len(by_name.stability[0][0]["steps"]) == SMALL["steps"] + 1
    files = {os.path.basename(f) for f in by_name.files}
    assert {"stability.csv", "stability.md", "robustness.md", "world.toml"} <= files


def test_a_python_policy_is_evaluated_exactly_as_the_rust_agent(tiny_agent, tmp_path):
    rust = aerotrack.evaluate(
        aerotrack.PPO.load(tiny_agent), "stability", out=tmp_path / "r", **SMALL
    )

    class Mine:
        """The same agent, but acting through Python calls one observation at a time."""

        def __init__(self):
            self.agent = aerotrack.PPO.load(tiny_agent)
            self.resets = 0

        def reset(self, seed):
            self.resets += 1
            self.agent.reset(seed)

        def act(self, obs):
            return self.agent.act(obs)

    mine = Mine()
    py = aerotrack.evaluate(mine, "stability", name="ppo", out=tmp_path / "p", **SMALL)
    assert mine.resets == 7
    assert py.stability == rust.stability, "bitwise the same episodes"
    assert py.markdown == rust.markdown
    assert py.table() == rust.table()


def test_two_controllers_are_compared(tmp_path):
    ev = aerotrack.evaluate(
        lambda obs: [2, 2, 2, 2], "stability", name="hold", baseline="pid", out=tmp_path, **SMALL
    )
    assert "hold vs pid" in ev.markdown
    assert "## Comparison" in ev.markdown
    assert [r["controller"] for r in ev.summaries[0]][:1] == ["hold"]


def test_a_failing_policy_raises_its_error(tmp_path):
    def broken(obs):
        raise KeyError("no such thing")

    with pytest.raises(KeyError, match="no such thing"):
        aerotrack.evaluate(broken, "stability", out=tmp_path / "x", **SMALL)
    with pytest.raises(ValueError, match="policy"):
        aerotrack.evaluate(lambda o: [9, 9, 9, 9], "stability", out=tmp_path / "y", **SMALL)
    with pytest.raises(ValueError, match="protocol"):
        aerotrack.evaluate("pid", "everything", out=tmp_path / "z", **SMALL)
    with pytest.raises(ValueError, match="controller"):
        aerotrack.evaluate("nobody", "stability", out=tmp_path / "w", **SMALL)


def test_ppo_acts_on_observations_and_resets_its_memory(tiny_agent):
    agent = aerotrack.PPO.load(tiny_agent)
    env = aerotrack.make("AeroTrack-v0", episode_steps=20)
    runs = []
    for _ in range(2):
        obs, _ = env.reset(seed=3)
        agent.reset()
        acts = []
        for _ in range(20):
            a = agent.act(obs)
            assert a.shape == (4,) and env.action_space.contains(a)
            acts.append(a)
            obs, *_ = env.step(a)
        runs.append(np.array(acts))
    assert np.array_equal(runs[0], runs[1])


def test_train_reuses_a_finished_run_and_reports_progress(tiny_agent):
    seen = []
    out = aerotrack.train(
        TINY,
        out=tiny_agent,
        recognizer="teacher",
        validation_episodes=1,
        progress=lambda done, total, msg: seen.append((done, total)),
    )
    assert out == tiny_agent
    summary = aerotrack.training.last_training
    assert summary is not None
    assert summary["provenance"] == "reused"
    assert summary["episodes"] == TINY.episodes
    # OUT/best names the selected checkpoint inside the folder's live generation (the
    # folder is committed as a whole), so it is loaded, not listed
    assert summary["best"] is not None and aerotrack.PPO.load(summary["best"]) is not None


def test_train_reports_each_episode(tmp_path):
    seen = []
    aerotrack.train(
        dataclasses.replace(TINY, episodes=2),
        out=str(tmp_path),
        recognizer="teacher",
        validation_episodes=0,
        progress=lambda done, total, msg: seen.append((done, total)),
    )
    assert seen[-1] == (2, 2) and len(seen) >= 2


def test_train_rejects_a_bad_config_by_name(tmp_path):
    # the wrong types below are what mypy catches statically; here the run-time checks
    with pytest.raises(TypeError, match="no_such_field"):
        aerotrack.TrainConfig(**{"no_such_field": 1})  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="episodes"):
        aerotrack.TrainConfig(episodes="300")  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="anneal_lr"):
        aerotrack.TrainConfig(anneal_lr=1)  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="obs_scale"):
        aerotrack.TrainConfig(obs_scale=(1.0, 2.0))  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="inputs"):
        aerotrack.TrainConfig(inputs="pixels")  # type: ignore[arg-type]
    with pytest.raises(TypeError, match=r"config: expected an aerotrack\.TrainConfig"):
        aerotrack.train({"episodes": 4}, out=str(tmp_path))  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="recipe"):
        aerotrack.train(TINY, out=str(tmp_path), recipe="magic", recognizer="teacher")
    with pytest.raises(ValueError, match="episodes"):
        bad = dataclasses.replace(TINY, episodes=0)
        aerotrack.train(bad, out=str(tmp_path), recognizer="teacher")
    assert "ours" in aerotrack.recipes() and "paper" in aerotrack.recipes()


def test_train_config_has_every_rust_field_and_the_recipes_values():
    """TrainConfig's fields are the Rust TrainConfig's (the dataclass holds no defaults of
    its own: an unset field takes the recipe's value)."""
    rust = aerotrack.train_config()
    assert [f.name for f in dataclasses.fields(aerotrack.TrainConfig)] == list(rust)
    assert all(v is None for v in dataclasses.astuple(aerotrack.TrainConfig()))
    ours = aerotrack.train_config("ours")
    assert ours["inputs"] == "observation-action" and rust["inputs"] == "observation"
    tiny = aerotrack.train_config("ours", TINY)
    assert tiny["episodes"] == 4 and tiny["hidden"] == 8 and tiny["anneal_lr"] is False
    # an unset field keeps the recipe's value, a set one wins over it
    mixed = aerotrack.train_config("ours", aerotrack.TrainConfig(inputs="observation"))
    assert mixed["inputs"] == "observation"
    assert {k: v for k, v in mixed.items() if k != "inputs"} == {
        k: v for k, v in ours.items() if k != "inputs"
    }
