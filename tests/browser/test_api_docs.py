"""The interactive API docs render offline, under the strict CSP."""


def test_api_docs_render_every_endpoint(browser, live_server):
    page = browser.new_page()
    errors = []
    page.on("pageerror", lambda error: errors.append(str(error)))
    page.on("console", lambda message: message.type == "error" and errors.append(message.text))
    page.on("response", lambda response: response.status >= 400 and errors.append(f"{response.status} {response.url}"))
    page.goto(live_server + "/api/docs")
    page.wait_for_selector(".opblock", timeout=30_000)
    summaries = page.locator(".opblock-summary-path").all_inner_texts()
    assert any("/api/evolutions/{evolution_id}/steps" in s.replace("\u200b", "") for s in summaries)
    assert len(summaries) >= 15
    assert errors == []
    page.close()
