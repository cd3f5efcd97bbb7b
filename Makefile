# The two commands of the README: `make study` and `make test`.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: study test install clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e ".[test]"
	touch $(STAMP)

install: $(STAMP)

study: $(STAMP)
	$(BIN)/brakevib paper --out study

test: $(STAMP)
	$(BIN)/python -m pytest

clean:
	rm -rf $(VENV) study .pytest_cache
