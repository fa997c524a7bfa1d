"""Shared fixtures: one tiny trained agent for the tests that need a checkpoint."""

import pytest

import aerotrack

# a run small enough for a test (seconds), with the training's every stage: lock-step
# environments, updates, checkpoints at segment ends and the validation that picks best/
TINY = aerotrack.TrainConfig(
    episodes=4,
    max_steps=30,
    envs=2,
    hidden=8,
    minibatch=16,
    seq_len=8,
    update_every=10,
    checkpoint_every=2,
    anneal_lr=False,
)


@pytest.fixture(scope="session")
def tiny_agent(tmp_path_factory: pytest.TempPathFactory) -> str:
    """The directory of a tiny agent trained with the teacher's reward."""
    out = tmp_path_factory.mktemp("agent")
    return aerotrack.train(
        TINY, out=str(out), recognizer="teacher", validation_episodes=1, progress=False
    )
