"""`mlagents-modelreg experiment GRID.yaml`: scenarios x methods x seeds, resumable, reported.

A grid file names scenarios of mlagents_modelreg.research.scenarios with their methods, seeds and
budgets::

    name: 3dball-reduced
    workers: 2            # runs at once (default 2)
    retries: 1            # a failed run is tried again this many times, resumed
    update_backend: mlagents   # the update path of every run, sources too (default: the
                               # configs', `fast`); the grids behind docs/results say mlagents
    scenarios:
      3dball:
        methods: [transfer, single]
        seeds: [0, 1, 2]
        source_steps: 60000      # default: the scenario's
        target_steps: 150000
        report_at: [60000, 120000]
        overrides: {detach_next_latent: true}   # hyperparameters of every target run
        source_overrides: {regularizer_weight: 1.0}   # and of every source run
        tag: detached            # appended to the method in the target run ids
        source_tag: actorq       # appended to "source" in the source run ids; required when
                                 # source_overrides set more than save_replay_buffer or
                                 # update_backend (sources trained otherwise)
        summary_freq: 12000      # default: the configs'
        alignment_pairs: 20000   # pairs a time_aligned target's `align` records (default: 10%
                                 # of the source's training steps, the paper's N)
        stop_after_episodes: 200 # default: the last report_at for the per-episode scenarios
        target_launcher: variants/slippery/3DBallHard   # default: envs/<target>
        source_launcher: variants/slippery/3DBall       # default: envs/<source>

Every run is a real mlagents-learn invocation of the shipped configs
(trainer_configs/<target>_<method>.yaml), on the scenario's launchers in envs/ or on variants
of them (a launcher of the same name under envs/, written with ``make_launcher --dir``). Each
target that needs a source loads its seed's and starts as soon as that source is done. Runs
go to ``RESULTS/<scenario>/<run id>``; a finished run (its final .onnx) is skipped, an
interrupted one resumed from its checkpoint. A failed run's log is kept and listed in
``RESULTS/failed.txt`` (until a later invocation runs it again). When all have ended, each
scenario is reported (mlagents_modelreg.research.report) into ``RESULTS/<scenario>/report``. A
results folder remembers its grid (``RESULTS/grid.yaml``) and refuses another. With ``--keep-runs
DIR`` each finished run is also kept, small enough to commit, in ``DIR/<scenario>/<run id>``,
and a results folder that lacks a kept run takes it from there instead of training it again
(mlagents_modelreg.research.kept_runs): a grid longer than one machine's life goes on elsewhere.
``--only PATTERN`` runs only the runs whose ids match (shell-style), so that a machine that
lives a few hours takes the runs it can finish; a selected target whose source is neither
finished nor selected is refused before anything starts.
"""

from __future__ import annotations

import dataclasses
import fnmatch
import functools
import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Optional

import attr
import yaml

from mlagents_modelreg.paths import CONFIG_DIR, ENV_DIR
from mlagents_modelreg.research.kept_runs import is_kept, keep_run, restore_run
from mlagents_modelreg.research.report import (
    CurveConflictError,
    UnreadableDataError,
    read_run,
    report,
    write_curve_file,
)
from mlagents_modelreg.research.run_folder import checkpoint_step, final_step
from mlagents_modelreg.research.run_resources import run_cost
from mlagents_modelreg.research.runs import (
    HELD,
    NOT_STARTED,
    STOPPED_BEFORE_START,
    RunResult,
    RunSpec,
    run_parallel,
)
from mlagents_modelreg.research.scenarios import (
    METHOD_MODES,
    METHODS_WITH_SOURCE,
    SCENARIOS,
    Scenario,
)
from mlagents_modelreg.runtime.children import RunsStoppedError
from mlagents_modelreg.runtime.folder_lock import GRID_LOCK, FolderHeldError, FolderLock, acquire
from mlagents_modelreg.trainers.episode_log import read_episode_returns
from mlagents_modelreg.trainers.settings import DQNModelRegSettings, SACModelRegSettings
from mlagents_modelreg.trainers.update_backend import UPDATE_BACKENDS

GRID_COPY = "grid.yaml"
#: The runs that failed after their retries, one per line: run id, tab, log path.
FAILED_FILE = "failed.txt"
_TOP_KEYS = {"name", "workers", "retries", "scenarios", "update_backend"}
_SCENARIO_KEYS = {
    "methods",
    "seeds",
    "source_steps",
    "target_steps",
    "report_at",
    "overrides",
    "source_overrides",
    "tag",
    "source_tag",
    "summary_freq",
    "alignment_pairs",
    "stop_after_episodes",
    "source_launcher",
    "target_launcher",
}
_SETTINGS = {"sac_modelreg": SACModelRegSettings, "dqn_modelreg": DQNModelRegSettings}
# source_overrides that change nothing a source learns (what is saved, and which of two
# equivalent update paths runs): such sources keep the scenario's own run ids.
_SOURCE_BOOKKEEPING_KEYS = frozenset({"save_replay_buffer", "update_backend"})


class GridError(Exception):
    """A grid file that cannot be run; the message names its file and line."""


