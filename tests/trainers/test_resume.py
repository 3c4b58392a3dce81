"""--resume checks the run's own checkpoint before anything is loaded or saved."""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np
import pytest
import torch
from trainer_helpers import (
    RunsCodeWhenUnpickled,
    behavior_spec,
    dqn_settings,
    make_batch,
    make_dqn_optimizer,
    make_optimizer,
    save_checkpoint,
    trainer_settings,
)

from mlagents_modelreg.trainers.checkpoint import (
    DYNAMICS_MODULE,
    ENTROPY_COEFFICIENT_MODULE,
    REWARD_SIGNAL_UPDATE_COUNT_MODULE,
    UPDATE_COUNT_MODULE,
)
from mlagents_modelreg.trainers.export import ModelRegModelSaver
from mlagents_modelreg.trainers.resume import ResumeCheckpointError


def _resume(optimizer, folder: Path) -> None:
    saver = ModelRegModelSaver(optimizer.trainer_settings, str(folder), load=True)
    saver.register(optimizer.policy)
    saver.register(optimizer)
    saver.initialize_or_load()


def test_matching_checkpoint_resumes_with_its_step(tmp_path: Path) -> None:
    spec = behavior_spec((8,))
    source = make_optimizer(spec, trainer_settings())
    source.policy.set_step(77)
    path = save_checkpoint(source, tmp_path / "Run", 77)
    resumed = make_optimizer(spec, trainer_settings(), seed=3)
    _resume(resumed, path.parent)
    assert resumed.policy.get_current_step() == 77


def test_other_latent_size_names_both_and_loads_nothing(tmp_path: Path) -> None:
    spec = behavior_spec((8,))
    path = save_checkpoint(make_optimizer(spec, trainer_settings(latent_size=8)), tmp_path / "R")
    resumed = make_optimizer(spec, trainer_settings(latent_size=16), seed=3)
    before = {k: v.clone() for k, v in resumed.policy.actor.state_dict().items()}
    with pytest.raises(ResumeCheckpointError) as error:
        _resume(resumed, path.parent)
    message = str(error.value)
    assert str(path) in message
    assert "written with latent_size 8" in message and "configured with latent_size 16" in message
    for key, value in resumed.policy.actor.state_dict().items():
        assert torch.equal(value, before[key]), key
    assert resumed.policy.get_current_step() == 0


def test_other_policy_head_layers_names_both(tmp_path: Path) -> None:
    spec = behavior_spec((8,))
    path = save_checkpoint(
        make_optimizer(spec, trainer_settings(policy_head_layers=2)), tmp_path / "R"
    )
    resumed = make_optimizer(spec, trainer_settings(policy_head_layers=1))
    with pytest.raises(ResumeCheckpointError, match=r"policy_head_layers 2.*policy_head_layers 1"):
        _resume(resumed, path.parent)


def test_other_observation_spec_is_refused(tmp_path: Path) -> None:
    path = save_checkpoint(make_optimizer(behavior_spec((8,)), trainer_settings()), tmp_path / "R")
    resumed = make_optimizer(behavior_spec((9,)), trainer_settings())
    with pytest.raises(ResumeCheckpointError, match=r"observations \[\(9,\)\]"):
        _resume(resumed, path.parent)


def test_missing_modules_are_named(tmp_path: Path) -> None:
    spec = behavior_spec((8,))
    path = save_checkpoint(make_optimizer(spec, trainer_settings()), tmp_path / "R")
    saved = torch.load(path, weights_only=True)
    del saved[DYNAMICS_MODULE]
    torch.save(saved, path)
    with pytest.raises(ResumeCheckpointError, match=f"missing modules \\['{DYNAMICS_MODULE}'\\]"):
        _resume(make_optimizer(spec, trainer_settings()), path.parent)


def test_dqn_resume_with_other_action_count_is_refused(tmp_path: Path) -> None:
    path = save_checkpoint(
        make_dqn_optimizer(behavior_spec((4,), discrete_branches=(2,)), dqn_settings()),
        tmp_path / "R",
    )
    resumed = make_dqn_optimizer(behavior_spec((4,), discrete_branches=(3,)), dqn_settings())
    with pytest.raises(ResumeCheckpointError, match=r"2 discrete actions.*3 discrete actions"):
        _resume(resumed, path.parent)


