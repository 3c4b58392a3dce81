"""`mlagents-modelreg inspect`: is a trained source worth transferring from?

Reads a source run (run id, run folder or checkpoint.pt) without training: its behaviour,
trainer type, mode, latent size, steps and the dynamics model's action space. With an
environment it also rolls the source's own policy out for fresh transitions and measures how
well the frozen model predicts them in the source's latent space: the held-out transition
error mean((P(phi(o), a) - phi(o'))^2) over every latent dimension (transitions into terminal
states left out) and the reward error mean((R(phi(o), a) - r)^2), each next to the same
errors of a randomly initialised model of the same shape and of predicting no change. The
paper's theory says transfer helps when the model's errors are small; the verdict compares
them with both references (see :func:`verdict`).

Given a target run instead (modes transfer, transfer_transition, transfer_reward, random),
the same measures say how far the target's new encoder agrees with the frozen model it was
regularised with (:func:`target_verdict`): a source's encoder is trained together with its
model, a target's only pulled towards it, so the two shares tell how strongly the
regulariser bound.
"""

from __future__ import annotations

import dataclasses
import math
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Optional

import numpy as np
import torch
import yaml

from mlagents_modelreg.method.modes import REWARD, TRANSITION, Mode
from mlagents_modelreg.method.regularizer import LatentDynamicsModel
from mlagents_modelreg.research.rollouts import (
    launcher_behavior,
    launcher_problem,
    rebuild_policy,
    step_through,
)
from mlagents_modelreg.research.run_folder import final_step
from mlagents_modelreg.research.run_resources import run_cost
from mlagents_modelreg.trainers.checkpoint import (
    CHECKPOINT_NAME,
    DYNAMICS_MODULE,
    POLICY_MODULE,
    SourceCheckpoint,
    SourceCheckpointError,
    load_source,
    refusal_reason,
    resolve_source,
)

GOOD_RATIO = 0.1  # at most a tenth of a random model's transition error ...
POOR_RATIO = 0.5  # ... and at most half of predicting no change: a good source


class InspectError(Exception):
    """The source cannot be inspected; the message says what it is and what it lacks."""


@dataclass(frozen=True)
class SourceRun:
    """A source checkpoint and what its run folder says about it."""

    checkpoint: SourceCheckpoint
    behavior: str
    trainer_type: str
    mode: str
    steps: int
    config: dict[str, Any]
    regularizer_weight: Optional[float] = None
    model_path: Optional[str] = None  # where the model came from, when not this checkpoint


@dataclass(frozen=True)
class ModelErrors:
    """Held-out errors of a dynamics model on fresh transitions.

    Attributes:
        transition: mean((P(phi(o), a) - phi(o'))^2) over non-terminal transitions.
        reward: mean((R(phi(o), a) - r)^2).
        transitions: Transitions measured.
        no_change: mean((phi(o) - phi(o'))^2): the error of predicting no change.
        mean_reward: mean((mean(r) - r)^2): the error of predicting the mean reward.
    """

    transition: float
    reward: float
    transitions: int
    no_change: float
    mean_reward: float = float("nan")


def _read_checkpoint(path: str, *, need_model: bool = True) -> dict[str, Any]:
    try:
        saved = torch.load(path, map_location="cpu", weights_only=True)
    except FileNotFoundError as error:
        raise InspectError(f"{path}: file not found") from error
    except Exception as error:  # torch raises several types for files that are not its own
        raise InspectError(
            f"{path}: not a torch checkpoint (expected ML-Agents' checkpoint.pt of a "
            f"sac_modelreg or dqn_modelreg run). {refusal_reason(error)}"
        ) from error
    if not isinstance(saved, dict):
        raise InspectError(
            f"{path}: expected a checkpoint holding a dict of modules, got a {type(saved).__name__}"
        )
    if POLICY_MODULE not in saved:
        raise InspectError(
            f"{path}: expected an ML-Agents checkpoint with module {POLICY_MODULE!r}, got "
            f"{', '.join(sorted(saved)) or 'none'}"
        )
    if need_model and DYNAMICS_MODULE not in saved:
        modules = ", ".join(sorted(saved)) or "none"
        what = (
            "an ML-Agents checkpoint of a stock trainer (ppo, sac, poca)"
            if POLICY_MODULE in saved
            else "a torch file that is not an ML-Agents checkpoint"
        )
        raise InspectError(
            f"{path}: this is {what}: it holds the modules {modules} but no latent dynamics "
            f"model ({DYNAMICS_MODULE!r}), which only sac_modelreg and dqn_modelreg runs in "
            "modes learn, transfer* and finetune save. Train the source with trainer_type "
            "sac_modelreg or dqn_modelreg, mode learn; or, to measure a source's model on "
            "this run's encoder, give --model SOURCE."
        )
    return saved


