// Time to the first frame of one or more built sites, loaded in turn (A, B, A, B, …) so that
// they are compared in the same minutes of a noisy machine: from navigation to the first
// frame the app reports, in a fresh browser page each time.
//
// Usage: node web/first_frame.mjs ROUNDS SITE_DIR [SITE_DIR…]   (prints each load and the medians)
import { dirname, join, resolve } from "node:path";
import { fileURLToPath } from "node:url";
import { timeToFirstFrameMs, launchChromium, serveSite } from "./site.mjs";

const root = join(dirname(fileURLToPath(import.meta.url)), "..");
const [rounds, ...sites] = process.argv.slice(2);
if (!rounds || sites.length === 0) {
  console.error("usage: node web/first_frame.mjs ROUNDS SITE_DIR [SITE_DIR…]");
  process.exit(2);
}
const servers = await Promise.all(sites.map((site) => serveSite(root, resolve(site))));
const browser = await launchChromium();
const times = sites.map(() => []);
try {
  for (let round = 0; round < Number(rounds); round++) {
    for (const [i, { url }] of servers.entries()) {
      const context = await browser.newContext({ viewport: { width: 1280, height: 800 } });
      const page = await context.newPage();
      times[i].push(await timeToFirstFrameMs(page, url));
      console.log(`${sites[i]}: ${times[i].at(-1)} ms`);
      await context.close();
    }
  }
} finally {
  await browser.close();
  for (const { server } of servers) server.kill();
}
for (const [i, site] of sites.entries()) {
  const sorted = [...times[i]].sort((a, b) => a - b);
  console.log(`${site}: median ${sorted[Math.floor(sorted.length / 2)]} ms over ${sorted.length} loads (${sorted.join(", ")})`);
}
