"""scripts/view.py driven in a real headless browser: Chromium (the system's, e.g. Debian's ``chromium``) through
Playwright, on a policy trained for one iteration. The character moves between two screenshots; Pause stops it
(two screenshots equal where it is, the NR text unchanged); Restart, the clip and speed menus and Play respond.
One screenshot of the shipped backflip is kept as ``benchmarks/viewer.png``.

Slow (``pytest -m slow tests/test_viewer_browser.py``): it needs a browser outside the Python install
(``apt-get install -y chromium``; ``MIMIC_CHROMIUM=<path>`` names another) and ``pip install -e ".[browser-test]"``;
without either it is skipped, saying which is missing."""

import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

from mimic import PROJECT_ROOT
from tests.subprocesses import sigint_as_from_a_terminal
from tests.tiny_run import write_run

pytestmark = pytest.mark.slow
sync_api = pytest.importorskip("playwright.sync_api", reason="the browser test needs playwright: "
                               "pip install -e \".[browser-test]\"")

SCRIPT = PROJECT_ROOT / "scripts" / "view.py"
SCREENSHOT = PROJECT_ROOT / "benchmarks" / "viewer.png"
SHIPPED = "humanoid/backflip"  # the policy of the screenshot (assets/policies)
CHROMIUM_NAMES = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")
# Software WebGL (SwiftShader): the headless machines of CI have no GPU.
CHROMIUM_ARGS = ["--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader"]
VIEWPORT = {"width": 960, "height": 640}
# One real iteration of the default humanoid walk, on two clips for the clip menu; a non-zero last actor layer.
RUN = ["env.num_envs=2", "train.steps_per_env=8", "train.max_iterations=1", "train.eval_every=0",
       "train.log_every=0", "train.checkpoint_every=1", "algo.actor_hidden=[64]", "algo.critic_hidden=[16]",
       "algo.num_epochs=1", "algo.num_minibatches=1", "algo.actor_out_init=0.3", "algo.hidden_precision=float32",
       "skill.clips=[walk,run]"]
START_TIMEOUT_S = 240  # the viewer loads torch, the run and its env on a busy CPU
MIN_CHARACTER_PIXELS = 2000


def find_chromium() -> str | None:
    named = os.environ.get("MIMIC_CHROMIUM")
    if named:
        return named if os.path.exists(named) else shutil.which(named)
    return next((path for path in map(shutil.which, CHROMIUM_NAMES) if path), None)


def free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


def character_pixels(shot: np.ndarray) -> np.ndarray:
    """[H, W] bool: the character's orange (mimic.render.CHARACTER_RGBA, lit and shaded); the ghost is blue, the
    ground grey and white, the panel white and blue."""
    r, g, b = (shot[..., i].astype(int) for i in range(3))
    return (r > 110) & (r - b > 60) & (r > g) & (g > b)


@pytest.fixture(scope="module")
def chromium():
    path = find_chromium()
    if path is None:
        pytest.skip("no chromium found: apt-get install -y chromium (or set MIMIC_CHROMIUM=<path to a Chromium>)")
    return path


@pytest.fixture(scope="module")
def viewer(chromium, tmp_path_factory):
    """The URL of scripts/view.py serving a run trained for one iteration; stopped with Ctrl-C afterwards."""
    run = write_run(tmp_path_factory.mktemp("viewer_browser") / "run", *RUN, train=True)
    yield from serve(f"run={run}")


@pytest.fixture(scope="module")
def shipped_viewer(chromium):
    """The URL of scripts/view.py serving the shipped backflip (assets/policies)."""
    yield from serve(f"policy={SHIPPED}")


def serve(target: str):
    """scripts/view.py serving ``target`` (run= or policy=) on a free port: its URL, then Ctrl-C."""
    port = free_port()
    process = subprocess.Popen([sys.executable, str(SCRIPT), target, f"port={port}"], cwd=PROJECT_ROOT,
                               stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                               preexec_fn=sigint_as_from_a_terminal)
    output, started = [], threading.Event()

    def read():
        for line in process.stdout:
            output.append(line)
            if line.startswith("viewer: http"):
                started.set()

    threading.Thread(target=read, daemon=True).start()
    if not started.wait(START_TIMEOUT_S) or process.poll() is not None:
        process.kill()
        pytest.fail("scripts/view.py did not start:\n" + "".join(output))
    yield f"http://127.0.0.1:{port}"
    process.send_signal(signal.SIGINT)
    try:
        assert process.wait(30) == 130, "".join(output)  # Ctrl-C: the page closed, the message, status 130
    finally:
        if process.poll() is None:
            process.kill()