@dataclass(frozen=True)
class ScenarioPlan:
    """One scenario of a grid, its defaults filled in."""

    name: str
    scenario: Scenario
    methods: tuple[str, ...]
    seeds: tuple[int, ...]
    source_steps: int
    target_steps: int
    report_at: tuple[int, ...]
    overrides: dict[str, Any]
    source_overrides: dict[str, Any] = dataclasses.field(default_factory=dict)
    tag: str = ""
    source_tag: str = ""
    summary_freq: Optional[int] = None
    alignment_pairs: Optional[int] = None
    stop_after_episodes: Optional[int] = None
    source_launcher: Optional[str] = None
    target_launcher: Optional[str] = None

    @property
    def episodes_to_stop_after(self) -> Optional[int]:
        """Episodes after which runs stop: as set, else the last report point when by episode."""
        if self.stop_after_episodes is not None:
            return self.stop_after_episodes or None
        return max(self.report_at) if self.scenario.by_episode else None


@dataclass(frozen=True)
class Grid:
    """A parsed grid file."""

    name: str
    workers: int
    retries: int
    scenarios: tuple[ScenarioPlan, ...]
    text: str


def _where(path: Path, node: yaml.Node) -> str:
    return f"{path}:{node.start_mark.line + 1}"


def _mapping(path: Path, node: yaml.Node, what: str) -> dict[str, tuple[yaml.Node, yaml.Node]]:
    if not isinstance(node, yaml.MappingNode):
        raise GridError(f"{_where(path, node)}: {what}: expected a mapping, got {node.tag}")
    return {str(key.value): (key, value) for key, value in node.value}


#: The tags of plain YAML values (what yaml.safe_load builds); any other tag is refused.
_PLAIN_TAG = "tag:yaml.org,2002:"


def _refuse_tags(path: Path, node: yaml.Node) -> None:
    """Refuses a node with a tag other than a plain value's (`!!python/...`, `!custom`).

    Raises:
        GridError: Naming the file, line and tag.
    """
    tag = str(node.tag)
    if not tag.startswith(_PLAIN_TAG) or tag.startswith(f"{_PLAIN_TAG}python/"):
        raise GridError(
            f"{_where(path, node)}: expected plain YAML values (numbers, strings, lists,"
            f" mappings), got a value tagged {tag!r}; a grid file never makes objects"
        )
    if isinstance(node, yaml.MappingNode):
        for key, value in node.value:
            _refuse_tags(path, key)
            _refuse_tags(path, value)
    elif isinstance(node, yaml.SequenceNode):
        for item in node.value:
            _refuse_tags(path, item)


def _value(node: yaml.Node) -> Any:
    return yaml.safe_load(yaml.serialize(node))


def _int_list(path: Path, node: yaml.Node, what: str) -> tuple[int, ...]:
    value = _value(node)
    if (
        not isinstance(value, list)
        or not value
        or any(not isinstance(v, int) or isinstance(v, bool) or v < 0 for v in value)
    ):
        raise GridError(
            f"{_where(path, node)}: {what}: expected a list of integers >= 0, got {value!r}"
        )
    return tuple(value)


def _positive(path: Path, node: yaml.Node, what: str, minimum: int = 1) -> int:
    value = _value(node)
    if not isinstance(value, int) or isinstance(value, bool) or value < minimum:
        raise GridError(
            f"{_where(path, node)}: {what}: expected an integer >= {minimum}, got {value!r}"
        )
    return value


def _tag(path: Path, node: yaml.Node, what: str) -> str:
    value = _value(node)
    if not isinstance(value, str) or not value.isalnum():
        raise GridError(
            f"{_where(path, node)}: {what}: expected letters and digits (appended to the run "
            f"ids, e.g. 'detached'), got {value!r}"
        )
    return value


def _launcher(path: Path, node: yaml.Node, what: str, behavior: str) -> str:
    """A launcher variant under envs/ that serves `behavior` (its file name is the behaviour's)."""
    value = _value(node)
    launcher = ENV_DIR / str(value)
    if (
        not isinstance(value, str)
        or Path(value).is_absolute()
        or ".." in Path(value).parts
        or Path(value).name != behavior
        or not launcher.is_file()
        or not os.access(launcher, os.X_OK)
    ):
        raise GridError(
            f"{_where(path, node)}: {what}: expected the path under envs/ of an executable "
            f"launcher named {behavior!r} (e.g. 'variants/<name>/{behavior}', written by "
            f"make_launcher --dir), got {value!r}"
        )
    return value


def _trainer_type(config: str) -> str:
    data = yaml.safe_load((CONFIG_DIR / config).read_text())
    (settings,) = data["behaviors"].values()
    return str(settings["trainer_type"])


def _check_overrides(
    path: Path, node: yaml.Node, name: str, plan_configs: list[str], field: str = "overrides"
) -> dict:
    overrides = _value(node)
    if not isinstance(overrides, dict):
        raise GridError(f"{_where(path, node)}: scenarios.{name}.{field}: expected a mapping")
    for config in plan_configs:
        settings = _SETTINGS.get(_trainer_type(config))
        known = {f.name for f in attr.fields(settings)} if settings else set()
        for key in overrides:
            if key not in known:
                raise GridError(
                    f"{_where(path, node)}: scenarios.{name}.{field}: expected hyperparameters "
                    f"of {config}, got unknown key {key!r}"
                )
    return dict(overrides)


