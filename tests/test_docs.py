"""The documentation site: it builds in strict mode, its formulas are math and not Markdown
emphasis, its navigation follows the pipeline, and in a real browser, without network, every
page typesets its formulas with no console error."""

import json
import os
import queue
import re
import shutil
import subprocess
import sys
import threading
import time
from functools import partial
from html.parser import HTMLParser
from http.server import SimpleHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path, PurePosixPath

import pytest

ROOT = Path(__file__).parent.parent
PIPELINE = ["index", "theory", "descriptions", "urdf", "mjcf", "checking", "notation", "customized", "kinematics",
            "derivatives", "identification", "c-code", "compiled", "performance", "validation"]
CHROMIUM_NAMES = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")
# Emphasis that Markdown made of a formula's `_` or `*`: prose in <em>/<strong> (code aside)
# has no subscript or TeX character; a formula split by one keeps some of its other `_`.
FORMULA_CHARACTERS = re.compile(r"[_^{}\\]")


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    site_dir = tmp_path_factory.mktemp("site")
    result = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(site_dir)],
        cwd=ROOT, capture_output=True, text=True, env={**os.environ, "NO_MKDOCS_2_WARNING": "1"},
    )
    assert result.returncode == 0, result.stdout + result.stderr
    return site_dir


def pages(site):
    """Every page of the site (mkdocs' 404 page aside) by its path in the site: "" for home."""
    paths = {path.parent.relative_to(site).as_posix(): path for path in site.rglob("index.html")}
    return {("" if name == "." else name + "/"): path for name, path in sorted(paths.items())}


def article(path):
    html = path.read_text(encoding="utf-8")
    return re.search(r"<article\b.*?</article>", html, re.S).group(0)


class Emphasis(HTMLParser):
    """The text of each <em>/<strong>, and whether it lies inside an arithmatex formula."""

    VOID = {"area", "br", "col", "hr", "img", "input", "link", "meta", "source", "wbr"}

    def __init__(self):
        super().__init__()
        self.open = []  # (tag, inside math, index in emphases or None) of enclosing elements
        self.emphases = []  # [text, inside math]

    def handle_starttag(self, tag, attrs):
        if tag in self.VOID:
            return
        in_math = bool(self.open and self.open[-1][1]) or "arithmatex" in (
            dict(attrs).get("class") or "").split()
        is_emphasis = tag in ("em", "strong")
        self.open.append((tag, in_math, len(self.emphases) if is_emphasis else None))
        if is_emphasis:
            self.emphases.append(["", in_math])

    def handle_endtag(self, tag):
        while self.open and self.open.pop()[0] != tag:
            pass

    def handle_data(self, data):
        if any(tag == "code" for tag, _, _ in self.open):
            return
        for _, _, index in self.open:
            if index is not None:
                self.emphases[index][0] += data


def emphases(path):
    parser = Emphasis()
    parser.feed(article(path))
    return parser.emphases


def test_docs_build_strict(site):
    assert (site / "theory" / "index.html").exists()


def test_no_emphasis_inside_math(site):
    inside = [(name, text) for name, path in pages(site).items()
              for text, in_math in emphases(path) if in_math]
    assert not inside


def test_no_formula_lost_to_emphasis(site):
    """`θ̇_i ... v_{i-1}` and `×*)M_k ... ×̄*` once became <em>: write formulas as TeX."""
    stray = [(name, text) for name, path in pages(site).items()
             for text, _ in emphases(path) if FORMULA_CHARACTERS.search(text)]
    assert not stray


def test_emphasis_check_can_fail():
    """The HTML that the two stray italics once gave, and a formula with emphasis in it."""
    parser = Emphasis()
    parser.feed("<p>chain: ω_i = R_iᵀ ω_{i-1} + a_i θ̇<em>i for a revolute joint, v_i = R_iᵀ(v"
                "</em>{i-1} + ω_{i-1}</p><p>B_k = ½[(V_k×<em>)M_k − M_k(V_k×) + (M_k V_k)×̄</em>]"
                '</p><p><span class="arithmatex">\\(x<em>y</em>\\)</span>, '
                "<em>Robot Modeling and Control</em></p>")
    texts = [text for text, _ in parser.emphases]
    assert [in_math for _, in_math in parser.emphases] == [False, False, True, False]
    assert [FORMULA_CHARACTERS.search(text) is not None for text in texts] == [
        True, True, False, False]