@pytest.fixture(scope="module")
def browser(chromium):
    with sync_api.sync_playwright() as playwright:
        launched = playwright.chromium.launch(executable_path=chromium, args=CHROMIUM_ARGS)
        try:
            yield launched
        finally:
            launched.close()


@pytest.fixture(scope="module")
def page(viewer, browser):
    tab = open_tab(browser, viewer)
    yield tab
    tab.close()


def dismiss_software_webgl_note(tab, timeout_ms: int) -> None:
    """Close viser's note on software WebGL, if it shows (a machine with a GPU shows none)."""
    try:
        tab.locator("#webgl-software-rendering button").click(timeout=timeout_ms)
    except sync_api.TimeoutError:
        pass


def open_tab(browser, url: str):
    """A browser tab on the viewer at ``url``, once the character is on screen."""
    tab = browser.new_page(viewport=VIEWPORT)
    tab.goto(url)
    status(tab)  # the panel is there: connected
    dismiss_software_webgl_note(tab, timeout_ms=10_000)
    deadline = time.monotonic() + 60
    while character_pixels(screenshot(tab)).sum() < MIN_CHARACTER_PIXELS:
        assert time.monotonic() < deadline, "the character never appeared on the page"
        tab.wait_for_timeout(500)
    return tab


def screenshot(tab) -> np.ndarray:
    import io

    from PIL import Image

    return np.asarray(Image.open(io.BytesIO(tab.screenshot())).convert("RGB"))


def status(tab) -> str:
    """The panel's status text (ViewerPage's markdown)."""
    line = tab.get_by_text(re.compile(r"^NR \d")).first
    line.wait_for(timeout=60_000)
    return line.evaluate("element => element.closest('div').innerText")


def choose(tab, menu: str, option: str) -> None:
    tab.get_by_label(menu).click()
    tab.get_by_role("option", name=option, exact=True).click()


def wait_for_status(tab, pattern: str, timeout_s: float = 30) -> str:
    deadline = time.monotonic() + timeout_s
    while not re.search(pattern, text := status(tab)):
        assert time.monotonic() < deadline, f"the status never matched {pattern!r}: {text!r}"
        tab.wait_for_timeout(200)
    return text


def test_the_character_moves_and_the_controls_respond(page):
    first, first_status = screenshot(page), status(page)
    page.wait_for_timeout(1500)
    second, second_status = screenshot(page), status(page)
    where = character_pixels(first) | character_pixels(second)
    assert character_pixels(first).sum() >= MIN_CHARACTER_PIXELS
    moved = (np.abs(first.astype(int) - second.astype(int)).max(-1) > 30) & where
    assert moved.sum() > 300, f"only {moved.sum()} pixels of the character changed in 1.5 s"
    assert first_status != second_status  # the live NR and the step count go on

    page.get_by_role("button", name="Pause").click()
    page.get_by_role("button", name="Play").wait_for()
    paused_status = wait_for_status(page, r", paused")
    page.wait_for_timeout(500)  # the last frame's messages arrive
    held, held_status = screenshot(page), status(page)
    page.wait_for_timeout(1500)
    later, later_status = screenshot(page), status(page)
    assert held_status == later_status and "paused" in paused_status
    where = character_pixels(held) | character_pixels(later)
    assert where.sum() >= MIN_CHARACTER_PIXELS and np.array_equal(held[where], later[where])

    page.get_by_role("button", name="Restart").click()
    wait_for_status(page, r"step 0 / ")
    choose(page, "Speed", "2x")
    wait_for_status(page, r", 2x")
    choose(page, "Clip", "run")
    text = wait_for_status(page, r"step 0 / .*clip run")
    assert "paused" in text
    page.get_by_role("button", name="Play").click()
    page.get_by_role("button", name="Pause").wait_for()
    wait_for_status(page, r"(?m)step [1-9]\d* / .*, clip run, 2x$")  # playing again: no ", paused"


def test_a_shipped_policy_plays_in_the_viewer(shipped_viewer, browser):
    """The shipped backflip in the page, mid-flip: the screenshot of benchmarks/viewer.png."""
    tab = open_tab(browser, shipped_viewer)
    wait_for_status(tab, r"step 1[2-9] / ", timeout_s=60)  # the pause lands in the first flip's flight
    tab.get_by_role("button", name="Pause").click()
    tab.get_by_role("button", name="Play").wait_for()
    wait_for_status(tab, r", paused")
    dismiss_software_webgl_note(tab, timeout_ms=2_000)
    tab.wait_for_timeout(500)
    assert character_pixels(screenshot(tab)).sum() >= MIN_CHARACTER_PIXELS
    SCREENSHOT.parent.mkdir(exist_ok=True)
    SCREENSHOT.write_bytes(tab.screenshot())
    tab.close()