def _find_checkpoint(source: str, results_dir: str) -> str:
    path = resolve_source(source, results_dir)
    if path is None:
        raise InspectError(
            f"{source!r}: no {CHECKPOINT_NAME} found (looked for a file, a run or behaviour "
            f"folder, and a run id under {results_dir!r})"
        )
    return path


def _run_of(checkpoint: SourceCheckpoint, saved: dict[str, Any]) -> SourceRun:
    """A SourceRun of the run whose checkpoint is `checkpoint.path`, from its run folder."""
    step = saved.get("global_step", {})
    behavior_dir = Path(checkpoint.path).parent
    if isinstance(step, dict) and step:
        steps = int(next(iter(step.values())).item())
    else:  # a kept source's slim checkpoint (mlagents_modelreg.research.kept_runs): its final step
        steps = final_step(behavior_dir.parent, behavior_dir.name) or 0
    configuration = behavior_dir.parent / "configuration.yaml"
    config: dict[str, Any] = {}
    if configuration.is_file():
        config = yaml.safe_load(configuration.read_text()) or {}
    behaviors = config.get("behaviors") or {}
    settings = behaviors.get(behavior_dir.name, {})
    return SourceRun(
        checkpoint=checkpoint,
        behavior=behavior_dir.name,
        trainer_type=str(settings.get("trainer_type", "unknown (no configuration.yaml)")),
        mode=str((settings.get("hyperparameters") or {}).get("mode", "unknown")),
        steps=steps,
        config=config,
        regularizer_weight=(settings.get("hyperparameters") or {}).get("regularizer_weight"),
    )


def load_source_run(source: str, results_dir: str = "results") -> SourceRun:
    """Finds and reads a source run.

    Args:
        source: A run id (under results_dir), a run or behaviour folder, or a checkpoint.pt.
        results_dir: Where run ids are looked up.

    Returns:
        The source run.

    Raises:
        InspectError: Nothing is found, or what is found is not a model-regularised checkpoint.
    """
    path = _find_checkpoint(source, results_dir)
    saved = _read_checkpoint(path)
    try:
        checkpoint = load_source(path)
    except SourceCheckpointError as error:
        raise InspectError(str(error)) from error
    return _run_of(checkpoint, saved)


def load_run_with_model(run: str, model: str, results_dir: str = "results") -> SourceRun:
    """A run (any sac_modelreg or dqn_modelreg run, single too) paired with another's model.

    Its policy and encoder act and encode; the model of `model` (a source) is measured on
    them, e.g. a source's model on a single run's encoder, the control for a transfer target.

    Args:
        run: The run whose policy is rolled out: run id, folder or checkpoint.pt.
        model: The run whose dynamics model is measured (a source).
        results_dir: Where run ids are looked up.

    Returns:
        The run, its checkpoint's model replaced by `model`'s.

    Raises:
        InspectError: Either is not found or unreadable, or their latent sizes differ.
    """
    modelled = load_source_run(model, results_dir)
    path = _find_checkpoint(run, results_dir)
    paired = _run_of(
        dataclasses.replace(modelled.checkpoint, path=path),
        _read_checkpoint(path, need_model=False),
    )
    if paired.trainer_type not in ("sac_modelreg", "dqn_modelreg"):
        raise InspectError(
            f"{path}: expected a run of trainer sac_modelreg or dqn_modelreg (their encoders "
            f"give the latents), got trainer {paired.trainer_type}"
        )
    behaviors = paired.config.get("behaviors") or {}
    hyperparameters = (behaviors.get(paired.behavior) or {}).get("hyperparameters") or {}
    latent = hyperparameters.get("latent_size")
    if latent is not None and int(latent) != modelled.checkpoint.latent_size:
        raise InspectError(
            f"--model {model}: expected a model of this run's latent_size {latent}, got "
            f"{modelled.checkpoint.latent_size}"
        )
    return dataclasses.replace(paired, model_path=modelled.checkpoint.path)