def test_navigation_follows_the_pipeline(site):
    nav = (site / "index.html").read_text(encoding="utf-8")
    nav = nav[nav.index('class="md-nav md-nav--primary"'):]
    links = re.findall(r'<a href="([^"#]*)" class="md-nav__link', nav)
    names = [PurePosixPath(link).name or "index" for link in links]
    names = [name for name in dict.fromkeys(names) if name in PIPELINE]
    assert names == PIPELINE


def test_pages_need_no_network(site):
    """Scripts, styles and fonts come from the site itself."""
    external = [
        (name, url) for name, path in pages(site).items()
        for url in re.findall(r'<(?:script|link|img)\b[^>]*(?:src|href)="((?:https?:)?//[^"]+)"',
                              path.read_text(encoding="utf-8"))
    ]
    assert not external
    assert (site / "mathjax" / "tex-mml-chtml.js").is_file()
    assert (site / "mathjax" / "output" / "chtml" / "fonts" / "woff-v2").is_dir()


# --- a real browser ---------------------------------------------------------------------


def chromium():
    """Chromium's executable; without it the browser test skips, except in CI."""
    found = next(filter(None, map(shutil.which, CHROMIUM_NAMES)), None)
    if found is None:
        if os.environ.get("CI") == "true":
            pytest.fail("CI=true but no Chromium on PATH (.ci/run installs Debian's chromium)")
        pytest.skip("no Chromium on PATH: apt-get install chromium (CI installs it)")
    return found


class QuietHandler(SimpleHTTPRequestHandler):
    def log_message(self, *args):
        pass


@pytest.fixture(scope="module")
def served(site):
    server = ThreadingHTTPServer(("127.0.0.1", 0), partial(QuietHandler, directory=str(site)))
    threading.Thread(target=server.serve_forever, daemon=True).start()
    yield f"http://127.0.0.1:{server.server_address[1]}/"
    server.shutdown()
    server.server_close()


class DevTools:
    """Chromium driven over the DevTools protocol on a pipe (--remote-debugging-pipe: it
    reads commands from fd 3 and writes answers and events to fd 4, each message JSON
    ended by a NUL byte), so no driver or websocket package is needed."""

    def __init__(self, executable, profile):
        to_browser, self._to_browser = os.pipe()
        self._from_browser, from_browser = os.pipe()

        def pipes_as_3_and_4():  # in the child, before exec
            os.dup2(to_browser, 3)
            os.dup2(from_browser, 4)
            os.set_inheritable(3, True)  # dup2 onto itself keeps close-on-exec
            os.set_inheritable(4, True)

        self.process = subprocess.Popen(
            [executable, "--headless", "--remote-debugging-pipe", "--no-sandbox", "--disable-gpu",
             "--disable-dev-shm-usage", "--disable-background-networking",
             "--disable-component-update", "--disable-sync", "--no-first-run",
             "--no-default-browser-check", "--disable-extensions", "--mute-audio",
             f"--user-data-dir={profile}", "about:blank"],
            stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
            close_fds=False, preexec_fn=pipes_as_3_and_4,  # Python's own fds are not inherited
        )
        os.close(to_browser)
        os.close(from_browser)
        self.messages = queue.Queue()
        self.events = []
        self.next_id = 0
        threading.Thread(target=self._read, daemon=True).start()
        target = self.call("Target.createTarget", url="about:blank")["targetId"]
        self.session = self.call("Target.attachToTarget", targetId=target, flatten=True)["sessionId"]
        for domain in ("Page", "Runtime", "Log", "Network"):
            self.call(f"{domain}.enable", session=True)

    def _read(self):
        buffer = b""
        while chunk := os.read(self._from_browser, 1 << 16):
            buffer += chunk
            *complete, buffer = buffer.split(b"\0")
            for message in complete:
                self.messages.put(json.loads(message))
        self.messages.put(None)

    def _next(self, deadline):
        try:
            message = self.messages.get(timeout=max(deadline - time.monotonic(), 0.01))
        except queue.Empty:
            raise AssertionError("Chromium did not answer in time") from None
        assert message is not None, "Chromium closed its DevTools pipe"
        if "id" not in message:
            self.events.append(message)
        return message

    def send(self, method, session=False, **params):
        self.next_id += 1
        command = {"id": self.next_id, "method": method, "params": params}
        if session:
            command["sessionId"] = self.session
        os.write(self._to_browser, json.dumps(command).encode() + b"\0")

    def call(self, method, session=False, timeout=20, **params):
        """Send a command and return its result, keeping the events that come before it."""
        self.send(method, session, **params)
        deadline = time.monotonic() + timeout
        while (message := self._next(deadline)).get("id") != self.next_id:
            pass
        assert "error" not in message, (method, message["error"])
        return message["result"]

    def open(self, url, timeout=20):
        """Load url; return once its load event has fired."""
        self.events.clear()
        self.call("Page.navigate", session=True, url=url)
        deadline = time.monotonic() + timeout
        while not any(e["method"] == "Page.loadEventFired" for e in self.events):
            self._next(deadline)

    def evaluate(self, expression):
        result = self.call("Runtime.evaluate", session=True, expression=expression,
                           awaitPromise=True, returnByValue=True)
        assert "exceptionDetails" not in result, result["exceptionDetails"]
        return result["result"]["value"]

    def problems(self, origin):
        """Console errors, uncaught exceptions, failed loads and requests off the site."""
        found = []
        for event in self.events:
            method, params = event["method"], event.get("params", {})
            if method == "Runtime.consoleAPICalled" and params["type"] in ("error", "assert"):
                found.append(("console", [a.get("value", a.get("description"))
                                          for a in params["args"]]))
            elif method == "Runtime.exceptionThrown":
                found.append(("exception", params["exceptionDetails"].get("exception", {})
                              .get("description", params["exceptionDetails"]["text"])))
            elif method == "Log.entryAdded" and params["entry"]["level"] == "error":
                found.append(("log", params["entry"]["text"], params["entry"].get("url")))
            elif method == "Network.requestWillBeSent":
                url = params["request"]["url"]
                if not url.startswith((origin, "data:", "blob:")):
                    found.append(("off the site", url))
        return found

    def close(self):
        try:
            self.send("Browser.close")
            self.process.wait(timeout=10)
        finally:
            if self.process.poll() is None:
                self.process.kill()
                self.process.wait()
        os.close(self._to_browser)
        os.close(self._from_browser)


