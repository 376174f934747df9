import threading

import pytest


def start(client, **params):
    response = client.post("/api/evolutions", json={"params": params})
    assert response.status_code == 201, response.get_json()
    return response.get_json()


def test_what_is_made_says_where_it_is_read(client):
    made = client.post("/api/evolutions", json={"params": {"population": 9}})
    assert made.status_code == 201 and made.headers["Location"] == f"/api/evolutions/{made.get_json()['id']}"
    assert client.get(made.headers["Location"]).get_json()["id"] == made.get_json()["id"]
    branch = client.post(f"{made.headers['Location']}/branches", json={"generation": 0})
    assert branch.headers["Location"] == f"/api/evolutions/{branch.get_json()['id']}"
    saved = client.post("/api/perturbations", json={"name": "n", "genome": {"mode": "uniform", "trees": ["x"]}})
    assert client.get(saved.headers["Location"]).get_json()["name"] == "n"


def test_empty_body_starts_with_defaults(client):
    body = start(client)
    assert body["generation"] == 0 and len(body["id"]) >= 22
    assert body["params"]["population"] == 300 and body["params"]["mode"] == "uniform"
    assert body["params"]["fitness"] == "guided" and body["params"]["model_id"] == "human"
    # The work limit counts the strategy's cost: guided costs five times the paper's GA.
    assert body["max_generations_per_step"] == 133
    assert start(client, population=1000, fitness="paper")["max_generations_per_step"] == 200
    assert start(client, population=100, fitness="paper")["max_generations_per_step"] == 1000
    # Tree edit distance costs about 200 paper individuals each: one generation of
    # a population past 1,000 would hold a worker for minutes, and is refused.
    assert start(client, population=1000, fitness="tree")["max_generations_per_step"] == 1
    refused = client.post("/api/evolutions", json={"params": {"population": 1001, "fitness": "tree"}})
    assert refused.status_code == 422 and "at most 1000" in refused.get_json()["detail"]
    # Three trees an individual in mode axes: three times the work.
    assert start(client, population=100, fitness="paper", mode="axes")["max_generations_per_step"] == 666
    shown = body["shown"]
    assert len(shown) == 9 and len({i["id"] for i in shown}) == 9
    assert len({i["text"] for i in shown}) == 9
    for individual in shown:
        assert "sb_displacement" in individual["glsl"] and individual["genome"]["mode"] == "uniform"
    again = client.get(f"/api/evolutions/{body['id']}").get_json()
    assert again["shown"] == shown


def test_same_seed_same_nine(client):
    first = start(client, seed=42, population=30)
    second = start(client, seed=42, population=30)
    assert [i["genome"] for i in first["shown"]] == [i["genome"] for i in second["shown"]]


def test_step_keeps_picks_and_records_history(client):
    body = start(client, seed=7, population=40)
    picks = [body["shown"][0]["id"], body["shown"][4]["id"]]
    response = client.post(f"/api/evolutions/{body['id']}/steps", json={"picks": picks})
    assert response.status_code == 200, response.get_json()
    stepped = response.get_json()
    assert stepped["generation"] == 1 and stepped["version"] == body["version"] + 1
    kept = {i["id"]: i["genome"] for i in stepped["shown"]}
    for pick in picks:
        assert pick in kept
    assert {i["id"] for i in stepped["shown"]} != {i["id"] for i in body["shown"]}
    history = client.get(f"/api/evolutions/{body['id']}/generations/0").get_json()
    assert history["picks"] == picks and [i["id"] for i in history["shown"]] == [i["id"] for i in body["shown"]]
    many = client.post(f"/api/evolutions/{body['id']}/steps", json={"picks": [stepped["shown"][0]["id"]], "generations": 5})
    assert many.status_code == 200 and many.get_json()["generation"] == 6


def test_branch_goes_on_from_an_earlier_generation(client):
    body = start(client, seed=3, population=30)
    stepped = client.post(f"/api/evolutions/{body['id']}/steps", json={"picks": [body["shown"][1]["id"]]}).get_json()
    branch = client.post(f"/api/evolutions/{body['id']}/branches", json={"generation": 0})
    assert branch.status_code == 201
    branched = branch.get_json()
    assert branched["id"] != body["id"] and branched["generation"] == 0 and branched["branched_from"] == body["id"]
    assert [i["id"] for i in branched["shown"]] == [i["id"] for i in body["shown"]]
    # the original is untouched
    assert client.get(f"/api/evolutions/{body['id']}").get_json()["generation"] == stepped["generation"]
    assert client.post(f"/api/evolutions/{body['id']}/branches", json={"generation": 9}).status_code == 404


