"""Do two checkouts train the same? Short runs in each, same seed, checkpoints compared.

For refactors that must not change behaviour: each checkout runs, with its own .venv and
launchers, a 3DBall source (sac_modelreg, mode learn), a 3DBallHard transfer target from that
source (regularize_critic, the SAC hand-over to the policy loss) and a CartPolePixelsV0 single
(dqn_modelreg, the BatchNorm pixel encoder), all with updates; then every tensor of the final
checkpoints is compared bit for bit. Runs are deterministic per seed on one machine.

    .venv/bin/python scripts/same_training.py OLD_CHECKOUT NEW_CHECKOUT --out DIR

``--new-hyperparameter KEY=YAML`` sets a hyperparameter in the new checkout's runs only, for
a key the old checkout does not know: ``update_backend=mlagents`` compares ML-Agents' update
path of a checkout whose default is the fast path with a checkout from before it.
"""

from __future__ import annotations

import argparse
import subprocess
from pathlib import Path
from typing import Any

import torch
import yaml

from mlagents_modelreg.research.runs import first_free_port

# (run id, config, launcher, max_steps, hyperparameter overrides)
RUNS: tuple[tuple[str, str, str, int, dict[str, Any]], ...] = (
    ("src", "3DBall.yaml", "3DBall", 3000, {}),
    ("tgt", "3DBallHard_transfer.yaml", "3DBallHard", 6000, {"transfer_from": "src"}),
    ("cps", "CartPolePixels_single.yaml", "CartPolePixelsV0", 400, {}),
)


def _config(checkout: Path, name: str, steps: int, overrides: dict, out: Path) -> Path:
    config = yaml.safe_load((checkout / "trainer_configs" / name).read_text())
    for settings in config["behaviors"].values():
        settings.update(max_steps=steps, summary_freq=steps, checkpoint_interval=10 * steps)
        hyperparameters = settings["hyperparameters"]
        hyperparameters.update(overrides)
        if "buffer_init_steps" in hyperparameters:
            hyperparameters["buffer_init_steps"] = min(
                hyperparameters["buffer_init_steps"], steps // 4
            )
    out.write_text(yaml.safe_dump(config))
    return out


def _train(checkout: Path, results: Path, port: int, seed: int, extra: dict[str, Any]) -> None:
    for index, (run_id, name, launcher, steps, overrides) in enumerate(RUNS):
        config = _config(checkout, name, steps, {**overrides, **extra}, results / f"{run_id}.yaml")
        command = [
            str(checkout / ".venv" / "bin" / "mlagents-learn"),
            str(config),
            f"--env={checkout / 'envs' / launcher}",
            f"--run-id={run_id}",
            f"--results-dir={results}",
            f"--seed={seed}",
            f"--base-port={first_free_port(port + 10 * index)}",
            "--no-graphics",
            "--force",
        ]
        # cwd: the results folder. The launcher runs `python -m mlagents_modelreg.host`, which
        # puts the working directory first on sys.path: started inside the other checkout,
        # it would import that checkout's package.
        with open(results / f"{run_id}.log", "w") as log:
            subprocess.run(command, stdout=log, stderr=subprocess.STDOUT, check=True, cwd=results)


def _differences(first: Path, second: Path) -> tuple[int, list[str]]:
    a = torch.load(first, weights_only=False)
    b = torch.load(second, weights_only=False)
    count, different = 0, sorted(set(a) ^ set(b))
    for module in set(a) & set(b):
        if not hasattr(a[module], "items"):
            continue
        for key, value in a[module].items():
            if isinstance(value, torch.Tensor):
                count += 1
                other = b[module].get(key)
                if not isinstance(other, torch.Tensor) or not torch.equal(value, other):
                    different.append(f"{module}.{key}")
    return count, different


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("old", type=Path, help="a checkout with its .venv (make install)")
    parser.add_argument("new", type=Path, help="another checkout with its .venv")
    parser.add_argument("--out", type=Path, required=True, help="results folder (created)")
    parser.add_argument("--seed", type=int, default=3)
    parser.add_argument("--base-port", type=int, default=7300)
    parser.add_argument(
        "--new-hyperparameter",
        action="append",
        default=[],
        metavar="KEY=YAML",
        help="a hyperparameter of the new checkout's runs only (e.g. update_backend=mlagents)",
    )
    args = parser.parse_args(argv)
    extra: dict[str, Any] = {}
    for item in args.new_hyperparameter:
        key, separator, value = item.partition("=")
        if not separator or not key:
            parser.error(f"--new-hyperparameter: expected KEY=YAML, got {item!r}")
        extra[key] = yaml.safe_load(value)
    for index, checkout in enumerate((args.old, args.new)):
        results = args.out / f"checkout{index}"
        results.mkdir(parents=True, exist_ok=True)
        _train(
            checkout.resolve(),
            results,
            args.base_port + 100 * index,
            args.seed,
            extra if index == 1 else {},
        )
    same = True
    for run_id, _, launcher, _, _ in RUNS:
        paths = [args.out / f"checkout{i}" / run_id / launcher / "checkpoint.pt" for i in (0, 1)]
        count, different = _differences(*paths)
        same = same and not different
        print(f"{run_id} ({launcher}): {count} tensors, {len(different)} different {different[:5]}")
    print("same training" if same else "DIFFERENT training")
    return 0 if same else 1


if __name__ == "__main__":
    raise SystemExit(main())