def _scenario(path: Path, key: yaml.Node, node: yaml.Node) -> ScenarioPlan:
    name = str(key.value)
    if name not in SCENARIOS:
        raise GridError(
            f"{_where(path, key)}: scenarios: expected one of {sorted(SCENARIOS)}, got {name!r}"
        )
    scenario = SCENARIOS[name]
    fields = _mapping(path, node, f"scenarios.{name}")
    for field, (field_key, _) in fields.items():
        if field not in _SCENARIO_KEYS:
            raise GridError(
                f"{_where(path, field_key)}: scenarios.{name}: expected keys from "
                f"{sorted(_SCENARIO_KEYS)}, got {field!r}"
            )
    if "methods" not in fields or "seeds" not in fields:
        raise GridError(f"{_where(path, node)}: scenarios.{name}: expected methods and seeds")
    methods_node = fields["methods"][1]
    methods = _value(methods_node)
    if not isinstance(methods, list) or not methods or any(m not in METHOD_MODES for m in methods):
        raise GridError(
            f"{_where(path, methods_node)}: scenarios.{name}.methods: expected a list from "
            f"{list(METHOD_MODES)}, got {methods!r}"
        )
    target_prefix = scenario.target_config or scenario.target
    configs = [f"{target_prefix}_{method}.yaml" for method in methods]
    missing = [c for c in configs if not (CONFIG_DIR / c).is_file()]
    if missing:
        raise GridError(
            f"{_where(path, methods_node)}: scenarios.{name}.methods: no config {missing}"
        )

    def optional(field: str, default: Any, parse: Callable[[yaml.Node], Any]) -> Any:
        return parse(fields[field][1]) if field in fields else default

    if "source_overrides" in fields and "source_tag" not in fields:
        overrides_node = fields["source_overrides"][1]
        given = _value(overrides_node)
        learned = sorted(set(given) - _SOURCE_BOOKKEEPING_KEYS) if isinstance(given, dict) else []
        if learned:
            raise GridError(
                f"{_where(path, overrides_node)}: scenarios.{name}.source_overrides: expected "
                f"a source_tag with {learned} (sources trained otherwise need run ids of their "
                "own, else a finished or kept source of the scenario's own is taken for them), "
                "got no source_tag"
            )
    if "alignment_pairs" in fields:
        pairs_key = fields["alignment_pairs"][0]
        aligned = [m for m in methods if m.startswith("time_aligned")]
        if not aligned:
            raise GridError(
                f"{_where(path, pairs_key)}: scenarios.{name}.alignment_pairs: expected a "
                f"time_aligned or time_aligned_reuse method, got {methods}"
            )
        if "tag" not in fields:
            raise GridError(
                f"{_where(path, pairs_key)}: scenarios.{name}.alignment_pairs: expected with a "
                "tag (targets fitted to other pairs need run ids and curve files of their own), "
                "got no tag"
            )
    for launcher_key in ("source_launcher", "target_launcher"):
        if launcher_key in fields and "tag" not in fields:
            raise GridError(
                f"{_where(path, fields[launcher_key][0])}: scenarios.{name}.{launcher_key}: "
                "expected with a tag (so that the variant's run ids and curve files differ "
                "from the scenario's own), got no tag"
            )
    return ScenarioPlan(
        name=name,
        scenario=scenario,
        methods=tuple(methods),
        seeds=_int_list(path, fields["seeds"][1], f"scenarios.{name}.seeds"),
        source_steps=optional(
            "source_steps",
            scenario.source_steps,
            lambda n: _positive(path, n, f"scenarios.{name}.source_steps"),
        ),
        target_steps=optional(
            "target_steps",
            scenario.target_steps,
            lambda n: _positive(path, n, f"scenarios.{name}.target_steps"),
        ),
        report_at=optional(
            "report_at",
            scenario.report_at,
            lambda n: _int_list(path, n, f"scenarios.{name}.report_at"),
        ),
        overrides=optional("overrides", {}, lambda n: _check_overrides(path, n, name, configs)),
        tag=optional("tag", "", lambda n: _tag(path, n, f"scenarios.{name}.tag")),
        source_tag=optional(
            "source_tag", "", lambda n: _tag(path, n, f"scenarios.{name}.source_tag")
        ),
        summary_freq=optional(
            "summary_freq", None, lambda n: _positive(path, n, f"scenarios.{name}.summary_freq")
        ),
        alignment_pairs=optional(
            "alignment_pairs",
            None,
            lambda n: _positive(path, n, f"scenarios.{name}.alignment_pairs"),
        ),
        stop_after_episodes=optional(
            "stop_after_episodes",
            None,
            lambda n: _positive(path, n, f"scenarios.{name}.stop_after_episodes", 0),
        ),
        source_launcher=optional(
            "source_launcher",
            None,
            lambda n: _launcher(path, n, f"scenarios.{name}.source_launcher", scenario.source),
        ),
        target_launcher=optional(
            "target_launcher",
            None,
            lambda n: _launcher(path, n, f"scenarios.{name}.target_launcher", scenario.target),
        ),
        source_overrides=optional(
            "source_overrides",
            {},
            lambda n: _check_overrides(
                path,
                n,
                name,
                [f"{scenario.source_config or scenario.source}.yaml"],
                "source_overrides",
            ),
        ),
    )


