"""Driving the viewer in Debian's headless chromium (Selenium with /usr/bin/chromedriver).

Nothing is downloaded: the browser and its driver are the Debian packages that
scripts/setup.sh installs; without them the browser tests are skipped.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
CHROMIUM, DRIVER = Path("/usr/bin/chromium"), Path("/usr/bin/chromedriver")
MISSING = None if CHROMIUM.exists() and DRIVER.exists() else (
    "Debian's chromium and chromium-driver are not installed (/usr/bin/chromium, /usr/bin/chromedriver; "
    "scripts/setup.sh installs them with apt-get)")
FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--window-size=1060,880", "--hide-scrollbars")
WAIT = 90  # seconds a page may take to solve and draw (polled, never timed)


def browser(profile: Path) -> Any:
    """A headless chromium with a fresh profile."""
    from selenium import webdriver
    from selenium.webdriver.chrome.options import Options
    from selenium.webdriver.chrome.service import Service

    opts = Options()
    for f in FLAGS:
        opts.add_argument(f)
    opts.add_argument(f"--user-data-dir={profile}")
    opts.binary_location = str(CHROMIUM)
    return webdriver.Chrome(service=Service(str(DRIVER)), options=opts)


@contextmanager
def viewer(spec: str, save_dir: Path) -> Iterator[str]:
    """``reachavoid view SPEC --no-browser`` as a whole process: its URL; Ctrl-C at the end."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    p = subprocess.Popen([sys.executable, "-m", "reachavoid.cli", "view", spec, "--no-browser",
                          "--save-dir", str(save_dir)], cwd=ROOT, env=env, stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)
    try:
        line = p.stdout.readline() if p.stdout else ""
        assert line.startswith("reachavoid view: http://127.0.0.1:"), (line, p.stderr and p.stderr.read())
        yield line.split(": ", 1)[1].strip()
    finally:
        p.send_signal(signal.SIGINT)
        _, err = p.communicate(timeout=30)
    assert p.returncode == 0 and err.strip() == "reachavoid view: stopped", err


def until(driver: Any, script: str, what: str) -> Any:
    """Wait until the page's ``script`` returns a true value (polled), and return it."""
    from selenium.webdriver.support.ui import WebDriverWait

    return WebDriverWait(driver, WAIT, poll_frequency=0.05).until(
        lambda d: d.execute_script(script), message=f"the page never showed {what}: "
        + str(driver.execute_script("return document.getElementById('message').textContent")))


def open_page(driver: Any, url: str) -> dict[str, Any]:
    """Load the page, wait for the solved scene and its first region; the page's state."""
    driver.get(url)
    until(driver, "return document.body.dataset.status === 'ready'", "the solved scene")
    until(driver, "return RA.S.scene.kind === 'grid-arena' || RA.S.regions >= 1", "a region")
    return state(driver)


def state(driver: Any) -> dict[str, Any]:
    return driver.execute_script("return JSON.parse(JSON.stringify(RA.S))")


def settled(driver: Any) -> dict[str, Any]:
    """The state once no step and no region request is in flight."""
    until(driver, "return !RA.S.busy && !RA.regionBusy()", "the end of the requests")
    return state(driver)


def _pixel(driver: Any, world: list[float]) -> tuple[float, float]:
    x, y = driver.execute_script("return RA.toCanvas(arguments[0])", world)
    return float(x), float(y)


def drag(driver: Any, src: list[float], dst: list[float]) -> None:
    """Press the mouse at world point ``src`` on the canvas, move to ``dst`` in steps, release."""
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.by import By

    canvas = driver.find_element(By.ID, "canvas")
    w, h = canvas.size["width"], canvas.size["height"]
    (sx, sy), (dx, dy) = _pixel(driver, src), _pixel(driver, dst)
    chain = ActionChains(driver).move_to_element_with_offset(canvas, int(sx - w / 2), int(sy - h / 2))
    chain.click_and_hold()
    for _ in range(4):
        chain.move_by_offset(int((dx - sx) / 4), int((dy - sy) / 4))
    chain.release().perform()


def click(driver: Any, world: list[float]) -> None:
    """A click at a world point of the canvas."""
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.by import By

    canvas = driver.find_element(By.ID, "canvas")
    x, y = _pixel(driver, world)
    w, h = canvas.size["width"], canvas.size["height"]
    ActionChains(driver).move_to_element_with_offset(canvas, int(x - w / 2), int(y - h / 2)).click().perform()


def press(driver: Any, key: str) -> None:
    """An arrow key on the canvas (``"right"``, ``"up"``, ...): the attacker steps that way."""
    from selenium.webdriver.common.by import By
    from selenium.webdriver.common.keys import Keys

    driver.find_element(By.ID, "canvas").send_keys(getattr(Keys, f"ARROW_{key.upper()}"))


def button(driver: Any, ident: str) -> None:
    from selenium.webdriver.common.by import By

    driver.find_element(By.ID, ident).click()