def test_seed_appears_in_the_next_nine(client):
    body = start(client, seed=11, population=30)
    saved = client.post("/api/perturbations", json={"name": "s", "genome": {"mode": "uniform", "trees": [["mul", 0.75, ["sin", ["mul", "x", "y"]]]]}}).get_json()
    seeded = client.post(f"/api/evolutions/{body['id']}/seeds", json={"perturbation_id": saved["id"]})
    assert seeded.status_code == 201, seeded.get_json()
    # The response is the write as made, and what is stored says the same.
    assert seeded.get_json() == client.get(f"/api/evolutions/{body['id']}").get_json()
    assert seeded.get_json()["version"] == body["version"] + 1
    stepped = client.post(f"/api/evolutions/{body['id']}/steps", json={"picks": [body["shown"][0]["id"]]}).get_json()
    assert saved["genome"] in [i["genome"] for i in stepped["shown"]] or saved["genome"] in [i["genome"] for i in seeded.get_json()["shown"]]


def test_start_from_a_saved_perturbation(client):
    genome = {"mode": "uniform", "trees": [["sin", ["mul", "y", "t"]]]}
    saved = client.post("/api/perturbations", json={"name": "s", "genome": genome}).get_json()
    response = client.post("/api/evolutions", json={"params": {"seed": 1}, "seed_perturbation_id": saved["id"]})
    assert response.status_code == 201
    assert genome in [i["genome"] for i in response.get_json()["shown"]]


def test_the_grid_shaders_skip_saturation_that_cannot_bite_and_exports_keep_it(client):
    """The nine's three.js snippets run on the normalised model over the time loop, so
    a product of bounded terms needs no clamp there; what leaves the app keeps it."""
    genome = {"mode": "uniform", "trees": [["add", ["mul", "y", "t"], ["mul", ["mul", 1e6, ["mul", 1e6, "x"]], ["mul", 1e6, "z"]]]]}
    saved = client.post("/api/perturbations", json={"name": "s", "genome": genome}).get_json()
    shown = client.post("/api/evolutions", json={"params": {"seed": 1}, "seed_perturbation_id": saved["id"]}).get_json()
    (cell,) = [i for i in shown["shown"] if i["genome"] == genome]
    function = cell["glsl"][cell["glsl"].index("float sb_f0"):].split("\n")[0]
    assert "(y * t)" in function and "(1000000.0 * (1000000.0 * x))" in function
    assert function.count("sb_mul(") == 1  # 1e12 x times 1e6 z may reach 1e20: saturated
    parsed = client.post("/api/expressions/parse", json={"text": "y * t"})  # no model, no loop: saturated
    assert parsed.status_code == 200 and "sb_mul(y, t)" in parsed.get_json()["glsl"]


@pytest.mark.parametrize("params", [
    {"population": 0}, {"population": -1}, {"population": 10**9}, {"population": "many"},
    {"mode": "sideways"}, {"crossover": 2}, {"mutation": -0.1}, {"fitness": "vibes"}, {"colour": "red"},
    {"model_id": 5},
])
def test_bad_params_are_422_and_create_nothing(client, params):
    response = client.post("/api/evolutions", json={"params": params})
    assert response.status_code == 422, response.get_json()
    assert response.mimetype == "application/problem+json"


def test_unknown_model_is_404(client):
    assert client.post("/api/evolutions", json={"params": {"model_id": "nope"}}).status_code == 404


def test_bad_steps(client):
    body = start(client, seed=5, population=20)
    url = f"/api/evolutions/{body['id']}/steps"
    assert client.post(url, json={"picks": []}).status_code == 422
    assert client.post(url, json={"picks": ["not-shown"]}).status_code == 422
    assert client.post(url, json={"picks": [body["shown"][0]["id"]], "generations": 10**6}).status_code == 422
    assert client.post(url, json={"picks": [body["shown"][0]["id"]], "generations": 0}).status_code == 422
    assert client.post("/api/evolutions/unknown/steps", json={"picks": ["a"]}).status_code == 404
    assert client.get(f"/api/evolutions/{body['id']}").get_json()["generation"] == 0
    ok = client.post(url, json={"picks": [body["shown"][0]["id"]]})
    assert ok.status_code == 200


