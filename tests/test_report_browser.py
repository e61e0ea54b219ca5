"""report.html in a real headless browser (Debian's chromium, driven by Playwright): it opens
from disk without asking the network for anything and without a console error, the replay is
drawn and its vehicle is on screen where the time series says at the time the timeline is at,
play moves it, the event markers jump to the events, and Table 2's numbers are table2.json's.

UAM_COSIM_REPLAY_SCREENSHOT=PATH also saves the replay's screenshot there (docs/report-replay.png)."""
import json
import os
import shutil

import numpy as np
import pytest

from cosim import api
from cosim.report.folder_data import read_folder
from cosim.report.scene import frames
from scenarios import make

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
pytestmark = pytest.mark.skipif(CHROMIUM is None, reason="chromium is not installed (apt-get install chromium; "
                                                         ".ci/run installs it)")
sync_api = pytest.importorskip("playwright.sync_api", reason="playwright (the test extra) is not installed")

# A hop: a diagonal move with the arm swinging out, a gust, then the object picked up.
HOP = {
    "name": "hop",
    "stop_time": 4.0,
    "start": {"q": [0.0, 0.0, 0.0, 0.5, 2.7, 1.0, 0.0, 0.0, 0.0]},
    "planner": {"kind": "straight"},
    "segment": [{"kind": "move", "start": 0.0, "end": 3.0, "target": [1.7, 3.3, 1.0]},
                {"kind": "hold", "start": 3.0, "end": 4.0}],
    "disturbance": [{"start": 1.0, "end": 2.0, "y": 1.0}, {"start": 3.5, "z": -1.8}],
}
LOAD_MS = 240_000      # a software-rendered WebGL page on a shared machine: slow, never hung
SHOTS = [0.0, 1.2, 1.8, 3.0]   # s: the replay's times the vehicle is looked for at


@pytest.fixture(scope="module")
def compared(tmp_path_factory, fmus):
    c = api.compare(make(HOP), ["hinf", "winf"], out=tmp_path_factory.mktemp("hop"), figures=False,
                    log=lambda line: None)
    assert c.problems == [] and all(s == "completed" for s in c.statuses.values())
    return c.folder


@pytest.fixture(scope="module")
def page(compared):
    """The report opened from disk; every request that is not a file is recorded and refused,
    and every console error or uncaught exception recorded."""
    with sync_api.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=["--enable-unsafe-swiftshader",
                                                                    "--use-angle=swiftshader"])
        tab = browser.new_page(viewport={"width": 1500, "height": 1100})
        tab.set_default_timeout(LOAD_MS)
        tab.set_default_navigation_timeout(LOAD_MS)
        tab.asked, tab.errors = [], []

        def route(r):
            if r.request.url.startswith("file://"):
                r.continue_()
            else:
                tab.asked.append(r.request.url)
                r.abort()
        tab.route("**/*", route)
        tab.on("console", lambda m: tab.errors.append(m.text) if m.type == "error" else None)
        tab.on("pageerror", lambda e: tab.errors.append(str(e)))
        tab.goto((compared / "report.html").as_uri(), timeout=LOAD_MS)
        tab.wait_for_function("document.body.dataset.replayFrame === '0'", timeout=LOAD_MS)
        yield tab
        browser.close()


def frame_of(tab, t):
    return int(round(t / tab.evaluate("window.uamReplay.step")))


def scrub(tab, frame):
    """Move the timeline's slider to `frame` as a user does, and wait for the views to be drawn."""
    tab.eval_on_selector("#replay-time", "(s, k) => { s.value = k; s.dispatchEvent(new Event('input')); }", frame)
    tab.wait_for_function(f"document.body.dataset.replayFrame === '{frame}'", timeout=LOAD_MS)


def vehicle_on_screen(tab, view):
    """The centre (x, y) in pixels of the vehicle in the first replay view, seen from above with
    everything but the vehicle hidden: the mean of the pixels that are not background."""
    from PIL import Image
    import io
    png = tab.locator(f"#replay-{view}").screenshot()
    rgb = np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(int)
    dark = np.argwhere(rgb.sum(axis=2) < 3 * 160)
    dark = dark[dark[:, 0] > 40]          # below the view's title
    assert len(dark) > 30, "the vehicle is not drawn"
    return np.array([dark[:, 1].mean(), dark[:, 0].mean()])


