"""Test episodes of an exported policy: the `.onnx` a run wrote, acting as Unity would run it.

`mlagents-modelreg evaluate RUN/BEHAVIOUR.onnx --env envs/NAME` starts the environment as
mlagents-learn does and lets the exported policy act through onnxruntime, with its
deterministic actions (the most probable action; `--stochastic` samples as in training),
until the given number of episodes has ended; it prints each return and their mean with a
95% interval. Training curves are the returns of the training episodes, with exploration
noise; the paper's MuJoCo figures are deterministic test episodes, and this is how ours
compare with them. Only the `.onnx` is read, the file Unity's inference engine loads, so it
also checks that what a game ships acts as the training run did.

Given several files (a run's checkpoints, `RUN/BEHAVIOUR/BEHAVIOUR-<step>.onnx`, beside its
final `RUN/BEHAVIOUR.onnx`), each plays the same episodes (the same environment seed) and they
are ranked by mean return; `--copy-best PATH` copies the best one to PATH. A run's last policy
can be far from its best: on HopperMoreSensor one run's saved policies tested at 1298 to 3341
from one checkpoint to the next (docs/results/hopper/README.md).
"""

from __future__ import annotations

import re
import tempfile
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Optional

import numpy as np
from mlagents.trainers.torch_entities.model_serialization import TensorNames

from mlagents_modelreg.research.seed_stats import mean_interval

#: ML-Agents' output names of an exported policy, per kind of action and mode.
_OUTPUTS = {
    ("continuous", True): TensorNames.deterministic_continuous_action_output,
    ("continuous", False): TensorNames.continuous_action_output,
    ("discrete", True): TensorNames.deterministic_discrete_action_output,
    ("discrete", False): TensorNames.discrete_action_output,
}
#: Graph operations whose output is a linear layer's: a deterministic action made by one of
#: them is the unsquashed mean of a tanh-squashed policy (ML-Agents 1.1.0's SAC export).
_LINEAR_OPS = {"Gemm", "MatMul", "Add"}


class EvaluateError(Exception):
    """A policy that cannot act in the environment given, said before any episode."""


@dataclass(frozen=True)
class Evaluation:
    """The returns of the test episodes of one policy.

    Attributes:
        policy: The `.onnx` file.
        launcher: The environment it acted in.
        behavior: The behaviour it acted for.
        deterministic: Whether the actions were the policy's deterministic ones.
        returns: One return per episode: the first episodes to start, in the order they began.
        lengths: The number of decisions of each episode.
        unsquashed: The file's deterministic continuous action is an unsquashed mean.
    """

    policy: Path
    launcher: Path
    behavior: str
    deterministic: bool
    returns: tuple[float, ...]
    lengths: tuple[int, ...]
    unsquashed: bool = False

    def summary(self) -> str:
        """The lines `mlagents-modelreg evaluate` prints."""
        mode = "deterministic" if self.deterministic else "stochastic (sampled)"
        count = len(self.returns)
        lines = [
            f"policy: {self.policy} ({self.behavior}), {mode} actions, in {self.launcher}",
            f"{count} episode{'s' if count > 1 else ''} of {min(self.lengths)}-"
            f"{max(self.lengths)} decisions: " + ", ".join(f"{r:.1f}" for r in self.returns),
            f"mean return {mean_interval(self.returns)} (95% interval over episodes)"
            if count > 1
            else f"return {self.returns[0]:.1f} (one episode: no interval)",
        ]
        if self.deterministic and self.unsquashed:
            lines.append(
                "warning: this file's deterministic action is the mean before the tanh squash"
                " (ML-Agents 1.1.0's SAC export, also sac_modelreg's before 2026-12-18), not an"
                " action the policy was trained to take; export it again from its run"
                " (scripts/export_policy.py) or use --stochastic"
            )
        return "\n".join(lines)


def best_evaluation(evaluations: Sequence[Evaluation]) -> Evaluation:
    """The evaluation of highest mean return (the first given, among equal ones).

    Raises:
        ValueError: No evaluation given.
    """
    if not evaluations:
        raise ValueError("evaluations: expected at least one, got none")
    return max(evaluations, key=lambda e: float(np.mean(e.returns)))


def ranking(evaluations: Sequence[Evaluation]) -> str:
    """The lines that rank several policies' evaluations, best first.

    The best is picked on the very episodes its figure comes from, which flatters it; the last
    line says how to get a figure that does not (its own episodes, another seed).
    """
    ordered = sorted(evaluations, key=lambda e: -float(np.mean(e.returns)))
    width = max(len(str(e.policy)) for e in ordered)
    lines = [f"{len(ordered)} policies, best first (mean return [95% interval], lowest episode):"]
    for evaluation in ordered:
        interval = mean_interval(evaluation.returns)
        lowest = min(evaluation.returns)
        lines.append(f"  {evaluation.policy!s:<{width}}  {interval}  {lowest:.1f}")
    best = ordered[0]
    lines.append(
        f"best: {best.policy}; its figure is flattered by being chosen on these episodes: "
        f"evaluate it again with another --seed for one that is not"
    )
    return "\n".join(lines)