def _role(mode: str) -> str:
    if is_target(mode):
        return "target"
    return "run" if _known_mode(mode) not in (None, Mode.LEARN) else "source"


def describe(run: SourceRun) -> list[str]:
    """What the checkpoint and its run folder say, one fact per line."""
    checkpoint = run.checkpoint
    return [
        f"{_role(run.mode)}: {checkpoint.path}",
        *([] if run.model_path is None else [f"model measured: {run.model_path}"]),
        f"behaviour: {run.behavior} (trainer {run.trainer_type}, mode {run.mode})",
        f"steps trained: {run.steps}",
        f"latent size: {checkpoint.latent_size}; actions: {checkpoint.describe_actions()}",
    ]


def _model(
    checkpoint: SourceCheckpoint, *, random_seed: Optional[int] = None
) -> LatentDynamicsModel:
    """The source's model, or (with random_seed) a freshly initialised one of the same shape."""
    with torch.random.fork_rng():
        if random_seed is not None:
            torch.manual_seed(random_seed)
        model = LatentDynamicsModel(
            checkpoint.latent_size,
            continuous_action_size=checkpoint.continuous_action_size,
            num_discrete_actions=checkpoint.num_discrete_actions,
        )
    if random_seed is None:
        model.load_state_dict(checkpoint.dynamics_state)
    return model.eval()


def model_errors(
    model: LatentDynamicsModel,
    latent: torch.Tensor,
    action: torch.Tensor,
    next_latent: torch.Tensor,
    reward: torch.Tensor,
    done: torch.Tensor,
) -> ModelErrors:
    """Transition and reward errors of a model on transitions (terminal ones left out of P's).

    Args:
        model: The dynamics model.
        latent: phi(o), (n, d).
        action: Actions, (n, a) continuous or (n,) discrete.
        next_latent: phi(o'), (n, d).
        reward: Rewards, (n,).
        done: 1 where o' is terminal, (n,).

    Returns:
        The mean squared errors.
    """
    with torch.no_grad():
        predicted_next, predicted_reward = model(latent, action)
        keep = done < 0.5
        transition = ((predicted_next - next_latent) ** 2)[keep].mean()
        reward_error = ((predicted_reward - reward) ** 2).mean()
        no_change = ((latent - next_latent) ** 2)[keep].mean()
        mean_reward = ((reward - reward.mean()) ** 2).mean()
    return ModelErrors(
        float(transition), float(reward_error), len(latent), float(no_change), float(mean_reward)
    )


def verdict(
    trained: ModelErrors, random: ModelErrors, regularizer_weight: Optional[float] = None
) -> str:
    """A plain sentence on whether the source is worth transferring from.

    Two references: a random model of the same shape (has the model learned anything?) and
    predicting no change, phi(o') = phi(o) (does it know what the action does, beyond
    "the next latent is near this one"?). Good: under a tenth of the random model's error and
    under half of no change's; poor: no better than no change; weak in between. The advice
    depends on whether the source's encoder was shaped by the model (regularizer_weight > 0).
    """
    advice = (
        "Train the source with regularizer_weight > 0, so that its encoder is shaped by the "
        "model (the paper's Algorithm 1), or longer."
        if not regularizer_weight
        else "Train the source longer."
    )
    explained = 1.0 - trained.transition / max(trained.no_change, 1e-12)
    versus_random = trained.transition / max(random.transition, 1e-12)
    if trained.transition >= trained.no_change:
        return (
            "poor source: its model predicts the next latent no better than assuming nothing "
            f"changes ({trained.transition:.4f} vs {trained.no_change:.4f}); transfer from it "
            f"is not expected to help. {advice}"
        )
    if versus_random < GOOD_RATIO and explained > 1.0 - POOR_RATIO:
        return (
            f"good source: its model explains {100 * explained:.0f}% of the change from "
            f"phi(o) to phi(o') and has {100 * versus_random:.1f}% of a random model's error; "
            "transferring it should help a new encoder."
        )
    return (
        f"weak source: its model explains {100 * explained:.0f}% of the change from phi(o) "
        f"to phi(o') ({100 * versus_random:.0f}% of a random model's error); transfer may "
        f"help less than the paper reports. {advice}"
    )


