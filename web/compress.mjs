// Precompress the built site for serving: a `.br` (brotli, quality 11) and a `.gz` (gzip -9)
// beside every text, wasm or track (.npy) file above 1 kB, which web/serve.py sends with
// `Content-Encoding` when the browser accepts it (nginx's `brotli_static`/`gzip_static` and
// most static hosts do the same).
//
// Usage: node web/compress.mjs DIR [--cache CACHE_DIR] [--json OUT.json]
//   Prints one line per file (raw, gzip and brotli bytes). With --cache, a file whose bytes
//   were compressed before (same SHA-256) takes its siblings from CACHE_DIR instead of being
//   compressed again: brotli 11 costs about 6 s of CPU a megabyte, and Pyodide's 13 MB never
//   change. Files are compressed in parallel on node's thread pool. --json writes the sizes.
import { createHash } from "node:crypto";
import { copyFileSync, existsSync, mkdirSync, readdirSync, readFileSync, statSync, writeFileSync } from "node:fs";
import { join, relative } from "node:path";
import { promisify } from "node:util";
import { brotliCompress, constants, gzip } from "node:zlib";

const COMPRESSED = [".wasm", ".js", ".mjs", ".html", ".json", ".css", ".svg", ".npy"];
const brotliAsync = promisify(brotliCompress);
const gzipAsync = promisify(gzip);

function* files(dir) {
  for (const name of readdirSync(dir)) {
    const path = join(dir, name);
    if (statSync(path).isDirectory()) {
      yield* files(path);
    } else {
      yield path;
    }
  }
}

function option(name) {
  const i = process.argv.indexOf(name);
  return i > 0 ? process.argv[i + 1] : undefined;
}

const root = process.argv[2];
if (!root || root.startsWith("--")) {
  console.error("usage: node web/compress.mjs DIR [--cache CACHE_DIR] [--json OUT.json]");
  process.exit(2);
}
const cache = option("--cache");
const jsonOut = option("--json");
if (cache) mkdirSync(cache, { recursive: true });

// The siblings of one file: from the cache when its bytes were seen, else compressed now.
async function compress(path) {
  const bytes = readFileSync(path);
  const key = createHash("sha256").update(bytes).digest("hex");
  const cached = cache && [".br", ".gz"].every((s) => existsSync(join(cache, key + s)));
  if (cached) {
    copyFileSync(join(cache, key + ".br"), path + ".br");
    copyFileSync(join(cache, key + ".gz"), path + ".gz");
  } else {
    const [br, gz] = await Promise.all([
      brotliAsync(bytes, {
        params: {
          [constants.BROTLI_PARAM_QUALITY]: 11,
          [constants.BROTLI_PARAM_SIZE_HINT]: bytes.length,
        },
      }),
      gzipAsync(bytes, { level: 9 }),
    ]);
    writeFileSync(path + ".br", br);
    writeFileSync(path + ".gz", gz);
    if (cache) {
      writeFileSync(join(cache, key + ".br"), br);
      writeFileSync(join(cache, key + ".gz"), gz);
    }
  }
  return {
    file: relative(root, path),
    raw: bytes.length,
    gzip: statSync(path + ".gz").size,
    brotli: statSync(path + ".br").size,
    cached: Boolean(cached),
  };
}

const wanted = [...files(root)].filter(
  (path) => COMPRESSED.some((ext) => path.endsWith(ext)) && statSync(path).size >= 1024,
);
const sizes = await Promise.all(wanted.map(compress));
sizes.sort((a, b) => a.file.localeCompare(b.file));
const mb = (n) => (n / 1e6).toFixed(2);
for (const s of sizes) {
  console.log(
    `${s.file}: ${mb(s.raw)} MB raw, ${mb(s.gzip)} MB gzip, ${mb(s.brotli)} MB brotli${s.cached ? " (cached)" : ""}`,
  );
}
if (jsonOut) writeFileSync(jsonOut, JSON.stringify(sizes, null, 2) + "\n");