def episode_returns(
    steps: Iterable[tuple[Any, Any]], episodes: int
) -> tuple[list[float], list[int]]:
    """Returns and lengths of the first `episodes` episodes to start, once all have ended.

    Taking the first episodes to end instead would favour short ones wherever several agents
    act at once (on 3DBall, the balls that fall first). As in ML-Agents' statistics, an
    episode's return is the sum of the rewards after its first decision.

    Args:
        steps: (decision steps, terminal steps) of each environment step.
        episodes: How many episodes.

    Returns:
        (returns, lengths) in the order the episodes started; fewer if `steps` ran out.
    """
    returns: dict[int, float] = {}
    lengths: dict[int, int] = {}
    current: dict[int, int] = {}  # agent id -> its episode being counted
    started = 0
    for decisions, terminals in steps:
        for agent_id, reward in zip(terminals.agent_id, terminals.reward, strict=True):
            if agent_id in current:
                index = current.pop(agent_id)
                returns[index] += float(reward)
                lengths[index] += 1
        for agent_id, reward in zip(decisions.agent_id, decisions.reward, strict=True):
            if agent_id in current:
                returns[current[agent_id]] += float(reward)
                lengths[current[agent_id]] += 1
            elif started < episodes:
                current[agent_id], returns[started], lengths[started] = started, 0.0, 0
                started += 1
        if started == episodes and not current:
            break
    done = sorted(i for i in returns if i not in current.values())
    return [returns[i] for i in done], [lengths[i] for i in done]


class OnnxPolicy:
    """An exported ML-Agents policy run by onnxruntime (continuous or discrete actions).

    Args:
        path: The `.onnx` file.
        deterministic: Use the deterministic outputs instead of the sampled ones.
        seed: Seed of onnxruntime's sampling (stochastic outputs).

    Raises:
        EvaluateError: The file is not a feed-forward ML-Agents policy.
    """

    def __init__(self, path: Path, *, deterministic: bool, seed: int = 0) -> None:
        import onnx
        import onnxruntime

        try:
            graph = onnx.load(str(path)).graph
            onnxruntime.set_seed(seed)
            self.session = onnxruntime.InferenceSession(
                str(path), providers=["CPUExecutionProvider"]
            )
        except Exception as error:  # onnx and onnxruntime raise their own types for bad files
            raise EvaluateError(f"{path}: expected an ONNX policy, got {error}") from error
        self.path = path
        names = [i.name for i in self.session.get_inputs()]
        if TensorNames.recurrent_in_placeholder in names:
            raise EvaluateError(f"{path}: expected a policy without memory, got a recurrent one")
        self.inputs = [i for i in self.session.get_inputs() if i.name.startswith("obs_")]
        self.has_masks = TensorNames.action_mask_placeholder in names
        outputs = {o.name: o for o in self.session.get_outputs()}
        self.outputs = {
            kind: outputs[_OUTPUTS[(kind, deterministic)]]
            for kind in ("continuous", "discrete")
            if _OUTPUTS[(kind, deterministic)] in outputs
        }
        if not self.inputs or not self.outputs:
            raise EvaluateError(
                f"{path}: expected ML-Agents' inputs obs_0, ... and outputs "
                f"{sorted(_OUTPUTS.values())}, got inputs {names} and outputs {sorted(outputs)}"
            )
        self.unsquashed = _made_by(graph, _OUTPUTS[("continuous", True)]) in _LINEAR_OPS

    def check(self, spec: Any, launcher: Path) -> None:
        """Refuses an environment whose observations or actions the policy does not take.

        Args:
            spec: The behaviour's BehaviorSpec.
            launcher: The environment, for the message.

        Raises:
            EvaluateError: The shapes, the kind or the size of the actions differ.
        """
        expected = [tuple(i.shape[1:]) for i in self.inputs]
        got = [tuple(o.shape) for o in spec.observation_specs]
        if not _shapes_match(expected, got):
            raise EvaluateError(
                f"{launcher}: expected observations of shapes {expected} (those of "
                f"{self.path.name}), got {got}"
            )
        sizes = {
            "continuous": spec.action_spec.continuous_size,
            "discrete": spec.action_spec.discrete_size,
        }
        wanted = {kind: size for kind, size in sizes.items() if size}
        given = {kind: output.shape[-1] for kind, output in self.outputs.items()}
        if set(wanted) - set(given) or any(
            isinstance(given[kind], int) and given[kind] != size for kind, size in wanted.items()
        ):
            raise EvaluateError(
                f"{launcher}: expected actions {given} (those of {self.path.name}), got {wanted}"
            )

    def act(self, decisions: Any, spec: Any) -> Any:
        """The ActionTuple for one batch of decision steps.

        Args:
            decisions: The behaviour's DecisionSteps.
            spec: Its BehaviorSpec.

        Returns:
            An mlagents_envs ActionTuple.
        """
        from mlagents_envs.base_env import ActionTuple

        feed = {
            i.name: o.astype(np.float32) for i, o in zip(self.inputs, decisions.obs, strict=True)
        }
        if self.has_masks:
            branches = spec.action_spec.discrete_branches
            if decisions.action_mask is not None:  # ML-Agents' masks are 1 where forbidden
                allowed = 1 - np.concatenate(decisions.action_mask, axis=1)
            else:
                allowed = np.ones((len(decisions), sum(branches)))
            feed[TensorNames.action_mask_placeholder] = allowed.astype(np.float32)
        kinds = [k for k in ("continuous", "discrete") if k in self.outputs]
        values = self.session.run([self.outputs[k].name for k in kinds], feed)
        action = ActionTuple()
        for kind, value in zip(kinds, values, strict=True):
            if kind == "continuous" and spec.action_spec.continuous_size:
                action.add_continuous(np.asarray(value, np.float32))
            elif kind == "discrete" and spec.action_spec.discrete_size:
                action.add_discrete(np.asarray(value).astype(np.int32))
        return action