def is_target(mode: str) -> bool:
    """Whether a run of `mode` is regularised by a frozen model (a target, or the ablation)."""
    known = _known_mode(mode)
    return known is not None and bool(known.spec.frozen) and known.spec.regularizes


def _known_mode(mode: str) -> Optional[Mode]:
    """The Mode named `mode`, or None for a name this package does not know (an old run's)."""
    return next((m for m in Mode if m.value == mode), None)


def _shares(trained: ModelErrors, transition_model: str, reward_model: str) -> tuple[str, str]:
    """What the transition and the reward model explain, in words (no meaningless shares)."""
    if trained.transition >= trained.no_change:
        transition = (
            f"{transition_model} predicts this encoder's next latent no better than "
            f"assuming nothing changes ({trained.transition:.5f} vs {trained.no_change:.5f})"
        )
    else:
        explained = 1.0 - trained.transition / trained.no_change
        transition = (
            f"{transition_model} explains {100 * explained:.0f}% of this encoder's change "
            "from phi(o) to phi(o')"
        )
    if not math.isfinite(trained.mean_reward):
        reward = "the reward's variance was not measured"
    elif trained.mean_reward < 1e-10:
        reward = "the reward is constant in these rollouts, so R's fit says nothing"
    elif trained.reward >= trained.mean_reward:
        reward = (
            f"{reward_model} predicts the reward no better than its mean "
            f"({trained.reward:.5f} vs {trained.mean_reward:.5f})"
        )
    else:
        share = 1.0 - trained.reward / trained.mean_reward
        reward = f"{reward_model} explains {100 * share:.1f}% of the reward's variance"
    return transition, reward


def paired_verdict(trained: ModelErrors, mode: str, model: str) -> str:
    """A plain sentence on another run's model measured on this run's encoder (`--model`).

    Args:
        trained: The errors of `model`'s dynamics model on this run's encoder and rollouts.
        mode: This run's mode.
        model: What `--model` named.

    Returns:
        The sentence.
    """
    transition, reward = _shares(trained, "its P", "its R")
    return (
        f"run (mode {mode}) measured with the model of {model}: {transition}; {reward}. A run "
        "never trained with the model (single) is the control for a target that was."
    )


def target_verdict(
    trained: ModelErrors, mode: str, regularizer_weight: Optional[float] = None
) -> str:
    """A plain sentence on how far a target run's encoder agrees with the model it was trained with.

    Only a frozen part can say how strongly the regulariser bound the new encoder: a part the
    run learned (P in transfer_reward, R in transfer_transition) fits this encoder by
    construction, and is said to be learned.

    Args:
        trained: The model's errors on the target's own encoder and rollouts.
        mode: The target's mode (one for which :func:`is_target` holds).
        regularizer_weight: The run's lambda, where its configuration says; at 0 the frozen
            model shaped nothing (a reuse run whose encoder was fitted to pairs instead).

    Returns:
        The sentence.
    """
    frozen = Mode(mode).spec.frozen
    origin = "random" if mode == Mode.RANDOM.value else "source"

    def whose(part: str, letter: str) -> str:
        return f"the frozen {origin} {letter}" if part in frozen else f"{letter} (learned here)"

    transition, reward = _shares(trained, whose(TRANSITION, "P"), whose(REWARD, "R"))
    advice = (
        "compare with `inspect` on the source, whose encoder was trained with the model: a "
        "much lower share here means the regulariser bound the new encoder weakly"
        if origin == "source"
        else "a random model has no source to compare with (the ablation's control)"
    )
    if regularizer_weight == 0:
        advice = (
            "its regularizer_weight is 0, so the model did not shape this encoder: the shares "
            "say how far it agrees with the source's dynamics anyway (compare with `inspect` on "
            "the source; `--jump-start` measures what reusing the source's head gives)"
        )
    return f"target run (mode {mode}): {transition}; {reward}; {advice}."