def test_not_like_this_marks(client, app):
    body = start(client, seed=5, population=40)
    url = f"/api/evolutions/{body['id']}/steps"
    shown = [i["id"] for i in body["shown"]]
    for bad in (["not-shown"], [shown[0]], "x", [shown[1]] * 9, [7]):
        response = client.post(url, json={"picks": [shown[0]], "rejects": bad})
        assert response.status_code == 422, bad
        assert response.get_json()["status"] == 422 and response.headers["Content-Type"] == "application/problem+json"
    assert client.get(f"/api/evolutions/{body['id']}").get_json()["version"] == body["version"]  # nothing changed
    marked = client.post(url, json={"picks": [shown[0]], "rejects": [shown[2], shown[5]]})
    assert marked.status_code == 200, marked.get_json()
    # The marks are remembered as the round's negative evidence, in the stored state.
    from shapebreeder.storage import evolutions as store
    with app.app_context():
        from shapebreeder.api.context import database
        record = store.load(database(), body["id"])
    (last,) = record.state["guidance"]["rounds"][-1:]
    genomes = {i["id"]: i["genome"] for i in body["shown"]}
    assert len(last["rejected"]) == 2 and all(r in last["others"] for r in last["rejected"])
    assert genomes[shown[2]] != genomes[shown[5]]
    unmarked = start(client, seed=5, population=40)
    plain = client.post(f"/api/evolutions/{unmarked['id']}/steps", json={"picks": [shown[0]]}).get_json()
    assert [i["genome"] for i in plain["shown"]] != [i["genome"] for i in marked.get_json()["shown"]]


def test_a_step_past_the_cpu_limit_is_422_and_changes_nothing(client, app):
    # The estimate (population x generations) cannot see how big the trees are:
    # found from outside, deep trees in mode axes made a step within it take a minute.
    body = start(client, population=40, mode="axes", init_depth=[6, 8])
    path = f"/api/evolutions/{body['id']}"
    app.config["WORK_SECONDS"] = 0.05
    refused = client.post(f"{path}/steps", json={"picks": [body["shown"][0]["id"]], "generations": 200})
    assert refused.status_code == 422, refused.get_json()
    problem = refused.get_json()
    assert problem["title"] == "Too much work for one request" and "nothing was changed" in problem["detail"]
    after = client.get(path).get_json()
    assert (after["version"], after["generation"], after["shown"]) == (body["version"], 0, body["shown"])
    assert client.get(f"{path}/generations").get_json()["numbers"] == [0]
    app.config["WORK_SECONDS"] = 60.0
    assert client.post(f"{path}/steps", json={"picks": [body["shown"][0]["id"]]}).status_code == 200


def test_a_pick_sent_twice_counts_and_is_stored_once(client):
    body = start(client, population=30)
    first, second = body["shown"][0]["id"], body["shown"][1]["id"]
    stepped = client.post(f"/api/evolutions/{body['id']}/steps",
                          json={"picks": [first, first, second], "rejects": [body["shown"][2]["id"]] * 2})
    assert stepped.status_code == 200, stepped.get_json()
    assert client.get(f"/api/evolutions/{body['id']}/generations/0").get_json()["picks"] == [first, second]


def test_stale_version_is_409(client):
    body = start(client, seed=9, population=20)
    url = f"/api/evolutions/{body['id']}/steps"
    pick = body["shown"][0]["id"]
    assert client.post(url, json={"picks": [pick], "expected_version": body["version"]}).status_code == 200
    stale = client.post(url, json={"picks": [pick], "expected_version": body["version"]})
    assert stale.status_code == 409


def test_a_pick_a_seed_took_off_show_is_409_and_a_seed_can_be_conditional(client):
    # Found from outside: a seed took the last cell off show, and the other client's
    # Next on it was a 422 "not an individual on show"; a seed took no expected_version.
    body = start(client, seed=9, population=20)
    evolution = f"/api/evolutions/{body['id']}"
    seed = {"genome": {"mode": "uniform", "trees": [["sin", "x"]]}}
    stale_seed = client.post(f"{evolution}/seeds", json={**seed, "expected_version": body["version"] + 1})
    assert stale_seed.status_code == 409 and client.get(evolution).get_json() == body
    seeded = client.post(f"{evolution}/seeds", json={**seed, "expected_version": body["version"]})
    assert seeded.status_code == 201
    displaced = body["shown"][-1]["id"]
    assert displaced not in [i["id"] for i in seeded.get_json()["shown"]]
    for field in ("picks", "rejects"):
        extra = {"picks": [seeded.get_json()["shown"][0]["id"]]} if field == "rejects" else {}
        response = client.post(f"{evolution}/steps", json={**extra, field: [displaced]})
        assert response.status_code == 409, response.get_json()
        assert "no longer on show" in response.get_json()["detail"]
    # An id it never gave out is still the client's mistake.
    for never in ("999999", "007", "1" * 30):
        assert client.post(f"{evolution}/steps", json={"picks": [never]}).status_code == 422
    assert client.get(evolution).get_json() == seeded.get_json()


