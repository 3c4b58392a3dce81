"""The trainer mixin: set-up that cannot write over a run, time-aligned pre-training."""

from __future__ import annotations

import pytest
from mlagents.trainers.exception import UnityTrainerException
from mlagents.trainers.settings import NetworkSettings

from mlagents_modelreg.trainers.trainer_mixin import refuse_memory


def test_recurrent_network_settings_are_refused() -> None:
    settings = NetworkSettings(memory=NetworkSettings.MemorySettings())
    with pytest.raises(UnityTrainerException, match=r"sets network_settings\.memory"):
        refuse_memory("sac_modelreg", "3DBall", settings)


class _Trainer:
    """Stands in for ML-Agents' trainer under the mixin: add_policy keeps the policy.

    It also sets what ML-Agents' add_policy sets that the mixin reads after it (a new run).
    """

    def add_policy(self, parsed_behavior_id: str, policy: object) -> None:
        from types import SimpleNamespace

        from mlagents_modelreg.trainers.counts import SavedCount

        self.policies[parsed_behavior_id] = policy
        counts = {"updates": SavedCount(), "reward signal updates": SavedCount()}
        self.optimizer = SimpleNamespace(
            update_count=counts["updates"],
            reward_signal_update_count=counts["reward signal updates"],
            get_modules=lambda: counts,
        )
        self.update_buffer = SimpleNamespace(num_experiences=0, saved_at_step=None)
        self._step = 0
        self.steps_per_update = self.reward_signal_steps_per_update = 1.0


@pytest.mark.parametrize(
    ("mode", "resumed", "pretrains"),
    [
        ("time_aligned", False, True),
        ("time_aligned", True, False),  # the checkpoint holds the pre-trained encoder
        ("single", False, False),
    ],
)
def test_the_time_aligned_pretraining_runs_in_new_runs_only(
    mode: str, resumed: bool, pretrains: bool, tmp_path
) -> None:
    from types import SimpleNamespace

    from mlagents_modelreg.method.modes import Mode
    from mlagents_modelreg.trainers.trainer_mixin import ModelRegTrainerMixin

    class Trainer(ModelRegTrainerMixin, _Trainer):
        def _pretrain_time_aligned(self, policy: object) -> None:
            self.pretrained.append(policy)

    trainer = object.__new__(Trainer)  # no ML-Agents set-up: only add_policy is exercised
    trainer.policies, trainer.pretrained, trainer.load = {}, [], resumed
    trainer.artifact_path, trainer.checkpoint_replay_buffer = str(tmp_path), False
    trainer.hyperparameters = SimpleNamespace(
        parsed_mode=Mode(mode), buffer_init_steps=0, new_input_statistics_steps=0
    )
    trainer.add_policy("3DBallHard", "policy")
    assert trainer.pretrained == (["policy"] if pretrains else [])
    assert trainer.policies == {"3DBallHard": "policy"}


def test_a_failed_pretraining_leaves_no_policy_to_save() -> None:
    from types import SimpleNamespace

    from mlagents_modelreg.method.modes import Mode
    from mlagents_modelreg.trainers.trainer_mixin import ModelRegTrainerMixin

    class Trainer(ModelRegTrainerMixin, _Trainer):
        def _pretrain_time_aligned(self, policy: object) -> None:
            raise UnityTrainerException("hyperparameters.alignment_data: bad file")

    trainer = object.__new__(Trainer)
    trainer.policies, trainer.load = {}, False
    trainer.hyperparameters = SimpleNamespace(parsed_mode=Mode.TIME_ALIGNED, buffer_init_steps=0)
    with pytest.raises(UnityTrainerException, match="bad file"):
        trainer.add_policy("3DBallHard", "policy")
    assert trainer.policies == {}


@pytest.mark.parametrize(
    ("resumed", "saves_buffer", "warns"),
    [(True, False, True), (True, True, False), (False, False, False)],
)
def test_resuming_without_a_saved_replay_buffer_says_so(
    resumed: bool, saves_buffer: bool, warns: bool, caplog: pytest.LogCaptureFixture
) -> None:
    from mlagents_modelreg.trainers.trainer_mixin import ModelRegTrainerMixin

    class Base:
        def maybe_load_replay_buffer(self) -> None:
            self.loaded_buffer = True

    class Trainer(ModelRegTrainerMixin, Base):
        pass

    trainer = object.__new__(Trainer)
    trainer.load, trainer.checkpoint_replay_buffer = resumed, saves_buffer
    trainer.brain_name = "CartPolePixelsV0"
    with caplog.at_level("WARNING"):
        trainer.maybe_load_replay_buffer()
    assert trainer.loaded_buffer  # ML-Agents' own still runs
    warned = [
        r.getMessage() for r in caplog.records if "without the replay buffer" in r.getMessage()
    ]
    assert bool(warned) == warns
    if warns:
        assert warned[0].startswith("CartPolePixelsV0: ")
        assert "save_replay_buffer" in warned[0]


def test_a_save_waits_for_the_trainer_threads_advance() -> None:
    # threaded: true: ML-Agents saves from its main thread after waiting 1 s for the trainer
    # thread, which may be in the middle of a burst of updates.
    import threading

    from mlagents_modelreg.trainers.trainer_mixin import ModelRegTrainerMixin

    advancing, may_finish = threading.Event(), threading.Event()
    events: list[str] = []

    class Base:
        def __init__(self) -> None:
            self.policies = {"B": "policy"}

        def advance(self) -> None:
            advancing.set()
            may_finish.wait(5)
            events.append("advance ended")

        def save_model(self) -> None:
            events.append("saved")

    class Trainer(ModelRegTrainerMixin, Base):
        replay_capacity = 10
        brain_name = "B"

    trainer = Trainer()
    thread = threading.Thread(target=trainer.advance)
    thread.start()
    assert advancing.wait(5)
    saver = threading.Thread(target=trainer.save_model)
    saver.start()
    saver.join(0.2)
    assert saver.is_alive() and events == []  # the save waits
    may_finish.set()
    saver.join(5)
    thread.join(5)
    assert events == ["advance ended", "saved"]
    trainer.save_model()  # not threaded: the lock is free again
    assert events[-1] == "saved"


def test_a_trainer_whose_set_up_failed_saves_nothing(caplog: pytest.LogCaptureFixture) -> None:
    # ML-Agents saves every trainer in a `finally:`, also one whose optimizer never got built.
    from mlagents_modelreg.trainers.trainer_mixin import ModelRegTrainerMixin

    saved: list[str] = []

    class Base:
        def save_model(self) -> None:
            saved.append("saved")

    class Trainer(ModelRegTrainerMixin, Base):
        brain_name = "3DBall"

    trainer = object.__new__(Trainer)
    trainer.policies = {}
    with caplog.at_level("WARNING"):
        trainer.save_model()
    assert saved == []
    assert "3DBall: set-up did not finish; nothing saved" in caplog.text
