#!/usr/bin/env python3
"""web/serve.py sends a precompressed sibling with the right headers, and only when asked.

A temporary site holds app.wasm with .br and .gz siblings (the .br bytes are a marker: the
server must send them untouched, it never compresses), page.html without siblings, and
index.html with a .br sibling, which the site's own URL (`/`) must serve. Requests
with several Accept-Encoding headers check the coding chosen, the Content-Type of the original,
Vary, Content-Length and the body.
"""
import gzip
import http.client
import os
import re
import subprocess
import sys
import tempfile
import urllib.request

HERE = os.path.dirname(os.path.abspath(__file__))
SERVE = os.path.join(HERE, "..", "..", "web", "serve.py")
INDEX = os.path.join(HERE, "..", "..", "index.html")
sys.path.insert(0, os.path.dirname(SERVE))
import serve  # noqa: E402


def status_of(base, path, host=None):
    """The status of GET `path`, with the Host header given (else the server's own)."""
    address = base.split("//")[1].rstrip("/")
    connection = http.client.HTTPConnection(address, timeout=10)
    connection.putrequest("GET", path, skip_host=host is not None)
    if host is not None:
        connection.putheader("Host", host)
    connection.endheaders()
    response = connection.getresponse()
    response.read()
    connection.close()
    return response.status


def check_safety(base, outside):
    """The policy and nosniff on every answer; Host, listings and links out refused."""
    with open(INDEX, encoding="utf-8") as f:
        meta = re.search(r'http-equiv="Content-Security-Policy" content="([^"]*)"', f.read())
    assert meta and meta.group(1) == serve.CONTENT_SECURITY_POLICY, \
        "index.html's <meta> policy and serve.py's differ"
    headers, _ = fetch(base + "page.html", None)
    assert headers["Content-Security-Policy"] == \
        serve.CONTENT_SECURITY_POLICY + "; frame-ancestors 'none'", dict(headers)
    assert headers["X-Content-Type-Options"] == "nosniff", dict(headers)
    port = base.rsplit(":", 1)[1].rstrip("/")
    cases = [
        ("/page.html", None, 200),
        ("/page.html", f"localhost:{port}", 200),
        # DNS rebinding: a name that resolves here, but is not ours.
        ("/page.html", f"attacker.example:{port}", 421),
        ("/page.html", "127.0.0.1:1", 421),
        ("/page.html", "", 421),
        # No listing of a folder without index.html.
        ("/sub/", None, 404),
        # A link out of the folder, and its precompressed sibling.
        ("/out.txt", None, 404),
        ("/../" + os.path.basename(outside), None, 404),
    ]
    for path, host, expected in cases:
        got = status_of(base, path, host)
        assert got == expected, (path, host, got)
    # A precompressed sibling that links out is not sent: the file itself is.
    headers, data = fetch(base + "linked.txt", "br")
    assert headers.get("Content-Encoding") is None and data == b"inside", (dict(headers), data)
    return len(cases) + 2


def fetch(url, accept):
    request = urllib.request.Request(url)
    if accept is not None:
        request.add_header("Accept-Encoding", accept)
    with urllib.request.urlopen(request) as response:
        return response.headers, response.read()


def main():
    wasm = bytes(range(256)) * 64
    with tempfile.TemporaryDirectory() as site:
        with open(os.path.join(site, "app.wasm"), "wb") as f:
            f.write(wasm)
        with open(os.path.join(site, "app.wasm.gz"), "wb") as f:
            f.write(gzip.compress(wasm))
        with open(os.path.join(site, "app.wasm.br"), "wb") as f:
            f.write(b"brotli bytes as written")
        with open(os.path.join(site, "page.html"), "w", encoding="utf-8") as f:
            f.write("<p>hello</p>")
        with open(os.path.join(site, "index.html"), "w", encoding="utf-8") as f:
            f.write("<p>the page</p>")
        with open(os.path.join(site, "index.html.br"), "wb") as f:
            f.write(b"the page as brotli")
        os.mkdir(os.path.join(site, "sub"))
        outside = tempfile.NamedTemporaryFile(delete=False)
        outside.write(b"a secret")
        outside.close()
        os.symlink(outside.name, os.path.join(site, "out.txt"))
        with open(os.path.join(site, "linked.txt"), "w", encoding="utf-8") as f:
            f.write("inside")
        os.symlink(outside.name, os.path.join(site, "linked.txt.br"))
        server = subprocess.Popen(
            [sys.executable, SERVE, "--dir", site, "--port", "0"],
            stdout=subprocess.PIPE,
            stderr=subprocess.DEVNULL,
            text=True,
        )
        try:
            base = server.stdout.readline().split(" is at ")[1].strip()
            cases = [
                ("gzip, deflate, br, zstd", "br", b"brotli bytes as written"),
                ("gzip, deflate", "gzip", wasm),
                ("br;q=0, gzip;q=0.5", "gzip", wasm),
                ("identity", None, wasm),
                (None, None, wasm),
                ("*", "br", b"brotli bytes as written"),
            ]
            for accept, coding, body in cases:
                headers, data = fetch(base + "app.wasm", accept)
                assert headers.get("Content-Encoding") == coding, (accept, dict(headers))
                assert headers["Content-Type"] == "application/wasm", (accept, dict(headers))
                assert int(headers["Content-Length"]) == len(data), (accept, dict(headers))
                if coding:
                    assert headers["Vary"] == "Accept-Encoding", (accept, dict(headers))
                if coding == "gzip":
                    data = gzip.decompress(data)
                assert data == body, (accept, data[:40])
            headers, data = fetch(base + "page.html", "br, gzip")
            assert headers.get("Content-Encoding") is None and data == b"<p>hello</p>"
            assert headers["Content-Type"] == "text/html; charset=utf-8", dict(headers)
            # The site's own URL serves index.html, precompressed like any file.
            headers, data = fetch(base, "br")
            assert headers.get("Content-Encoding") == "br" and data == b"the page as brotli"
            assert headers["Content-Type"] == "text/html; charset=utf-8", dict(headers)
            headers, data = fetch(base, None)
            assert headers.get("Content-Encoding") is None and data == b"<p>the page</p>"
            safety = check_safety(base, outside.name)
        finally:
            server.terminate()
            server.wait()
            os.remove(outside.name)
    print(f"check_serve: {len(cases) + 3} requests served as asked, {safety} refused or "
          "sent with the policy as they should be")


if __name__ == "__main__":
    main()
