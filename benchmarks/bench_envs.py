"""Steps/s of launcher environments, stepped directly vs through the host and UnityEnvironment.

Default cases: HalfCheetah with 1 and with 8 copies (a spec launcher, ``--num-areas`` 1 and
8) and 3DBall (12 areas). "direct" steps the same vector env in this process with random
actions; "hosted" starts the launcher as mlagents-learn would (UnityEnvironment, gRPC, the
environment host) and sets random actions for the deciding agents at each step. The host's
own split of the time per step (logged when it exits) is printed as in bench_host.py.

Usage: python benchmarks/bench_envs.py [--steps 2000] [--cases HalfCheetah:1,HalfCheetah:8,3DBall:1]
(a case is LAUNCHER:NUM_AREAS, LAUNCHER a file in envs/).
"""

from __future__ import annotations

import argparse
import re
import sys
import tempfile
import time
from pathlib import Path

from gymnasium.vector import VectorEnv

SCRIPTS = Path(__file__).resolve().parent
REPO = SCRIPTS.parent
sys.path.insert(0, str(REPO))

from mlagents_modelreg.launchers.factory import make_for_launcher  # noqa: E402
from mlagents_modelreg.launchers.via_host import started_via_host  # noqa: E402

DEFAULT_CASES = "HalfCheetah:1,HalfCheetah:8,3DBall:1"


def make_direct(name: str, num_areas: int) -> VectorEnv:
    """The vector env that the launcher envs/NAME serves for num_areas, built in-process."""
    env = make_for_launcher(REPO / "envs" / name, num_areas=num_areas, seed=0)
    if not isinstance(env, VectorEnv):
        raise SystemExit(f"{name}: serves several behaviours; not measured directly")
    return env


def bench_direct(env: VectorEnv, steps: int) -> float:
    """Vector steps/s of an env stepped with random actions (sampled beforehand)."""
    env.action_space.seed(0)
    actions = [env.action_space.sample() for _ in range(steps)]
    env.reset(seed=0)
    start = time.perf_counter()
    for action in actions:
        env.step(action)
    return steps / (time.perf_counter() - start)


def bench_hosted(launcher: Path, num_areas: int, steps: int) -> tuple[float, int, str]:
    """Vector steps/s through UnityEnvironment and the host, agents, and the host's timings."""
    with tempfile.TemporaryDirectory() as tmp:
        with started_via_host(launcher, tmp, num_areas=num_areas, seed=0) as env:
            env.reset()
            behavior = next(iter(env.behavior_specs))
            action_spec = env.behavior_specs[behavior].action_spec
            agents = len(env.get_steps(behavior)[0])

            def one_step() -> None:
                decisions, _ = env.get_steps(behavior)
                env.set_actions(behavior, action_spec.random_action(len(decisions)))
                env.step()

            for _ in range(min(50, steps)):  # warm-up
                one_step()
            start = time.perf_counter()
            for _ in range(steps):
                one_step()
            elapsed = time.perf_counter() - start
        log = (Path(tmp) / "Player-0.log").read_text()
    timings = re.findall(r"served \d+ steps: (.*)", log)
    return steps / elapsed, agents, timings[-1] if timings else "no host timings"


def main() -> None:
    """Runs every case and prints one block per case."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=2000)
    parser.add_argument("--cases", default=DEFAULT_CASES, help="LAUNCHER:NUM_AREAS,...")
    args = parser.parse_args()
    for case in args.cases.split(","):
        name, _, areas = case.partition(":")
        num_areas = int(areas or 1)
        env = make_direct(name, num_areas)
        slots = env.num_envs
        direct = bench_direct(env, args.steps)
        env.close()
        hosted, agents, host_timings = bench_hosted(REPO / "envs" / name, num_areas, args.steps)
        overhead_us = (1 / hosted - 1 / direct) * 1e6
        print(f"{name}, num_areas {num_areas} ({slots} agents), {args.steps} steps")
        print(f"  direct vector env    {direct:9.0f} steps/s ({direct * slots:.0f} agent-steps/s)")
        print(f"  via host + UnityEnv  {hosted:9.0f} steps/s ({hosted * agents:.0f} agent-steps/s)")
        print(
            f"  overhead per step    {overhead_us:9.0f} us ({overhead_us / slots:.1f} us per agent)"
        )
        print(f"  host timings: {host_timings}", flush=True)


if __name__ == "__main__":
    main()
