# Newcomer commands (see README.md):
#   make demo   set-up, then a short simulator run with a summary
#   make test   set-up, lint, then the whole test suite
# Both run scripts/setup.sh first (fast when nothing changed).

.PHONY: demo test lint setup

setup:
	@bash scripts/setup.sh

demo: setup
	@bash scripts/demo.sh

lint: setup
	@bash scripts/lint.sh

test: setup lint
	@bash scripts/test.sh
