"""`mlagents-modelreg align`: the time-aligned baseline's pairs, from a source run.

The source policy acts in the source environment from a seed; its actions are recorded per
step and agent, and its encoder's latents of the observations it acted on are kept. The
target environment is then started from the same seed (or another, `target_seed`) and the
recorded actions are replayed, step by step and agent by agent. Each target observation is
paired with the source latent of the same agent at the same step.

With the same seed and deterministic physics (the 3DBall stand-ins, gymnasium MuJoCo and
classic control) the two environments go through the same states, so the pairs are exactly
aligned: the best case for the baseline's assumption. The paper's appendix found the
baseline weak because its episodes started from different random states; `target_seed`
reproduces that. The source acts as it would when exported (SAC samples its Gaussian, DQN
is epsilon-greedy with its `exploration_final_eps`), where the paper recorded episodes during
the source's training; this is written down in docs/modes.md.
"""

from __future__ import annotations

import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Optional

import numpy as np
import torch
from mlagents_envs.base_env import ActionTuple, DecisionSteps

from mlagents_modelreg.method.networks import eval_mode
from mlagents_modelreg.research.inspect_source import (
    InspectError,
    SourceRun,
    checked_launcher,
    load_source_run,
    require_config,
)
from mlagents_modelreg.research.rollouts import (
    launcher_behavior,
    rebuild_with_critic_encoders,
    step_through,
)
from mlagents_modelreg.trainers.time_aligned import ACTOR_LATENTS, AlignmentData, indistinct_pairs

#: Share of the source's training steps that the paper records as trajectories (N = 10%).
DEFAULT_SHARE = 0.1
_ENCODE_CHUNK = 512


@dataclass
class _SourceStep:
    """What the source saw and did at one environment step (no agents: no decision asked)."""

    agent_ids: np.ndarray
    observations: list[np.ndarray]
    action: ActionTuple
    rewards: np.ndarray


_NO_DECISION = _SourceStep(np.zeros(0, np.int32), [], ActionTuple(), np.zeros(0, np.float32))
#: Rewards of the same agent at the same step that differ by more than this: not aligned.
_REWARD_TOLERANCE = 1e-5


def default_pairs(run: SourceRun) -> int:
    """10% of the source's training steps (the paper's N), at least one batch of 256."""
    return max(256, int(DEFAULT_SHARE * run.steps))


def _encode(body: Any, observations: list[np.ndarray]) -> np.ndarray:
    latents = []
    with torch.no_grad(), eval_mode(body):
        for start in range(0, len(observations[0]), _ENCODE_CHUNK):
            chunk = [torch.as_tensor(o[start : start + _ENCODE_CHUNK]) for o in observations]
            latents.append(body.encode(chunk).cpu().numpy())
    return np.concatenate(latents).astype(np.float32)


def _record_source(
    run: SourceRun, launcher: Path, pairs: int, seed: int, max_steps: int
) -> tuple[list[_SourceStep], Any, dict[str, np.ndarray]]:
    """Plays the source policy until it has acted `pairs` times.

    Returns:
        The steps, the behaviour's spec, and the latents of the observations acted on: the
        actor's (under ACTOR_LATENTS) and, for a source with `latent_q_networks`, each
        critic's with a latent.
    """
    from mlagents_modelreg.launchers.via_host import started_via_host

    recorded: list[_SourceStep] = []
    acted = 0
    torch.manual_seed(seed)  # the policy's own sampling, so that a seed gives one file
    with tempfile.TemporaryDirectory() as logs, started_via_host(launcher, logs, seed=seed) as env:
        env.reset()
        name = launcher_behavior(env, run.behavior, launcher, InspectError)
        spec = env.behavior_specs[name]
        try:
            policy, critic_encoders = rebuild_with_critic_encoders(
                run.checkpoint.path, run.config, run.behavior, spec
            )
        except ValueError as error:
            raise InspectError(str(error)) from error
        if spec.action_spec.discrete_size:
            settings = (run.config.get("behaviors") or {}).get(run.behavior, {})
            epsilon = (settings.get("hyperparameters") or {}).get("exploration_final_eps", 0.05)
            policy.actor.exploration_epsilon = float(epsilon)

        def choose(_index: int, decisions: DecisionSteps) -> ActionTuple:
            action = policy.get_action(decisions).env_action
            recorded.append(
                _SourceStep(
                    decisions.agent_id.copy(),
                    [o.copy() for o in decisions.obs],
                    action,
                    decisions.reward.copy(),
                )
            )
            return action

        for index, decisions, _ in step_through(env, name, max_steps, choose):
            if acted >= pairs:
                break
            acted += len(decisions)
            while len(recorded) < index:  # steps without decisions keep their place
                recorded.append(_NO_DECISION)
        observations = [
            np.concatenate([step.observations[i] for step in recorded if step.observations])
            for i in range(len(spec.observation_specs))
        ]
        encoders = {ACTOR_LATENTS: policy.actor.network_body, **critic_encoders}
        latents = {name: _encode(body, observations) for name, body in encoders.items()}
    return recorded, spec, latents


