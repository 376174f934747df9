"""schemathesis against the app's own /api/openapi.json (in-process WSGI): no 5xx, and no
response that breaks its documented status, content type or schema; data the document
calls invalid is refused.  Seeded and derandomized, so CI runs the same requests."""

from __future__ import annotations

import atexit
import shutil
import tempfile
from collections import Counter

import pytest
import schemathesis
from hypothesis import HealthCheck, settings
from schemathesis import GenerationMode
from schemathesis.specs.openapi.checks import (
    content_type_conformance,
    negative_data_rejection,
    response_schema_conformance,
    status_code_conformance,
)

from shapebreeder.api import create_app

REQUESTS: Counter = Counter()
MIN_REQUESTS = 1000
EXAMPLES_PER_OPERATION = 60


def not_a_server_error(ctx, response, case):
    assert response.status_code < 500, f"{response.status_code}: {response.text[:300]}"


def _make_app():
    # Built at import: schemathesis's fixture-based loader does not run under pytest 9.
    directory = tempfile.mkdtemp(prefix="shapebreeder-schemathesis-")
    atexit.register(shutil.rmtree, directory, True)
    app = create_app({"DATABASE_URL": f"sqlite:///{directory}/api.sqlite3", "TESTING": True, "RATE_LIMIT": "off"})
    client = app.test_client()
    # something to find: a saved perturbation (id 1) and an evolution
    client.post("/api/perturbations", json={"name": "one", "genome": {"mode": "uniform", "trees": [["sin", "x"]]}})
    client.post("/api/evolutions", json={"params": {"population": 9, "seed": 1}})
    return app


APP = _make_app()
schema = schemathesis.openapi.from_wsgi("/api/openapi.json", APP)
schema.config.generation.update(modes=[GenerationMode.POSITIVE, GenerationMode.NEGATIVE],
                                max_examples=EXAMPLES_PER_OPERATION, deterministic=True)
# Inputs learnt from responses (random ids, 422 messages) would make runs differ.
for phase in (schema.config.phases.examples, schema.config.phases.fuzzing):
    phase.extra_data_sources.responses = False
schema.config.phases.fuzzing.error_feedback.is_enabled = False


@schema.parametrize()
@settings(max_examples=EXAMPLES_PER_OPERATION, derandomize=True, deadline=None, database=None,
          suppress_health_check=list(HealthCheck))
def test_the_api_keeps_its_contract(case):
    response = case.call_and_validate(checks=[not_a_server_error, status_code_conformance, content_type_conformance,
                                   response_schema_conformance, negative_data_rejection])
    REQUESTS[(case.method, case.path, response.status_code)] += 1


def test_enough_requests_were_made():
    if not REQUESTS:
        pytest.skip("run with the schemathesis test above")
    total = sum(REQUESTS.values())
    operations = {(method, path) for method, path, _ in REQUESTS}
    succeeded = {(method, path) for method, path, status in REQUESTS if status < 300}
    print(f"\nschemathesis: {total} requests over {len(operations)} operations, {len(succeeded)} with a 2xx")
    for (method, path, status), count in sorted(REQUESTS.items()):
        print(f"  {method:6} {path:55} {status}  {count}")
    assert total >= MIN_REQUESTS, REQUESTS


CHECKS = [not_a_server_error, status_code_conformance, content_type_conformance, response_schema_conformance]
STATEFUL_CALLS: Counter = Counter()


# Workflows send valid requests only, so that each step builds on a real resource.
workflow_schema = schemathesis.openapi.from_wsgi("/api/openapi.json", APP)
workflow_schema.config.generation.update(modes=[GenerationMode.POSITIVE], deterministic=True)
for phase in (workflow_schema.config.phases.examples, workflow_schema.config.phases.fuzzing,
              workflow_schema.config.phases.stateful):
    if hasattr(phase, "extra_data_sources"):
        phase.extra_data_sources.responses = False


class Workflows(workflow_schema.as_state_machine()):
    """Follows the document's links: start → step → step → branch, save → delete with
    the owner token, upload → evolve on it; every response checked as above."""

    def validate_response(self, response, case, additional_checks=None, **kwargs):
        STATEFUL_CALLS[(case.method, case.path, response.status_code)] += 1
        case.validate_response(response, checks=CHECKS)


TestWorkflows = Workflows.TestCase
TestWorkflows.settings = settings(max_examples=30, stateful_step_count=10, derandomize=True, deadline=None,
                                  database=None, suppress_health_check=list(HealthCheck))


def test_workflows_reached_deep_into_the_api():
    if not STATEFUL_CALLS:
        pytest.skip("run with the workflows above")
    deep = {(m, p) for m, p, status in STATEFUL_CALLS if status < 300 and "{" in p}
    print(f"\nschemathesis workflows: {sum(STATEFUL_CALLS.values())} requests, "
          f"{len(deep)} operations on an existing resource with a 2xx")
    for (method, path, status), count in sorted(STATEFUL_CALLS.items()):
        print(f"  {method:6} {path:55} {status}  {count}")
    # Which links random valid bodies get through varies with the examples drawn;
    # that some do is what shows the workflows reach past the front door.
    assert len(deep) >= 3, deep
