# The two commands of the README: `make run` and `make test`.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
PORT ?= 8000
HOST ?= 127.0.0.1
DATABASE ?=

.PHONY: run test test-blender install build test-python test-web bench clean

run: build
	$(BIN)/shapebreeder serve --host $(HOST) --port $(PORT) $(if $(DATABASE),--database $(DATABASE))

$(BIN)/activate: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e '.[test]'
	touch $(BIN)/activate

web/node_modules/.installed: web/package.json web/package-lock.json
	cd web && npm ci --no-audit --no-fund
	touch $@

install: $(BIN)/activate web/node_modules/.installed

build: install
	cd web && npm run build

test: build
	cd web && npm run typecheck && npm test
	SHAPEBREEDER_TEST_POSTGRES_URL=$${SHAPEBREEDER_TEST_POSTGRES_URL:-$$(scripts/postgres-for-tests 2>/dev/null)} \
	SHAPEBREEDER_TEST_REDIS_URL=$${SHAPEBREEDER_TEST_REDIS_URL:-$$(scripts/redis-for-tests 2>/dev/null)} \
		$(BIN)/pytest -q

# Blender's import of the animated GLB alone (about 6 s; `make test` runs it too).
test-blender: install
	$(BIN)/pytest -q tests/blender

bench: install
	for script in bench/*.py; do $(BIN)/python $$script --quick || exit 1; done

clean:
	rm -rf $(VENV) web/node_modules shapebreeder/static
