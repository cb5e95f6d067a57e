"""Headless Chromium for the tests that open pages (the validation report, the documentation
site): find it, open pages with a probe that reports every image and video and what the page
shows, take a screenshot."""

from __future__ import annotations

import http.server
import json
import os
import shutil
import subprocess
import threading
from pathlib import Path

import pytest

CHROMIUM = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
            "--disable-background-networking", "--disable-component-update", "--disable-sync",
            "--hide-scrollbars", "--autoplay-policy=no-user-gesture-required"]

#: inspect(doc): what a loaded document shows: every image (loaded?), every video (its
#: readyState once it has data, or after 15 s), its text's length, and the body's font (which
#: tells whether its stylesheets applied).
INSPECT = """
async function inspect(doc) {
  const images = [...doc.images].map(i => ({src: i.getAttribute("src"),
                                             ok: i.complete && i.naturalWidth > 0}));
  const videos = await Promise.all([...doc.querySelectorAll("video")].map(v =>
    new Promise(done => {
      const report = () => done({src: v.getAttribute("src"), readyState: v.readyState});
      if (v.readyState >= 2) return report();
      v.addEventListener("loadeddata", report);
      v.addEventListener("error", report);
      setTimeout(report, 15000);
    })));
  const view = doc.defaultView;
  return {images, videos, text: doc.body.innerText.length,
          font: view.getComputedStyle(doc.body).fontFamily};
}
function show(found) {
  const out = document.createElement("pre");
  out.id = "physswarm-check";
  out.textContent = JSON.stringify(found);
  document.body.appendChild(out);
}
"""
#: Added to a page: inspects it once it has loaded.
PROBE = f"""<script>{INSPECT}
window.addEventListener("load", async () => show(await inspect(document)));
</script>"""


def chromium() -> str:
    """Debian's Chromium; a test that needs it fails in CI without it, else skips."""
    found = shutil.which("chromium") or shutil.which("chromium-browser")
    if found is None:
        if os.environ.get("CI"):
            pytest.fail("Chromium is not installed: .ci/run must install Debian's chromium")
        pytest.skip("no Chromium here (apt-get install chromium) to open the page")
    return found


def command(tmp_path: Path) -> list[str]:
    return [chromium(), *CHROMIUM, f"--user-data-dir={tmp_path / 'profile'}"]


def dump(tmp_path: Path, page: Path, budget_ms: int = 30000) -> dict:
    """Open `page` (which shows its findings, `show`) and return what it found."""
    dom = subprocess.run([*command(tmp_path), f"--virtual-time-budget={budget_ms}",
                          "--dump-dom", page.as_uri()], capture_output=True, text=True,
                         timeout=180).stdout
    start = dom.index('<pre id="physswarm-check">') + len('<pre id="physswarm-check">')
    return json.loads(dom[start:dom.index("</pre>", start)].replace("&quot;", '"')
                      .replace("&amp;", "&").replace("&lt;", "<").replace("&gt;", ">"))


def probe(tmp_path: Path, page: Path) -> dict:
    """What `page` shows once loaded (a copy of it with `PROBE` added, beside it)."""
    probed = page.with_name("_check.html")
    probed.write_text(page.read_text().replace("</body>", PROBE + "</body>"))
    try:
        return dump(tmp_path, probed)
    finally:
        probed.unlink()


def probe_all(tmp_path: Path, root: Path, pages: list[str], timeout: float = 150) -> dict:
    """What each page under `root` shows, all opened in one browser, one at a time in an iframe
    of a probe page, served from `root` over HTTP on this machine (the probe posts what it
    found back to the server, which ends the browser)."""
    found: dict = {}
    done = threading.Event()

    class Handler(http.server.SimpleHTTPRequestHandler):
        def __init__(self, *args, **kwargs):
            super().__init__(*args, directory=str(root), **kwargs)

        def log_message(self, *args):
            pass

        def do_POST(self):
            found.update(json.loads(self.rfile.read(int(self.headers["Content-Length"]))))
            self.send_response(204)
            self.end_headers()
            done.set()

    probed = root / "_check.html"
    probed.write_text(f"""<!doctype html><html><body><script>{INSPECT}
window.addEventListener("load", async () => {{
  const found = {{}};
  for (const page of {json.dumps(pages)}) {{
    const frame = document.createElement("iframe");
    frame.style.width = "1200px"; frame.style.height = "900px";
    const loaded = new Promise(done => frame.addEventListener("load", done));
    frame.src = page;
    document.body.appendChild(frame);
    await loaded;
    try {{ found[page] = await inspect(frame.contentDocument); }}
    catch (e) {{ found[page] = {{error: String(e)}}; }}
    frame.remove();
  }}
  await fetch("/found", {{method: "POST", body: JSON.stringify(found)}});
}});
</script></body></html>""")
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), Handler)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    opened = subprocess.Popen([*command(tmp_path), f"http://127.0.0.1:{server.server_port}/_check.html"],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        assert done.wait(timeout), f"the probe found nothing within {timeout} s"
    finally:
        opened.kill()
        opened.wait()
        server.shutdown()
        probed.unlink()
    return found


def screenshot(tmp_path: Path, page: Path, size: str = "1200,2400"):
    """The page's pixels (RGB, 0..1) as a browser window of `size` shows them."""
    from matplotlib.image import imread

    shot = tmp_path / "page.png"
    subprocess.run([*command(tmp_path), f"--window-size={size}", f"--screenshot={shot}",
                    page.as_uri()], capture_output=True, timeout=180)
    return imread(shot)[..., :3]