@pytest.mark.parametrize("content", [b"", b"PK\x03\x04 truncated", b"not a checkpoint"])
def test_truncated_or_foreign_file_is_refused_whole(tmp_path: Path, content: bytes) -> None:
    spec = behavior_spec((8,))
    path = save_checkpoint(make_optimizer(spec, trainer_settings()), tmp_path / "R")
    path.write_bytes(content)
    with pytest.raises(ResumeCheckpointError) as error:
        _resume(make_optimizer(spec, trainer_settings()), path.parent)
    assert "not a checkpoint this package can load safely" in str(error.value)
    assert "nothing in it was executed" in str(error.value)
    assert path.read_bytes() == content


def test_a_checkpoint_with_code_in_it_is_refused_and_nothing_runs(tmp_path: Path) -> None:
    spec = behavior_spec((8,))
    path = save_checkpoint(make_optimizer(spec, trainer_settings()), tmp_path / "R")
    marker = tmp_path / "code-ran"
    torch.save({DYNAMICS_MODULE: RunsCodeWhenUnpickled(str(marker))}, path)
    content = path.read_bytes()
    with pytest.raises(ResumeCheckpointError) as error:
        _resume(make_optimizer(spec, trainer_settings()), path.parent)
    assert "nothing in it was executed" in str(error.value)
    assert not marker.exists()
    assert path.read_bytes() == content


def test_missing_checkpoint_is_refused(tmp_path: Path) -> None:
    with pytest.raises(ResumeCheckpointError, match="got no such file"):
        _resume(make_optimizer(behavior_spec((8,)), trainer_settings()), tmp_path / "Nothing")


def _started_trainer(
    trainer_type: str,
    folder: Path,
    *,
    load: bool,
    init_path: str | None = None,
    transitions: int = 64,
    **hyperparameters,
):
    """A trainer of `trainer_type` with its policy and `transitions` in its buffer, in `folder`."""
    from mlagents.plugins.trainer_type import register_trainer_plugins
    from mlagents.trainers.behavior_id_utils import BehaviorIdentifiers

    from mlagents_modelreg.trainers.dqn.trainer import DQNModelRegTrainer
    from mlagents_modelreg.trainers.sac.trainer import SACModelRegTrainer

    register_trainer_plugins()
    if trainer_type == "sac_modelreg":
        trainer_class, make_settings, spec = SACModelRegTrainer, trainer_settings, behavior_spec()
    else:
        trainer_class, make_settings = DQNModelRegTrainer, dqn_settings
        spec = behavior_spec(discrete_branches=(3,))
    settings = make_settings(
        buffer_init_steps=20, steps_per_update=2.0, batch_size=8, **hyperparameters
    )
    settings.init_path = init_path
    behavior_id = BehaviorIdentifiers.from_name_behavior_id("B")
    trainer = trainer_class("B", 10, settings, True, load, 0, str(folder))
    policy = trainer.create_policy(behavior_id, spec)
    if transitions:  # where a resumed run's saved replay buffer is loaded
        trainer._append_to_update_buffer(make_batch(spec, size=transitions))
    trainer.add_policy(behavior_id, policy)
    return trainer


def _updates_until(trainer, step: int) -> int:
    """Runs ML-Agents' update loop at `step`; returns the updates it made."""
    before = trainer.optimizer.update_count.value
    trainer._step = step
    trainer._update_policy()
    return trainer.optimizer.update_count.value - before


def _reward_signal_updates_until(trainer, step: int) -> int:
    """Runs ML-Agents' reward-signal update loop at `step`; returns the updates it made."""
    before = trainer.optimizer.reward_signal_update_count.value
    trainer._step = step
    trainer._update_reward_signals()
    return trainer.optimizer.reward_signal_update_count.value - before


