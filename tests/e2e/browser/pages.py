"""The dashboard's page in a browser tab: what the browser modules share besides their fixtures
(those are in tests/e2e/browser/conftest.py): the Chromium the tests drive, the window size, and the
helpers that open a tab and work its controls the way a user does.

Not a test module: imported by the ``test_*.py`` modules here and by their conftest.py.
"""

from __future__ import annotations

import re
import time

from tests.support.servers import session_of

CHROMIUM = "/usr/bin/chromium"  # Debian's chromium (no browser is downloaded)
FLAGS = [
    "--no-sandbox", "--disable-gpu", "--disable-background-networking", "--disable-component-update",
    "--disable-sync", "--no-first-run", "--use-gl=angle", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
]
VIEWPORT = {"width": 1100, "height": 750}


def open_page(browser, host, dialogs: list | None = None, viewport: dict = VIEWPORT, folders=("Playback",)):
    """A new tab on ``host`` (the server, or any of its sessions), its session's first result shown;
    the session is ``page.mrtrack_session``. With ``dialogs``, the message of any dialog a script opens
    is appended to it (and the dialog dismissed). The GUI folders named in ``folders`` are opened, as a
    user opens them (Playback starts closed: the tests of its controls find it open)."""
    host = getattr(host, "host", host)

    def connect():
        page = browser.new_context(viewport=viewport, accept_downloads=True).new_page()
        if dialogs is not None:
            page.on("dialog", lambda d: (dialogs.append(d.message), d.dismiss()))
        page.goto(f"http://127.0.0.1:{host.port}/")
        page.locator("#h2norm").wait_for(timeout=20_000)
        return page

    page, session = session_of(host, connect)
    page.mrtrack_session = session
    for title in folders:
        open_folder(page, title)
    return page


def folder_header(page, title: str):
    """The header of the GUI folder ``title`` (a click on it opens or closes the folder)."""
    header = page.locator(".mantine-Paper-root", has_text=re.compile(rf"^{re.escape(title)}$")).first
    header.wait_for(timeout=20_000)
    return header


def folder_open(page, title: str) -> bool:
    """Whether the GUI folder ``title`` shows its controls (viser keeps a closed folder's controls in the page,
    hidden)."""
    return folder_header(page, title).evaluate(
        "e => !!e.nextElementSibling && e.nextElementSibling.getAttribute('aria-hidden') !== 'true'")


def open_folder(page, title: str, tries: int = 3) -> None:
    """Open the GUI folder ``title`` with a click on its header, unless it is open (a click while the panel
    is still being drawn may be lost: then it is clicked again)."""
    for _ in range(tries):
        if folder_open(page, title):
            break
        folder_header(page, title).click()
        deadline = time.monotonic() + 5.0
        while time.monotonic() < deadline and not folder_open(page, title):
            time.sleep(0.05)
    folder_header(page, title).locator("xpath=following-sibling::*[1]").wait_for(state="visible", timeout=10_000)


def label_of(page, label: str):
    lab = page.locator("label", has_text=re.compile(rf"^{re.escape(label)}$")).first
    lab.wait_for(timeout=10_000)
    return lab


def by_label(page, label: str):
    """The element a viser GUI label points at (its `for` id)."""
    return page.locator(f"[id='{label_of(page, label).get_attribute('for')}']")


def input_of(page, label: str):
    """The visible text/number box in the GUI row of ``label`` (for a slider: its number box)."""
    row = label_of(page, label).locator("xpath=ancestor::div[contains(@class, 'mantine-Flex-root')][1]")
    return row.locator("input:not([type=hidden])").first


def set_number(page, label: str, value) -> None:
    box = input_of(page, label)
    box.fill(str(value))
    box.press("Enter")


def tab(page, name: str) -> None:
    page.get_by_role("tab", name=name).click()


def shown_norm(page) -> float:
    return float(page.locator("#h2norm").inner_text())


def choose(page, label: str, option: str, tries: int = 3) -> None:
    """Pick ``option`` in the viser dropdown (a Mantine Select) labelled ``label``. An update of the
    dropdown's options from the server (the edit just before removed "<name> (edited)", say) re-renders
    it and may close the list as it opens: then it is opened again, as a user would."""
    from playwright.sync_api import Error as PlaywrightError

    for k in range(tries):
        by_label(page, label).click()
        item = page.get_by_role("option", name=option, exact=True)
        try:
            item.wait_for(timeout=5_000)
            item.click(timeout=5_000)
            return
        except PlaywrightError:
            if k == tries - 1:
                raise
            page.keyboard.press("Escape")


def next_frames(page, n: int = 2) -> None:
    """Until the page has drawn ``n`` more animation frames: what the page was sent before is on screen."""
    page.evaluate("""(n) => new Promise(done => {
        const step = (k) => k <= 0 ? done() : requestAnimationFrame(() => step(k - 1));
        step(n); })""", n)
