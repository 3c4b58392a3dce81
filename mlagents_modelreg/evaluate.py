"""Test episodes of an exported policy: the `.onnx` a run wrote, acting as Unity would run it.

`mlagents-modelreg evaluate RUN/BEHAVIOUR.onnx --env envs/NAME` starts the environment as
mlagents-learn does and lets the exported policy act through onnxruntime, with its
deterministic actions (the mean of the policy; `--stochastic` samples as in training), until
the given number of episodes has ended; it prints each return and their mean with a 95%
interval. Training curves are the returns of the training episodes, with exploration noise;
the paper's MuJoCo figures are deterministic test episodes, and this is how ours compare with
them. Only the `.onnx` is read, the file Unity's inference engine loads, so it also checks
that what a game ships acts as the training run did.
"""

from __future__ import annotations

import tempfile
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Optional

import numpy as np

from mlagents_modelreg.seed_stats import mean_interval

#: ML-Agents' output names of an exported policy, per kind of action and mode.
_OUTPUTS = {
    ("continuous", True): "deterministic_continuous_actions",
    ("continuous", False): "continuous_actions",
    ("discrete", True): "deterministic_discrete_actions",
    ("discrete", False): "discrete_actions",
}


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
        returns: One return per episode, in the order the episodes ended.
        steps: Environment steps taken.
        largest_action: The largest magnitude of a continuous action given (None: discrete).
    """

    policy: Path
    launcher: Path
    behavior: str
    deterministic: bool
    returns: tuple[float, ...]
    steps: int
    largest_action: Optional[float] = None

    def summary(self) -> str:
        """The lines `mlagents-modelreg evaluate` prints."""
        interval = mean_interval(self.returns)
        mode = "deterministic" if self.deterministic else "stochastic (sampled)"
        return "\n".join(
            [
                f"policy: {self.policy} ({self.behavior}), {mode} actions, in {self.launcher}",
                f"{len(self.returns)} episodes in {self.steps} steps: "
                + ", ".join(f"{value:.1f}" for value in self.returns),
                f"mean return {interval} (95% interval over episodes)"
                if len(self.returns) > 1
                else f"return {self.returns[0]:.1f} (one episode: no interval)",
            ]
            + (
                [
                    f"warning: continuous actions up to {self.largest_action:.2f}, outside"
                    " [-1, 1]: this file's deterministic output is the unsquashed mean (ML-Agents"
                    " 1.1.0's SAC export, also sac_modelreg's before 2026-12-18), not the"
                    " action the policy was trained to take; export it again from its checkpoint"
                    " (scripts/export_policy.py) or use --stochastic"
                ]
                if self.deterministic and (self.largest_action or 0.0) > 1.0 + 1e-6
                else []
            )
        )


def _shapes_match(expected: list[tuple[Any, ...]], got: list[tuple[int, ...]]) -> bool:
    """Whether observation shapes fit an ONNX model's inputs (named dimensions fit any)."""
    return len(expected) == len(got) and all(
        len(e) == len(g)
        and all(not isinstance(d, int) or d == n for d, n in zip(e, g, strict=True))
        for e, g in zip(expected, got, strict=True)
    )