def _interrupt_after(optimizer, method: str, *, calls: int) -> None:
    """Makes `optimizer.<method>` raise KeyboardInterrupt (a stop) after `calls` calls."""
    original, made = getattr(optimizer, method), []

    def interrupting(*args, **kwargs):
        if len(made) == calls:
            raise KeyboardInterrupt
        made.append(1)
        return original(*args, **kwargs)

    setattr(optimizer, method, interrupting)


def _checkpoint(trainer, step: int) -> Path:
    trainer.policy.set_step(step)
    trainer.model_saver.save_checkpoint("B", step)
    return Path(trainer.model_saver.model_path) / "checkpoint.pt"


@pytest.mark.parametrize("trainer_type", ["sac_modelreg", "dqn_modelreg"])
def test_a_resumed_run_makes_the_updates_an_uninterrupted_run_makes(
    trainer_type: str, tmp_path: Path
) -> None:
    uninterrupted = _started_trainer(trainer_type, tmp_path / "whole", load=False)
    assert [_updates_until(uninterrupted, step) for step in (20, 35, 50)] == [0, 7, 7]

    # Stopped in the burst of updates at step 50, after 3 of its 7.
    stopped = _started_trainer(trainer_type, tmp_path / "parts", load=False)
    assert [_updates_until(stopped, step) for step in (20, 35)] == [0, 7]
    _interrupt_after(stopped.optimizer, "update", calls=3)
    with pytest.raises(KeyboardInterrupt):
        _updates_until(stopped, 50)
    _checkpoint(stopped, 50)

    resumed = _started_trainer(trainer_type, tmp_path / "parts", load=True)
    assert resumed._step == 50
    assert resumed.optimizer.update_count.value == 10
    assert _updates_until(resumed, 50) == 4  # the rest of the burst
    assert _updates_until(resumed, 60) == _updates_until(uninterrupted, 60) == 5
    assert resumed.update_steps == uninterrupted.update_steps


@pytest.mark.parametrize("trainer_type", ["sac_modelreg", "dqn_modelreg"])
def test_a_resumed_run_makes_the_reward_signal_updates_an_uninterrupted_run_makes(
    trainer_type: str, tmp_path: Path
) -> None:
    every_2_steps = {"reward_signal_steps_per_update": 2.0}  # DQN's default is 4
    uninterrupted = _started_trainer(trainer_type, tmp_path / "whole", load=False, **every_2_steps)
    assert [_reward_signal_updates_until(uninterrupted, step) for step in (20, 35, 50)] == [
        0,
        7,
        7,
    ]

    # Stopped in the burst of reward-signal updates at step 50, after 3 of its 7.
    stopped = _started_trainer(trainer_type, tmp_path / "parts", load=False, **every_2_steps)
    assert [_reward_signal_updates_until(stopped, step) for step in (20, 35)] == [0, 7]
    _interrupt_after(stopped.optimizer, "update_reward_signals", calls=3)
    with pytest.raises(KeyboardInterrupt):
        _reward_signal_updates_until(stopped, 50)
    _checkpoint(stopped, 50)

    resumed = _started_trainer(trainer_type, tmp_path / "parts", load=True, **every_2_steps)
    assert resumed.optimizer.reward_signal_update_count.value == 10
    assert _reward_signal_updates_until(resumed, 50) == 4  # the rest of the burst
    assert _reward_signal_updates_until(resumed, 60) == 5
    assert _reward_signal_updates_until(uninterrupted, 60) == 5
    assert resumed.reward_signal_update_steps == uninterrupted.reward_signal_update_steps