def load_grid(path: Path) -> Grid:
    """Reads and checks a grid file.

    Raises:
        GridError: The file is missing, not YAML, or names an unknown scenario, method, key or
            hyperparameter; the message gives the file and line.
    """
    try:
        text = path.read_text()
        root = yaml.compose(text)
    except OSError as error:
        raise GridError(f"{path}: cannot read the grid: {error}") from error
    except yaml.YAMLError as error:
        raise GridError(f"{path}: not YAML: {error}") from error
    if root is None:
        raise GridError(f"{path}: empty grid")
    _refuse_tags(path, root)
    top = _mapping(path, root, "the grid")
    for key, (key_node, _) in top.items():
        if key not in _TOP_KEYS:
            raise GridError(
                f"{_where(path, key_node)}: expected keys from {sorted(_TOP_KEYS)}, got {key!r}"
            )
    if "name" not in top or "scenarios" not in top:
        raise GridError(f"{path}:1: expected a name and scenarios")
    name = _value(top["name"][1])
    if not isinstance(name, str) or not name:
        raise GridError(f"{_where(path, top['name'][1])}: name: expected a string, got {name!r}")
    scenarios_node = top["scenarios"][1]
    plans = tuple(
        _scenario(path, key, node)
        for key, node in _mapping(path, scenarios_node, "scenarios").values()
    )
    if not plans:
        raise GridError(f"{_where(path, scenarios_node)}: scenarios: expected at least one")
    workers = _positive(path, top["workers"][1], "workers") if "workers" in top else 2
    retries = _positive(path, top["retries"][1], "retries", 0) if "retries" in top else 1
    if "update_backend" in top:
        plans = tuple(
            _with_update_backend(plan, _update_backend(path, top["update_backend"][1]))
            for plan in plans
        )
    return Grid(name, workers, retries, plans, text)


def _update_backend(path: Path, node: yaml.Node) -> str:
    backend = _value(node)
    if backend not in UPDATE_BACKENDS:
        raise GridError(
            f"{_where(path, node)}: update_backend: expected one of {UPDATE_BACKENDS}, "
            f"got {backend!r}"
        )
    return str(backend)


def _with_update_backend(plan: ScenarioPlan, backend: str) -> ScenarioPlan:
    """The plan with `update_backend` in its sources' and targets' hyperparameters.

    A scenario's own `overrides` / `source_overrides` of the key win.
    """
    return dataclasses.replace(
        plan,
        overrides={"update_backend": backend, **plan.overrides},
        source_overrides={"update_backend": backend, **plan.source_overrides},
    )


def _source_run_id(plan: ScenarioPlan, seed: int) -> str:
    """A source's run id: with `source_tag`, else with the tag on a launcher variant."""
    tag = plan.source_tag or (plan.tag if plan.source_launcher else "")
    return f"{plan.scenario.source}-source{tag}-s{seed}"


def plan_runs(plan: ScenarioPlan) -> tuple[list[RunSpec], list[RunSpec]]:
    """The source runs and the target runs of one scenario."""
    scenario = plan.scenario
    stop_after = plan.episodes_to_stop_after
    needs_source = {m for m in plan.methods if m.startswith(METHODS_WITH_SOURCE)}
    sources = [
        RunSpec(
            f"{scenario.source_config or scenario.source}.yaml",
            scenario.source,
            _source_run_id(plan, seed),
            plan.source_steps,
            seed,
            summary_freq=plan.summary_freq,
            stop_after_episodes=stop_after,
            overrides=plan.source_overrides or None,
            launcher=plan.source_launcher,
        )
        for seed in plan.seeds
        if needs_source
    ]
    targets = [
        RunSpec(
            f"{scenario.target_config or scenario.target}_{method}.yaml",
            scenario.target,
            f"{scenario.target}-{method}{plan.tag}-s{seed}",
            plan.target_steps,
            seed,
            transfer_from=_source_run_id(plan, seed),
            summary_freq=plan.summary_freq,
            stop_after_episodes=stop_after,
            overrides=plan.overrides or None,
            after=_source_run_id(plan, seed) if method in needs_source else None,
            launcher=plan.target_launcher,
        )
        for seed in plan.seeds
        for method in plan.methods
    ]
    return sources, targets


def _is_time_aligned(spec: RunSpec) -> bool:
    return spec.config.endswith(("_time_aligned.yaml", "_time_aligned_reuse.yaml"))


def alignment_file(folder: Path, spec: RunSpec, pairs: Optional[int] = None) -> Path:
    """Where a time_aligned target's pairs are kept: in its source run's folder.

    Pairs of a number other than the default (`alignment_pairs`) get a file of their own.
    """
    count = "" if pairs is None else f"-{pairs}pairs"
    return folder / (spec.transfer_from or "") / f"alignment-{spec.env}{count}.npz"


def _with_alignment_files(
    folder: Path, targets: list[RunSpec], pairs: Optional[int] = None
) -> list[RunSpec]:
    """The targets, each time_aligned one pointed at its alignment file (an absolute path).

    An `alignment_data` given in the grid's overrides is kept as it is.
    """
    return [
        dataclasses.replace(
            spec,
            overrides={
                "alignment_data": str(alignment_file(folder, spec, pairs).resolve()),
                **(spec.overrides or {}),
            },
        )
        if _is_time_aligned(spec)
        else spec
        for spec in targets
    ]


