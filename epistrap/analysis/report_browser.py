"""Open a ``report.html`` in a real headless Chromium and check it (#38): no console errors,
every image decoded, the leaderboard reorders on a header click, the expected sections present,
and a screenshot. Used by ``tests/test_report_browser.py`` and by ``epistrap report
--screenshot`` (the committed screenshots come from this code).

Driven by Playwright's Python client pointed at the system's Chromium (Debian's ``chromium``
package): no browser is downloaded at run time. :func:`find_chromium` says which binary, or
None; callers skip with its one-line reason.
"""

from __future__ import annotations

import os
import shutil
from pathlib import Path

from epistrap.utils import EpistrapError

#: flags for a closed network: without the background-networking ones Chromium keeps trying to
#: reach Google's hosts, and as root it needs --no-sandbox
CHROMIUM_ARGS = [
    "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync",
]  # fmt: skip


def find_chromium() -> str | None:
    """$EPISTRAP_CHROMIUM, else ``chromium`` / ``chromium-browser`` / ``google-chrome`` on PATH."""
    env = os.environ.get("EPISTRAP_CHROMIUM")
    if env:
        return env if Path(env).is_file() else None
    for name in ("chromium", "chromium-browser", "google-chrome"):
        path = shutil.which(name)
        if path:
            return path
    return None


def why_unavailable() -> str | None:
    """One line saying why the browser check cannot run here, or None when it can."""
    if find_chromium() is None:
        return "no Chromium installed (apt-get install chromium, or set EPISTRAP_CHROMIUM)"
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        return "Playwright's Python client is not installed (pip install -e '.[dev]')"
    return None


_IMAGES_JS = "Array.from(document.images).map(i => [i.alt, i.complete, i.naturalWidth])"
_FIRST_COLUMN_JS = (
    "(id) => Array.from(document.querySelectorAll('#' + id + ' tbody tr'))"
    ".map(r => r.cells[0].textContent + '|' + r.cells[1].textContent)"
)


def check_report(html_path: str | Path, screenshot: str | Path | None = None,
                 sort_column: int = 3, section: str | None = None) -> dict:  # fmt: skip
    """Load ``html_path`` from disk in headless Chromium and return what it found:
    ``console_errors`` (console errors and page errors), ``images`` (alt, complete,
    naturalWidth), ``sections`` (the ids present), ``leaderboard_before`` / ``_after`` (the
    first two cells of each leaderboard row before and after clicking header ``sort_column``,
    empty when the page has no leaderboard); writes a ``screenshot`` PNG if given: of the whole
    page, or of the section whose id is ``section`` (an unknown id is a one-line error)."""
    why = why_unavailable()
    if why:
        raise EpistrapError(f"browser check: {why}")
    from playwright.sync_api import Error as PlaywrightError

    try:
        return _check(Path(html_path), screenshot, sort_column, section)
    except PlaywrightError as e:  # Chromium failed to start or the page to load: one line
        first = (str(e).strip().splitlines() or [type(e).__name__])[0]
        raise EpistrapError(f"browser check of {html_path}: {first}") from None


def _check(html_path: Path, screenshot, sort_column: int, section: str | None) -> dict:
    from playwright.sync_api import sync_playwright

    url = html_path.resolve().as_uri()
    errors: list[str] = []
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=find_chromium(), args=CHROMIUM_ARGS)
        try:
            page = browser.new_page(viewport={"width": 1200, "height": 900})
            page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
            page.on("pageerror", lambda e: errors.append(str(e)))
            page.goto(url, wait_until="load")
            images = [tuple(x) for x in page.evaluate(_IMAGES_JS)]
            sections = page.evaluate(
                "Array.from(document.querySelectorAll('section[data-section]')).map(s => s.id)"
            )
            before = after = []
            if page.query_selector("#leaderboard-table") is not None:
                before = page.evaluate(_FIRST_COLUMN_JS, "leaderboard-table")
                page.click(f"#leaderboard-table thead th:nth-child({sort_column + 1})")
                after = page.evaluate(_FIRST_COLUMN_JS, "leaderboard-table")
            if screenshot is not None and section is None:
                page.screenshot(path=str(screenshot), full_page=True)
            elif screenshot is not None:
                if section not in sections:
                    raise EpistrapError(
                        f"--section {section!r}: the page has {', '.join(sections)}"
                    )
                page.locator(f"#{section}").screenshot(path=str(screenshot))
        finally:
            browser.close()
    return dict(console_errors=errors, images=images, sections=sections,
                leaderboard_before=before, leaderboard_after=after)  # fmt: skip
