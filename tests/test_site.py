"""The course website: built with Sphinx + MyST-NB (every lesson's page, one lesson executed, as CI
can afford), then opened in headless Chromium: the index lists every lesson, every page loads
without a console error, and every image is present and decoded."""
import functools
import http.server
import os
import shutil
import threading

import pytest

from demlab import site

pytest.importorskip("myst_nb", reason="the site needs Sphinx and MyST-NB (pip install -e '.[test]')")
webdriver = pytest.importorskip("selenium.webdriver", reason="the browser check needs selenium (the test extra)")

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
DRIVER = shutil.which("chromedriver")
# one lesson with `%matplotlib inline`, one drawing through the kernel's default backend
EXECUTED = ["04_friction", "06_algorithm"]


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    out = str(tmp_path_factory.mktemp("site") / "site")
    info = site.build_site(out, execute=EXECUTED)
    return info


class _QuietHandler(http.server.SimpleHTTPRequestHandler):
    def log_message(self, *args):
        pass


@pytest.fixture(scope="module")
def server(built):
    handler = functools.partial(_QuietHandler, directory=built["out"])
    httpd = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    thread = threading.Thread(target=httpd.serve_forever, daemon=True)
    thread.start()
    yield f"http://127.0.0.1:{httpd.server_address[1]}"
    httpd.shutdown()
    httpd.server_close()


@pytest.fixture(scope="module")
def browser():
    if CHROMIUM is None or DRIVER is None:
        pytest.skip("headless Chromium and its driver are not installed (Debian: apt-get install chromium "
                    "chromium-driver; .ci/run installs them)")
    from selenium.webdriver.chrome.options import Options
    from selenium.webdriver.chrome.service import Service
    opts = Options()
    opts.binary_location = CHROMIUM
    for arg in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage", "--window-size=1200,900"):
        opts.add_argument(arg)
    opts.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver = webdriver.Chrome(service=Service(DRIVER), options=opts)
    driver.set_page_load_timeout(60)
    yield driver
    driver.quit()


def _pages(out):
    return sorted(os.path.relpath(os.path.join(d, f), out) for d, _, files in os.walk(out) for f in files
                  if f.endswith(".html") and not d.startswith(os.path.join(out, "_")))


def _open(browser, url):
    browser.get_log("browser")       # drop what an earlier page left
    browser.get(url)
    browser.execute_async_script("const done = arguments[0]; if (document.readyState === 'complete') done(); "
                                 "else window.addEventListener('load', () => done());")
    # and after MathJax has typeset the page (its fonts load then)
    browser.execute_async_script("const done = arguments[0]; "
                                 "if (window.MathJax && MathJax.Hub) MathJax.Hub.Queue(() => done()); else done();")
    images = browser.execute_script(
        "return Array.from(document.images).map(i => [i.getAttribute('src'), i.complete, i.naturalWidth]);")
    errors = [e for e in browser.get_log("browser") if e["level"] == "SEVERE"]
    return images, errors


def test_the_index_lists_every_lesson(built, server, browser):
    names = site.lesson_names(os.path.join(site.ROOT, "solutions"))
    assert built["lessons"] == names and len(names) >= 10
    browser.get(server + "/index.html")
    links = browser.execute_script("return Array.from(document.querySelectorAll('article a')).map(a => [a.href, a.textContent]);")
    for name in names:
        title = site.lesson_title(os.path.join(site.ROOT, "solutions", name, "lesson.ipynb"))
        assert any(href.endswith(f"/lessons/{name}/lesson.html") and title in text.replace("\n", " ")
                   for href, text in links), (name, title)


def test_every_page_loads_without_a_console_error_and_its_images_decode(built, server, browser):
    pages = _pages(built["out"])
    assert {"index.html", "tour.html", "grading.html", "glossary.html"} <= set(pages)
    assert len([p for p in pages if p.startswith("lessons")]) == len(built["lessons"])
    seen_images = {}
    for page in pages:
        images, errors = _open(browser, f"{server}/{page}")
        assert errors == [], (page, errors)
        broken = [src for src, complete, width in images if not complete or width == 0]
        assert broken == [], (page, broken)
        seen_images[page] = len(images)
    # the executed lessons' figures are on their pages (lesson 4: its own and the slider's fallback)
    assert seen_images["lessons/04_friction/lesson.html"] >= 5
    assert seen_images["lessons/06_algorithm/lesson.html"] >= 2


def test_the_index_animation_is_a_decoded_gif(built, server, browser):
    import io
    import urllib.request
    from PIL import Image
    browser.get(server + "/index.html")
    gifs = browser.execute_script("return Array.from(document.images).filter(i => i.src.endsWith('.gif'))"
                                  ".map(i => [i.src, i.complete, i.naturalWidth, i.naturalHeight]);")
    assert len(gifs) == 1 and gifs[0][1] and gifs[0][2] > 100 and gifs[0][3] > 100, gifs
    with urllib.request.urlopen(gifs[0][0]) as response:
        im = Image.open(io.BytesIO(response.read()))
        assert im.format == "GIF" and im.n_frames >= 20      # an animation, 0.1 time units a frame


def test_mathematics_is_typeset_offline_and_the_pages_carry_the_course(built, server, browser):
    browser.get(f"{server}/lessons/04_friction/lesson.html")
    if built["mathjax"]:
        typeset = browser.execute_async_script(
            "const done = arguments[0]; const t0 = Date.now(); (function wait() {"
            " const n = document.querySelectorAll('.MathJax_CHTML, mjx-container').length;"
            " if (n > 0 || Date.now() - t0 > 20000) done(n); else setTimeout(wait, 200); })();")
        assert typeset > 5
    browser.get(f"{server}/glossary.html")
    text = browser.find_element("tag name", "article").text
    assert "coefficient de restitution" in text and "ressort tangentiel" in text and "chaînes de forces" in text
    browser.get(f"{server}/tour.html")
    assert "Simulation(scene)" in browser.find_element("tag name", "article").text
    browser.get(f"{server}/grading.html")
    assert "demlab grade" in browser.find_element("tag name", "article").text


def test_unknown_lessons_are_refused_with_the_names_that_exist(tmp_path):
    from demlab.errors import SceneError
    with pytest.raises(SceneError, match="04_friction"):
        site.build_site(str(tmp_path / "s"), lessons=["04_frictoin"])