def test_a_seed_deeper_than_the_runs_height_limit_is_refused(client):
    # Found from outside: a depth-17 seed joined a run of height_limit 2 and stayed.
    body = start(client, seed=3, population=20, height_limit=2, init_depth=[0, 2])
    evolution = f"/api/evolutions/{body['id']}"
    deep = {"genome": {"mode": "uniform", "trees": [["sin", ["sin", ["sin", "x"]]]]}}
    refused = client.post(f"{evolution}/seeds", json=deep)
    assert refused.status_code == 422 and "at most 2 deep" in refused.get_json()["detail"]
    assert client.get(evolution).get_json() == body
    assert client.post(f"{evolution}/seeds", json={"genome": {"mode": "uniform", "trees": [["sin", ["sin", "x"]]]}}).status_code == 201


def test_concurrent_steps_one_wins_one_conflicts(app):
    client = app.test_client()
    body = start(client, seed=13, population=200)
    url = f"/api/evolutions/{body['id']}/steps"
    pick = body["shown"][0]["id"]
    barrier = threading.Barrier(2)
    statuses = []

    def step():
        local = app.test_client()
        barrier.wait()
        statuses.append(local.post(url, json={"picks": [pick], "generations": 3}).status_code)

    threads = [threading.Thread(target=step) for _ in range(2)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    final = client.get(f"/api/evolutions/{body['id']}").get_json()
    assert sorted(statuses) in ([200, 409], [200, 200])
    # never a lost or duplicated generation: the generation equals 3 x the successes
    assert final["generation"] == 3 * statuses.count(200)
    assert final["version"] == 1 + statuses.count(200)


def test_each_shown_individual_says_where_it_reaches(client):
    # A shift of 30 clamped to max_displacement 3: the box is the model's moved by 3.
    body = client.post("/api/evolutions", json={"params": {"population": 30, "seed": 2, "max_displacement": 3},
                                                "seed_genome": {"mode": "uniform", "trees": [30.0]}}).get_json()
    boxes = [i["extent"] for i in body["shown"]]
    assert all(len(box["low"]) == 3 and len(box["high"]) == 3 for box in boxes)
    assert all(lo <= hi for box in boxes for lo, hi in zip(box["low"], box["high"]))
    stepped = client.post(f"/api/evolutions/{body['id']}/steps", json={"picks": [body["shown"][0]["id"]]}).get_json()
    history = client.get(f"/api/evolutions/{body['id']}/generations/0").get_json()
    assert [i["extent"] for i in history["shown"]] == boxes
    assert all(i["extent"] is not None for i in stepped["shown"])
    shifted = [box for box, ind in zip(boxes, body["shown"]) if ind["text"] == "30"]  # whole numbers print without ".0"
    assert shifted, [i["text"] for i in body["shown"]]
    # The human is 10 tall (y): its box shifted by 3 on every axis.
    assert 7 < shifted[0]["high"][1] < 8.5 and -2.5 < shifted[0]["low"][1] < -1


def test_the_history_says_which_generations_it_holds(client):
    body = start(client, seed=5, population=20)
    picks = [body["shown"][0]["id"]]
    one = client.post(f"/api/evolutions/{body['id']}/steps", json={"picks": picks}).get_json()
    client.post(f"/api/evolutions/{body['id']}/steps", json={"picks": [one["shown"][0]["id"]], "generations": 4})
    listed = client.get(f"/api/evolutions/{body['id']}/generations")
    assert listed.status_code == 200
    assert listed.get_json() == {"evolution_id": body["id"], "numbers": [0, 1, 5]}
    branch = client.post(f"/api/evolutions/{body['id']}/branches", json={"generation": 1}).get_json()
    assert client.get(f"/api/evolutions/{branch['id']}/generations").get_json()["numbers"] == [1]
    missing = client.get("/api/evolutions/" + "x" * 32 + "/generations")
    assert missing.status_code == 404 and missing.content_type.startswith("application/problem+json")
