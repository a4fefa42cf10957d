// Measures a large run dropped on the page in headless Chromium: the time to read it and to
// analyse it, the wasm memory after it (linear memory only grows, so that is its peak), the
// progress the page reported and how often it drew frames while it worked.
//
// Usage (after a web build into target/site):
//   python3 scripts/big_run.py /tmp/big_run.tar.gz 1000000
//   node web/measure_run.mjs /tmp/big_run.tar.gz
// The archive is copied into target/site and fetched by the page, then dropped on the canvas
// as a File (the same path a user's drop takes).

import { copyFileSync, rmSync } from "node:fs";
import { basename, dirname, join } from "node:path";
import { fileURLToPath } from "node:url";
import { launchChromium, serveSite } from "./site.mjs";

const root = join(dirname(fileURLToPath(import.meta.url)), "..");
const site = join(root, "target", "site");
const archive = process.argv[2];
if (!archive) {
  console.error("usage: node web/measure_run.mjs RUN.tar.gz");
  process.exit(2);
}
const name = basename(archive);
copyFileSync(archive, join(site, name));

const { url, server } = await serveSite(root, site);
const browser = await launchChromium();
try {
  const page = await browser.newPage({ viewport: { width: 1280, height: 800 } });
  await page.goto(url, { waitUntil: "load" });
  await page.waitForFunction(() => window.reward_studio && JSON.parse(window.reward_studio.status_json()).frames >= 2, null, { timeout: 60_000 });
  const status = async () => JSON.parse(await page.evaluate(() => window.reward_studio.status_json()));
  const before = await status();
  await page.evaluate(async (file) => {
    const bytes = await (await fetch(file)).arrayBuffer();
    window.__dropped_at = performance.now();
    const dt = new DataTransfer();
    dt.items.add(new File([bytes], file));
    const canvas = document.querySelector("canvas");
    for (const type of ["dragenter", "dragover", "drop"]) {
      canvas.dispatchEvent(new DragEvent(type, { dataTransfer: dt, bubbles: true, cancelable: true }));
    }
  }, name);
  const t0 = Date.now();
  let read = null;
  let analysed = null;
  const samples = [];
  let last = await status();
  for (;;) {
    await page.waitForTimeout(200);
    const s = await status();
    samples.push({ ms: Date.now() - t0, frames: s.frames - last.frames, loading: s.loading, run: s.run?.analysed });
    last = s;
    if (read === null && s.run && s.loading === null) read = Date.now() - t0;
    if (s.run?.analysed) {
      analysed = Date.now() - t0;
      break;
    }
    if (Date.now() - t0 > 600_000) break;
  }
  const after = await status();
  const gaps = samples.filter((x) => x.frames === 0).length;
  const framesPerSample = samples.map((x) => x.frames).sort((a, b) => a - b);
  console.log(JSON.stringify({
    file: name,
    episodes: after.run?.episodes,
    iterations: after.run?.iterations,
    read_ms: read,
    read_and_analysed_ms: analysed,
    wasm_memory_before_mb: before.wasm_memory_bytes / 1e6,
    wasm_memory_after_mb: after.wasm_memory_bytes / 1e6,
    samples: samples.length,
    samples_without_a_frame: gaps,
    median_frames_per_200ms: framesPerSample[framesPerSample.length >> 1],
    progress_seen: samples.filter((x) => x.loading !== null).map((x) => x.loading?.toFixed(2)).slice(0, 12),
    message: after.message,
  }, null, 2));
} finally {
  await browser.close();
  server.kill();
  rmSync(join(site, name), { force: true });
}