def _prepare_alignment(
    plan: ScenarioPlan,
    folder: Path,
    sources: list[RunSpec],
    spec: RunSpec,
    print_line: Callable[[str], None],
) -> None:
    """Writes the alignment file of a time_aligned target about to start, from its source.

    Called just before the target starts, that is after its source succeeded (a target of a
    failed source does not start). Only a finished source (see :func:`finished`) is used: if
    it is not, or the collection fails, this is reported, the target gets no file and fails
    naming the missing file, and the grid goes on. A target that already started (it has a
    checkpoint) pre-trained already and needs none.
    """
    if not _is_time_aligned(spec):
        return
    from mlagents_modelreg.research.alignment_rollouts import write_alignment

    path = Path(str((spec.overrides or {})["alignment_data"]))
    source = folder / (spec.transfer_from or "")
    started = (folder / spec.run_id / spec.env / "checkpoint.pt").is_file()
    if path.is_file() or started or finished(folder, spec):
        return
    source_spec = next((s for s in sources if s.run_id == spec.transfer_from), None)
    if source_spec is None or not finished(folder, source_spec):
        print_line(f"{spec.run_id}: no alignment file (its source {source.name} did not finish)")
        return
    try:
        lines = write_alignment(
            str(source),
            source_env=str(ENV_DIR / (plan.source_launcher or plan.scenario.source)),
            target_env=str(ENV_DIR / (plan.target_launcher or plan.scenario.target)),
            out=path,
            pairs=plan.alignment_pairs,
            seed=spec.seed,
        )
    except Exception as error:  # one failed collection must not stop the grid
        print_line(f"{spec.run_id}: no alignment file ({type(error).__name__}: {error})")
        return
    print_line(f"{spec.run_id}: " + lines.replace("\n", "; "))


def finished(results_dir: Path, spec: RunSpec) -> bool:
    """Whether a run ended at its budget, not by an interruption.

    mlagents-learn writes the final .onnx beside the behaviour folder when a run ends, also
    when it is interrupted (Ctrl-C, SIGTERM), so the .onnx alone does not say the run is
    done: its final step must have reached max_steps (run_logs/training_status.json), or its
    episode log the episodes it stops after. An interrupted run is resumed instead.
    """
    run_dir = results_dir / spec.run_id
    if not (run_dir / f"{spec.env}.onnx").is_file():
        return False
    if spec.stop_after_episodes is not None:
        episodes = len(read_episode_returns(str(run_dir / spec.env)))
        if episodes >= spec.stop_after_episodes:
            return True
    steps = final_step(run_dir, spec.env)
    if steps is None:
        return True  # no status to check (a run from elsewhere): trust the .onnx
    return steps >= spec.max_steps


class Progress:
    """Runs done, running and failed, and the time left, on the console."""

    def __init__(self, total: int, workers: int, print_line: Callable[[str], None]) -> None:
        """Counts `total` runs, `workers` at a time."""
        self.total, self.workers, self.print_line = total, workers, print_line
        self.done = self.failed = 0
        self.durations: list[float] = []

    def skipped(self, count: int) -> None:
        """Runs finished before this invocation."""
        self.done += count

    def ended(self, result: RunResult, final: bool) -> None:
        """One run ended (final: no retry follows)."""
        ok = result.returncode == 0
        if ok or final:
            self.done += 1
            self.failed += 0 if ok else 1
        if result.returncode != NOT_STARTED:
            self.durations.append(result.wall_seconds)
        left = self.total - self.done
        mean = sum(self.durations) / len(self.durations) if self.durations else 0.0
        eta = mean * left / self.workers
        if ok:
            status = "ok"
        elif result.returncode == NOT_STARTED:
            status = f"not started, {result.spec.after} failed"
        elif result.returncode == HELD:
            status = f"NOT STARTED, {result.note}"
        else:
            status = f"FAILED ({result.log_path})"
        status += "" if ok or final else ", retrying"
        cost = _cost_of(result) if ok else None
        self.print_line(
            f"[{self.done}/{self.total} done, {self.failed} failed] {result.spec.run_id}: "
            f"{status}, {result.wall_seconds:.0f} s{'' if cost is None else ', ' + cost}; "
            f"about {eta / 60:.0f} min left"
        )


def _cost_of(result: RunResult) -> Optional[str]:
    """'31.2 steps/s (...), peak memory 3.10 GiB (...)' of a finished run, None if unrecorded."""
    try:
        resources = run_cost(result.run_dir / result.spec.env)
    except Exception:  # a line on the console must not fail the grid
        return None
    return None if resources is None else resources.describe()


def _run_with_retries(
    specs: list[RunSpec],
    results_dir: Path,
    grid: Grid,
    port: int,
    progress: Progress,
    ray_address: Optional[str] = None,
    on_finished: Optional[Callable[[RunSpec], None]] = None,
    before_start: Optional[Callable[[RunSpec], None]] = None,
) -> list[RunResult]:
    """Runs the unfinished specs, retrying failures; calls on_finished as each one succeeds.

    A spec waits for its unfinished `after` run (see
    :class:`mlagents_modelreg.research.runs.Schedule`);
    before_start is called with each spec just before it starts.
    """

    attempts: dict[str, int] = {}  # starts of each run; a run not started uses up none
    given_up: set[str] = set()  # failed runs that get no retry

    def is_final(result: RunResult) -> bool:
        """Whether a failed result gets no retry: its run, or the run it waits for, is out."""
        if result.returncode == NOT_STARTED:
            return result.spec.after in given_up
        if result.returncode == HELD:  # another process trains it: no retry would start it
            return True
        return attempts[result.spec.run_id] > grid.retries

    def ended(result: RunResult) -> None:
        # Called for the run a not-started one waits for before that one (runs.Schedule).
        if result.returncode != NOT_STARTED:
            attempts[result.spec.run_id] = attempts.get(result.spec.run_id, 0) + 1
        final = result.returncode == 0 or is_final(result)
        if result.returncode != 0 and final:
            given_up.add(result.spec.run_id)
        progress.ended(result, final)
        if on_finished is not None and result.returncode == 0:
            try:
                on_finished(result.spec)
            except Exception as error:  # one failed copy must not stop the grid
                progress.print_line(
                    f"{result.spec.run_id}: curve or kept copy not written ({error}); the"
                    " scenario's end writes the curve again, the next invocation the copy"
                )

    todo = [s for s in specs if not finished(results_dir, s)]
    progress.skipped(len(specs) - len(todo))
    failed: list[RunResult] = []
    runner: Callable[..., list[RunResult]] = run_parallel
    if ray_address is not None:
        from mlagents_modelreg.research.ray_runs import run_parallel_on_ray

        runner = functools.partial(run_parallel_on_ray, address=ray_address)
    # Each pass starts at least the runs that wait for none, so attempts grow and this ends.
    while todo:
        todo = [
            dataclasses.replace(
                s, resume=(results_dir / s.run_id / s.env / "checkpoint.pt").is_file()
            )
            for s in todo
        ]
        results = runner(
            todo,
            results_dir=results_dir,
            base_port=port,
            workers=grid.workers,
            on_done=ended,
            before_start=before_start,
        )
        unsuccessful = [r for r in results if r.returncode != 0]
        failed += [r for r in unsuccessful if is_final(r)]
        todo = [r.spec for r in unsuccessful if not is_final(r)]
    return failed


