# The course's commands. Each target makes .venv first when it is missing or older than
# environment.txt / pyproject.toml.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
# The classroom's tools (nbgrader), in an environment of their own so that learners'
# JupyterLab stays as environment.txt makes it: classroom/requirements.txt.
CLASSROOM := .venv-classroom
CLASSROOM_STAMP := $(CLASSROOM)/.installed

.PHONY: lab test test-fast lint bench html present assignments

lab: $(STAMP)
	$(BIN)/jupyter lab --notebook-dir=notebooks --ip=127.0.0.1 --allow-root

test: $(STAMP) $(CLASSROOM_STAMP)
	$(BIN)/python -m pytest

# The unit tests only: no notebook executed, no browser started, no book figure rerun.
test-fast: $(STAMP)
	$(BIN)/python -m pytest tests --ignore=tests/browser --ignore=tests/test_figures.py \
		--ignore=tests/test_site.py --ignore=tests/test_notebook_widgets.py \
		--ignore=tests/test_assignments.py --ignore=tests/test_precompile.py

html: $(STAMP)
	$(BIN)/python -m tdlib.site site $(if $(filter no,$(SOLUTIONS)),--no-solutions)

present: $(STAMP)
	@test -n "$(NB)" || { echo "usage: make present NB=01"; exit 2; }
	$(BIN)/voila --no-browser --Voila.ip=127.0.0.1 $(firstword $(wildcard notebooks/$(NB)_*.ipynb))

bench: $(STAMP)
	$(BIN)/python -m tdlib.bench

# nbgrader's course folder: source/ (the lessons with solution regions and autograder
# cells, built from notebooks/ and notebooks/solutions/) and release/ (what learners get).
assignments: $(CLASSROOM_STAMP)
	$(CLASSROOM)/bin/python tools/assignments.py assignments

lint: $(STAMP)
	$(BIN)/ruff check tdlib tests tools conftest.py
	$(BIN)/ruff format --check tdlib tests tools conftest.py

$(STAMP): environment.txt pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -r environment.txt
	touch $@

$(CLASSROOM_STAMP): environment.txt pyproject.toml classroom/requirements.txt
	test -x $(CLASSROOM)/bin/python || $(PYTHON) -m venv $(CLASSROOM)
	$(CLASSROOM)/bin/python -m pip install --quiet --upgrade pip
	$(CLASSROOM)/bin/python -m pip install --quiet -r classroom/requirements.txt
	touch $@
