# The two commands of the README: `make study` and `make test`; `make docs` builds the site.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
DOCS_STAMP := $(VENV)/.docs-installed
BENCH_STAMP := $(VENV)/.bench-installed

.PHONY: study test docs bench install clean

# pip, upgraded, and the requirements: through uv where it installs (the same versions,
# byte-compiled as pip does, which matters where PYTHONDONTWRITEBYTECODE is set: 19 s of CPU
# and 11 s instead of pip's 26 s and 27 s, downloading and compiling on every core), else
# through pip itself. uv reads no pip.conf: it takes the system's certificates
# (UV_SYSTEM_CERTS; UV_NATIVE_TLS for older uv)
PIP := $(BIN)/python -m pip install --quiet
install_requirements = { $(PIP) uv && UV_SYSTEM_CERTS=1 UV_NATIVE_TLS=1 $(BIN)/python -m uv pip install \
	--quiet --compile-bytecode --python $(BIN)/python --upgrade-package pip pip $(1); } \
	|| { $(PIP) --upgrade pip && $(PIP) $(1); }

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(call install_requirements,-e ".[test]")
	$(BIN)/python -m brakevib.precompile  # every kernel once, on every core (else on first use)
	touch $(STAMP)

install: $(STAMP)

study: $(STAMP)
	$(BIN)/brakevib paper --out study

# every core, one test file per worker (module fixtures are computed once), the slowest
# files first (tests/conftest.py SLOWEST_FIRST; xdist would order them by their number of
# tests); the browser test's chromium is installed first where it is missing and may be
test: $(STAMP)
	.ci/ensure-chromium
	$(BIN)/python -m pytest -n auto --dist loadfile --no-loadscope-reorder

# the peers of the benchmarks (jax + diffrax); the benchmark skips diffrax where it does not install
$(BENCH_STAMP): $(STAMP)
	-$(call install_requirements,-e ".[bench]")
	touch $(BENCH_STAMP)

# performance figures (table + JSON in benchmarks/results/); never pass/fail
bench: $(BENCH_STAMP)
	$(BIN)/python benchmarks/run.py --out benchmarks/results

$(DOCS_STAMP): $(STAMP)
	$(call install_requirements,-e ".[docs]")
	touch $(DOCS_STAMP)

# fails on any warning (mkdocs --strict); the pages' examples run while it builds
docs: $(DOCS_STAMP)
	NO_MKDOCS_2_WARNING=1 $(BIN)/mkdocs build --strict --site-dir site

clean:
	rm -rf $(VENV) study site .pytest_cache