def export_curves(
    folder: Path,
    specs: list[RunSpec],
    curves_dir: Path,
    by_episode: bool,
    print_line: Callable[[str], None] = print,
) -> None:
    """Writes the curve of every finished run of `specs` to `curves_dir/<run id>.csv`.

    A file there that holds another run's curve of the same id is left as it is, and
    `print_line` says so (report.write_curve_file).
    """
    for spec in specs:
        _export_one(folder, curves_dir, by_episode, spec, print_line)


def _export_one(
    folder: Path,
    curves_dir: Path,
    by_episode: bool,
    spec: RunSpec,
    print_line: Callable[[str], None],
) -> None:
    if finished(folder, spec):
        for curve in read_run(folder / spec.run_id, by_episode=by_episode):
            name = curve.run_id.replace("/", "-")
            try:
                write_curve_file(curves_dir / f"{name}.csv", curve, by_episode=by_episode)
            except CurveConflictError as conflict:
                print_line(f"curve not written: {conflict}")


def _printed_once(print_line: Callable[[str], None]) -> Callable[[str], None]:
    """`print_line` that leaves out a line it printed before."""
    printed: set[str] = set()

    def print_new(line: str) -> None:
        if line not in printed:
            printed.add(line)
            print_line(line)

    return print_new


def _run_finished(
    folder: Path,
    curves_dir: Optional[Path],
    by_episode: bool,
    keep_dir: Optional[Path],
    source_ids: set[str],
    print_line: Callable[[str], None],
    spec: RunSpec,
) -> None:
    """What a grid does as each run finishes: export its curve, keep it."""
    if curves_dir is not None:
        _export_one(folder, curves_dir, by_episode, spec, print_line)
    if keep_dir is not None and finished(folder, spec):
        kept = keep_run(folder / spec.run_id, keep_dir, is_source=spec.run_id in source_ids)
        print_line(f"{spec.run_id}: kept in {kept}")


def _take_kept_runs(
    folder: Path,
    specs: list[RunSpec],
    source_ids: set[str],
    keep_dir: Path,
    print_line: Callable[[str], None],
) -> None:
    """Restores the kept runs this folder lacks; keeps the finished ones not kept yet."""
    for spec in specs:
        if restore_run(keep_dir, spec.run_id, folder):
            print_line(f"{spec.run_id}: taken from {keep_dir / spec.run_id} (finished before)")
        elif finished(folder, spec) and not is_kept(keep_dir, spec.run_id):
            kept = keep_run(folder / spec.run_id, keep_dir, is_source=spec.run_id in source_ids)
            print_line(f"{spec.run_id}: kept in {kept}")


def _select(
    planned: list[tuple[ScenarioPlan, list[RunSpec], list[RunSpec]]],
    only: Sequence[str],
    results_dir: Path,
) -> list[tuple[ScenarioPlan, list[RunSpec], list[RunSpec]]]:
    """The runs of `planned` whose ids match a pattern of `only`, checked.

    Raises:
        GridError: A pattern matches no run of the grid, or a selected run waits for a source
            that is neither finished nor selected.
    """
    every = [spec.run_id for _, sources, targets in planned for spec in sources + targets]
    for pattern in only:
        if not any(fnmatch.fnmatchcase(run_id, pattern) for run_id in every):
            raise GridError(
                f"--only: expected a pattern matching run ids of this grid ({', '.join(every)}),"
                f" got {pattern!r}"
            )

    def chosen(spec: RunSpec) -> bool:
        return any(fnmatch.fnmatchcase(spec.run_id, pattern) for pattern in only)

    selected = []
    for plan, sources, targets in planned:
        picked_sources = [s for s in sources if chosen(s)]
        picked_targets = [t for t in targets if chosen(t)]
        folder = results_dir / plan.name
        ready = {s.run_id for s in sources if finished(folder, s) or chosen(s)}
        for target in picked_targets:
            if target.after in ready or target.after is None or finished(folder, target):
                continue
            raise GridError(
                f"--only: {target.run_id} needs its source {target.after}, which is neither"
                f" finished in {folder} (nor kept in --keep-runs) nor selected; expected it"
                " among the patterns too"
            )
        selected.append((plan, picked_sources, picked_targets))
    return selected