def test_the_page_asks_the_network_for_nothing_and_logs_no_error(page):
    assert page.asked == [] and page.errors == []
    assert page.evaluate("typeof Plotly") == "object"           # the inlined plotly.js ran


def test_the_replay_is_drawn(page):
    from PIL import Image
    import io
    shot = np.asarray(Image.open(io.BytesIO(page.locator("#replay-views").screenshot())).convert("RGB"))
    colours = len(np.unique(shot.reshape(-1, 3), axis=0))
    not_white = (shot.sum(axis=2) < 740).mean()
    assert colours > 50 and not_white > 0.05, "the replay's views are blank"
    assert page.locator(".replay-view").count() == 2


def test_turning_one_view_turns_the_others(page):
    eye = {"x": 0.3, "y": -1.4, "z": 0.8}
    page.evaluate("eye => Plotly.relayout('replay-0', {'scene.camera.eye': eye})", eye)
    page.wait_for_function("eye => { const e = document.getElementById('replay-1').layout.scene.camera.eye; "
                           "return e && Math.abs(e.x - eye.x) < 1e-9 && Math.abs(e.y - eye.y) < 1e-9; }", arg=eye)


def test_the_events_are_marked_on_the_timeline_and_jump_there(page):
    buttons = page.locator("#replay-event-list button")
    assert [b.split(":")[0] for b in buttons.all_inner_texts()] == ["1 s", "2 s", "3.5 s"]
    assert page.locator(".event-tick").count() == 3
    buttons.nth(2).click()
    page.wait_for_function(f"document.body.dataset.replayFrame === '{frame_of(page, 3.5)}'", timeout=LOAD_MS)
    assert page.inner_text("#replay-clock") == "3.50 s"


def test_the_vehicle_moves_on_screen_the_way_the_data_say(page, compared):
    """Seen from straight above (orthographic), the screen is the x-y plane at one scale: each
    move of the vehicle between two times of the timeline is the data's move (x right, y up),
    scaled by one factor for all of them."""
    page.evaluate("""() => window.uamReplay.views.forEach(div => {
        const keep = ['body', 'rotors', 'arm', 'end effector', 'body origin'];
        Plotly.restyle(div, {visible: div.data.map(t => keep.includes(t.name))});
        Plotly.relayout(div, {'scene.camera': {eye: {x: 0, y: 0, z: 2.5}, up: {x: 0, y: 1, z: 0},
                                               center: {x: 0, y: 0, z: 0}, projection: {type: 'orthographic'}},
                              'scene.xaxis.visible': false, 'scene.yaxis.visible': false,
                              'scene.zaxis.visible': false});
    })""")
    times, runs = frames(read_folder(compared))
    origin = runs[0][1]["origin"]
    seen, data = [], []
    for t in SHOTS:
        k = frame_of(page, t)
        scrub(page, k)
        seen.append(vehicle_on_screen(page, 0))
        data.append(origin[k, :2] * [1, -1])          # screen y grows downwards
    seen, data = np.diff(seen, axis=0), np.diff(data, axis=0)
    assert np.linalg.norm(data, axis=1).min() > 0.3    # the hop moves the vehicle between the shots
    scale = np.linalg.norm(seen, axis=1) / np.linalg.norm(data, axis=1)
    assert scale.min() > 20 and scale.max() / scale.min() < 1.1
    cosines = np.sum(seen * data, axis=1) / np.linalg.norm(seen, axis=1) / np.linalg.norm(data, axis=1)
    assert cosines.min() > 0.99
    shot = os.environ.get("UAM_COSIM_REPLAY_SCREENSHOT")
    if shot:       # the README's picture, from this run: every trace back, the default camera
        page.reload(timeout=LOAD_MS)
        page.wait_for_function("document.body.dataset.replayFrame === '0'", timeout=LOAD_MS)
        scrub(page, frame_of(page, 3.75))
        page.locator("#replay-section").screenshot(path=shot)