def _actions_for(
    decisions: DecisionSteps, step: _SourceStep, action_spec: Any
) -> tuple[ActionTuple, np.ndarray, np.ndarray]:
    """The recorded actions of the decision agents (zero for an agent the source did not have
    at that step), the row of each agent in the recording (-1 if none), and rows >= 0."""
    count = len(decisions)
    continuous = np.zeros((count, action_spec.continuous_size), np.float32)
    discrete = np.zeros((count, action_spec.discrete_size), np.int32)
    position = {int(agent): row for row, agent in enumerate(step.agent_ids)}
    rows = np.array([position.get(int(agent), -1) for agent in decisions.agent_id], dtype=int)
    found = rows >= 0
    if action_spec.continuous_size and found.any():
        continuous[found] = step.action.continuous[rows[found]]
    if action_spec.discrete_size and found.any():
        discrete[found] = step.action.discrete[rows[found]]
    return ActionTuple(continuous=continuous, discrete=discrete), rows, found


def collect_alignment(
    run: SourceRun,
    source_launcher: Path,
    target_launcher: Path,
    *,
    pairs: Optional[int] = None,
    seed: int = 0,
    target_seed: Optional[int] = None,
    target_behavior: Optional[str] = None,
) -> AlignmentData:
    """Records the source's episodes and replays their actions in the target environment.

    Args:
        run: The source run (see inspect_source.load_source_run).
        source_launcher: The source environment's launcher (envs/NAME) or build.
        target_launcher: The target environment's launcher or build.
        pairs: Source decisions to record (default: 10% of the source's training steps).
        seed: Seed of the source environment, and of the target unless `target_seed`.
        target_seed: Start the target from another seed (unaligned starts, as the paper's).
        target_behavior: The target's behaviour, if its environment has several.

    Returns:
        The pairs, with what made them in `meta`.

    Raises:
        InspectError: The run cannot be rebuilt, or source and target actions differ.
    """
    from mlagents_modelreg.launchers.via_host import started_via_host

    require_config(run)
    wanted = pairs if pairs is not None else default_pairs(run)
    max_steps = 100 * wanted + 1000
    recorded, source_spec, latents = _record_source(run, source_launcher, wanted, seed, max_steps)
    offsets = np.cumsum([0] + [len(step.agent_ids) for step in recorded])
    target_seed = seed if target_seed is None else target_seed
    kept_observations: list[list[np.ndarray]] = []
    kept_rows: list[np.ndarray] = []
    mismatched_steps = 0
    reward_mismatched_steps = 0
    with (
        tempfile.TemporaryDirectory() as logs,
        started_via_host(target_launcher, logs, seed=target_seed) as env,
    ):
        env.reset()
        name = launcher_behavior(env, target_behavior, target_launcher, InspectError)
        spec = env.behavior_specs[name]
        if spec.action_spec != source_spec.action_spec:
            raise InspectError(
                f"{target_launcher}: expected the source's actions "
                f"{source_spec.action_spec}, got {spec.action_spec}"
            )

        def replay(index: int, decisions: DecisionSteps) -> ActionTuple:
            return _actions_for(decisions, recorded[index], spec.action_spec)[0]

        for index, decisions, _ in step_through(env, name, len(recorded), replay):
            step = recorded[index]
            _, rows, found = _actions_for(decisions, step, spec.action_spec)
            if not found.all() or len(step.agent_ids) != len(decisions):
                mismatched_steps += 1
            if found.any():
                rewards = decisions.reward[found]
                if np.any(np.abs(rewards - step.rewards[rows[found]]) > _REWARD_TOLERANCE):
                    reward_mismatched_steps += 1
                kept_observations.append([o[found] for o in decisions.obs])
                kept_rows.append(offsets[index] + rows[found])
    if not kept_rows:
        raise InspectError(
            f"{target_launcher}: no target step matched the source's agents; "
            "are these the same environment with other observations?"
        )
    observations = [
        np.concatenate([step[i] for step in kept_observations])
        for i in range(len(spec.observation_specs))
    ]
    meta = {
        "source": str(run.checkpoint.path),
        "source_env": str(source_launcher),
        "target_env": str(target_launcher),
        "target_behavior": name.split("?")[0],
        "seed": seed,
        "target_seed": target_seed,
        "source_decisions": int(offsets[-1]),
        "environment_steps": len(recorded),
        "mismatched_steps": mismatched_steps,
        "reward_mismatched_steps": reward_mismatched_steps,
        "requested_pairs": wanted,
    }
    kept = np.concatenate(kept_rows)
    critic_latents = {name: v[kept] for name, v in latents.items() if name != ACTOR_LATENTS}
    return AlignmentData(observations, latents[ACTOR_LATENTS][kept], meta, critic_latents)


