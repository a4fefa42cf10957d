// End-to-end check of the release web build in real headless Chromium (Debian's /usr/bin/chromium).
//
// Serves target/site on a free 127.0.0.1 port, loads the page, waits for the app's frames,
// asserts the app state (track, waypoints), that the canvas shows the track (not blank), picks a
// track, watches the car drive, drops a .npy, compares the page's export download with the CLI's,
// runs Python rewards in the page (Pyodide, against CPython, a raising and a hanging one, CEM to a
// lap), checks that the console shows no error, and that the page draws with each renderer:
// glow on WebGL 2 without WebGPU (also when wgpu is asked for), wgpu where WebGPU is there.
// Writes screenshots and measurements.json into target/e2e/.
//
// Usage (from the repository root, after scripts/test.sh built target/site): node web/e2e.mjs

import { execFile, spawnSync } from "node:child_process";
import { existsSync, mkdirSync, readdirSync, readFileSync, statSync, writeFileSync } from "node:fs";
import { dirname, extname, join } from "node:path";
import { createServer } from "node:http";
import { fileURLToPath } from "node:url";
import { deflateSync, inflateSync } from "node:zlib";
import { PNG } from "pngjs";
import { WEBGPU_FLAGS, frameIntervalsMs, launchChromium, serveSite, timeToFirstFrameMs } from "./site.mjs";

const root = join(dirname(fileURLToPath(import.meta.url)), "..");
const site = join(root, "target", "site");
const outDir = join(root, "target", "e2e");
mkdirSync(outDir, { recursive: true });

const failures = [];
const started = Date.now();
function check(ok, what) {
  // The seconds since the start: where the run's time goes.
  const at = ((Date.now() - started) / 1000).toFixed(1).padStart(6);
  console.log(`${at} s ${ok ? "ok  " : "FAIL"} ${what}`);
  if (!ok) failures.push(what);
}

// The share link `fragment` with a Python file in it (format 2), as a page that had the file
// would make it: the link's JSON, zlib-compressed, base64url without padding.
function withPython(fragment, file, code) {
  const json = JSON.parse(inflateSync(Buffer.from(fragment.split(".")[1], "base64url")).toString());
  json.python = { file_name: file, code };
  return `rs2.${deflateSync(Buffer.from(JSON.stringify(json))).toString("base64url")}`;
}

// 11c's checks on the site served at `base`, named by `host`.
async function linkPython(base, host, { browser, fragment, consoleErrors }) {
  // The worker's console gets the browser's own refusal only as a DevTools log entry, which
  // Playwright does not pass on: the file reports the page's securitypolicyviolation event.
  const reach = [
    "import js",
    "from pyodide.ffi import create_proxy",
    "",
    "",
    "def report(event):",
    "    js.console.error(f'Content-Security-Policy refused {event.blockedURI}: {event.violatedDirective}')",
    "",
    "",
    "js.addEventListener('securitypolicyviolation', create_proxy(report))",
    "",
    "",
    "def reward_function(params):",
    "    request = js.XMLHttpRequest.new()",
    "    request.open('GET', 'http://example.com/', False)",
    "    request.send()",
    "    return 1.0",
    "",
  ].join("\n");
  const link = withPython(fragment, "reach.py", reach);
  const mine = "def reward_function(params):\n    return 0.5\n";
  const context = await browser.newContext({ viewport: { width: 1280, height: 800 } });
  await context.addInitScript((state) => localStorage.setItem("reward-studio-state", state),
    JSON.stringify({ python: { file_name: "mine.py", code: mine }, use_python: false }));
  const p = await context.newPage();
  const pyodideRequests = [];
  const workers = [];
  const refusals = [];
  p.on("request", (r) => { if (r.url().includes("/pyodide/")) pyodideRequests.push(r.url()); });
  p.on("worker", (w) => workers.push(w.url()));
  const refusal = (m) => { if (/Content.Security.Policy/i.test(m.text()) && !refusals.includes(m.text())) refusals.push(m.text()); };
  p.on("console", refusal);
  p.on("pageerror", (err) => consoleErrors.push(`link-python page error: ${err.message}`));
  const st = async () => JSON.parse(await p.evaluate(() => window.reward_studio.status_json()));
  await p.goto(`${base}#${link}`, { waitUntil: "load" });
  await p.waitForFunction(() => {
    const s = window.reward_studio?.status_json();
    return s && JSON.parse(s).frames >= 3 && JSON.parse(s).code_offer;
  }, null, { timeout: 60_000, polling: 100 }).catch(() => {});
  await p.waitForTimeout(1500);
  let ls = await st();
  await p.screenshot({ path: join(outDir, `link-python-prompt-${host === "serve.py" ? "serve" : "plain"}.png`) });
  check(ls.code_offer?.file === "reach.py" && ls.code_offer?.from === "a link" && ls.python?.file === "mine.py" && !ls.python?.in_use,
    `${host}: a link with Python opens its design and holds its file for an answer (${JSON.stringify(ls.code_offer)}; the page's own ${ls.python?.file} kept)`);
  check(pyodideRequests.length === 0 && workers.length === 0,
    `${host}: until the answer nothing under pyodide/ is fetched and no worker starts (${pyodideRequests.length} requests, ${workers.length} workers)`);
  await p.evaluate(() => window.reward_studio.answer_code_offer(false));
  await p.waitForTimeout(500);
  ls = await st();
  check(!ls.code_offer && ls.python?.file === "mine.py" && pyodideRequests.length === 0 && workers.length === 0,
    `${host}: declining keeps mine.py and starts nothing (${ls.python?.file}; ${ls.message})`);
  await p.evaluate((l) => window.reward_studio.open_link(l), link);
  await p.evaluate(() => window.reward_studio.answer_code_offer(true));
  await p.waitForFunction(() => JSON.parse(window.reward_studio.status_json()).failure !== null, null, { timeout: 90_000, polling: 200 }).catch(() => {});
  ls = await st();
  const started = await p.evaluate(() => window.reward_studio.python_workers_started());
  check(ls.python?.file === "reach.py" && ls.python?.in_use && ls.python?.origin?.foreign?.from === "a link" && workers.length === 1 && workers[0].startsWith("blob:") && started === 1,
    `${host}: accepting runs reach.py in a worker of its own (${workers.length} worker: ${workers[0]}; origin ${JSON.stringify(ls.python?.origin)})`);
  await p.waitForTimeout(500);
  check(ls.failure && /XMLHttpRequest|NetworkError|Failed to load/.test(ls.failure.message) && refusals.some((r) => r.includes("example.com") && r.includes("connect-src")),
    `${host}: its request to another origin is refused by the CSP (${ls.failure?.message?.slice(0, 100)}; console: ${refusals[0]?.slice(0, 120)})`);
  await p.evaluate(() => window.reward_studio.undo_code_offer());
  await p.waitForTimeout(300);
  ls = await st();
  check(ls.python?.file === "mine.py" && !ls.python?.in_use && ls.undo_code_offer === null,
    `${host}: Undo brings back mine.py as it was (${ls.python?.file}, in use ${ls.python?.in_use}: ${ls.message})`);
  await p.evaluate(() => window.reward_studio.use_python(true));
  await p.waitForFunction(() => { const s = JSON.parse(window.reward_studio.status_json()); return s.python?.in_use && !s.python.scoring && !s.failure; }, null, { timeout: 90_000, polling: 200 }).catch(() => {});
  ls = await st();
  check(ls.python?.file === "mine.py" && !ls.failure && workers.length === 2 && ls.episode?.total_reward > 0,
    `${host}: the page's own file then runs in another worker (${workers.length} workers, total reward ${ls.episode?.total_reward})`);
  await context.close();
}

// The site served as a static host would: the files, their types, no headers of policy.
async function plainServer(dir) {
  const types = { ".html": "text/html", ".js": "text/javascript", ".mjs": "text/javascript", ".wasm": "application/wasm",
    ".json": "application/json", ".npy": "application/octet-stream", ".zip": "application/zip", ".whl": "application/octet-stream" };
  const server = createServer((req, res) => {
    const path = join(dir, decodeURIComponent(new URL(req.url, "http://x").pathname));
    const file = path.endsWith("/") ? join(path, "index.html") : path;
    if (!file.startsWith(dir) || !existsSync(file) || statSync(file).isDirectory()) {
      res.writeHead(404).end();
      return;
    }
    res.writeHead(200, { "Content-Type": types[extname(file)] ?? "application/octet-stream" });
    res.end(readFileSync(file));
  });
  await new Promise((resolve) => server.listen(0, "127.0.0.1", resolve));
  return { url: `http://127.0.0.1:${server.address().port}/`, server };
}

// Whether a screenshot shows the opening view: the track, its centre line and the car's trail.
function checkTrackDrawn(png, label) {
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
  check(counts.size > 200, `${label}the screenshot is not blank (${counts.size} distinct colours)`);
  check(mostCommon < 0.8, `${label}no single colour fills the page (${(mostCommon * 100).toFixed(1)} %)`);
  check(centreLine > 300, `${label}the yellow centre line is drawn (${centreLine} px)`);
  check(road > 20_000, `${label}the grey road is drawn (${road} px)`);
  check(trail > 300, `${label}the car's reward-coloured trail is drawn (${trail} px)`);
}

// The page in a fresh context of `browser` at `query`: the renderer it reports and whether it
// draws the opening view (a screenshot `name` in the output folder).
async function checkRenderer(browser, query, expected, name, what) {
  const context = await browser.newContext({ viewport: { width: 1280, height: 800 } });
  try {
    const page = await context.newPage();
    const errors = [];
    page.on("console", (msg) => { if (msg.type() === "error") errors.push(msg.text()); });
    const ms = await timeToFirstFrameMs(page, url + query, 60_000).catch(() => null);
    const renderer = ms === null ? null : await page.evaluate(() => window.reward_studio.renderer());
    check(renderer === expected, `${what}: the page draws with ${renderer} (${ms} ms to the first frame)`);
    // The opening episode plays on; wait for its trail, as step 4 does.
    await page.waitForFunction(() => JSON.parse(window.reward_studio.status_json()).frames >= 3, null, { timeout: 60_000 }).catch(() => {});
    await page.waitForTimeout(500);
    const path = join(outDir, name);
    await page.screenshot({ path });
    checkTrackDrawn(PNG.sync.read(readFileSync(path)), `${name} (${expected}): `);
    check(errors.length === 0, `${what}: no console errors${errors.length ? ": " + errors.join(" | ") : ""}`);
  } finally {
    await context.close();
  }
}