def test_play_moves_the_timeline_and_pause_stops_it(page):
    scrub(page, 0)
    page.select_option("#replay-speed", "0.25")     # the 4 s hop in 16 s: paused long before its end
    page.click("#replay-play")
    page.wait_for_function("+document.body.dataset.replayFrame >= 1", polling=50, timeout=LOAD_MS)
    # paused in the same task that sees it playing (a slow machine could otherwise reach the end first)
    was = page.evaluate("() => { const b = document.getElementById('replay-play'); const t = b.textContent; "
                        "b.click(); return t; }")
    assert was == "pause" and page.inner_text("#replay-play") == "play"
    page.wait_for_timeout(500)            # the frame being drawn when paused is finished
    stopped = page.evaluate("+document.body.dataset.replayFrame")
    page.wait_for_timeout(1500)
    assert 1 <= stopped < page.evaluate("window.uamReplay.times.length - 1")
    assert page.evaluate("+document.body.dataset.replayFrame") == stopped
    assert page.evaluate("+document.getElementById('replay-time').value") == stopped


def test_table2_in_the_page_is_table2_json(page, compared):
    table = json.loads((compared / "table2.json").read_text())
    cells = page.eval_on_selector_all("#table2 td[data-value]", """cs => cs.map(c => ({index: c.dataset.index,
        controller: c.dataset.controller || null, kind: c.dataset.kind, value: c.dataset.value, text: c.textContent}))""")
    rows = {r["index"]: r for r in table["rows"]}
    assert len(cells) == len(rows) * 4            # two values, H-infinity's ratio to W-infinity, the paper's
    for c in cells:
        row = rows[c["index"]]
        want = row[c["controller"]] if c["kind"] == "value" else \
            row["ratios"][c["controller"]] if c["kind"] == "ratio" else row["paper_ratio"]
        assert float(c["value"]) == want
        assert c["text"] == f"{want:.{4 if c['kind'] == 'value' else 3}g}"


def test_the_time_series_are_drawn_when_scrolled_to_and_their_time_axes_zoom_together(page):
    page.locator("#fig3").scroll_into_view_if_needed()
    page.wait_for_function("document.getElementById('fig2').dataset.plotted && "
                           "document.getElementById('fig3').dataset.plotted", timeout=LOAD_MS)
    page.evaluate("Plotly.relayout('fig2', {'xaxis.range': [1, 2]})")
    page.wait_for_function("JSON.stringify(document.getElementById('fig3').layout.xaxis.range) === '[1,2]'",
                           timeout=LOAD_MS)
    assert page.evaluate("document.getElementById('fig2')._fullLayout.xaxis5.range") == [1, 2]   # linked inside too
    page.evaluate("Plotly.relayout('fig3', {'xaxis4.range[0]': 0.5, 'xaxis4.range[1]': 1.5})")   # a zoom on f4
    page.wait_for_function("JSON.stringify(document.getElementById('fig2').layout.xaxis.range) === '[0.5,1.5]'",
                           timeout=LOAD_MS)
    assert page.errors == []


def test_no_title_or_legend_is_under_plotly_s_tool_bar(page):
    """Each view's and figure's title, and each legend, is clear of the tool bar plotly draws in
    the top right corner (shown on hover; its place is laid out all the same), so no control
    covers a run's name or its divergence note. Every figure drawn first (they draw when near)."""
    page.locator("#fig3").scroll_into_view_if_needed()
    page.wait_for_function("document.getElementById('fig2').dataset.plotted && "
                           "document.getElementById('fig3').dataset.plotted", timeout=LOAD_MS)
    boxes = page.evaluate("""() => Array.from(document.querySelectorAll('.js-plotly-plot')).map(d => {
        const box = e => { const r = e.getBoundingClientRect(); return [r.left, r.top, r.right, r.bottom]; };
        const bar = d.querySelector('.modebar');
        return {id: d.id, bar: bar ? box(bar) : null,
                words: Array.from(d.querySelectorAll('.gtitle, .legend')).filter(e => e.getBBox().width > 0).map(box)};
    })""")
    assert {b["id"] for b in boxes} >= {"replay-0", "replay-1", "fig2", "fig3"}
    for b in boxes:
        assert b["bar"] is not None and b["words"], b
        l, t, r, bottom = b["bar"]
        for (wl, wt, wr, wb) in b["words"]:
            overlap = min(r, wr) - max(l, wl) > 0 and min(bottom, wb) - max(t, wt) > 0
            assert not overlap, f"{b['id']}: {[wl, wt, wr, wb]} is under the tool bar {b['bar']}"