def test_a_checkpoint_without_the_reward_signal_count_resumes_with_the_count_of_its_step(
    tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    trainer = _started_trainer("sac_modelreg", tmp_path / "B", load=False)
    assert [_reward_signal_updates_until(trainer, step) for step in (20, 50)] == [0, 14]
    path = _checkpoint(trainer, 50)
    saved = torch.load(path, weights_only=False)
    del saved[REWARD_SIGNAL_UPDATE_COUNT_MODULE]  # as written before 47ea6ed
    torch.save(saved, path)

    with caplog.at_level(logging.WARNING):
        resumed = _started_trainer("sac_modelreg", tmp_path / "B", load=True)
    assert f"has no '{REWARD_SIGNAL_UPDATE_COUNT_MODULE}'" in caplog.text
    assert resumed.optimizer.reward_signal_update_count.value == 14
    assert resumed.reward_signal_update_steps == trainer.reward_signal_update_steps
    assert _reward_signal_updates_until(resumed, 60) == 5


@pytest.mark.parametrize("trainer_type", ["sac_modelreg", "dqn_modelreg"])
def test_a_checkpoint_without_the_update_count_resumes_with_the_count_of_its_step(
    trainer_type: str, tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    trainer = _started_trainer(trainer_type, tmp_path / "B", load=False)
    assert [_updates_until(trainer, step) for step in (20, 35, 50)] == [0, 7, 7]
    path = _checkpoint(trainer, 50)
    saved = torch.load(path, weights_only=False)
    del saved[UPDATE_COUNT_MODULE]  # as written before 2026-12-18
    torch.save(saved, path)

    with caplog.at_level(logging.WARNING):
        resumed = _started_trainer(trainer_type, tmp_path / "B", load=True)
    assert f"has no '{UPDATE_COUNT_MODULE}'" in caplog.text
    # ML-Agents' own count (step / steps_per_update = 25) would make no update until step 70.
    assert resumed.optimizer.update_count.value == 14
    assert resumed.update_steps == trainer.update_steps
    assert _updates_until(resumed, 60) == 5


@pytest.mark.parametrize("trainer_type", ["sac_modelreg", "dqn_modelreg"])
def test_a_run_initialised_from_a_checkpoint_counts_its_own_updates(
    trainer_type: str, tmp_path: Path
) -> None:
    # --initialize-from loads every module, the saved counts too, and sets the step to 0.
    trained = _started_trainer(trainer_type, tmp_path / "first", load=False)
    assert [_updates_until(trained, step) for step in (20, 50)] == [0, 14]
    if trainer_type == "dqn_modelreg":
        trained.optimizer.end_episode()
    path = _checkpoint(trained, 50)

    initialised = _started_trainer(
        trainer_type, tmp_path / "second", load=False, init_path=str(path)
    )
    assert initialised._step == 0
    assert initialised.optimizer.update_count.value == 0
    assert [_updates_until(initialised, step) for step in (20, 50)] == [0, 14]
    if trainer_type == "dqn_modelreg":
        assert initialised.optimizer.episode_count.value == 0


def test_dqn_resumes_its_episode_count_and_the_epsilon_of_its_step(tmp_path: Path) -> None:
    trainer = _started_trainer(
        "dqn_modelreg",
        tmp_path / "B",
        load=False,
        exploration_initial_eps=1.0,
        exploration_final_eps=0.1,
        exploration_steps=100,
    )
    for _ in range(3):
        trainer.optimizer.end_episode()
    _checkpoint(trainer, 50)
    resumed = _started_trainer(
        "dqn_modelreg",
        tmp_path / "B",
        load=True,
        exploration_initial_eps=1.0,
        exploration_final_eps=0.1,
        exploration_steps=100,
    )
    assert resumed.optimizer.episode_count.value == 3
    assert resumed.policy.actor.exploration_epsilon == pytest.approx(0.55)


def test_a_run_resumed_without_its_replay_buffer_collects_buffer_init_steps_again(
    tmp_path: Path,
) -> None:
    trainer = _started_trainer("sac_modelreg", tmp_path / "B", load=False)
    assert [_updates_until(trainer, step) for step in (20, 50)] == [0, 14]
    _checkpoint(trainer, 50)
    resumed = _started_trainer("sac_modelreg", tmp_path / "B", load=True, transitions=0)
    resumed._append_to_update_buffer(make_batch(behavior_spec(), size=64))
    assert resumed.optimizer.update_count.value == 14
    # No update until step 70 (50 + buffer_init_steps), then one per steps_per_update.
    assert [_updates_until(resumed, step) for step in (60, 70, 80)] == [0, 0, 5]


@pytest.mark.parametrize("steps_per_update", [0.7, 1.0, 2.0, 3.3, 10.0])
def test_the_inferred_update_count_is_where_ml_agents_loop_stops(steps_per_update: float) -> None:
    from mlagents_modelreg.trainers.counts import update_steps_at

    counter = 1
    for steps in range(0, 3000):
        while steps / counter > steps_per_update:  # OffPolicyTrainer._update_policy
            counter += 1
        assert update_steps_at(steps, steps_per_update) == counter, steps


def test_the_tuned_entropy_coefficient_is_resumed(tmp_path: Path) -> None:
    # ML-Agents checkpoints the entropy optimizer's state but not the coefficient itself, so
    # its resumed SAC runs start again at init_entcoef (0.2 against a tuned 0.03 in a
    # HalfCheetah source).
    spec, settings = behavior_spec(), trainer_settings(init_entcoef=0.2)
    trained = make_optimizer(spec, settings)
    with torch.no_grad():
        trained._log_ent_coef.continuous.fill_(float(np.log(0.03)))
    save_checkpoint(trained, tmp_path, step=10)
    resumed = make_optimizer(spec, settings, seed=1)
    _resume(resumed, tmp_path)
    assert resumed._log_ent_coef.continuous.exp().item() == pytest.approx(0.03)


def test_a_checkpoint_without_the_entropy_coefficient_resumes_with_a_warning(
    tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    spec, settings = behavior_spec(), trainer_settings(init_entcoef=0.2)
    trained = make_optimizer(spec, settings)
    path = save_checkpoint(trained, tmp_path, step=10)
    saved = torch.load(path, weights_only=False)
    del saved[ENTROPY_COEFFICIENT_MODULE]  # as written before 2026-12-18
    torch.save(saved, path)
    resumed = make_optimizer(spec, settings, seed=1)
    with caplog.at_level(logging.WARNING):
        _resume(resumed, tmp_path)
    assert resumed._log_ent_coef.continuous.exp().item() == pytest.approx(0.2)
    assert f"has no '{ENTROPY_COEFFICIENT_MODULE}'" in caplog.text
    assert "starts again at init_entcoef" in caplog.text


def _write_half_then_stop(file, **kwargs) -> None:
    """Stands for a save killed half-way: some bytes written, then the stop."""
    if isinstance(file, (str, Path)):  # torch.save's own open(path, "wb")
        Path(file).write_bytes(b"PK\x03\x04 half of a file")
    else:
        file.write(b"PK\x03\x04 half of a file")
    raise KeyboardInterrupt


def test_a_stop_while_the_checkpoint_is_written_leaves_the_last_one(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    trainer = _started_trainer("sac_modelreg", tmp_path / "B", load=False)
    _checkpoint(trainer, 50)
    save, calls = torch.save, []

    def stopped_in_the_second_file(state, file) -> None:  # the step's .pt, then checkpoint.pt
        calls.append(file)
        if len(calls) == 2:
            _write_half_then_stop(file)
        save(state, file)

    with monkeypatch.context() as patched:
        patched.setattr(torch, "save", stopped_in_the_second_file)
        with pytest.raises(KeyboardInterrupt):
            _checkpoint(trainer, 60)
    resumed = _started_trainer("sac_modelreg", tmp_path / "B", load=True)
    assert resumed._step == 50


@pytest.mark.parametrize("trainer_type", ["sac_modelreg", "dqn_modelreg"])
def test_the_replay_buffer_is_written_once_per_save_and_never_half(
    trainer_type: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    trainer = _started_trainer(trainer_type, tmp_path / "B", load=False, save_replay_buffer=True)
    trainer.policy.set_step(50)
    trainer._step = 50
    writes: list[int] = []
    save_to_file = trainer.update_buffer.save_to_file

    def counted(file, **kwargs) -> None:
        writes.append(1)
        save_to_file(file, **kwargs)

    monkeypatch.setattr(trainer.update_buffer, "save_to_file", counted)
    trainer.save_model()  # OffPolicyTrainer.save_model asks for the buffer twice
    assert len(writes) == 1
    trainer._append_to_update_buffer(make_batch(trainer.policy.behavior_spec, size=8))
    trainer._step = 58
    trainer.save_replay_buffer()  # a changed buffer is written again
    assert len(writes) == 2

    monkeypatch.setattr(trainer.update_buffer, "save_to_file", _write_half_then_stop)
    trainer._append_to_update_buffer(make_batch(trainer.policy.behavior_spec, size=8))
    trainer._step = 66
    with pytest.raises(KeyboardInterrupt):
        trainer.save_replay_buffer()
    resumed = _started_trainer(
        trainer_type, tmp_path / "B", load=True, transitions=0, save_replay_buffer=True
    )
    resumed.maybe_load_replay_buffer()
    assert resumed.update_buffer.num_experiences == 72  # the buffer of the last whole save


def test_a_run_resumed_after_a_kill_logs_each_episode_once(
    tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    import os

    from mlagents_modelreg.trainers.episode_log import read_episode_returns

    trainer = _started_trainer("dqn_modelreg", tmp_path / "B", load=False)
    _checkpoint(trainer, 50)
    for step in (20, 40, 60, 80):  # 60 and 80 after the checkpoint, then the kill
        trainer.episode_log.record(step, float(step))
    with caplog.at_level(logging.WARNING):
        resumed = _started_trainer("dqn_modelreg", tmp_path / "B", load=True)
    assert "2 episodes logged after it" in caplog.text
    resumed.episode_log.record(70, 7.0)
    assert read_episode_returns(os.path.dirname(resumed.episode_log.path)) == [20.0, 40.0, 7.0]


def test_a_stop_between_checkpoint_and_replay_buffer_is_said_on_resume(
    tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    trainer = _started_trainer("sac_modelreg", tmp_path / "B", load=False, save_replay_buffer=True)
    trainer._step = 50
    _checkpoint(trainer, 50)
    trainer.save_replay_buffer()
    with caplog.at_level(logging.WARNING):
        _started_trainer("sac_modelreg", tmp_path / "B", load=True, save_replay_buffer=True)
    assert "replay buffer was saved at step" not in caplog.text
    _checkpoint(trainer, 60)  # and killed before ML-Agents writes the buffer
    (Path(trainer.model_saver.model_path) / "B-60.pt.partial").write_bytes(b"cut off")
    _checkpoint(trainer, 70)
    assert not list(Path(trainer.model_saver.model_path).glob("*.partial"))
    with caplog.at_level(logging.WARNING):
        resumed = _started_trainer(
            "sac_modelreg", tmp_path / "B", load=True, save_replay_buffer=True
        )
    assert resumed.update_buffer.saved_at_step == 50
    assert "replay buffer was saved at step 50, the checkpoint at step 70" in caplog.text


def test_dqn_kickstarting_resumes_with_its_teacher_not_a_new_one(tmp_path: Path) -> None:
    source_spec = behavior_spec((4,), discrete_branches=(3,))
    source = make_dqn_optimizer(source_spec, dqn_settings())
    path = save_checkpoint(source, tmp_path / "src" / "Source", 100)
    reuse = {
        "mode": "transfer_reuse",
        "transfer_from": str(path),
        "kickstart_weight": 1.0,
        "kickstart_steps": 1000,
    }
    trainer = _started_trainer("dqn_modelreg", tmp_path / "run", load=False, **reuse)
    assert _updates_until(trainer, 35) == 7  # the teacher is taken at the first of them
    teacher = {k: v.clone() for k, v in trainer.optimizer.kickstart_teacher.state_dict().items()}
    moved = trainer.optimizer.q_network.state_dict()
    assert any(not torch.equal(moved[k], v) for k, v in teacher.items())
    _checkpoint(trainer, 35)

    resumed = _started_trainer("dqn_modelreg", tmp_path / "run", load=True, **reuse)
    assert resumed.optimizer.update_count.value == 7
    _updates_until(resumed, 50)
    kept = resumed.optimizer.kickstart_teacher.state_dict()
    assert all(torch.equal(kept[k], v) for k, v in teacher.items())
