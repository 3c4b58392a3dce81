# The two commands a user needs: `make demo` and `make test`. Both set up .venv on first use.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: install demo test test-unit test-slow lint format bench clean

# The Python check below repeats pyproject.toml's requires-python (>=3.10,<3.12): change both.
$(STAMP): requirements.lock pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	@$(BIN)/python -c 'import sys; sys.exit(None if (3, 10) <= sys.version_info[:2] < (3, 12) else "$(VENV) has Python " + sys.version.split()[0] + ": mlagents-modelreg needs 3.10 or 3.11 (its lock is tested on 3.11). Remove $(VENV) and run make again with PYTHON=python3.11")'
	@$(BIN)/python -m pip --version >/dev/null 2>&1 || { echo "$(VENV) has no pip: the venv module could not install it (on Debian/Ubuntu install python3.11-venv). Remove $(VENV) and run make again" >&2; exit 1; }
	$(BIN)/python -m pip install -q --upgrade "pip>=23"
	# torch first, with its own dependencies, so each platform gets its own build.
	$(BIN)/python -m pip install -q torch==2.13.0
	# mlagents 1.1.0 declares Python<=3.10.12 and stale pins: install the tested lock as is.
	$(BIN)/python -m pip install -q --no-deps --ignore-requires-python -r requirements.lock
	$(BIN)/python -m pip install -q --no-deps --no-build-isolation -e .
	touch $@

install: $(STAMP)

demo: install
	$(BIN)/python -m mlagents_modelreg.research.demo

test: install
	$(BIN)/python -m pytest -q

# The unit tier alone (seconds, for the edit-test loop): `make test` minus the end-to-end runs.
test-unit: install
	$(BIN)/python -m pytest -q -m "not e2e and not slow"

test-slow: install
	$(BIN)/python -m pytest -q -m slow

# Speed and memory figures (minutes; results go in benchmarks/RESULTS.md by hand, with the
# machine and date). Not part of `make test`.
bench: install
	$(BIN)/python benchmarks/parse.py
	$(BIN)/python benchmarks/transport.py CartPolePixelsV0 CheetahRunPixels 3DBallHard --markdown
	$(BIN)/python benchmarks/replay_memory.py CheetahRunPixels
	$(BIN)/python benchmarks/sac_speed.py 3dball
	$(BIN)/python benchmarks/dqn_speed.py

lint: install
	$(BIN)/ruff check . && $(BIN)/ruff format --check . && $(BIN)/mypy

format: install
	$(BIN)/ruff format . && $(BIN)/ruff check --fix .

clean:
	rm -rf $(VENV) results