def write_alignment(
    source: str,
    *,
    source_env: str,
    target_env: str,
    out: Path,
    pairs: Optional[int] = None,
    seed: int = 0,
    target_seed: Optional[int] = None,
    results_dir: str = "results",
) -> str:
    """Collects the pairs of a source run and writes them to `out` (what `align` does).

    The file appears only once complete (written beside it, then renamed), so an interrupted
    collection leaves no file that a target run would read.

    Returns:
        The report `mlagents-modelreg align` prints.

    Raises:
        InspectError: Bad source, launcher, or environments whose actions differ.
    """
    run = load_source_run(source, results_dir)
    data = collect_alignment(
        run,
        checked_launcher("--source-env", source_env),
        checked_launcher("--target-env", target_env),
        pairs=pairs,
        seed=seed,
        target_seed=target_seed,
    )
    out.parent.mkdir(parents=True, exist_ok=True)
    data.save(out)
    meta = data.meta
    share, least = indistinct_pairs(data.observations, data.source_latents)
    centred = data.source_latents - data.source_latents.mean(axis=0, keepdims=True)
    return "\n".join(
        [
            f"source: {run.checkpoint.path} ({run.behavior}, {run.steps} steps trained)",
            f"recorded {meta['source_decisions']} source decisions in "
            f"{meta['environment_steps']} steps of {source_env} (seed {seed})",
            f"replayed in {target_env} (seed {meta['target_seed']}): {data.pairs} pairs "
            f"(asked for {meta['requested_pairs']}); {meta['mismatched_steps']} steps whose "
            f"agents differed from the source's, {meta['reward_mismatched_steps']} whose "
            "rewards did (both 0 when the two environments went through the same states)",
            f"{share:.1%} of the pairs share their target observation with another pair: no "
            f"encoder fits them below L_align {least:.5f} (the mean source latent gives "
            f"{float(np.mean(centred**2)):.5f}; near it, the new observations do not tell "
            "apart the states the source tells apart)",
            f"wrote {out} ({out.stat().st_size / 2**20:.1f} MiB)",
        ]
    )
