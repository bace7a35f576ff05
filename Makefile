# Two commands do all the set-up:  `make demo`  and  `make test`.
# Each creates the virtual environment it needs (.venv-compat, .venv-latest) on first use.
PYTHON ?= python3
STACKS := compat latest
EXTRAS_compat := dev,box2d,contrib,imitation,mujoco,video,minigrid,ray,stats
EXTRAS_latest := dev,box2d,contrib,docs,mujoco,video,minigrid,tune,stats
PYTEST_ARGS ?=

.PHONY: demo test test-compat test-latest test-install lint docs docs-serve clean

.venv-%/.installed: pyproject.toml requirements/%.txt .ci/torch_spec.py
	$(PYTHON) -m venv .venv-$*
	.venv-$*/bin/pip install -q "$$($(PYTHON) .ci/torch_spec.py)"
	.venv-$*/bin/pip install -q -e ".[$(EXTRAS_$*)]" -r requirements/$*.txt
	touch $@

## demo: SAIL end to end on CartPole (teacher -> demos -> SAIL and BC -> AER and P)
demo: .venv-compat/.installed
	.venv-compat/bin/python -m benchmarks.demo

## test: the whole test suite on both dependency stacks
test: test-compat test-latest

# (explicit rules: make skips pattern rules for .PHONY targets)
test-compat: .venv-compat/.installed
	@echo "== tests on the compat stack =="
	.venv-compat/bin/python -m pytest -q -p no:cacheprovider $(PYTEST_ARGS)

test-latest: .venv-latest/.installed
	@echo "== tests on the latest stack =="
	.venv-latest/bin/python -m pytest -q -p no:cacheprovider $(PYTEST_ARGS)

## test-install: the wheel in a fresh venv per documented install line, README's Usage in each
test-install:
	PYTHON=$(PYTHON) bash .ci/test_install.sh

lint: .venv-latest/.installed
	.venv-latest/bin/ruff check sail_sb3 tests benchmarks
	.venv-latest/bin/ruff format --check sail_sb3 tests benchmarks
	.venv-latest/bin/mypy sail_sb3

docs: .venv-latest/.installed
	.venv-latest/bin/mkdocs build --strict

docs-serve: .venv-latest/.installed
	.venv-latest/bin/mkdocs serve

clean:
	rm -rf .venv-compat .venv-latest site build artifacts *.egg-info