def check_folder_holds(results_dir: Path, grid: Grid) -> None:
    """Refuses a results folder that holds the runs of another grid (its ``grid.yaml``).

    Raises:
        GridError: The folder's grid copy names another grid, or none.
    """
    copy = results_dir / GRID_COPY
    if not copy.is_file():
        return
    loaded = yaml.safe_load(copy.read_text())
    other = loaded.get("name") if isinstance(loaded, dict) else None
    if other != grid.name:
        raise GridError(
            f"{results_dir}: holds the runs of grid {other!r}, not {grid.name!r} ({copy}); "
            "give this grid its own results folder"
        )


def _claim(results_dir: Path, grid: Grid, print_line: Callable[[str], None]) -> FolderLock:
    """Holds the results folder for this process (mlagents_modelreg.runtime.folder_lock), for
    `grid`.

    Raises:
        GridError: Another live process holds the folder, or it holds another grid.
    """
    try:
        check_folder_holds(results_dir, grid)
        results_dir.mkdir(parents=True, exist_ok=True)
        lock = acquire(results_dir, GRID_LOCK, warn=print_line)
    except FolderHeldError as error:
        raise GridError(
            f"{error}; two grids on one results folder would train each run twice"
        ) from None
    except OSError as error:  # a file, or a folder this user cannot write
        raise GridError(
            f"--results-dir: expected a folder this user can write, got {results_dir}"
            f" ({error.strerror or error}: {error.filename or results_dir})"
        ) from None
    try:
        (results_dir / GRID_COPY).write_text(grid.text)
    except BaseException:
        lock.release()
        raise
    return lock


def run_grid(
    grid: Grid,
    results_dir: Path,
    *,
    base_port: int = 5600,
    print_line: Callable[[str], None] = print,
    run_reports: bool = True,
    ray_address: Optional[str] = None,
    curves_dir: Optional[Path] = None,
    keep_runs: Optional[Path] = None,
    only: Optional[Sequence[str]] = None,
) -> list[RunResult]:
    """Runs every scenario of a grid; returns the runs that failed after their retries.

    Args:
        grid: The parsed grid.
        results_dir: Where its runs go.
        base_port: --base-port of the first run (scenarios 1000 apart).
        print_line: Where progress goes.
        run_reports: Report each scenario at the end.
        ray_address: Run each run as a Ray task on this cluster ("local": a Ray instance
            started on this machine); None runs them here (mlagents_modelreg.research.runs).
        curves_dir: Also write each finished run's curve here as `<run id>.csv` (small
            enough to commit; `mlagents-modelreg report` reads such files).
        keep_runs: Keep each finished run in `keep_runs/<scenario>/<run id>` (small enough
            to commit) and take from there the finished runs the results folder lacks
            (mlagents_modelreg.research.kept_runs).
        only: Run only the runs whose ids match one of these shell-style patterns (all when
            None); the curves exported still cover every finished run of its scenarios, and
            the report every run folder with a curve.

    Raises:
        GridError: The folder holds another grid, another live process holds it
            (``grid.lock``), or `only` selects no run or a target without its source: raised
            before any run starts. Or, after the runs, a scenario's report was refused: a
            file of its runs cannot be read (the report is strict; the warnings name them).
        RunsStoppedError: A stop came (SIGTERM or Ctrl-C, mlagents_modelreg.runtime.children): the
            runs that were running saved and ended, no other started.
    """
    lock = _claim(results_dir, grid, print_line)
    disconnect: Optional[Callable[[], None]] = None
    try:
        if ray_address is not None:
            from mlagents_modelreg.research.ray_runs import connect

            disconnect = connect(ray_address)
        return _run_scenarios(
            grid,
            results_dir,
            base_port,
            print_line,
            run_reports,
            ray_address,
            curves_dir,
            keep_runs,
            only,
        )
    finally:
        if disconnect is not None:
            disconnect()
        lock.release()


def _run_scenarios(
    grid: Grid,
    results_dir: Path,
    base_port: int,
    print_line: Callable[[str], None],
    run_reports: bool,
    ray_address: Optional[str],
    curves_dir: Optional[Path],
    keep_runs: Optional[Path],
    only: Optional[Sequence[str]],
) -> list[RunResult]:
    planned = [(plan, *plan_runs(plan)) for plan in grid.scenarios]
    source_ids = {spec.run_id for _, sources, _ in planned for spec in sources}
    if keep_runs is not None:  # before --only looks at what is finished
        for plan, sources, targets in planned:
            (results_dir / plan.name).mkdir(parents=True, exist_ok=True)
            _take_kept_runs(
                results_dir / plan.name,
                sources + targets,
                source_ids,
                keep_runs / plan.name,
                print_line,
            )
    all_planned = planned
    if only is not None:
        planned = _select(planned, only, results_dir)
    total = sum(len(sources) + len(targets) for _, sources, targets in planned)
    progress = Progress(total, grid.workers, print_line)
    chosen = "" if only is None else f" (--only {' '.join(only)})"
    print_line(
        f"grid {grid.name!r}: {total} runs{chosen}, {grid.workers} at a time, in {results_dir}"
    )
    failures: list[RunResult] = []
    for index, ((plan, every_source, every_target), (_, sources, targets)) in enumerate(
        zip(all_planned, planned, strict=True)
    ):
        folder = results_dir / plan.name
        port = base_port + 1000 * index
        keep_dir = keep_runs / plan.name if keep_runs is not None else None
        # Each run's curve (and kept copy) as soon as it finishes: a grid stopped half-way
        # keeps them.
        # A curve not written is said once, though both export as each run ends and at the end.
        print_once = _printed_once(print_line)
        on_finished = functools.partial(
            _run_finished,
            folder,
            curves_dir,
            plan.scenario.by_episode,
            keep_dir,
            source_ids,
            print_once,
        )
        targets = _with_alignment_files(folder, targets, plan.alignment_pairs)
        # One pool for sources and targets: a target starts once its own source is done.
        prepare = functools.partial(
            _prepare_alignment, plan, folder, every_source, print_line=print_line
        )
        failures += _run_with_retries(
            sources + targets, folder, grid, port, progress, ray_address, on_finished, prepare
        )
        if curves_dir is not None:  # every finished run, restored ones too
            every_run = every_source + every_target
            export_curves(folder, every_run, curves_dir, plan.scenario.by_episode, print_once)
    _record_failures(results_dir, all_planned, planned, failures)
    if run_reports:
        _report_scenarios(all_planned, results_dir, print_line)
    return failures