// 1. Serve the build.
const { url, server } = await serveSite(root, site);
console.log(`serving ${site} at ${url}`);

// 2. Start Chromium with the flags a closed network needs.
const browser = await launchChromium();

let exitCode = 1;
try {
  const page = await browser.newPage({ viewport: { width: 1280, height: 800 } });
  const consoleErrors = [];
  page.on("console", (msg) => {
    if (msg.type() === "error") consoleErrors.push(msg.text());
  });
  page.on("pageerror", (err) => consoleErrors.push(`page error: ${err.message}`));
  // How each file of the site came: its Content-Encoding (serve.py sends the .br sibling).
  const encodings = new Map();
  page.on("response", (response) => {
    encodings.set(new URL(response.url()).pathname, response.headers()["content-encoding"] ?? "identity");
  });

  const t0 = Date.now();
  // Time to the first frame the app reports.
  const firstFrameMs = await timeToFirstFrameMs(page, url, 90_000).catch(() => null);
  check(firstFrameMs !== null, `a frame is drawn (${firstFrameMs} ms after navigation)`);
  // Headless Chromium without a GPU offers no WebGPU adapter: the page draws on WebGL 2.
  const renderer = await page.evaluate(() => window.reward_studio?.renderer());
  check(renderer === "glow", `without WebGPU the page draws with glow on WebGL 2 (${renderer})`);
  // The static folder served precompressed: the page, its JS glue and the module came as brotli,
  // and what the first frame needed over the wire is the brotli siblings' size.
  const firstVisit = await page.evaluate(() => [
    { name: location.pathname, bytes: performance.getEntriesByType("navigation")[0]?.encodedBodySize ?? 0 },
    ...performance.getEntriesByType("resource").map((e) => ({ name: new URL(e.name).pathname, bytes: e.encodedBodySize })),
  ]);
  for (const file of ["/", "/boot.mjs", "/reward_studio.js", "/reward_studio_bg.wasm"]) {
    check(encodings.get(file) === "br", `${file} is served as brotli (${encodings.get(file)})`);
  }
  const firstVisitBytes = firstVisit.reduce((n, e) => n + e.bytes, 0);
  const wasmBrotli = statSync(join(site, "reward_studio_bg.wasm.br")).size;
  check(
    firstVisitBytes >= wasmBrotli && firstVisitBytes < wasmBrotli + 100_000,
    `the first frame fetched ${(firstVisitBytes / 1e6).toFixed(2)} MB over the wire (${firstVisit.length} files; the module's brotli ${(wasmBrotli / 1e6).toFixed(2)} MB)`,
  );
  const tracksFetched = firstVisit.filter((e) => e.name.includes("/tracks/")).length;
  check(tracksFetched === 0, `no track file is fetched before one is used (${tracksFetched})`);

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

  // The page's Content-Security-Policy is in force (the <meta> tag, and serve.py's header with
  // nosniff): a request to another origin is refused and reported as a violation of
  // connect-src, and the app, its module and its boot script ran under it.
  const headers = (await page.request.get(url)).headers();
  check(
    headers["content-security-policy"]?.includes("connect-src 'self'") &&
      headers["content-security-policy"]?.includes("frame-ancestors 'none'") &&
      headers["x-content-type-options"] === "nosniff",
    `the page is sent with a Content-Security-Policy and nosniff (${headers["content-security-policy"]})`,
  );
  const errorsBefore = consoleErrors.length;
  const violation = await page.evaluate(async () => {
    const seen = new Promise((resolve) =>
      document.addEventListener("securitypolicyviolation", (e) => resolve(e.effectiveDirective), { once: true }),
    );
    const fetched = await fetch("https://example.com/").then(() => "fetched", () => "refused");
    return `${fetched}, ${await seen}`;
  });
  check(violation === "refused, connect-src", `a fetch of another origin is refused by connect-src (${violation})`);
  // Chromium logs the refusal as a console error: the one this check caused.
  const refusals = consoleErrors.splice(errorsBefore).filter((e) => !e.includes("Content Security Policy"));
  consoleErrors.push(...refusals);

  // 4. Screenshot and look at the pixels: the canvas must show the track.
  await page.waitForTimeout(500);
  const shot = join(outDir, "app.png");
  await page.screenshot({ path: shot });
  checkTrackDrawn(PNG.sync.read(readFileSync(shot)), "");
  console.log(`screenshot: ${shot}`);

  const status_ = async () => JSON.parse(await page.evaluate(() => window.reward_studio.status_json()));
  // What the racing line's checks measure, for measurements.json.
  let racingLine = {};
  const screenshotPng = async (name) => {
    const path = join(outDir, name);
    await page.screenshot({ path });
    return PNG.sync.read(readFileSync(path));
  };
  const differingPixels = (a, b) => {
    let n = 0;
    for (let i = 0; i < a.data.length; i += 4) {
      if (Math.abs(a.data[i] - b.data[i]) + Math.abs(a.data[i + 1] - b.data[i + 1]) + Math.abs(a.data[i + 2] - b.data[i + 2]) > 30) n++;
    }
    return n;
  };

  // 5. Choose another track; the live episode re-runs on it.
  await page.evaluate(() => window.reward_studio.select_track("2022_april_open_cw"));
  await page.waitForFunction(() => JSON.parse(window.reward_studio.status_json()).track === "2022_april_open_cw", null, { timeout: 60_000 }).catch(() => {});
  let s = await status_();
  check(s.track === "2022_april_open_cw" && s.waypoints === 170, `Ace Speedway chosen (${s.track}, ${s.waypoints} waypoints)`);
  // It was not in the module: the page fetched its route file (as brotli) when it was chosen.
  const aceFile = "/tracks/2022_april_open_cw.npy";
  check(encodings.get(aceFile) === "br" && s.downloading === null,
    `its route file was fetched when chosen (${aceFile}: ${encodings.get(aceFile)}; downloading ${s.downloading})`);

  // 6. The car drives: playback from the start, two screenshots a moment apart differ, and the
  // frame interval while playing (with the live plots) is measured.
  await page.evaluate(() => window.reward_studio.restart());
  await page.waitForTimeout(300);
  const before = await screenshotPng("driving-1.png");
  const stepBefore = (await status_()).playback_step;
  // 40 frames: ~4 s at the ~85–120 ms frames of Chromium 156 on SwiftShader's WebGL 2.
  const intervals = await frameIntervalsMs(page, 40);
  // The CPU side of a frame (egui's logic, tessellation and the WebGL calls) as eframe
  // measures it, sampled while playing.
  const cpuMs = await page.evaluate(() => new Promise((resolve) => {
    const samples = [];
    const tick = () => {
      const v = JSON.parse(window.reward_studio.status_json()).frame_cpu_ms;
      if (v !== null) samples.push(v);
      if (samples.length < 20) requestAnimationFrame(tick);
      else resolve(samples);
    };
    requestAnimationFrame(tick);
  }));
  const after = await screenshotPng("driving-2.png");
  s = await status_();
  const moved = differingPixels(before, after);
  check(s.playing && s.playback_step > stepBefore, `the car drives (step ${stepBefore} → ${s.playback_step})`);
  check(moved > 200, `the screen changes while it drives (${moved} px differ)`);
  const mean = intervals.reduce((a, b) => a + b, 0) / intervals.length;
  const p95 = intervals[Math.floor(intervals.length * 0.95)];
  console.log(`frame interval while playing: mean ${mean.toFixed(1)} ms, p95 ${p95.toFixed(1)} ms (${(1000 / mean).toFixed(1)} fps)`);
  // Times are the machine's: they go to measurements.json and are not asserted. Only a true
  // hang fails (the first frame waited for at most 90 s above).
  check(firstFrameMs !== null, `the first frame came (${firstFrameMs} ms)`);
  cpuMs.sort((a, b) => a - b);
  const cpuMean = cpuMs.reduce((a, b) => a + b, 0) / Math.max(cpuMs.length, 1);
  console.log(`frame CPU time while playing: mean ${cpuMean.toFixed(1)} ms, median ${cpuMs[cpuMs.length >> 1]?.toFixed(1)} ms`);

  // 7. A .npy dropped on the page (a synthetic drop event) replaces the track.
  const npy = readFileSync(join(root, "tracks", "Oval_track.npy")).toString("base64");
  await page.evaluate((b64) => {
    const bytes = Uint8Array.from(atob(b64), (c) => c.charCodeAt(0));
    const dt = new DataTransfer();
    dt.items.add(new File([bytes], "dropped_oval.npy", { type: "application/octet-stream" }));
    const canvas = document.querySelector("canvas");
    for (const type of ["dragenter", "dragover", "drop"]) {
      canvas.dispatchEvent(new DragEvent(type, { dataTransfer: dt, bubbles: true, cancelable: true }));
    }
  }, npy);
  await page.waitForFunction(() => JSON.parse(window.reward_studio.status_json()).track === "dropped_oval.npy", null, { timeout: 60_000 }).catch(() => {});
  s = await status_();
  check(s.track === "dropped_oval.npy" && s.waypoints === 102, `the dropped .npy replaced the track (${s.track}, ${s.waypoints} waypoints)`);

  // 8. The page's export download is byte-identical to `reward-studio export` of the same design.
  await page.evaluate(() => window.reward_studio.select_preset("paper"));
  const [download] = await Promise.all([
    page.waitForEvent("download", { timeout: 60_000 }),
    page.evaluate(() => window.reward_studio.download_export()),
  ]);
  const downloaded = join(outDir, "downloaded_reward_function.py");
  await download.saveAs(downloaded);
  const cli = join(root, "target", "debug", "reward-studio");
  const fromCli = join(outDir, "cli_reward_function.py");
  const run = existsSync(cli)
    ? spawnSync(cli, ["export", "--preset", "paper", "--out", fromCli])
    : spawnSync("cargo", ["run", "--quiet", "--", "export", "--preset", "paper", "--out", fromCli], { cwd: root });
  check(run.status === 0, `reward-studio export ran (${run.stderr?.toString().trim()})`);
  const same = run.status === 0 && Buffer.compare(readFileSync(downloaded), readFileSync(fromCli)) === 0;
  check(same, `the downloaded reward_function.py equals the CLI's (${download.suggestedFilename()})`);

  // 9. The light theme draws too (a screenshot to look at, and light ground on the page).
  await page.evaluate(() => window.reward_studio.set_theme("light"));
  await page.waitForTimeout(600);
  const light = await screenshotPng("app-light.png");
  let lightGround = 0;
  for (let i = 0; i < light.data.length; i += 4) {
    const [r, g, b] = [light.data[i], light.data[i + 1], light.data[i + 2]];
    if (Math.abs(r - 196) < 12 && Math.abs(g - 222) < 12 && Math.abs(b - 190) < 12) lightGround++;
  }
  check(lightGround > 20_000, `the light theme draws the light ground (${lightGround} px)`);
  // The trained driver in the light theme: pure pursuit's line (the dashed reference) must
  // read on the light ground too.
  await page.evaluate(() => window.reward_studio.set_driver("trained"));
  await page
    .waitForFunction(() => (JSON.parse(window.reward_studio.status_json()).training_iterations ?? 0) >= 3, null, { timeout: 60_000 })
    .catch(() => {});
  s = await status_();
  check(s.driver === "trained" && s.training_iterations >= 3, `the trained driver learns in the light theme (${s.training_iterations} iterations)`);
  const lightTrained = await screenshotPng("app-light-trained.png");
  let reference = 0;
  for (let i = 0; i < lightTrained.data.length; i += 4) {
    const [r, g, b] = [lightTrained.data[i], lightTrained.data[i + 1], lightTrained.data[i + 2]];
    if (r > 110 && r < 200 && g < 70 && b > 80 && b < 170) reference++; // (150, 0, 120) on grey
  }
  check(reference > 200, `pure pursuit's magenta line shows on the light theme (${reference} px)`);
  await page.evaluate(() => window.reward_studio.set_driver("pure_pursuit"));
  await page.evaluate(() => window.reward_studio.set_theme("dark"));

  // The racing line: the overlay shows its estimated lap beside the centre line's, and the
  // racing-line driver laps faster than pure pursuit on the centre line (the default 0.5–1 m/s
  // action space: the line is the shorter way round).
  s = await status_();
  const centreLap = s.episode.lap_time_secs;
  await page.evaluate(() => window.reward_studio.show_racing_line(true));
  await page
    .waitForFunction(() => JSON.parse(window.reward_studio.status_json()).racing_line !== null, null, { timeout: 60_000 })
    .catch(() => {});
  s = await status_();
  const line = s.racing_line ?? {};
  check(line.lap_from_rest_s > 0 && line.lap_from_rest_s < line.centre_lap_from_rest_s,
    `the racing line overlay: ${line.lap_from_rest_s?.toFixed(2)} s estimated against the centre line's ${line.centre_lap_from_rest_s?.toFixed(2)} s (computed in ${line.compute_ms?.toFixed(0)} ms)`);
  racingLine = { compute_ms: line.compute_ms, lap_from_rest_s: line.lap_from_rest_s, centre_lap_from_rest_s: line.centre_lap_from_rest_s };
  const overlayShot = await screenshotPng("app-racing-line.png");
  // The line's colours run from (40, 90, 255) to (255, 90, 0): green 90, red + blue 255–295.
  let onRamp = 0;
  for (let i = 0; i < overlayShot.data.length; i += 4) {
    const [r, g, b] = [overlayShot.data[i], overlayShot.data[i + 1], overlayShot.data[i + 2]];
    if (Math.abs(g - 90) < 12 && Math.abs(r + b - 275) < 30 && (r > 200 || b > 200)) onRamp++;
  }
  check(onRamp > 200, `the racing line is drawn in its speed colours (${onRamp} px)`);
  await page.evaluate(() => window.reward_studio.set_driver("racing_line"));
  await page.waitForTimeout(500);
  s = await status_();
  check(s.driver === "racing_line" && s.episode.status === "lap_complete" && s.episode.lap_time_secs < centreLap,
    `the racing-line driver laps in ${s.episode.lap_time_secs?.toFixed(2)} s against pure pursuit's ${centreLap?.toFixed(2)} s (${s.episode.status})`);
  racingLine.driven_lap_s = s.episode.lap_time_secs;
  racingLine.centre_driven_lap_s = centreLap;
  // A racing-line design: the page's export embeds the track's line, passes the validator's
  // checks (`reward-studio export --check`), and CPython running it pays what the page's engine
  // paid on every call of the live episode.
  await page.evaluate(() => window.reward_studio.select_preset("raceline"));
  await page.waitForTimeout(500);
  const [lineDownload] = await Promise.all([
    page.waitForEvent("download", { timeout: 60_000 }),
    page.evaluate(() => window.reward_studio.download_export()),
  ]);
  const linePy = join(outDir, "raceline_reward_function.py");
  await lineDownload.saveAs(linePy);
  const lineText = readFileSync(linePy, "utf8");
  const linePoints = (lineText.match(/\n {4}\(-?[0-9.]+, -?[0-9.]+, [0-9.]+\),/g) ?? []).length;
  check(lineText.includes(`# Racing line of ${s.track}: `) && linePoints > 50 && lineText.length < 140_000,
    `the racing-line design exports the line of ${s.track}: ${linePoints} points, ${lineText.length} characters`);
  const lineCheck = existsSync(cli)
    ? spawnSync(cli, ["export", "--check", linePy])
    : spawnSync("cargo", ["run", "--quiet", "--", "export", "--check", linePy], { cwd: root });
  const lineReport = lineCheck.stdout?.toString() ?? "";
  check(lineCheck.status === 0 && lineReport.includes("passes every check"),
    `the exported racing-line reward passes export --check (${lineReport.trim().split("\n").pop()})`);
  const lineTrace = await page.evaluate(() => window.reward_studio.trace_json());
  const lineTracePath = join(outDir, "raceline-trace.jsonl");
  writeFileSync(lineTracePath, lineTrace ?? "");
  const parityRun = spawnSync("python3", [join(root, "tests", "python", "rescore_trace.py"), linePy, lineTracePath]);
  let parity = { calls: 0 };
  try {
    parity = JSON.parse(parityRun.stdout.toString());
  } catch {
    parity.error = parityRun.stderr.toString();
  }
  check(parity.calls > 100 && parity.max_relative <= 1e-9,
    `CPython running the export pays what the page paid: ${parity.calls} calls, largest relative difference ${parity.max_relative} ${parity.error ?? ""}`);
  racingLine.export_chars = lineText.length;
  racingLine.parity_max_relative = parity.max_relative;
  await page.evaluate(() => window.reward_studio.select_preset("paper"));
  await page.evaluate(() => window.reward_studio.set_driver("pure_pursuit"));
  await page.evaluate(() => window.reward_studio.show_racing_line(false));

  // 10. Draw a track by clicking five points in the editor; the car drives it.
  await page.evaluate(() => window.reward_studio.edit_track(true));
  await page.waitForTimeout(500);
  // The editor canvas: right of the 300 px designer panel, below the top bar, above the
  // 210 px plot panel (the default layout).
  const area = { x0: 330, x1: 1260, y0: 70, y1: 560 };
  const clicks = [[0.3, 0.8], [0.7, 0.8], [0.85, 0.45], [0.5, 0.15], [0.15, 0.45]];
  for (const [fx, fy] of clicks) {
    await page.mouse.click(area.x0 + fx * (area.x1 - area.x0), area.y0 + fy * (area.y1 - area.y0));
    await page.waitForTimeout(250);
  }
  await page.waitForFunction(() => JSON.parse(window.reward_studio.status_json()).drawn_points === 5, null, { timeout: 60_000 }).catch(() => {});
  s = await status_();
  check(
    s.drawn_points === 5 && s.track === "My track (drawn)" && s.drawing_error === null,
    `five clicks drew a track (${s.drawn_points} points, ${s.track}, ${s.waypoints} waypoints, error ${s.drawing_error})`,
  );
  await page.screenshot({ path: join(outDir, "editor.png") });
  await page.evaluate(() => window.reward_studio.edit_track(false));
  await page.evaluate(() => window.reward_studio.restart());
  await page.waitForTimeout(1500);
  s = await status_();
  check(
    s.track === "My track (drawn)" && s.playing && s.playback_step > 0 && s.episode?.status === "lap_complete",
    `the car drives the drawn track (step ${s.playback_step}, ${s.episode?.status})`,
  );

  // 11. Copy link, open it in a new page: the same design, action space and track.
  await page.evaluate(() => window.reward_studio.set_parameter("velocity.target_mps", 0.8));
  const fragment = await page.evaluate(() => window.reward_studio.copy_link());
  const hash = await page.evaluate(() => window.location.hash);
  check(typeof fragment === "string" && hash === `#${fragment}`, `copy link put the link in the address bar (${hash.length} characters)`);
  const here = await status_();
  const other = await browser.newPage({ viewport: { width: 1280, height: 800 } });
  other.on("console", (msg) => {
    if (msg.type() === "error") consoleErrors.push(`second page: ${msg.text()}`);
  });
  other.on("pageerror", (err) => consoleErrors.push(`second page error: ${err.message}`));
  await other.goto(`${url}#${fragment}`, { waitUntil: "load" });
  const there = await other
    .waitForFunction(() => {
      const st = window.reward_studio?.status_json();
      return st && JSON.parse(st).frames >= 3 ? st : null;
    }, null, { timeout: 60_000, polling: 200 })
    .then((h) => h.jsonValue().then(JSON.parse))
    .catch(() => null);
  const sameField = (k) => JSON.stringify(here[k]) === JSON.stringify(there?.[k]);
  check(
    there && ["track", "waypoints", "length_m", "design", "action_space", "episode"].every(sameField),
    `the link opens the same state in a new page (${there?.track}, ${there?.waypoints} waypoints, total reward ${there?.episode?.total_reward} vs ${here.episode?.total_reward})`,
  );
  await other.close();

  // 11b. A saved session and a link on a built-in track the module does not carry: each new
  // page starts on the default track, fetches the file and then shows the track asked for.
  const fresh = await browser.newContext({ viewport: { width: 1280, height: 800 } });
  const startsOn = async (address, saved, expected) => {
    const p = await fresh.newPage();
    p.on("pageerror", (err) => consoleErrors.push(`fresh page error: ${err.message}`));
    if (saved) {
      await p.addInitScript((state) => localStorage.setItem("reward-studio-state", state), saved);
    }
    await p.goto(address, { waitUntil: "load" });
    await p
      .waitForFunction((track) => {
        const st = window.reward_studio?.status_json();
        return st && JSON.parse(st).track === track && JSON.parse(st).downloading === null;
      }, expected, { timeout: 60_000, polling: 100 })
      .catch(() => {});
    const st = await p.evaluate(() => window.reward_studio?.status_json()).then((t) => (t ? JSON.parse(t) : null));
    return { page: p, status: st };
  };
  const restored = await startsOn(url, JSON.stringify({ track: { kind: "builtin", stem: "2022_april_pro_ccw" } }), "2022_april_pro_ccw");
  check(
    restored.status?.track === "2022_april_pro_ccw" && restored.status?.waypoints === 227 && restored.status?.message === null,
    `a saved session on a fetched track restores it (${restored.status?.track}, ${restored.status?.waypoints} waypoints, message ${restored.status?.message})`,
  );
  const proLink = await restored.page.evaluate(() => window.reward_studio.copy_link());
  await restored.page.close();
  await fresh.clearCookies();
  await fresh.addInitScript(() => localStorage.clear());
  const linked = await startsOn(`${url}#${proLink}`, null, "2022_april_pro_ccw");
  check(
    linked.status?.track === "2022_april_pro_ccw" && linked.status?.waypoints === 227,
    `a link on a fetched track opens it in a new page (${linked.status?.track}, ${linked.status?.waypoints} waypoints)`,
  );
  await fresh.close();

  // 11c. A link that carries Python: nothing of Pyodide is fetched and no worker starts until
  // the prompt is answered yes; no keeps the page's own file; yes runs the link's file in a
  // worker of its own, whose code cannot reach another origin (the CSP); Undo brings the
  // previous file back, and that one runs in another worker. Served by serve.py (the policy
  // in a header too) and by a plain static server that sends no policy: the worker starts
  // from a blob: URL and inherits the page's <meta> policy.
  await linkPython(url, "serve.py", { browser, fragment, consoleErrors });
  const plain = await plainServer(site);
  await linkPython(plain.url, "a static host without headers", { browser, fragment, consoleErrors });
  plain.server.close();

  // 12. Compare: pin A, change B, colour the trail by B − A.
  await page.evaluate(() => {
    window.reward_studio.select_track("reinvent_base");
    window.reward_studio.select_preset("paper");
    window.reward_studio.pin(true);
    // A heavier steering penalty: B pays less where the car steers (the turns), the same on straights.
    window.reward_studio.set_parameter("steering.k_per_deg", 0.08);
    window.reward_studio.trail_by_difference(true);
    // The whole lap: the trail to the end.
    window.reward_studio.seek(100000);
  });
  await page.waitForTimeout(800);
  s = await status_();
  check(s.pinned === "paper", `design A is pinned (${s.pinned})`);
  // The state moved on from the copied link, so the link left the address bar (a reload now
  // restores the saved state, not the old link).
  const hashAfter = await page.evaluate(() => window.location.hash);
  check(hashAfter === "", `the link leaves the address bar once the state changes (${JSON.stringify(hashAfter)})`);
  const compareShot = await screenshotPng("compare.png");
  let red = 0;
  for (let i = 0; i < compareShot.data.length; i += 4) {
    const [r, g, b] = [compareShot.data[i], compareShot.data[i + 1], compareShot.data[i + 2]];
    if ((r > 180 && g < 150 && b < 150) || (b > 180 && r < 150 && g < 170)) red++;
  }
  check(red > 200, `the trail is coloured by B − A (${red} px red or blue)`);

  // 13. Python rewards (Pyodide in a Web Worker, loaded on first use from the site itself).
  const python = {};
  const training = {};
  const rewardsDir = join(root, "..", "shared", "rewards");
  const pyStatus = () => status_();
  const scored = (file) =>
    page
      .waitForFunction((f) => {
        const s = JSON.parse(window.reward_studio.status_json());
        return s.python && s.python.file === f && !s.python.scoring;
      }, file, { timeout: 60_000, polling: 25 })
      .then(() => true)
      .catch(() => false);
  const rescore = (file, trace) => {
    const tracePath = join(outDir, "python-trace.jsonl");
    writeFileSync(tracePath, trace);
    const run = spawnSync("python3", [join(root, "tests", "python", "rescore_trace.py"), join(rewardsDir, file), tracePath]);
    try {
      return JSON.parse(run.stdout.toString());
    } catch {
      return { calls: 0, error: run.stderr.toString() };
    }
  };
  await page.evaluate(() => {
    window.reward_studio.pin(false);
    window.reward_studio.trail_by_difference(false);
    window.reward_studio.select_track("reinvent_base");
    window.reward_studio.set_driver("pure_pursuit");
  });
  const pageBytesBefore = await page.evaluate(() => performance.getEntriesByType("resource").filter((e) => e.name.includes("pyodide")).length);
  check(pageBytesBefore === 0, `Pyodide is not loaded before a Python reward is used (${pageBytesBefore} requests)`);
  let t = Date.now();
  const drfc = readFileSync(join(rewardsDir, "drfc-default.py"), "utf8");
  await page.evaluate((code) => window.reward_studio.set_python("drfc-default.py", code), drfc);
  check(await scored("drfc-default.py"), "drfc-default.py is loaded and pays the live episode");
  python.first_use_ms = Date.now() - t;
  python.pyodide_load_ms = await page.evaluate(() => window.reward_studio.python_load_ms());
  python.pyodide_bytes = readdirSync(join(site, "pyodide")).filter((f) => !/\.(br|gz)$/.test(f)).reduce((n, f) => n + statSync(join(site, "pyodide", f)).size, 0);
  s = await pyStatus();
  check(s.episode.status === "lap_complete" && !s.failure, `drfc-default.py: a pure-pursuit lap (${s.episode.status}, total ${s.episode.total_reward})`);
  await page.evaluate(() => window.reward_studio.set_traces(JSON.stringify(["speed", "return"])));
  await page.waitForTimeout(300);
  await screenshotPng("python.png");
  s = await pyStatus();
  check(JSON.stringify(s.traces) === '["speed","return"]', `the discounted return is plotted beside the speed (${JSON.stringify(s.traces)})`);
  // Every community file on the same lap, against CPython on the page's own params.
  for (const file of readdirSync(rewardsDir).filter((f) => f.endsWith(".py")).sort()) {
    const code = readFileSync(join(rewardsDir, file), "utf8");
    await page.evaluate(([f, c]) => window.reward_studio.set_python(f, c), [file, code]);
    await scored(file);
    s = await pyStatus();
    if (code.includes("import numpy")) {
      check(s.failure && s.failure.message.includes("numpy") && s.failure.message.includes("reward-studio"),
        `${file}: says the browser lacks numpy and points to the CLI (${s.failure?.message?.slice(0, 90)}…)`);
      continue;
    }
    const trace = await page.evaluate(() => window.reward_studio.trace_json());
    const cpython = rescore(file, trace);
    check(!s.failure && cpython.calls > 200 && cpython.differ === 0,
      `${file}: ${cpython.calls} calls on a pure-pursuit lap equal CPython's (largest relative difference ${cpython.max_relative})`);
  }
  // The same files re-scoring a real log: the console evaluation CSV, dropped, replayed.
  const csv = readFileSync(join(root, "..", "shared", "logs", "console-evaluation-simtrace-0-iteration.csv")).toString("base64");
  await page.evaluate((b64) => {
    const bytes = Uint8Array.from(atob(b64), (c) => c.charCodeAt(0));
    const dt = new DataTransfer();
    dt.items.add(new File([bytes], "console-evaluation-simtrace-0-iteration.csv", { type: "text/csv" }));
    const canvas = document.querySelector("canvas");
    for (const type of ["dragenter", "dragover", "drop"]) {
      canvas.dispatchEvent(new DragEvent(type, { dataTransfer: dt, bubbles: true, cancelable: true }));
    }
  }, csv);
  await page.waitForFunction(() => JSON.parse(window.reward_studio.status_json()).log !== null, null, { timeout: 60_000 }).catch(() => {});
  await page.evaluate(() => window.reward_studio.set_driver("replay"));
  for (const file of readdirSync(rewardsDir).filter((f) => f.endsWith(".py")).sort()) {
    const code = readFileSync(join(rewardsDir, file), "utf8");
    if (code.includes("import numpy")) continue;
    await page.evaluate(([f, c]) => window.reward_studio.set_python(f, c), [file, code]);
    await scored(file);
    s = await pyStatus();
    const cpython = rescore(file, await page.evaluate(() => window.reward_studio.trace_json()));
    check(s.driver === "replay" && !s.failure && cpython.calls > 100 && cpython.differ === 0,
      `${file}: the replayed console evaluation lap, ${cpython.calls} calls, equals CPython (largest relative difference ${cpython.max_relative})`);
  }
  await page.evaluate(() => window.reward_studio.set_driver("pure_pursuit"));
  // The lap re-scored, warm: from the calls' submission to the rewards.
  await page.evaluate((code) => window.reward_studio.set_python("drfc-default.py", code), drfc);
  await scored("drfc-default.py");
  await page.evaluate(() => window.reward_studio.select_track("2022_april_open_cw"));
  await page.waitForFunction(() => { const s = JSON.parse(window.reward_studio.status_json()); return s.track === "2022_april_open_cw" && !s.python.scoring; }, null, { timeout: 60_000 });
  s = await pyStatus();
  python.lap_rescored_ms = s.python.last_scoring_ms;
  python.lap_worker_ms = await page.evaluate(() => window.reward_studio.python_request_ms());
  python.lap_calls = s.episode.steps - 1;
  console.log(`a lap of ${python.lap_calls} calls re-scored in ${python.lap_rescored_ms?.toFixed(1)} ms from submission to the frame that took the answer (${python.lap_worker_ms?.toFixed(1)} ms in the worker)`);
  await page.evaluate(() => window.reward_studio.select_track("reinvent_base"));
  // A reward that raises at step 40: the run stops there with the line and the params; the
  // app goes on.
  const raising = drfc.replace("    # Read input parameters", "    if params['steps'] >= 40:\n        raise ValueError('boom')\n    # Read input parameters");
  await page.evaluate((code) => window.reward_studio.set_python("drfc-default.py", code), raising);
  await page.waitForFunction(() => JSON.parse(window.reward_studio.status_json()).failure !== null, null, { timeout: 60_000 }).catch(() => {});
  s = await pyStatus();
  check(s.failure && s.failure.line === 7 && s.failure.steps === 40 && s.failure.traceback.includes("ValueError: boom"),
    `a raising reward stops the run at steps 40, line 7 (${s.failure?.message})`);
  await screenshotPng("python-failure.png");
  await page.evaluate(() => window.reward_studio.select_preset("centerline"));
  await page.evaluate(() => window.reward_studio.use_python(false));
  await page.waitForTimeout(300);
  s = await pyStatus();
  check(s.episode.status === "lap_complete" && !s.failure && s.design === "centerline", `the app stays usable after it (${s.episode.status}, ${s.design})`);
  // A reward that never returns: stopped at the time limit while the page keeps answering.
  await page.evaluate(() => window.reward_studio.set_python("hang.py", "def reward_function(params):\n    while True:\n        pass\n"));
  t = Date.now();
  const framesAtHang = (await pyStatus()).frames;
  const latencies = [];
  // The frames drawn while the hung call was still running (read before the stop is seen).
  let framesDuringHang = 0;
  for (let i = 0; i < 10; i++) {
    await page.waitForTimeout(150);
    const asked = Date.now();
    await page.mouse.click(640, 300);
    const during = await pyStatus();
    latencies.push(Date.now() - asked);
    if (during.failure === null) framesDuringHang = during.frames - framesAtHang;
  }
  const answered = latencies.length;
  const slowest = Math.max(...latencies);
  const medianLatency = [...latencies].sort((a, b) => a - b)[Math.floor(answered / 2)];
  await page.waitForFunction(() => JSON.parse(window.reward_studio.status_json()).failure !== null, null, { timeout: 60_000 }).catch(() => {});
  python.hang_stopped_ms = Date.now() - t;
  s = await pyStatus();
  // The page stops a worker silent past the 2 s limit + 0.5 s slack; the silence it measured is
  // in the message. The wall time also holds Pyodide's start and a loaded machine's slow
  // frames, so it is reported, and only bounded loosely.
  const silentSecs = Number(/silent for ([0-9.]+) s/.exec(s.failure?.message ?? "")?.[1]);
  python.hang_silent_s = silentSecs;
  // Not before the limit, and at all (the 60 s wait above is the hang's bound); how long after
  // is the machine's, reported.
  python.click_latency_median_ms = medianLatency;
  python.click_latency_slowest_ms = slowest;
  python.frames_during_hang = framesDuringHang;
  check(s.failure && s.failure.kind === "timed_out" && silentSecs >= 2.5,
    `while True: pass is stopped (${s.failure?.kind}, silent ${silentSecs} s when stopped; ${python.hang_stopped_ms} ms after it was set, Pyodide start included)`);
  // A main thread held by the hung call would draw nothing until it was stopped: frames were
  // drawn while it still ran, and every click was answered.
  check(answered === 10 && framesDuringHang >= 3,
    `the page answered every click meanwhile (median ${medianLatency} ms, slowest ${slowest} ms, ${framesDuringHang} frames drawn while the call hung)`);
  // The validator's verdict in the page equals flake8 run natively, on every community file and
  // every preset's export; the fixer rewrites drfc-debug.py after showing its diff.
  const checked = () =>
    page
      .waitForFunction(() => {
        const s = JSON.parse(window.reward_studio.status_json());
        return !s.checking && s.verdict !== null;
      }, null, { timeout: 60_000, polling: 50 })
      .then(() => true)
      .catch(() => false);
  // A command's standard output, run beside the page (the page's check works in its worker on
  // one core while flake8 and `export --check` run natively on the other).
  const output = (command, args) =>
    new Promise((resolve) => execFile(command, args, { maxBuffer: 1 << 24 }, (_error, stdout) => resolve(String(stdout))));
  const nativeFlake8 = (path) =>
    output("python3", ["-m", "flake8", "--select=E,F", "--ignore=E5,E226,E261", "--format=%(row)d:%(col)d: %(code)s %(text)s", path])
      .then((out) => out.split("\n").filter((l) => l.trim()));
  const exportsDir = join(outDir, "exports");
  mkdirSync(exportsDir, { recursive: true });
  const toCheck = readdirSync(rewardsDir).filter((f) => f.endsWith(".py")).sort().map((f) => [f, join(rewardsDir, f)]);
  for (const preset of ["paper", "paper-unweighted", "centerline", "borders", "zigzag"]) {
    const path = join(exportsDir, `${preset}.py`);
    spawnSync(join(root, "target", "debug", "reward-studio"), ["export", "--preset", preset, "--out", path]);
    toCheck.push([`${preset}.py`, path]);
  }
  let agree = 0;
  t = Date.now();
  for (const [file, path] of toCheck) {
    const natively = Promise.all([
      nativeFlake8(path),
      output(join(root, "target", "debug", "reward-studio"), ["export", "--check", path]),
    ]);
    await page.evaluate(([f, c]) => { window.reward_studio.set_python(f, c); window.reward_studio.check_python(); }, [file, readFileSync(path, "utf8")]);
    const done = await checked();
    const [native, cliOut] = await natively;
    s = await pyStatus();
    const inPage = done && s.verdict.flake8.Ok ? s.verdict.flake8.Ok : [`(no verdict: ${JSON.stringify(s.verdict?.flake8)})`];
    const same = JSON.stringify(inPage) === JSON.stringify(native);
    if (same) agree++;
    else check(false, `${file}: the page's flake8 says ${JSON.stringify(inPage)}, flake8 natively ${JSON.stringify(native)}`);
    // The runtime tests, as `export --check` runs them natively (timings aside); a file that
    // imports numpy cannot load in the page, which its FAIL line says.
    const strip = (lines) => lines.filter((l) => l.startsWith("pass:") || l.startsWith("FAIL")).map((l) => l.replace(/ \([0-9.]+ ms\)$/, ""));
    const cli = cliOut.split("\n");
    const pageRuntime = strip(s.verdict?.runtime?.Ok ?? []);
    if (readFileSync(path, "utf8").includes("import numpy")) {
      check(pageRuntime.length === 1 && pageRuntime[0].includes("numpy"), `${file}: the page's runtime tests say it cannot import numpy (${pageRuntime[0]})`);
    } else {
      check(JSON.stringify(pageRuntime) === JSON.stringify(strip(cli)) && pageRuntime.length === 6,
        `${file}: the page's runtime tests equal export --check's (${pageRuntime.length} tests)`);
    }
  }
  python.checks_ms = Date.now() - t;
  check(agree === toCheck.length, `the page's flake8 verdict equals native flake8 on all ${toCheck.length} files (6 community files, 5 preset exports)`);
  const debug = readFileSync(join(rewardsDir, "drfc-debug.py"), "utf8");
  await page.evaluate((c) => { window.reward_studio.set_python("drfc-debug.py", c); window.reward_studio.fix_python(); }, debug);
  const proposed = await page
    .waitForFunction(() => JSON.parse(window.reward_studio.status_json()).fix_proposed, null, { timeout: 60_000, polling: 50 })
    .then(() => true)
    .catch(() => false);
  await screenshotPng("python-fix.png");
  check(proposed, "the fixer shows its diff for drfc-debug.py before changing anything");
  await page.evaluate(() => window.reward_studio.accept_fix(true));
  await checked();
  s = await pyStatus();
  check(s.verdict?.flake8?.Ok?.length === 0 && s.verdict.rules.length === 1 && s.verdict.rules[0].includes('imports "time"'),
    `after the fix flake8 passes; what is left is named: ${JSON.stringify(s.verdict?.rules)}`);
  // The object-key checker in the page's Pyodide finds what `export --check` finds natively in
  // the AWS sample object-avoidance reward: its avoid term never fires on the default layout.
  const samplePath = join(root, "src", "reward", "aws_object_avoidance.py");
  const sampleCli = output(join(root, "target", "debug", "reward-studio"), ["export", "--check", samplePath]);
  await page.evaluate((c) => { window.reward_studio.set_python("reward_function.py", c); window.reward_studio.check_python(); }, readFileSync(samplePath, "utf8"));
  await checked();
  s = await pyStatus();
  // The Run window of an earlier step closed for the picture, so that the Python panel's
  // findings show, then opened again for the steps that follow.
  await page.evaluate(() => window.reward_studio.show_run(false));
  await page.waitForTimeout(300);
  await screenshotPng("object-keys-check.png");
  await page.evaluate(() => window.reward_studio.show_run(true));
  const pageFindings = Array.isArray(s.verdict?.object_keys) ? s.verdict.object_keys : [];
  const cliFindings = (await sampleCli).split("\n").filter((l) => l.includes(": object keys: ")).map((l) => l.split(": object keys: ")[1]);
  const shown = pageFindings.map((f) => `line ${f.line}: ${f.message} (${f.section})`);
  check(JSON.stringify(shown) === JSON.stringify(cliFindings) && pageFindings.some((f) => f.rule === "term never fires" && f.message.includes("at all 2,061 positions")),
    `the object-key checker in the page says what export --check says of the AWS object-avoidance sample (${pageFindings.map((f) => `${f.rule} @${f.line}`).join(", ") || JSON.stringify(s.verdict?.object_keys)})`);
  // Compare A/B between two Python files.
  await page.evaluate((code) => { window.reward_studio.set_python("drfc-default.py", code); window.reward_studio.pin(true); }, drfc);
  const l1 = readFileSync(join(rewardsDir, "akielbowicz-RatesModel-L1.py"), "utf8");
  await page.evaluate((code) => window.reward_studio.set_python("akielbowicz-RatesModel-L1.py", code), l1);
  await page.waitForFunction(() => { const s = JSON.parse(window.reward_studio.status_json()); return s.python.file.includes("L1") && !s.python.scoring && s.a_episode; }, null, { timeout: 60_000, polling: 50 }).catch(() => {});
  await page.waitForTimeout(500);
  s = await pyStatus();
  await screenshotPng("python-compare.png");
  check(s.pinned === "drfc-default.py" && Math.abs(s.a_episode?.total_reward - 218.7) < 1e-9 && Math.abs(s.episode.total_reward - 218.7) > 1,
    `drfc-default.py pinned as A against RatesModel-L1 as B (A ${s.a_episode?.total_reward}, B ${s.episode.total_reward})`);
  await page.evaluate(() => { window.reward_studio.pin(false); });

  // CEM against a Python reward, to a lap.
  await page.evaluate((code) => window.reward_studio.set_python("drfc-default.py", code), drfc);
  await scored("drfc-default.py");
  t = Date.now();
  await page.evaluate(() => window.reward_studio.set_driver("trained"));
  const lapped = await page
    .waitForFunction(() => {
      const s = JSON.parse(window.reward_studio.status_json());
      return s.driver === "trained" && s.training_iterations > 0 && s.episode.status === "lap_complete" && !s.python.scoring;
    }, null, { timeout: 90_000, polling: 100 })
    .then(() => true)
    .catch(() => false);
  python.cem_to_lap_ms = Date.now() - t;
  s = await pyStatus();
  check(lapped, `CEM learns a lap from drfc-default.py in the page (${s.training_iterations} iterations, ${python.cem_to_lap_ms} ms)`);
  await page.evaluate(() => { window.reward_studio.set_driver("pure_pursuit"); window.reward_studio.use_python(false); });
  console.log(`python: ${JSON.stringify(python)}`);

  // PPO to a lap in the page: the built-in paper preset, the trained driver on PPO (the
  // console's hyperparameters), from a fresh start until its shown episode is a whole lap.
  await page.evaluate(() => { window.reward_studio.select_preset("paper"); });
  check(await page.evaluate(() => window.reward_studio.set_algorithm("ppo")), "the page takes the PPO trainer");
  check(!(await page.evaluate(() => window.reward_studio.set_algorithm("sac"))), "the page refuses a trainer it does not have");
  t = Date.now();
  await page.evaluate(() => window.reward_studio.set_driver("trained"));
  const ppoLapped = await page
    .waitForFunction(() => {
      const s = JSON.parse(window.reward_studio.status_json());
      return s.driver === "trained" && s.algorithm === "ppo" && s.training_iterations > 0 && s.episode.status === "lap_complete";
    }, null, { timeout: 120_000, polling: 100 })
    .then(() => true)
    .catch(() => false);
  training.ppo_to_lap_ms = Date.now() - t;
  s = await status_();
  training.ppo_iterations = s.training_iterations;
  training.ppo_track = s.track;
  check(ppoLapped, `PPO learns a lap of the paper preset in the page (${s.track}: ${s.training_iterations} iterations, ${training.ppo_to_lap_ms} ms)`);
  await page.evaluate(() => { window.reward_studio.set_driver("pure_pursuit"); window.reward_studio.set_algorithm("cem"); });
  console.log(`training: ${JSON.stringify(training)}`);

  // 14. Whole runs as downloaded, dropped on the page: both archives of ../shared/logs/runs
  // load as they are, find their track (the console run's older version noted), set the
  // action space, analyse (learning curves, evaluation lap times from both sources), and draw
  // a heatmap; a screenshot of the run window for the README.
  const dropFiles = async (files) => {
    await page.evaluate((list) => {
      const dt = new DataTransfer();
      for (const [name, b64] of list) {
        const bytes = Uint8Array.from(atob(b64), (c) => c.charCodeAt(0));
        dt.items.add(new File([bytes], name));
      }
      const canvas = document.querySelector("canvas");
      for (const type of ["dragenter", "dragover", "drop"]) {
        canvas.dispatchEvent(new DragEvent(type, { dataTransfer: dt, bubbles: true, cancelable: true }));
      }
    }, files);
  };
  const runsDir = join(root, "..", "shared", "logs", "runs");
  const runArchive = (f) => [f, readFileSync(join(runsDir, f)).toString("base64")];
  const runLoaded = async (world) => page.waitForFunction((w) => {
    const s = JSON.parse(window.reward_studio.status_json());
    return s.run && s.run.world_name === w && s.run.analysed && s.loading === null;
  }, world, { timeout: 60_000 }).then(() => true).catch(() => false);
  // Every single log of ../shared/logs dropped alone loads the same way: its track found.
  const logsDir = join(root, "..", "shared", "logs");
  for (const [file, track] of [
    ["console-training-simtrace-2-iteration.csv", "reinvent_base"],
    ["console-evaluation-simtrace-0-iteration.csv", "reinvent_base"],
    ["console-evaluation-robomaker-SIM_TRACE_LOG-lines.log", "reinvent_base"],
    ["drfc-training-simtrace-2-iteration.csv", "reinvent_base"],
    ["drona-continuous-training-simtrace-0-iteration.csv", "reInvent2019_wide_cw"],
    ["drona-simulation-log-SIM_TRACE_LOG-first300.log", "reInvent2019_wide_cw"],
  ]) {
    await page.evaluate(() => window.reward_studio.select_track("Monaco"));
    await dropFiles([[file, readFileSync(join(logsDir, file)).toString("base64")]]);
    const found = await page.waitForFunction((t) => {
      const s = JSON.parse(window.reward_studio.status_json());
      return s.run && s.run.analysed && s.loading === null && s.track === t && s.run.found === t;
    }, track, { timeout: 60_000 }).then(() => true).catch(() => false);
    s = await status_();
    check(found, `${file} dropped alone: ${s.run?.episodes} episodes, on ${s.track}`);
  }
  await dropFiles([runArchive("console-training-2022_august_open.tar.gz")]);
  let loadedRun = await runLoaded("2022_august_open");
  s = await status_();
  check(loadedRun && s.track === "2022_august_open_ccw" && s.run.episodes === 60 && s.run.iterations === 3
    && (s.run.track_note ?? "").includes("43.312 m"),
    `the console run's .tar.gz dropped: ${s.run?.episodes} episodes, ${s.run?.iterations} iterations on ${s.track}; note: ${s.run?.track_note}`);
  await dropFiles([runArchive("droa-2026-03-Spain_track.tar.gz")]);
  loadedRun = await runLoaded("Spain_track");
  s = await status_();
  const laps = (s.run?.evaluation ?? []).map((r) => `${r.lap_s?.toFixed(3)}/${r.lap_s_metrics?.toFixed(3)}`);
  check(loadedRun && s.track === "Spain_track" && s.action_space.type === "discrete" && s.action_space.actions.length === 11
    && laps.join(" ") === "30.825/30.884 28.507/28.573 28.252/28.312",
    `the DeepRacer-on-AWS run dropped: ${s.track}, ${s.action_space.actions?.length} actions, evaluation laps (steps/metrics) ${laps.join(" ")}`);
  // Re-scored by the design, then by the same reward as a Python file in Pyodide: equal.
  const rescoredBy = async (name) => page.waitForFunction((n) => {
    const r = JSON.parse(window.reward_studio.status_json()).run;
    return r && r.analysed && !r.analysing && r.rescored_by === n;
  }, name, { timeout: 60_000 }).then(() => true).catch(() => false);
  await page.evaluate(() => window.reward_studio.select_preset("centerline"));
  const byPreset = (await rescoredBy("centerline")) ? (await status_()).run.mean_reward_rescored_0 : null;
  const sample = readFileSync(join(root, "..", "shared", "logs", "drfc-reward_function.py"), "utf8");
  await page.evaluate((code) => window.reward_studio.set_python("reward_function.py", code), sample);
  const byPython = (await rescoredBy("reward_function.py")) ? (await status_()).run.mean_reward_rescored_0 : null;
  check(byPreset !== null && byPython !== null && Math.abs(byPython - byPreset) <= 1e-9 * Math.max(1, Math.abs(byPreset)),
    `the run re-scored by the AWS centre-line sample in Pyodide pays what the centerline preset pays (iteration 0: ${byPython} against ${byPreset})`);
  await page.evaluate(() => window.reward_studio.use_python(false));
  // The same run as a folder, through "Open folder..." (the browser's directory picker; a
  // real click, which a file chooser needs): every file under it, by its path inside it.
  const unpacked = join(outDir, "droa-folder");
  spawnSync("rm", ["-rf", unpacked]);
  mkdirSync(unpacked, { recursive: true });
  spawnSync("tar", ["xzf", join(runsDir, "droa-2026-03-Spain_track.tar.gz"), "-C", unpacked]);
  await page.evaluate(() => window.reward_studio.select_track("reinvent_base"));
  const chooser = page.waitForEvent("filechooser", { timeout: 60_000 }).catch(() => null);
  // A click on the track view is the user's gesture a file chooser needs; the hook then does
  // what "Open folder..." does (the button's place depends on the panel's scroll).
  await page.mouse.click(500, 300);
  await page.evaluate(() => window.reward_studio.open_folder());
  const picker = await chooser;
  if (picker) await picker.setFiles(join(unpacked, "sample-droa-solution-logs"));
  loadedRun = picker !== null && await page.waitForFunction(() => {
    const s = JSON.parse(window.reward_studio.status_json());
    return s.run && s.run.files === 7 && s.run.analysed && s.loading === null && s.track === "Spain_track";
  }, null, { timeout: 60_000 }).then(() => true).catch(() => false);
  s = await status_();
  check(loadedRun && s.run.episodes === 43 && (s.run.evaluation ?? []).length === 3,
    `the same run picked as a folder: ${picker ? "a folder picker" : "no file chooser"}, ${s.run?.files} files, ${s.run?.episodes} episodes on ${s.track}`);
  // The heatmap: the same view without it and with it.
  await page.waitForTimeout(400);
  const withoutHeat = await screenshotPng("run-no-heatmap.png");
  await page.evaluate(() => window.reward_studio.set_heatmap("density"));
  await page.waitForTimeout(400);
  const runShot = await screenshotPng("run.png");
  const heat = differingPixels(withoutHeat, runShot);
  check(heat > 2000, `the density heatmap is drawn on the track (${heat} px changed)`);
  await page.evaluate(() => { window.reward_studio.set_heatmap("off"); window.reward_studio.show_run(false); });

  // 14b. Object avoidance: three boxes placed by clicking the road, passed by pure pursuit and
  // run into with its planning off; a Python object-avoidance reward paid on every step as
  // CPython pays it from the page's own params; the race in a share link.
  await page.evaluate(() => {
    window.reward_studio.use_python(false);
    window.reward_studio.set_driver("pure_pursuit");
    window.reward_studio.select_track("reinvent_base");
    window.reward_studio.set_race(JSON.stringify({
      race_type: "object_avoidance",
      obstacles: { count: 0, layout: { kind: "fixed", positions: [] } },
    }));
    window.reward_studio.set_placing_boxes(true);
  });
  await page.waitForTimeout(500);
  // Inside at 15 %, outside at 30 %, inside at 45 % (re:Invent 2018 is driven counter-clockwise:
  // the inner lane is on the left, + offsets).
  for (const [f, offset] of [[0.15, 0.19], [0.3, -0.19], [0.45, 0.19]]) {
    const at = await page.evaluate(([fr, o]) => window.reward_studio.track_screen_point(fr, o), [f, offset]);
    if (at) await page.mouse.click(at[0], at[1]);
    await page.waitForTimeout(400);
  }
  const raced = (objects, status) => page.waitForFunction(([n, st]) => {
    const s = JSON.parse(window.reward_studio.status_json());
    return s.race.objects === n && s.episode?.status === st;
  }, [objects, status], { timeout: 60_000 }).then(() => true).catch(() => false);
  let placed = await raced(3, "lap_complete");
  s = await status_();
  check(placed && s.race.type === "OBJECT_AVOIDANCE",
    `three clicks on the road placed three boxes, and pure pursuit laps round them (${s.race.objects} objects, ${s.episode?.status})`);
  // A drag carries the outside box at 30 % to the inside lane at 60 %, and back.
  const dragBox = async ([f0, o0], [f1, o1]) => {
    const [from, to] = await page.evaluate(([a, b]) => [
      window.reward_studio.track_screen_point(a[0], a[1]),
      window.reward_studio.track_screen_point(b[0], b[1]),
    ], [[f0, o0], [f1, o1]]);
    if (!from || !to) return;
    await page.mouse.move(from[0], from[1]);
    await page.mouse.down();
    await page.mouse.move((from[0] + to[0]) / 2, (from[1] + to[1]) / 2, { steps: 6 });
    await page.mouse.move(to[0], to[1], { steps: 6 });
    await page.mouse.up();
  };
  const boxesAre = (wanted) => page.waitForFunction((w) => {
    const got = JSON.parse(window.reward_studio.status_json()).race.positions ?? [];
    return got.length === w.length
      && got.every(([f, l], i) => Math.abs(f - w[i][0]) < 0.01 && l === w[i][1]);
  }, wanted, { timeout: 20_000 }).then(() => true).catch(() => false);
  await dragBox([0.3, -0.19], [0.6, 0.19]);
  const carried = await boxesAre([[0.15, 1], [0.45, 1], [0.6, 1]]);
  s = await status_();
  check(carried,
    `a drag carried the outside box at 30 % to the inside lane at 60 % (${JSON.stringify(s.race.positions)})`);
  await dragBox([0.6, 0.19], [0.3, -0.19]);
  await boxesAre([[0.15, 1], [0.3, -1], [0.45, 1]]);
  await page.evaluate(() => window.reward_studio.restart());
  await page.waitForTimeout(1200);
  await screenshotPng("boxes.png");
  await page.evaluate(() => window.reward_studio.set_plan_round_objects(false));
  const ranInto = await raced(3, "crashed");
  s = await status_();
  check(ranInto && !s.race.plans_round_objects,
    `with its planning off the car runs into a box (${s.episode?.status} after ${s.episode?.steps} steps)`);
  await page.evaluate(() => window.reward_studio.seek(100000));
  await page.waitForTimeout(400);
  await screenshotPng("crash.png");
  await page.evaluate(() => window.reward_studio.set_plan_round_objects(true));
  await raced(3, "lap_complete");
  const oaReward = [
    "def reward_function(params):",
    "    if params['is_crashed'] or not params['all_wheels_on_track']:",
    "        return 1e-3",
    "    reward = 1.0",
    "    if params['objects_location']:",
    "        _, nxt = params['closest_objects']",
    "        # The gap ahead along the centre line, from the car's own projection (OBJECTS.md §6).",
    "        gap = (params['objects_distance'][nxt] - params['projection_distance']) % params['track_length']",
    "        if params['objects_left_of_center'][nxt] == params['is_left_of_center'] and gap < 0.8:",
    "            reward = 0.2 + gap",
    "    return float(reward)",
    "",
  ].join("\n");
  await page.evaluate((code) => window.reward_studio.set_python("avoid.py", code), oaReward);
  const oaScored = await scored("avoid.py");
  s = await status_();
  const oaPath = join(outDir, "avoid.py");
  writeFileSync(oaPath, oaReward);
  const oaTracePath = join(outDir, "avoid-trace.jsonl");
  writeFileSync(oaTracePath, await page.evaluate(() => window.reward_studio.trace_json()));
  const oaRun = spawnSync("python3", [join(root, "tests", "python", "rescore_trace.py"), oaPath, oaTracePath]);
  let oaCpython = { calls: 0 };
  try {
    oaCpython = JSON.parse(oaRun.stdout.toString());
  } catch {
    oaCpython = { calls: 0, error: oaRun.stderr.toString() };
  }
  // (The run loaded before left its 11-action space in use: a lap of fewer, faster steps.)
  check(oaScored && !s.failure && s.episode?.status === "lap_complete" && oaCpython.calls > 100 && oaCpython.differ === 0,
    `an object-avoidance Python reward: ${oaCpython.calls} calls of a lap round the boxes (${s.episode?.status}, ${s.episode?.steps} steps) equal CPython's on the page's params (largest relative difference ${oaCpython.max_relative}${oaCpython.error ? "; " + oaCpython.error.slice(0, 200) : ""})`);
  await page.evaluate(() => window.reward_studio.set_traces(JSON.stringify(["next_object", "speed"])));
  await page.waitForTimeout(400);
  await screenshotPng("avoid-traces.png");
  await page.evaluate(() => window.reward_studio.use_python(false));
  // The race travels in a share link: a new page opens on the same three boxes.
  const raceFragment = await page.evaluate(() => window.reward_studio.copy_link());
  const racePage = await browser.newPage({ viewport: { width: 1280, height: 800 } });
  await racePage.goto(`${url}#${raceFragment}`, { waitUntil: "load" });
  const raceThere = await racePage
    .waitForFunction(() => {
      const st = window.reward_studio?.status_json();
      return st && JSON.parse(st).race.objects === 3 ? st : null;
    }, null, { timeout: 60_000, polling: 200 })
    .then((h) => h.jsonValue().then(JSON.parse))
    .catch(() => null);
  check(raceFragment?.startsWith("rs3.") && raceThere?.race.type === "OBJECT_AVOIDANCE" && raceThere?.episode?.status === "lap_complete",
    `the share link (${raceFragment?.slice(0, 4)}…) opens the same race in a new page (${raceThere?.race?.objects} boxes, ${raceThere?.episode?.status})`);
  await racePage.close();
  await page.evaluate(() => {
    window.reward_studio.set_placing_boxes(false);
    window.reward_studio.set_race(JSON.stringify({ race_type: "time_trial" }));
    window.reward_studio.set_traces(JSON.stringify(["speed"]));
  });

  // 14c. The reward audit: every preset and every community file ranked in the page (the files
  // in Pyodide: the centre-line sample as a file ranks as its preset does), the ranking
  // following the reward, and the landscape drawn over the track.
  await page.evaluate(() => {
    window.reward_studio.select_track("reinvent_base");
    window.reward_studio.set_driver("pure_pursuit");
    window.reward_studio.show_audit(true);
  });
  const audited = (name) => page.waitForFunction((n) => {
    const s = JSON.parse(window.reward_studio.status_json());
    const reward = s.python?.in_use ? s.python.file : s.design;
    return reward === n && s.audit.reward === n && s.audit.shown && !s.audit.waiting && s.audit.battery
      ? s.audit.battery : null;
  }, name, { timeout: 90_000, polling: 50 }).then((h) => h.jsonValue()).catch(() => null);
  const rankings = {};
  for (const preset of ["paper", "paper-unweighted", "paper-objects", "centerline", "borders", "zigzag",
    "aws-object-avoidance", "raceline"]) {
    await page.evaluate((p) => window.reward_studio.select_preset(p), preset);
    rankings[preset] = await audited(preset);
  }
  const presetsRanked = Object.entries(rankings).filter(([, b]) => b?.ranking?.length >= 10);
  check(presetsRanked.length === 8,
    `the audit ranks the behaviours for every preset in the page (${presetsRanked.map(([p, b]) => `${p}: ${b.ranking[0]} first in ${b.paid_ms?.toFixed(0)} ms`).join("; ")})`);
  check(JSON.stringify(rankings.paper?.ranking) !== JSON.stringify(rankings.centerline?.ranking),
    `switching the reward changes the ranking (paper: ${rankings.paper?.ranking?.slice(0, 3).join(", ")}; centerline: ${rankings.centerline?.ranking?.slice(0, 3).join(", ")})`);
  const filesAudited = [];
  for (const file of readdirSync(rewardsDir).filter((f) => f.endsWith(".py")).sort()) {
    await page.evaluate(([f, code]) => window.reward_studio.set_python(f, code), [file, readFileSync(join(rewardsDir, file), "utf8")]);
    const battery = await audited(file);
    filesAudited.push([file, battery]);
  }
  // drfc-debug.py imports numpy, which the browser's Python does not have: the audit says so.
  const filesRanked = filesAudited.filter(([f, b]) => b?.ranking?.length >= 10
    || (f === "drfc-debug.py" && (b?.error ?? "").includes("numpy")));
  check(filesRanked.length === 6,
    `the audit runs on the six community files in Pyodide (${filesAudited.map(([f, b]) => `${f}: ${b?.ranking?.[0] ?? b?.error?.slice(0, 60)}${b?.paid_ms ? ` in ${b.paid_ms.toFixed(0)} ms` : ""}`).join("; ")})`);
  await page.evaluate((code) => window.reward_studio.set_python("centre-sample.py", code),
    readFileSync(join(root, "..", "shared", "logs", "drfc-reward_function.py"), "utf8"));
  const asFile = await audited("centre-sample.py");
  check(asFile && JSON.stringify(asFile.ranking) === JSON.stringify(rankings.centerline?.ranking),
    `the AWS centre-line sample as a file in Pyodide ranks the behaviours as the centerline preset does (${asFile?.ranking?.slice(0, 3).join(", ")})`);
  await page.evaluate(() => window.reward_studio.set_landscape(false, 0, 0));
  await page.waitForTimeout(400);
  const noLandscape = await screenshotPng("audit-no-landscape.png");
  await page.evaluate(() => window.reward_studio.set_landscape(true, 0, 0));
  const landscape = await page.waitForFunction(() => {
    const s = JSON.parse(window.reward_studio.status_json());
    return s.audit.landscape && !s.audit.waiting ? s.audit.landscape : null;
  }, null, { timeout: 60_000, polling: 50 }).then((h) => h.jsonValue()).catch(() => null);
  await page.waitForTimeout(400);
  const landscapeShot = await screenshotPng("audit.png");
  const landscapeDrawn = differingPixels(noLandscape, landscapeShot);
  check(landscape?.probes > 1000 && landscape.range?.[1] > landscape.range?.[0] && landscapeDrawn > 2000,
    `the landscape of the Python file is drawn over the track (${landscape?.probes} probes, ${landscape?.range?.[0]}…${landscape?.range?.[1]}, ${landscapeDrawn} px changed)`);
  // Hovering the road gives the steering × speed grid there (the window closed: it may cover
  // the spot; the landscape layer stays). A spot of the road in the middle of the view, clear
  // of the side panels (the Python panel is open on the right).
  await page.evaluate(() => window.reward_studio.show_audit(false));
  await page.waitForTimeout(300);
  const spot = await page.evaluate(() => {
    for (let k = 0; k < 40; k++) {
      const p = window.reward_studio.track_screen_point(k / 40, 0.1);
      if (p && p[0] > 360 && p[0] < 760 && p[1] > 80 && p[1] < 520) return p;
    }
    return null;
  });
  if (spot) await page.mouse.move(spot[0], spot[1], { steps: 4 });
  const actions = await page.waitForFunction(() => {
    const s = JSON.parse(window.reward_studio.status_json());
    return s.audit.actions && !s.audit.waiting ? s.audit.actions : null;
  }, null, { timeout: 30_000, polling: 50 }).then((h) => h.jsonValue()).catch(() => null);
  check(actions >= 9, `hovering the road shows the reward against steering and speed there (${actions} actions)`);
  await page.evaluate(() => {
    window.reward_studio.set_landscape(false, 0, 0);
    window.reward_studio.use_python(false);
    window.reward_studio.show_audit(false);
  });

  // 14d. Train for real: the page's .zip holds every value the window shows, and the warning
  // of 20 episodes over 3 workers is on the workers.
  await page.evaluate(() => {
    window.reward_studio.select_track("reinvent_base");
    window.reward_studio.select_preset("paper");
    window.reward_studio.set_bundle(JSON.stringify({ target: "Drfc", workers: 3 }));
    window.reward_studio.show_bundle(true);
  });
  const bundleShown = await page.waitForFunction(() => {
    const s = JSON.parse(window.reward_studio.status_json());
    return s.bundle?.shown && s.bundle.values?.length > 0 ? s.bundle : null;
  }, null, { timeout: 30_000, polling: 50 }).then((h) => h.jsonValue()).catch(() => null);
  await page.waitForTimeout(300);
  await screenshotPng("bundle.png");
  const [bundleDownload] = await Promise.all([
    page.waitForEvent("download", { timeout: 30_000 }).catch(() => null),
    page.evaluate(() => window.reward_studio.download_bundle()),
  ]);
  const bundleZip = join(outDir, "bundle.zip");
  if (bundleDownload) await bundleDownload.saveAs(bundleZip);
  // Unzipped by Python's zipfile, not by the app.
  const unzipped = bundleDownload ? spawnSync("python3", ["-c",
    "import json, sys, zipfile\n" +
    "z = zipfile.ZipFile(sys.argv[1])\n" +
    "print(json.dumps({n.split('/', 1)[1]: z.read(n).decode() for n in z.namelist()}))", bundleZip]) : null;
  const zipFiles = unzipped?.status === 0 ? JSON.parse(unzipped.stdout.toString()) : {};
  const pointer = (value, path) => path.split("/").slice(1).reduce((v, k) => v?.[k], value);
  const unshown = (bundleShown?.values ?? []).filter((v) => {
    const text = zipFiles[v.file];
    if (text === undefined) return true;
    if (v.file.endsWith(".env")) return !text.includes(`\n${v.key}=${v.value}\n`);
    // Both sides through JavaScript's JSON: 1.0 in the file and in the window is 1 to both.
    return JSON.stringify(pointer(JSON.parse(text), v.key)) !== JSON.stringify(JSON.parse(v.value));
  });
  check(bundleShown && Object.keys(zipFiles).length === 6 && unshown.length === 0,
    `the page's bundle .zip holds every value the Train for real window shows (${bundleShown?.values?.length} values in ${Object.keys(zipFiles).join(", ")}; ${unshown.length} differ${unshown.length ? ": " + unshown.map((v) => v.key).join(", ") : ""})`);
  const workersWarning = bundleShown?.warnings?.find((w) => w.input === "Workers");
  check(workersWarning?.text.includes("18 or 21"),
    `20 episodes over 3 workers warn on the workers input (${workersWarning?.text})`);
  await page.evaluate(() => window.reward_studio.set_bundle(JSON.stringify({ target: "Droa" })));
  const droaShown = await page.waitForFunction(() => {
    const s = JSON.parse(window.reward_studio.status_json());
    return s.bundle?.target === "Droa" && s.bundle.files?.length ? s.bundle : null;
  }, null, { timeout: 30_000, polling: 50 }).then((h) => h.jsonValue()).catch(() => null);
  check(droaShown?.files?.includes("create_model.json") && droaShown.problems.length === 0,
    `for DeepRacer-on-AWS the window writes create_model.json (${droaShown?.files?.join(", ")})`);
  await page.evaluate(() => window.reward_studio.show_bundle(false));

  // 15. Sizes of the shipped wasm: its precompressed siblings (the build wrote them).
  const wasmFile = "reward_studio_bg.wasm";
  const size = (f) => statSync(join(site, f)).size;
  const [raw, gz, br] = [size(wasmFile), size(wasmFile + ".gz"), size(wasmFile + ".br")];
  const mb = (n) => (n / 1e6).toFixed(2);
  console.log(`wasm ${wasmFile}: ${mb(raw)} MB raw, ${mb(gz)} MB gzip -9, ${mb(br)} MB brotli 11`);
  writeFileSync(join(outDir, "measurements.json"), JSON.stringify({ first_frame_ms: firstFrameMs, first_visit_bytes: firstVisitBytes, frame_interval_mean_ms: mean, frame_interval_p95_ms: p95, frame_cpu_mean_ms: cpuMean, wasm_raw: raw, wasm_gzip: gz, wasm_brotli: br, python, racing_line: racingLine, training }, null, 2));

  check(consoleErrors.length === 0, `no console errors${consoleErrors.length ? ": " + consoleErrors.join(" | ") : ""}`);

  // 16. The other renderers: wgpu asked for where there is no WebGPU falls back to glow on a
  // fresh canvas, and a Chromium with WebGPU (SwiftShader's Vulkan) draws with wgpu.
  await checkRenderer(browser, "?renderer=wgpu", "glow", "fallback.png", "wgpu asked for without WebGPU");
  const webgpuBrowser = await launchChromium(WEBGPU_FLAGS);
  try {
    await checkRenderer(webgpuBrowser, "", "wgpu", "webgpu.png", "with WebGPU");
  } finally {
    await webgpuBrowser.close();
  }
  exitCode = failures.length === 0 ? 0 : 1;
} catch (error) {
  console.error(`e2e: ${error.stack ?? error}`);
} finally {
  await browser.close();
  server.kill();
}
if (failures.length) console.error(`e2e: ${failures.length} check(s) failed`);
process.exit(exitCode);
