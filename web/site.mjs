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

// Debian's Chromium headless: no sandbox (root in a container), no GPU (SwiftShader draws),
// and nothing that calls home on a closed network.
export const CHROMIUM_FLAGS = [
  "--no-sandbox",
  "--disable-gpu",
  "--disable-quic",
  "--no-first-run",
  "--disable-background-networking",
  "--disable-component-update",
  "--disable-sync",
];

// The same with WebGPU on SwiftShader's Vulkan (no `--disable-gpu`, which leaves WebGPU blank).
export const WEBGPU_FLAGS = [
  ...CHROMIUM_FLAGS.filter((flag) => flag !== "--disable-gpu"),
  "--enable-unsafe-webgpu",
  "--enable-features=Vulkan",
  "--use-angle=swiftshader",
  "--use-vulkan=swiftshader",
];

export function launchChromium(args = CHROMIUM_FLAGS) {
  return chromium.launch({ executablePath: "/usr/bin/chromium", headless: true, args });
}

// Loads `url` in `page`; resolves to the milliseconds from navigation to the first frame the
// app reports (its exported handle's `frames`), or rejects after `timeoutMs`.
export async function timeToFirstFrameMs(page, url, timeoutMs = 60_000) {
  const t0 = Date.now();
  await page.goto(url, { waitUntil: "load" });
  await page.waitForFunction(() => {
    const s = window.reward_studio?.status_json();
    return s && JSON.parse(s).frames >= 1;
  }, null, { timeout: timeoutMs, polling: 20 });
  return Date.now() - t0;
}

// The frame intervals (ms, sorted) of the next `count` animation frames of `page`.
export function frameIntervalsMs(page, count) {
  return page.evaluate((count) => new Promise((resolve) => {
    const times = [];
    const tick = (t) => {
      times.push(t);
      if (times.length <= count) requestAnimationFrame(tick);
      else resolve(times.slice(1).map((x, i) => x - times[i]).sort((a, b) => a - b));
    };
    requestAnimationFrame(tick);
  }), count);
}