class OnnxPolicy:
    """An exported ML-Agents policy run by onnxruntime (continuous or discrete actions).

    Args:
        path: The `.onnx` file.
        deterministic: Use the deterministic outputs instead of the sampled ones.

    Raises:
        EvaluateError: The file is not an ML-Agents policy with the outputs needed.
    """

    def __init__(self, path: Path, *, deterministic: bool) -> None:
        import onnxruntime

        try:
            self.session = onnxruntime.InferenceSession(
                str(path), providers=["CPUExecutionProvider"]
            )
        except Exception as error:  # onnxruntime raises its own types for every bad file
            raise EvaluateError(f"{path}: expected an ONNX policy, got {error}") from error
        self.path = path
        self.largest_action: Optional[float] = None
        self.inputs = [i for i in self.session.get_inputs() if i.name.startswith("obs_")]
        self.has_masks = any(i.name == "action_masks" for i in self.session.get_inputs())
        outputs = {o.name for o in self.session.get_outputs()}
        self.outputs = {
            kind: _OUTPUTS[(kind, deterministic)]
            for kind in ("continuous", "discrete")
            if _OUTPUTS[(kind, deterministic)] in outputs
        }
        if not self.inputs or not self.outputs:
            raise EvaluateError(
                f"{path}: expected ML-Agents' inputs obs_0, ... and outputs "
                f"{sorted(_OUTPUTS.values())}, got inputs "
                f"{[i.name for i in self.session.get_inputs()]} and outputs {sorted(outputs)}"
            )

    def check(self, spec: Any, launcher: Path) -> None:
        """Refuses an environment whose observations or actions the policy does not take.

        Raises:
            EvaluateError: The shapes or the kind of action differ.
        """
        expected = [tuple(i.shape[1:]) for i in self.inputs]
        got = [tuple(o.shape) for o in spec.observation_specs]
        if not _shapes_match(expected, got):
            raise EvaluateError(
                f"{launcher}: expected observations of shapes {expected} (those of "
                f"{self.path.name}), got {got}"
            )
        needs = {
            kind
            for kind, size in (
                ("continuous", spec.action_spec.continuous_size),
                ("discrete", spec.action_spec.discrete_size),
            )
            if size
        }
        if not needs <= set(self.outputs):
            raise EvaluateError(
                f"{launcher}: expected {sorted(self.outputs)} actions (those of "
                f"{self.path.name}), got {sorted(needs)}"
            )

    def act(self, observations: Sequence[np.ndarray], spec: Any) -> Any:
        """The ActionTuple for one batch of decision steps."""
        from mlagents_envs.base_env import ActionTuple

        feed = {
            i.name: o.astype(np.float32) for i, o in zip(self.inputs, observations, strict=True)
        }
        if self.has_masks:
            batch = len(observations[0])
            feed["action_masks"] = np.ones(
                (batch, sum(spec.action_spec.discrete_branches)), dtype=np.float32
            )
        names = [self.outputs[k] for k in ("continuous", "discrete") if k in self.outputs]
        values = dict(zip(names, self.session.run(names, feed), strict=True))
        action = ActionTuple()
        if spec.action_spec.continuous_size:
            continuous = np.asarray(values[self.outputs["continuous"]], np.float32)
            largest = float(np.abs(continuous).max(initial=0.0))
            self.largest_action = max(largest, self.largest_action or 0.0)
            action.add_continuous(continuous)
        if spec.action_spec.discrete_size:
            action.add_discrete(np.asarray(values[self.outputs["discrete"]]).astype(np.int32))
        return action


def evaluate(
    policy: Path,
    launcher: Path,
    *,
    episodes: int = 10,
    seed: int = 0,
    deterministic: bool = True,
    max_steps: int = 1_000_000,
) -> Evaluation:
    """Runs an exported policy in an environment until `episodes` episodes have ended.

    With several agents the first `episodes` to end are taken (ML-Agents' own statistics do
    the same); an episode cut at the environment's time limit counts.

    Args:
        policy: The `.onnx` file a run exported (`RUN/<behaviour>.onnx`).
        launcher: The environment (envs/NAME, or a Unity build).
        episodes: Episodes to collect.
        seed: The environment's seed.
        deterministic: The policy's deterministic actions (else sampled).
        max_steps: Environment steps at most.

    Raises:
        EvaluateError: Bad file, environment, or episodes count; or no episode ended.
    """
    from mlagents_modelreg.launchers.via_host import started_via_host
    from mlagents_modelreg.rollouts import behavior_named, step_through

    if episodes < 1:
        raise EvaluateError(f"--episodes: expected a positive integer, got {episodes}")
    if not policy.is_file():
        raise EvaluateError(f"{policy}: expected an .onnx file, got none")
    if not launcher.is_file():
        raise EvaluateError(f"{launcher}: expected a launcher or build, got none")
    actor = OnnxPolicy(policy, deterministic=deterministic)
    returns: list[float] = []
    running: dict[int, float] = {}
    steps = 0
    with tempfile.TemporaryDirectory() as logs, started_via_host(launcher, logs, seed=seed) as env:
        env.reset()
        names = [n.split("?")[0] for n in env.behavior_specs]
        try:
            name = behavior_named(env, policy.stem if policy.stem in names else None)
        except ValueError as error:
            raise EvaluateError(f"{launcher}: {error}") from error
        spec = env.behavior_specs[name]
        actor.check(spec, launcher)
        for index, decisions, terminals in step_through(
            env, name, max_steps, lambda _, d: actor.act(d.obs, spec)
        ):
            steps = index
            for agent_id, reward in zip(terminals.agent_id, terminals.reward, strict=True):
                returns.append(running.pop(agent_id, 0.0) + float(reward))
            if len(returns) >= episodes:
                break
            for agent_id, reward in zip(decisions.agent_id, decisions.reward, strict=True):
                running[agent_id] = running.get(agent_id, 0.0) + float(reward)
    if not returns:
        raise EvaluateError(f"{launcher}: no episode ended in {max_steps} steps")
    return Evaluation(
        policy,
        launcher,
        name.split("?")[0],
        deterministic,
        tuple(returns[:episodes]),
        steps,
        actor.largest_action,
    )
