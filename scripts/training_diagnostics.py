"""The regulariser's diagnostics of finished runs, read from their TensorBoard event files.

For each behaviour folder of the given runs, the first and last value of the latent spread
(``Latent/Mean Pairwise Cosine``, ``Latent/Mean Squared Distance To Mean``) and of the model
losses (``Losses/Transition Loss``, ``Losses/Reward Model Loss``) that sac_modelreg and
dqn_modelreg log, and, with ``--at-episode``, the run's return at that episode (the mean of
the 10 episodes up to it, from episodes.csv, as `mlagents-modelreg report --episodes`). A
tag a run does not log (single logs no model losses) is shown as "-".

    .venv/bin/python scripts/training_diagnostics.py results/CartPoleV0-source-s* \
        results/CartPolePixelsV0-transfer-s* --at-episode 200
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from mlagents_modelreg.research.curves import read_curve
from mlagents_modelreg.research.report import RunCurve, value_at
from mlagents_modelreg.trainers.episode_log import EPISODES_FILE, read_episode_returns

TAGS = {
    "cosine": "Latent/Mean Pairwise Cosine",
    "spread": "Latent/Mean Squared Distance To Mean",
    "transition": "Losses/Transition Loss",
    "reward": "Losses/Reward Model Loss",
}


def first_and_last(behavior_dir: Path) -> dict[str, tuple[float, float] | None]:
    """(first, last) value of each of TAGS in the folder's event files; None where absent."""
    values: dict[str, tuple[float, float] | None] = {}
    for name, tag in TAGS.items():
        curve = read_curve(str(behavior_dir), tag)
        values[name] = (curve.values[0], curve.values[-1]) if curve.values else None
    return values


def return_at(behavior_dir: Path, episode: int) -> float | None:
    """Mean return of the 10 episodes up to `episode` (report.value_at); None if fewer."""
    returns = read_episode_returns(str(behavior_dir))
    curve = RunCurve(
        behavior_dir.name,
        behavior_dir.name,
        None,
        tuple(range(1, len(returns) + 1)),
        tuple(returns),
    )
    value = value_at(curve, episode, by_episode=True)
    return None if math.isnan(value) else value


def _episode(text: str) -> int:
    if not text.isdigit() or int(text) < 1:
        raise argparse.ArgumentTypeError(f"expected an episode number >= 1, got {text!r}")
    return int(text)


def behavior_dirs(run_dir: Path) -> list[Path]:
    """The behaviour folders of a run: those holding TensorBoard event files."""
    return sorted(p for p in run_dir.iterdir() if p.is_dir() and any(p.glob("events.out.*")))


def main(argv: list[str] | None = None) -> int:
    """Prints one markdown row per behaviour folder of the runs given."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("runs", nargs="+", type=Path, help="run folders (<results>/<run id>)")
    parser.add_argument(
        "--at-episode", type=_episode, help="also the return at this episode (1 or more)"
    )
    args = parser.parse_args(argv)
    header = ["run", *(f"{name} first -> last" for name in TAGS)]
    if args.at_episode is not None:
        header.append(f"return @{args.at_episode}")
    print("| " + " | ".join(header) + " |")
    print("|" + "---|" * len(header))
    for run_dir in args.runs:
        if not run_dir.is_dir():
            parser.error(f"runs: expected run folders, got {str(run_dir)!r}")
        for behavior in behavior_dirs(run_dir):
            cells = [run_dir.name]
            for value in first_and_last(behavior).values():
                cells.append("-" if value is None else f"{value[0]:.3g} -> {value[1]:.3g}")
            if args.at_episode is not None:
                has_log = (behavior / EPISODES_FILE).is_file()
                value_at = return_at(behavior, args.at_episode) if has_log else None
                cells.append("-" if value_at is None else f"{value_at:.1f}")
            print("| " + " | ".join(cells) + " |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