def _made_by(graph: Any, output: str) -> Optional[str]:
    """The operation that computes `output`, looking through Identity nodes."""
    producers = {name: node for node in graph.node for name in node.output}
    node = producers.get(output)
    while node is not None and node.op_type == "Identity":
        node = producers.get(node.input[0])
    return None if node is None else str(node.op_type)


def _shapes_match(expected: list[tuple[Any, ...]], got: list[tuple[int, ...]]) -> bool:
    """Whether observation shapes fit an ONNX model's inputs (named dimensions fit any)."""
    return len(expected) == len(got) and all(
        len(e) == len(g)
        and all(not isinstance(d, int) or d == n for d, n in zip(e, g, strict=True))
        for e, g in zip(expected, got, strict=True)
    )


def _behavior_of(policy: Path) -> str:
    """The behaviour a run's .onnx is named after (`<behaviour>.onnx`, `<behaviour>-<step>`)."""
    return re.sub(r"-\d+$", "", policy.stem)


def evaluate(
    policy: Path,
    launcher: Path,
    *,
    episodes: int = 10,
    seed: int = 0,
    deterministic: bool = True,
    behavior: Optional[str] = None,
    max_steps: int = 1_000_000,
) -> Evaluation:
    """Runs an exported policy in an environment until `episodes` episodes have ended.

    With several agents the first `episodes` to start are taken (see episode_returns); an
    episode cut at the environment's time limit counts. Other behaviours of the environment
    get no actions (ML-Agents' zero actions).

    Args:
        policy: The `.onnx` file a run exported (`RUN/<behaviour>.onnx`).
        launcher: The environment (envs/NAME, or a Unity build).
        episodes: Episodes to collect.
        seed: The environment's seed, and onnxruntime's for sampled actions.
        deterministic: The policy's deterministic actions (else sampled).
        behavior: The behaviour to act for (default: the file's name, else the only one).
        max_steps: Environment steps at most.

    Returns:
        The episodes' returns.

    Raises:
        EvaluateError: Bad file, environment, or episodes count; or no episode ended.
    """
    from mlagents_envs.exception import UnityException

    from mlagents_modelreg.launchers.via_host import started_via_host
    from mlagents_modelreg.research.rollouts import (
        launcher_behavior,
        launcher_problem,
        step_through,
    )

    if episodes < 1:
        raise EvaluateError(f"--episodes: expected a positive integer, got {episodes}")
    if not policy.is_file():
        raise EvaluateError(f"{policy}: expected an .onnx file, got none")
    problem = launcher_problem(launcher)
    if problem is not None:
        raise EvaluateError(problem)
    actor = OnnxPolicy(policy, deterministic=deterministic, seed=seed)
    try:
        with (
            tempfile.TemporaryDirectory() as logs,
            started_via_host(launcher, logs, seed=seed) as env,
        ):
            env.reset()
            names = [n.split("?")[0] for n in env.behavior_specs]
            wanted = behavior or (_behavior_of(policy) if _behavior_of(policy) in names else None)
            name = launcher_behavior(env, wanted, launcher, EvaluateError)
            spec = env.behavior_specs[name]
            actor.check(spec, launcher)

            def act(_index: int, decisions: Any) -> Any:
                return actor.act(decisions, spec)

            steps = ((d, t) for _, d, t in step_through(env, name, max_steps, act))
            returns, lengths = episode_returns(steps, episodes)
    except UnityException as error:
        raise EvaluateError(f"{launcher}: {type(error).__name__}: {error}") from error
    if len(returns) < episodes:
        raise EvaluateError(
            f"{launcher}: expected {episodes} episodes in {max_steps} steps, got {len(returns)}"
        )
    return Evaluation(
        policy,
        launcher,
        name.split("?")[0],
        deterministic,
        tuple(returns),
        tuple(lengths),
        actor.unsquashed,
    )
