# Set-up and entry points. Every target creates the virtual environment when it is missing, from
# requirements.lock: the exact set of packages the suite last passed on.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
LOCK := requirements.lock
# torch goes first, alone and pinned, so that pip takes the CPU build that lies on these machines
# (a torch requirement that pip resolves together with the others can pull a CUDA build of several GB).
TORCH := torch==2.13.0

.PHONY: install reacher test benchmark lock clean

install: $(STAMP)

$(STAMP): pyproject.toml $(LOCK)
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet $(TORCH)
	$(BIN)/python -m pip install --quiet -r $(LOCK)
	$(BIN)/python -m pip install --quiet --no-deps -e .
	$(BIN)/python -m pip check
	touch $(STAMP)

reacher: $(STAMP)
	$(BIN)/python -m tasks.reacher --teacher sim

# Two pytest workers, one a core of the 2-core machines the suite is kept under 12 minutes on (the tests
# that start process pools of their own, sweeps and evaluations, would only crowd more).
test: $(STAMP)
	$(BIN)/python -m pytest -q -n 2

benchmark: $(STAMP)
	$(BIN)/python -m benchmarks.speed
	$(BIN)/python -m benchmarks.reacher_learning

# Refresh the lock: install the newest releases that pyproject.toml allows into a scratch
# environment, run the suite on them, and only if it passes write them to $(LOCK).
lock:
	rm -rf .venv-lock
	$(PYTHON) -m venv .venv-lock
	.venv-lock/bin/python -m pip install --quiet $(TORCH)
	.venv-lock/bin/python -m pip install --quiet --upgrade -e ".[dev,cluster,datasets]"
	.venv-lock/bin/python -m pip check
	.venv-lock/bin/python -m pytest -q -n 2
	{ echo "# The packages the suite passed on: written by 'make lock' on $$(date -u +%Y-%m-%d), installed by 'make'."; \
	  echo "# pyproject.toml keeps the ranges for installing the package into an environment of your own."; \
	  .venv-lock/bin/python -m pip freeze --all --exclude-editable | grep -v '^pip==' | sed 's/+cpu$$//'; } > $(LOCK)
	rm -rf .venv-lock
	@echo "$(LOCK) updated: review 'git diff $(LOCK)', then 'make clean test' installs it afresh"

clean:
	rm -rf $(VENV) .venv-lock