def require_config(run: SourceRun) -> None:
    """Raises InspectError when the run's configuration.yaml, needed to rebuild it, is missing."""
    if not run.config:
        raise InspectError(
            f"{run.checkpoint.path}: no configuration.yaml beside the run's behaviour folder, "
            "so the source network cannot be rebuilt; give a run folder as mlagents-learn "
            "wrote it"
        )


def checked_launcher(flag: str, env: str) -> Path:
    """The launcher or build `env` named by option `flag`; InspectError if not executable."""
    launcher = Path(env)
    problem = launcher_problem(launcher)
    if problem is not None:
        raise InspectError(f"{flag} {problem}")
    return launcher


def rollout_errors(
    run: SourceRun, launcher: Path, steps: int, seed: int = 0
) -> tuple[ModelErrors, ModelErrors]:
    """Rolls the run's policy out in a launcher and measures its model against a random one.

    Args:
        run: The run (a source, or a target with a model in its checkpoint).
        launcher: The environment's launcher (envs/NAME) or Unity build.
        steps: Environment steps to collect.
        seed: Environment seed.

    Returns:
        (trained model's errors, random model's errors).
    """
    from mlagents_modelreg.launchers.via_host import started_via_host

    require_config(run)
    records: list[tuple[list[np.ndarray], np.ndarray, float, list[np.ndarray], bool]] = []
    with (
        torch.random.fork_rng(),
        tempfile.TemporaryDirectory() as logs,
        started_via_host(launcher, logs, seed=seed) as env,
    ):
        torch.manual_seed(seed)  # the policy samples its actions: the same rollout each time
        env.reset()
        name = launcher_behavior(env, run.behavior, launcher, InspectError)
        spec = env.behavior_specs[name]
        policy = rebuild_policy(run.checkpoint.path, run.config, run.behavior, spec)
        pending: dict[int, tuple[list[np.ndarray], np.ndarray]] = {}

        def choose(_index: int, decisions: Any) -> Any:
            action = policy.get_action(decisions).env_action
            actions = (
                action.continuous if spec.action_spec.continuous_size else action.discrete[:, 0]
            )
            for index, agent_id in enumerate(decisions.agent_id):
                pending[agent_id] = ([o[index] for o in decisions.obs], actions[index])
            return action

        for _, decisions, terminals in step_through(env, name, steps, choose):
            for group, done in ((terminals, True), (decisions, False)):
                for agent_id in group.agent_id:
                    if agent_id in pending:
                        index = group.agent_id_to_index[agent_id]
                        observation, action = pending.pop(agent_id)
                        next_observation = [o[index] for o in group.obs]
                        terminal = done and not bool(group.interrupted[index])
                        records.append(
                            (
                                observation,
                                action,
                                float(group.reward[index]),
                                next_observation,
                                terminal,
                            )
                        )
    if not records:
        raise InspectError(f"{launcher}: no transitions in {steps} steps")
    count = len(spec.observation_specs)
    observations = [torch.as_tensor(np.stack([r[0][i] for r in records])) for i in range(count)]
    next_observations = [
        torch.as_tensor(np.stack([r[3][i] for r in records])) for i in range(count)
    ]
    with torch.no_grad():
        latent = policy.actor.network_body.encode(observations)
        next_latent = policy.actor.network_body.encode(next_observations)
    taken = torch.as_tensor(np.stack([r[1] for r in records]))
    if not spec.action_spec.continuous_size:
        taken = taken.long()
    rewards = torch.as_tensor([r[2] for r in records], dtype=torch.float32)
    dones = torch.as_tensor([float(r[4]) for r in records])
    trained = model_errors(_model(run.checkpoint), latent, taken, next_latent, rewards, dones)
    random = model_errors(
        _model(run.checkpoint, random_seed=seed), latent, taken, next_latent, rewards, dones
    )
    return trained, random


