# Two commands on a fresh clone: `make run` and `make test`.
PYTHON ?= python3.11
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: run test test-fast lint bench models clean

# The venv: the project (editable) with its dev tools, and TrackEval for the metric-parity
# tests (--no-deps: its opencv-python requirement would replace the headless cv2).
$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/pip install -q --upgrade pip
	$(BIN)/pip install -q -e '.[dev]'
	$(BIN)/pip install -q --no-deps trackeval==1.3.0
	touch $(STAMP)

run: $(STAMP)
	$(BIN)/paddysim run scenario crossing_farmer

test: $(STAMP)
	$(BIN)/python -m pytest

test-fast: $(STAMP)
	$(BIN)/python -m pytest -m "not slow"

lint: $(STAMP)
	$(BIN)/ruff check paddysim perception tests

clean:
	rm -rf $(VENV) runs build *.egg-info
