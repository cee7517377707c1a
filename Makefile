# Two commands on a fresh machine: `make demo` (train on the embedded stand-in) and `make test` (lint, types, tests).
PY ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test install clean-venv

$(STAMP): pyproject.toml constraints.txt scripts/install.sh
	VENV=$(VENV) PY=$(PY) bash scripts/install.sh
	touch $(STAMP)

install: $(STAMP)

demo: $(STAMP)
	$(BIN)/python -m lit_meshwm fit --config conf/hand.yaml --config conf/recipes/hand_fast.yaml --config conf/demo.yaml

test: $(STAMP)
	$(BIN)/ruff check lit_meshwm tests scripts
	$(BIN)/mypy
	OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 $(BIN)/python -m pytest -q

clean-venv:
	rm -rf $(VENV)
