// Where the first frame's time goes: the DevTools CPU profile of the page from navigation to
// the first frame the app reports, as self time and inclusive time per function and as a
// timeline of 100 ms slices. A probe, run by hand; not part of the test command. Results:
// docs/measurements.md, "Time to first frame".
//
// Function names need a module that kept its name section (the web build removes it):
//   cp -r target/site /tmp/site_named && rm /tmp/site_named/reward_studio*
//   wasm-bindgen --target web --no-typescript --out-dir /tmp/site_named \
//       target/wasm32-unknown-unknown/web/reward_studio.wasm
//   node web/profile_probe.mjs /tmp/site_named
import { dirname, join, resolve } from "node:path";
import { fileURLToPath } from "node:url";
import { timeToFirstFrameMs, launchChromium, serveSite } from "./site.mjs";

const root = join(dirname(fileURLToPath(import.meta.url)), "..");
const site = resolve(process.argv[2] ?? join(root, "target", "site"));
const { url, server } = await serveSite(root, site);
const browser = await launchChromium();
try {
  const page = await browser.newPage({ viewport: { width: 1280, height: 800 } });
  const cdp = await page.context().newCDPSession(page);
  await cdp.send("Profiler.enable");
  await cdp.send("Profiler.setSamplingInterval", { interval: 200 });
  await cdp.send("Profiler.start");
  const first = await timeToFirstFrameMs(page, url);
  const { profile } = await cdp.send("Profiler.stop");
  const resources = await page.evaluate(() => performance.getEntriesByType("resource")
    .map((e) => `${e.name.split("/").pop()} ${Math.round(e.startTime)}–${Math.round(e.responseEnd)} ms`));
  console.log(`first frame ${first} ms (profiler on); fetched: ${resources.join(", ")}`);

  const node = new Map(profile.nodes.map((n) => [n.id, n]));
  const parent = new Map();
  for (const n of profile.nodes) for (const c of n.children ?? []) parent.set(c, n.id);
  const name = (id) => node.get(id).callFrame.functionName || "(anonymous)";
  const stack = (id) => { const s = []; for (let x = id; x !== undefined; x = parent.get(x)) s.push(name(x)); return s; };
  const self = new Map(), inclusive = new Map(), slices = new Map();
  let t = 0;
  profile.samples.forEach((id, i) => {
    const ms = (profile.timeDeltas[i] ?? 0) / 1000;
    t += ms;
    const s = stack(id);
    self.set(s[0], (self.get(s[0]) ?? 0) + ms);
    for (const f of new Set(s)) inclusive.set(f, (inclusive.get(f) ?? 0) + ms);
    // The slice's work: the outermost frame below the event loop's that is ours or eframe's.
    const top = [...s].reverse().find((f) => /reward_studio|eframe|egui/.test(f)) ?? s[0];
    const slice = slices.get(Math.floor(t / 100)) ?? new Map();
    slice.set(top, (slice.get(top) ?? 0) + ms);
    slices.set(Math.floor(t / 100), slice);
  });
  const top = (m, k) => [...m].sort((a, b) => b[1] - a[1]).slice(0, k);
  console.log("--- self time");
  for (const [f, ms] of top(self, 30)) console.log(ms.toFixed(1).padStart(8), f.slice(0, 140));
  console.log("--- inclusive time");
  for (const [f, ms] of top(inclusive, 50)) console.log(ms.toFixed(1).padStart(8), f.slice(0, 140));
  console.log("--- timeline (100 ms slices: what ran most)");
  for (const [k, m] of [...slices].sort((a, b) => a[0] - b[0])) {
    console.log(`${k * 100}`.padStart(6), top(m, 3).map(([f, ms]) => `${f.slice(0, 60)} ${ms.toFixed(0)}`).join(" | "));
  }
} finally {
  await browser.close();
  server.kill();
}
