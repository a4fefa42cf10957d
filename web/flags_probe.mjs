// Chromium's flags against the first frame and the playing frame interval in headless
// Chromium (SwiftShader): a probe, run by hand after a web build; not part of the test
// command. Results: docs/measurements.md, "Time to first frame".
//
// Usage: node web/flags_probe.mjs [SET…]   (sets: the keys of `sets` below; all by default)
//        WIDTH=640 HEIGHT=400 node web/flags_probe.mjs current   (another window size)
import { dirname, join } from "node:path";
import { fileURLToPath } from "node:url";
import { CHROMIUM_FLAGS, timeToFirstFrameMs, frameIntervalsMs, launchChromium, serveSite } from "./site.mjs";

const root = join(dirname(fileURLToPath(import.meta.url)), "..");
const base = CHROMIUM_FLAGS.filter((f) => f !== "--disable-gpu");
const sets = {
  current: CHROMIUM_FLAGS,
  "gpu-not-disabled": base,
  "angle-swiftshader": [...base, "--use-angle=swiftshader", "--enable-unsafe-swiftshader"],
  "angle-swiftshader-webgl": [...base, "--use-gl=angle", "--use-angle=swiftshader-webgl"],
  "webgpu-swiftshader": [...base, "--enable-unsafe-webgpu", "--enable-features=Vulkan", "--use-angle=swiftshader", "--use-vulkan=swiftshader"],
  "no-gpu-compositing": [...base, "--disable-gpu-compositing"],
};
const viewport = { width: Number(process.env.WIDTH ?? 1280), height: Number(process.env.HEIGHT ?? 800) };
const chosen = process.argv.slice(2);
const { url, server } = await serveSite(root, join(root, "target", "site"));
try {
  for (const [name, args] of Object.entries(sets)) {
    if (chosen.length && !chosen.includes(name)) continue;
    const browser = await launchChromium(args);
    try {
      const page = await browser.newPage({ viewport });
      const first = await timeToFirstFrameMs(page, url);
      await page.evaluate(() => window.reward_studio.restart());
      await page.waitForTimeout(1000);
      const intervals = await frameIntervalsMs(page, 40);
      const cpu = JSON.parse(await page.evaluate(() => window.reward_studio.status_json())).frame_cpu_ms;
      const backend = await page.evaluate(async () => (navigator.gpu && await navigator.gpu.requestAdapter()) ? "WebGPU adapter" : "no WebGPU adapter");
      console.log(`${name}: first frame ${first} ms, playing frames median ${intervals[20].toFixed(0)} ms, p95 ${intervals[Math.floor(intervals.length * 0.95)].toFixed(0)} ms, frame CPU ${cpu?.toFixed(1)} ms, ${backend}`);
    } catch (e) {
      console.log(`${name}: failed: ${e.message.split("\n")[0]}`);
    } finally {
      await browser.close();
    }
  }
} finally {
  server.kill();
}