def _report_scenarios(
    planned: list[tuple[ScenarioPlan, list[RunSpec], list[RunSpec]]],
    results_dir: Path,
    print_line: Callable[[str], None],
) -> None:
    """Reports each scenario, strictly: a run file that cannot be read stops its report.

    Raises:
        GridError: A scenario's report was refused (its warnings were printed first).
    """
    refused = []
    for plan, _, _ in planned:
        folder = results_dir / plan.name
        try:
            paths = report(
                folder,
                folder / "report",
                plan.report_at,
                by_episode=plan.scenario.by_episode,
                warn=print_line,
                strict=True,
            )
        except FileNotFoundError as error:
            print_line(f"{plan.name}: no report ({error})")
            continue
        except UnreadableDataError as error:
            print_line(f"{plan.name}: no report ({error})")
            refused.append(plan.name)
            continue
        print_line(f"{plan.name}: report in {paths[1]}")
    if refused:
        raise GridError(
            f"report of {', '.join(refused)} refused: files of its runs cannot be read (named"
            " above); `mlagents-modelreg report FOLDER` without --strict writes one from the"
            " runs it can read"
        )


def _record_failures(
    results_dir: Path,
    all_planned: list[tuple[ScenarioPlan, list[RunSpec], list[RunSpec]]],
    planned: list[tuple[ScenarioPlan, list[RunSpec], list[RunSpec]]],
    failures: list[RunResult],
) -> None:
    """Writes ``failed.txt``: this invocation's failures, and the earlier ones it did not run.

    An earlier failure stays listed while its run was not selected this time (``--only``) and
    has not finished since; a run this invocation ran is listed only if it failed again.
    """
    path = results_dir / FAILED_FILE
    selected = {spec.run_id for _, sources, targets in planned for spec in sources + targets}
    unfinished = {
        spec.run_id
        for plan, sources, targets in all_planned
        for spec in sources + targets
        if not finished(results_dir / plan.name, spec)
    }
    kept = [
        (run_id, log)
        for run_id, log in read_failed(results_dir)
        if run_id not in selected and run_id in unfinished
    ]
    kept += [(r.spec.run_id, str(r.log_path)) for r in failures]
    path.write_text("".join(f"{run_id}\t{log}\n" for run_id, log in kept))


def read_failed(results_dir: Path) -> list[tuple[str, str]]:
    """(run id, log path) of each run a results folder's ``failed.txt`` lists (none: [])."""
    path = results_dir / FAILED_FILE
    if not path.is_file():
        return []
    rows = []
    for line in path.read_text().splitlines():
        run_id, _, log = line.strip().partition("\t")
        if run_id:
            rows.append((run_id, log))
    return rows


def default_results_dir(grid: Grid) -> Path:
    """Where a grid's runs go unless told: results/grids/<name>."""
    return Path("results") / "grids" / grid.name


def describe(grid: Grid) -> str:
    """One line per scenario: methods x seeds and budgets."""
    return "\n".join(
        f"{p.name}: {', '.join(p.methods)} x seeds {list(p.seeds)}; source {p.source_steps}, "
        f"target {p.target_steps} steps"
        for p in grid.scenarios
    )


def stopped_line(stopped: RunsStoppedError) -> str:
    """The one line a stopped grid ends with: which runs saved at which step, how to go on."""
    saved, unsaved = [], []
    for result in stopped.results:
        if result.returncode in (HELD, NOT_STARTED, STOPPED_BEFORE_START):
            continue
        behavior = result.spec.env
        step = final_step(result.run_dir, behavior) if result.returncode == 0 else None
        if step is not None:
            saved.append(f"{result.spec.run_id} at step {step}")
            continue
        last = checkpoint_step(result.run_dir, behavior)
        unsaved.append(
            f"{result.spec.run_id} (exit status {result.returncode}, "
            + (f"last checkpoint at step {last}" if last is not None else "no checkpoint")
            + f"; {result.log_path})"
        )
    parts = [f"saved {', '.join(saved)}"] if saved else ["no run was training"]
    if unsaved:
        parts.append(f"NOT saved: {', '.join(unsaved)}")
    return (
        f"stopped by {stopped.reason}: {'; '.join(parts)}; run the same command again to go on"
        " (saved runs resume from their step, finished ones are skipped)"
    )
