// What the browser checks share: the built site served on a free 127.0.0.1 port by
// web/serve.py, and Debian's Chromium started headless with the flags a closed network needs.

import { spawn } from "node:child_process";
import { join } from "node:path";
import { createInterface } from "node:readline";
import { chromium } from "playwright-core";

// Serve `site`; resolves to { url, server } once serve.py prints its URL.
export async function serveSite(root, site) {
  const server = spawn("python3", [join(root, "web", "serve.py"), "--dir", site, "--port", "0"], {
    stdio: ["ignore", "pipe", "inherit"],
  });
  const url = await new Promise((resolve, reject) => {
    const lines = createInterface({ input: server.stdout });
    lines.once("line", (line) => resolve(line.match(/http:\/\/\S+/)?.[0]));
    server.once("exit", (code) => reject(new Error(`serve.py exited with ${code}`)));
    setTimeout(() => reject(new Error("serve.py printed no URL within 10 s")), 10_000);
  });
  return { url, server };
}

export function launchChromium() {
  return chromium.launch({
    executablePath: "/usr/bin/chromium",
    headless: true,
    args: [
      "--no-sandbox",
      "--disable-gpu",
      "--disable-quic",
      "--no-first-run",
      "--disable-background-networking",
      "--disable-component-update",
      "--disable-sync",
    ],
  });
}
