#!/usr/bin/env python3
"""Serve the built web app (target/site) on 127.0.0.1 with the right MIME types.

A file with a precompressed sibling (`FILE.br`, `FILE.gz`, written by web/compress.mjs) is sent
as that sibling with `Content-Encoding: br` or `gzip` when the request's Accept-Encoding takes
it (brotli first), with the original's Content-Type and `Vary: Accept-Encoding`.

Every answer carries the page's Content-Security-Policy (the one index.html's <meta> tag
holds, with `frame-ancestors 'none'`, which a <meta> tag cannot carry) and
`X-Content-Type-Options: nosniff`: the worker that runs Python rewards gets its policy from
this header. It answers only requests whose Host names 127.0.0.1 or localhost on its port (a
page elsewhere cannot reach it through DNS rebinding), lists no directory and serves nothing
outside its folder, a symbolic link that points out of it included.

Usage: serve.py --dir target/site [--port 8080]   (--port 0 picks a free port)
Prints the URL on the first line of output, so scripts can read it.
"""
import argparse
import functools
import http.server
import os
import sys

# Content-Encoding and the sibling's suffix, in order of preference.
ENCODINGS = (("br", ".br"), ("gzip", ".gz"))

# index.html's <meta> policy (tests/python/check_serve.py holds the two equal), and the
# directive only a header can carry.
CONTENT_SECURITY_POLICY = (
    "default-src 'self'; script-src 'self' 'wasm-unsafe-eval'; connect-src 'self'; "
    "worker-src 'self' blob:; img-src 'self' data: blob:; style-src 'self' 'unsafe-inline'; "
    "object-src 'none'; base-uri 'none'; form-action 'none'"
)
HEADER_ONLY_POLICY = "frame-ancestors 'none'"


def accepted_encodings(header):
    """The codings an Accept-Encoding header takes (those with q > 0), lower case."""
    accepted = set()
    for part in (header or "").split(","):
        name, _, params = part.strip().partition(";")
        q = 1.0
        for param in params.split(";"):
            key, _, value = param.strip().partition("=")
            if key == "q":
                try:
                    q = float(value)
                except ValueError:
                    q = 0.0
        if name and q > 0:
            accepted.add(name.strip().lower())
    return accepted


class Handler(http.server.SimpleHTTPRequestHandler):
    extensions_map = {
        **http.server.SimpleHTTPRequestHandler.extensions_map,
        ".wasm": "application/wasm",
        ".js": "text/javascript",
        ".mjs": "text/javascript",
        ".zip": "application/zip",
        ".html": "text/html; charset=utf-8",
        ".json": "application/json",
        ".npy": "application/octet-stream",
    }

    def send_head(self):
        if not self.host_is_ours():
            self.send_error(421, "Misdirected Request: this server answers only 127.0.0.1 and localhost")
            return None
        path = self.translate_path(self.path)
        if os.path.isdir(path) and self.path.split("?", 1)[0].endswith("/"):
            path = os.path.join(path, "index.html")  # what the directory's URL serves
        if not self.is_inside(path):
            self.send_error(404, "File not found")
            return None
        if os.path.isfile(path):
            accepted = accepted_encodings(self.headers.get("Accept-Encoding"))
            for coding, suffix in ENCODINGS:
                sibling = path + suffix
                if (coding in accepted or "*" in accepted) and os.path.isfile(sibling) \
                        and self.is_inside(sibling):
                    return self.send_encoded(path, sibling, coding)
        return super().send_head()

    def send_encoded(self, path, encoded, coding):
        """Send `encoded` (the precompressed sibling of `path`) as `path` in `coding`."""
        try:
            f = open(encoded, "rb")
        except OSError:
            return super().send_head()
        size = os.fstat(f.fileno()).st_size
        self.send_response(200)
        self.send_header("Content-Type", self.guess_type(path))
        self.send_header("Content-Encoding", coding)
        self.send_header("Content-Length", str(size))
        self.send_header("Vary", "Accept-Encoding")
        self.end_headers()
        return f

    def host_is_ours(self):
        """The Host header names this server: 127.0.0.1 or localhost, on its own port."""
        host = (self.headers.get("Host") or "").strip().lower()
        port = self.server.server_address[1]
        return host in (f"127.0.0.1:{port}", f"localhost:{port}") or (
            port == 80 and host in ("127.0.0.1", "localhost"))

    def is_inside(self, path):
        """`path`, its links resolved, lies in the served folder."""
        root = os.path.realpath(self.directory)
        real = os.path.realpath(path)
        return real == root or real.startswith(root + os.sep)

    def list_directory(self, path):
        self.send_error(404, "File not found")
        return None

    def end_headers(self):
        # Always fetch the newest build while developing.
        self.send_header("Cache-Control", "no-cache")
        self.send_header("Content-Security-Policy", f"{CONTENT_SECURITY_POLICY}; {HEADER_ONLY_POLICY}")
        self.send_header("X-Content-Type-Options", "nosniff")
        super().end_headers()

    def log_message(self, format, *args):
        sys.stderr.write("serve.py: " + (format % args) + "\n")


def main():
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--dir", required=True)
    parser.add_argument("--port", type=int, default=8080)
    args = parser.parse_args()
    handler = functools.partial(Handler, directory=args.dir)
    try:
        server = http.server.ThreadingHTTPServer(("127.0.0.1", args.port), handler)
    except OSError as error:
        sys.exit(f"serve.py: cannot listen on 127.0.0.1:{args.port}: {error}")
    print(f"Reward Studio is at http://127.0.0.1:{server.server_address[1]}/", flush=True)
    try:
        server.serve_forever()
    except KeyboardInterrupt:
        pass


if __name__ == "__main__":
    main()
