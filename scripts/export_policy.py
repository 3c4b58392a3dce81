"""Exports a run's policy again, from its checkpoint, as the .onnx this checkout writes.

For an .onnx written before 2026-12-18, whose deterministic action is SAC's unsquashed mean
(ML-Agents 1.1.0's export; see mlagents_modelreg.method.networks.SquashedGaussianDistInstance): the
run's `checkpoint.pt` and `configuration.yaml` rebuild the policy, and the exporter writes
the file again; the weights are the checkpoint's, bit for bit.

    .venv/bin/python scripts/export_policy.py RUN_DIR --env envs/NAME --out FILE.onnx
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

import yaml

from mlagents_modelreg.launchers.via_host import started_via_host
from mlagents_modelreg.research.rollouts import behavior_named, rebuild_policy
from mlagents_modelreg.trainers.export import LegacyOnnxSerializer

#: The trainers whose policies this checkout exports with the squashed deterministic action.
PLUGIN_TRAINERS = ("sac_modelreg", "dqn_modelreg")


def main() -> int:
    """Writes the .onnx; returns the exit status."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("run_dir", type=Path, help="a run folder as mlagents-learn wrote it")
    parser.add_argument("--env", type=Path, required=True, help="its launcher (for the spec)")
    parser.add_argument("--behavior", help="the behaviour (default: the environment's only one)")
    parser.add_argument("--out", type=Path, required=True, help="the .onnx file to write")
    args = parser.parse_args()
    configuration = args.run_dir / "configuration.yaml"
    if not configuration.is_file():
        print(f"{configuration}: expected the run's configuration, got none", file=sys.stderr)
        return 1
    if args.out.suffix != ".onnx":
        print(f"--out: expected a path ending in .onnx, got {args.out}", file=sys.stderr)
        return 1
    config = yaml.safe_load(configuration.read_text())
    with tempfile.TemporaryDirectory() as logs, started_via_host(args.env, logs) as env:
        env.reset()
        name = behavior_named(env, args.behavior)
        spec = env.behavior_specs[name]
    behavior = name.split("?")[0]
    trainer_type = (config.get("behaviors") or {}).get(behavior, {}).get("trainer_type")
    if trainer_type not in PLUGIN_TRAINERS:
        print(
            f"{configuration}: expected a run of {' or '.join(PLUGIN_TRAINERS)}, got trainer"
            f" {trainer_type!r} for {behavior} (a stock trainer's policy exports as ML-Agents"
            " has it, its deterministic action unsquashed)",
            file=sys.stderr,
        )
        return 1
    checkpoint = args.run_dir / behavior / "checkpoint.pt"
    if not checkpoint.is_file():
        print(f"{checkpoint}: expected the run's checkpoint, got none", file=sys.stderr)
        return 1
    policy = rebuild_policy(str(checkpoint), config, behavior, spec)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    LegacyOnnxSerializer(policy).export_policy_model(str(args.out.with_suffix("")))
    print(f"wrote {args.out} from {checkpoint}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
