"""User errors end mlagents-learn and experiment with one line naming the cause, no traceback."""

from __future__ import annotations

import errno
import subprocess
from pathlib import Path

import pytest
import torch
import yaml
from mlagents.trainers.cli_utils import load_config
from mlagents.trainers.exception import TrainerConfigError
from mlagents_learn_helpers import REPO, mlagents_learn, tiny_config

from mlagents_modelreg import cli
from mlagents_modelreg.runtime.error_report import describe
from mlagents_modelreg.runtime.torch_device import check_torch_device

BALL = REPO / "envs" / "3DBall"
NO_CUDA = pytest.mark.skipif(torch.cuda.is_available(), reason="this machine has CUDA")


def _output(completed: subprocess.CompletedProcess) -> str:
    return completed.stdout + completed.stderr


def test_a_yaml_syntax_error_keeps_its_file_line_and_column(tmp_path: Path) -> None:
    config = tmp_path / "bad.yaml"
    config.write_text("behaviors:\n  3DBall:\n    trainer_type: [sac\n    max_steps: 10\n")
    with pytest.raises(TrainerConfigError) as error:
        load_config(str(config))
    line = describe(error.value)
    assert line is not None
    assert line.startswith("TrainerConfigError: Error parsing yaml file.")
    assert f"({config}:4:" in line


def test_a_yaml_error_mlagents_does_not_catch_is_named_with_its_place(tmp_path: Path) -> None:
    config = tmp_path / "tab.yaml"
    config.write_text("behaviors:\n\t3DBall: {}\n")
    with pytest.raises(yaml.YAMLError) as error:
        load_config(str(config))
    line = describe(error.value)
    assert line is not None and line.startswith(
        f"the trainer config is not valid YAML: {config}:2:"
    )


def test_a_full_disk_names_the_file_and_what_was_kept() -> None:
    full = OSError(errno.ENOSPC, "No space left on device", "results/x/3DBall/checkpoint.pt")
    line = describe(full)
    assert line is not None
    assert line.startswith(
        "No space left on device while writing results/x/3DBall/checkpoint.pt: this run stopped."
    )
    assert "nothing trained up to the last checkpoint was lost" in line
    assert describe(OSError(errno.EIO, "I/O error")) is None  # not the user's: a traceback


@NO_CUDA
@pytest.mark.parametrize("device", ["cuda", "cuda:0"])
def test_a_cuda_device_without_cuda_is_refused(device: str) -> None:
    with pytest.raises(TrainerConfigError, match="has no CUDA here"):
        check_torch_device(device)


def test_a_device_name_torch_does_not_know_is_refused_and_cpu_accepted() -> None:
    with pytest.raises(TrainerConfigError, match="expected a torch device"):
        check_torch_device("gpu0")
    check_torch_device("cpu")
    check_torch_device(None)


@pytest.mark.e2e
@NO_CUDA
def test_mlagents_learn_refuses_cuda_before_the_environment_starts(tmp_path: Path) -> None:
    config = tiny_config("3DBall.yaml", tmp_path / "c.yaml", max_steps=100)
    completed = mlagents_learn(config, BALL, "cuda", tmp_path, "--torch-device=cuda")
    output = _output(completed)
    assert completed.returncode == 1, output[-2000:]
    assert "--torch-device: expected a device this torch can use, got 'cuda'" in output
    assert "Traceback" not in output
    assert "Connected to Unity environment" not in output


@pytest.mark.e2e
def test_mlagents_learn_with_a_results_dir_that_is_a_file_says_so(tmp_path: Path) -> None:
    config = tiny_config("3DBall.yaml", tmp_path / "c.yaml", max_steps=100)
    results = tmp_path / "results"
    results.write_text("")
    completed = mlagents_learn(config, BALL, "run", results)
    output = _output(completed)
    assert completed.returncode == 1, output[-2000:]
    assert "--results-dir: expected a folder this user can write the run folder" in output
    assert "Traceback" not in output


@pytest.mark.e2e
def test_mlagents_learn_with_a_yaml_error_names_its_line(tmp_path: Path) -> None:
    config = tmp_path / "bad.yaml"
    config.write_text("behaviors:\n  3DBall:\n    trainer_type: [sac\n    max_steps: 10\n")
    completed = mlagents_learn(config, BALL, "yaml", tmp_path)
    output = _output(completed)
    assert completed.returncode == 1, output[-2000:]
    assert f"({config}:4:" in output.strip().splitlines()[-1]
    assert "Traceback" not in output


def test_experiment_refuses_a_results_dir_that_is_a_file(tmp_path: Path, capsys) -> None:
    grid = REPO / "trainer_configs" / "grids" / "3dball_reduced.yaml"
    results = tmp_path / "results"
    results.write_text("")
    assert cli.main(["experiment", str(grid), "--results-dir", str(results)]) == 1
    error = capsys.readouterr().err
    assert f"--results-dir: expected a folder this user can write, got {results}" in error
    assert "Traceback" not in error


def test_experiment_refuses_a_grid_value_with_a_python_tag(tmp_path: Path, capsys) -> None:
    grid = tmp_path / "grid.yaml"
    marker = tmp_path / "ran"
    grid.write_text(
        "name: tagged\nscenarios:\n  3dball:\n    methods: [single]\n"
        f'    seeds: !!python/object/apply:os.system ["touch {marker}"]\n'
    )
    assert cli.main(["experiment", str(grid), "--results-dir", str(tmp_path / "r")]) == 1
    error = capsys.readouterr().err
    assert f"{grid}:5: expected plain YAML values" in error and "python/object/apply" in error
    assert not marker.exists()


@pytest.mark.e2e
def test_an_environment_that_does_not_answer_in_time_ends_with_one_line(tmp_path: Path) -> None:
    silent = tmp_path / "Silent"
    silent.write_text("#!/bin/sh\nsleep 60\n")
    silent.chmod(0o755)
    config = tiny_config("3DBall.yaml", tmp_path / "c.yaml", max_steps=100)
    completed = mlagents_learn(config, silent, "silent", tmp_path, "--timeout-wait=3")
    output = _output(completed)
    assert completed.returncode == 1, output[-2000:]
    assert "Traceback" not in output
    assert (
        output.strip()
        .splitlines()[-1]
        .startswith("UnityTimeOutException: the environment took too long to respond")
    )
