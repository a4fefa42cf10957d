// End-to-end check of the release web build in real headless Chromium (Debian's /usr/bin/chromium).
//
// Serves target/site on a free 127.0.0.1 port, loads the page, waits for the app's frames,
// asserts the app state (track, waypoints), that the canvas shows the track (not blank), and that
// the console shows no error. Writes target/e2e/app.png.
//
// Usage (from the repository root, after scripts/test.sh built target/site): node web/e2e.mjs

import { spawn } from "node:child_process";
import { mkdirSync, readFileSync } from "node:fs";
import { dirname, join } from "node:path";
import { fileURLToPath } from "node:url";
import { createInterface } from "node:readline";
import { chromium } from "playwright-core";
import { PNG } from "pngjs";

const root = join(dirname(fileURLToPath(import.meta.url)), "..");
const site = join(root, "target", "site");
const outDir = join(root, "target", "e2e");
mkdirSync(outDir, { recursive: true });

const failures = [];
function check(ok, what) {
  console.log(`${ok ? "ok  " : "FAIL"} ${what}`);
  if (!ok) failures.push(what);
}

// 1. Serve the build.
const server = spawn("python3", [join(root, "web", "serve.py"), "--dir", site, "--port", "0"], {
  stdio: ["ignore", "pipe", "inherit"],
});
const url = await new Promise((resolve, reject) => {
  const lines = createInterface({ input: server.stdout });
  lines.once("line", (line) => resolve(line.match(/http:\/\/\S+/)?.[0]));
  server.once("exit", (code) => reject(new Error(`serve.py exited with ${code}`)));
  setTimeout(() => reject(new Error("serve.py printed no URL within 10 s")), 10_000);
});
console.log(`serving ${site} at ${url}`);

// 2. Start Chromium with the flags a closed network needs.
const browser = await chromium.launch({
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

let exitCode = 1;
try {
  const page = await browser.newPage({ viewport: { width: 1280, height: 800 } });
  const consoleErrors = [];
  page.on("console", (msg) => {
    if (msg.type() === "error") consoleErrors.push(msg.text());
  });
  page.on("pageerror", (err) => consoleErrors.push(`page error: ${err.message}`));

  const t0 = Date.now();
  await page.goto(url, { waitUntil: "load" });

  // 3. Wait for the app to draw frames (the exported handle reports them).
  const status = await page
    .waitForFunction(
      () => {
        const s = window.reward_studio?.status_json();
        return s && JSON.parse(s).frames >= 3 ? s : null;
      },
      null,
      { timeout: 90_000, polling: 200 },
    )
    .then((h) => h.jsonValue().then(JSON.parse))
    .catch((e) => {
      check(false, `the app drew frames within 90 s (${e.message.split("\n")[0]})`);
      return null;
    });
  if (status) {
    check(true, `the app drew ${status.frames} frames after ${Date.now() - t0} ms`);
    check(status.track === "reinvent_base", `opens on reinvent_base (got ${status.track})`);
    check(status.waypoints === 119, `with its 119 waypoints (got ${status.waypoints})`);
    check(
      Math.abs(status.length_m - 17.709159380834848) < 1e-12,
      `and length 17.709159380834848 m (got ${status.length_m})`,
    );
    // The live episode: pure pursuit under the paper preset completes its lap.
    check(
      status.design === "paper" && status.episode?.status === "lap_complete",
      `the paper design's episode completes a lap (got ${status.design}, ${status.episode?.status})`,
    );
  }
  const crashed = await page.evaluate(() => window.reward_studio?.has_panicked() ?? false);
  check(!crashed, "the app has not panicked");

  // 4. Screenshot and look at the pixels: the canvas must show the track.
  await page.waitForTimeout(500);
  const shot = join(outDir, "app.png");
  await page.screenshot({ path: shot });
  const png = PNG.sync.read(readFileSync(shot));
  const counts = new Map();
  let centreLine = 0;
  let road = 0;
  let trail = 0;
  for (let i = 0; i < png.data.length; i += 4) {
    const [r, g, b] = [png.data[i], png.data[i + 1], png.data[i + 2]];
    const key = (r << 16) | (g << 8) | b;
    counts.set(key, (counts.get(key) ?? 0) + 1);
    if (r > 200 && g > 160 && b < 120) centreLine++; // yellow centre line / waypoints
    if (Math.abs(r - g) < 8 && Math.abs(g - b) < 12 && r > 55 && r < 105) road++; // grey road
    if (g > 150 && g - r > 40 && b < 200 && r < 190) trail++; // teal-to-green reward trail
  }
  const pixels = png.width * png.height;
  const mostCommon = Math.max(...counts.values()) / pixels;
  check(counts.size > 200, `the screenshot is not blank (${counts.size} distinct colours)`);
  check(mostCommon < 0.8, `no single colour fills the page (${(mostCommon * 100).toFixed(1)} %)`);
  check(centreLine > 300, `the yellow centre line is drawn (${centreLine} px)`);
  check(road > 20_000, `the grey road is drawn (${road} px)`);
  check(trail > 300, `the car's reward-coloured trail is drawn (${trail} px)`);
  console.log(`screenshot: ${shot}`);

  check(consoleErrors.length === 0, `no console errors${consoleErrors.length ? ": " + consoleErrors.join(" | ") : ""}`);
  exitCode = failures.length === 0 ? 0 : 1;
} catch (error) {
  console.error(`e2e: ${error.stack ?? error}`);
} finally {
  await browser.close();
  server.kill();
}
if (failures.length) console.error(`e2e: ${failures.length} check(s) failed`);
process.exit(exitCode);