def _verdict_of(run: SourceRun, trained: ModelErrors, random: ModelErrors) -> str:
    if is_target(run.mode):
        return target_verdict(trained, run.mode, run.regularizer_weight)
    if run.mode != Mode.LEARN.value:
        return (
            f"none: in mode {run.mode} the model in this checkpoint did not shape the "
            "encoder, so its errors say nothing about this run"
        )
    return verdict(trained, random, run.regularizer_weight)


def inspect(
    source: str,
    *,
    env: Optional[str],
    steps: int,
    results_dir: str,
    model: Optional[str] = None,
    jump_start_episodes: int = 0,
) -> str:
    """The report `mlagents-modelreg inspect` prints.

    Args:
        source: The run: run id, run or behaviour folder, or checkpoint.pt.
        env: Its launcher (envs/NAME) or Unity build; None describes the checkpoint only.
        steps: Environment steps to roll out.
        results_dir: Where run ids are looked up.
        model: Measure this run's (a source's) model instead of the run's own, e.g. on a
            single run as the control for a transfer target (:func:`load_run_with_model`).
        jump_start_episodes: Also play this many test episodes with the source's policy
            head on the run's encoder, and with the run's own head
            (mlagents_modelreg.research.jump_start); the source is `model`, else the run's
            `transfer_from`. 0 skips them.

    Returns:
        The report's lines.
    """
    if model is None:
        run = load_source_run(source, results_dir)
    else:
        run = load_run_with_model(source, model, results_dir)
    lines = describe(run)
    resources = run_cost(Path(run.checkpoint.path).parent, run.config)
    if resources is not None:
        lines.append(f"cost: {resources.describe()}, trainer and environment processes")
    if env is None:
        lines.append("(give --env to measure the model on fresh rollouts)")
        return "\n".join(lines)
    launcher = checked_launcher("--env", env)
    trained, random = rollout_errors(run, launcher, steps)
    lines += [
        f"held-out transitions: {trained.transitions} ({steps} steps of the run's policy in {env})",
        f"transition error: {trained.transition:.5f} (random model of the same shape: "
        f"{random.transition:.5f})",
        f"reward error: {trained.reward:.5f} (random model: {random.reward:.5f})",
        f"for scale, predicting no change (phi(o') = phi(o)): {trained.no_change:.5f}; "
        f"predicting the mean reward: {trained.mean_reward:.5f}",
        "verdict: "
        + (
            paired_verdict(trained, run.mode, model)
            if model is not None
            else _verdict_of(run, trained, random)
        ),
    ]
    if jump_start_episodes > 0:
        lines += _jump_start_lines(run, launcher, jump_start_episodes, model, results_dir)
    return "\n".join(lines)


def _head_source(run: SourceRun, model: Optional[str], results_dir: str) -> SourceCheckpoint:
    """The source whose policy head the jump start puts on the run's encoder."""
    behaviors = run.config.get("behaviors") or {}
    hyperparameters = (behaviors.get(run.behavior) or {}).get("hyperparameters") or {}
    named = model or hyperparameters.get("transfer_from")
    if not named:
        raise InspectError(
            "--jump-start: expected --model SOURCE or a run with transfer_from in its "
            f"configuration, got mode {run.mode} without a source"
        )
    run_folder = Path(run.checkpoint.path).parent.parent
    for folder in (results_dir, str(run_folder.parent)):
        path = resolve_source(str(named), folder)
        if path is not None:
            try:
                return load_source(path)
            except SourceCheckpointError as error:
                raise InspectError(str(error)) from error
    raise InspectError(
        f"--jump-start: the source {named!r} is not found (looked in {results_dir!r} and "
        f"{str(run_folder.parent)!r}); give it with --model"
    )


def _jump_start_lines(
    run: SourceRun, launcher: Path, episodes: int, model: Optional[str], results_dir: str
) -> list[str]:
    from mlagents_modelreg.research.jump_start import JumpStartError, measure_jump_start

    source = _head_source(run, model, results_dir)
    try:
        measured = measure_jump_start(
            run.checkpoint.path, run.config, run.behavior, source, launcher, episodes=episodes
        )
    except JumpStartError as error:
        raise InspectError(str(error)) from error
    return [f"policy head from: {source.path}", *measured.lines()]
