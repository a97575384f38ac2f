# The two commands of the README: `make demo` and `make test`. Both bootstrap .venv.
PYTHON ?= python3.11
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: venv demo test test-all bench clean

venv: $(STAMP)

$(STAMP): requirements.txt constraints.txt setup.py setup.cfg package.xml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade 'pip>=24'
	$(BIN)/python -m pip install --quiet -c constraints.txt -r requirements.txt
	$(BIN)/python -m pip install --quiet --no-deps --no-build-isolation -e .
	touch $(STAMP)

demo: venv
	$(BIN)/physint-run door_handle_turn --plot door_handle_turn.png

test: venv
	$(BIN)/python -m pytest -q -m 'not slow' test

# also the ROS runs marked slow (test/test_run_scenarios.py: every scenario through DDS)
test-all: venv
	$(BIN)/python -m pytest -q test

# docs/benchmarks.md: every scenario, 100 trials per scenario x sensor set at +-5 deg / +-2 cm
# and at +-10 deg / +-4 cm, 2 jobs (hours on 2 cores).
bench: venv
	$(BIN)/python bench/make_benchmarks_md.py --out docs/benchmarks.md \
		--bounds 5:0.02 --bounds 10:0.04 -- --all --trials 100 --jobs 2 --seed 100 \
		--sensor-sets ft,ft_tactile

clean:
	rm -rf $(VENV) build install log *.egg-info