# Run in the page once MathJax (if it loaded) has typeset it and the fonts it asked for have
# loaded: the formulas arithmatex marked, how many hold MathJax's output, MathJax's error
# boxes, and any TeX delimiter left in the article's text outside code.
TYPESET_REPORT = r"""(() => {
const mathjax = window.MathJax && MathJax.startup;
return Promise.all([mathjax ? mathjax.promise : null, document.fonts.ready]).then(() => {
  const math = [...document.querySelectorAll("article .arithmatex")];
  const text = document.querySelector("article").cloneNode(true);
  text.querySelectorAll("pre, code").forEach(element => element.remove());
  return {
    mathjax: Boolean(mathjax),
    formulas: math.length,
    typeset: math.filter(element => element.querySelector("mjx-container")).length,
    errors: [...document.querySelectorAll("article mjx-merror")].map(e => e.textContent),
    raw: text.textContent.match(/\\[\[\]()]|\$\$/g) || [],
  };
});
})()"""


@pytest.fixture(scope="module")
def browser(tmp_path_factory):
    devtools = DevTools(chromium(), tmp_path_factory.mktemp("chromium-profile"))
    yield devtools
    devtools.close()


def test_every_page_typesets_its_formulas_in_a_browser(site, served, browser):
    names = pages(site)
    assert len(names) == len(list((ROOT / "docs").glob("*.md")))
    reports = {}
    for name in names:
        browser.open(served + name)
        reports[name or "index"] = (browser.evaluate(TYPESET_REPORT), browser.problems(served))
    assert sum(report["formulas"] for report, _ in reports.values()) > 100  # it saw math
    failures = {
        name: (report, problems) for name, (report, problems) in reports.items()
        if problems or not report["mathjax"] or report["errors"] or report["raw"]
        or report["typeset"] != report["formulas"]
    }
    assert not failures


def test_browser_check_can_fail(site, served, browser):
    """A page whose MathJax is missing shows raw TeX and a failed load: both are caught."""
    broken = site / "broken"
    broken.mkdir()
    html = (site / "theory" / "index.html").read_text(encoding="utf-8")
    (broken / "index.html").write_text(html.replace("mathjax/tex-mml-chtml.js", "mathjax/none.js"),
                                       encoding="utf-8")
    try:
        browser.open(served + "broken/")
        problems = browser.problems(served)
        assert any(kind == "log" for kind, *_ in problems), problems
        report = browser.evaluate(TYPESET_REPORT)
        assert not report["mathjax"] and report["raw"] and report["typeset"] == 0
    finally:
        shutil.rmtree(broken)
