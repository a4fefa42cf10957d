// Precompress the built site for serving: a `.br` (brotli, quality 11) and a `.gz` (gzip -9)
// beside every text, wasm or track (.npy) file above 1 kB, which web/serve.py sends with
// `Content-Encoding` when the browser accepts it (nginx's `brotli_static`/`gzip_static` and
// most static hosts do the same).
//
// Usage: node web/compress.mjs DIR [--cache CACHE_DIR] [--json OUT.json]
//        node web/compress.mjs --warm CACHE_DIR FILE…
//   Prints one line per file (raw, gzip and brotli bytes). With --cache, a file whose bytes
//   were compressed before (same SHA-256) takes its siblings from CACHE_DIR instead of being
//   compressed again: brotli 11 costs about 4 s of CPU a megabyte, and Pyodide's 13 MB never
//   change. Files are compressed in parallel on node's thread pool. --json writes the sizes.
//   --warm only fills CACHE_DIR with the FILEs' siblings (nothing is written beside them): the
//   web build runs it on Pyodide's files while cargo compiles the module.
import { createHash } from "node:crypto";
import { copyFileSync, existsSync, mkdirSync, readdirSync, readFileSync, renameSync, statSync, writeFileSync } from "node:fs";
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

const warm = process.argv[2] === "--warm";
const root = warm ? undefined : process.argv[2];
const cache = warm ? process.argv[3] : option("--cache");
const jsonOut = option("--json");
if (warm ? !cache : !root || root.startsWith("--")) {
  console.error("usage: node web/compress.mjs DIR [--cache CACHE_DIR] [--json OUT.json]\n" +
    "       node web/compress.mjs --warm CACHE_DIR FILE…");
  process.exit(2);
}
if (cache) mkdirSync(cache, { recursive: true });

// Written under a temporary name and renamed: a run killed halfway leaves no truncated file,
// in the cache above all, where it would be copied into every later build.
function writeWhole(path, bytes) {
  writeFileSync(path + ".partial", bytes);
  renameSync(path + ".partial", path);
}

// The file's siblings in the cache, compressed now unless its bytes were seen before.
async function cached(bytes) {
  const key = createHash("sha256").update(bytes).digest("hex");
  const [br, gz] = [".br", ".gz"].map((suffix) => join(cache, key + suffix));
  if (existsSync(br) && existsSync(gz)) return { br, gz, hit: true };
  const [brBytes, gzBytes] = await compressed(bytes);
  writeWhole(br, brBytes);
  writeWhole(gz, gzBytes);
  return { br, gz, hit: false };
}

function compressed(bytes) {
  return Promise.all([
    brotliAsync(bytes, {
      params: {
        [constants.BROTLI_PARAM_QUALITY]: 11,
        [constants.BROTLI_PARAM_SIZE_HINT]: bytes.length,
      },
    }),
    gzipAsync(bytes, { level: 9 }),
  ]);
}

// The siblings of one file: from the cache when its bytes were seen, else compressed now.
async function compress(path) {
  const bytes = readFileSync(path);
  let hit = false;
  if (cache) {
    const siblings = await cached(bytes);
    copyFileSync(siblings.br, path + ".br");
    copyFileSync(siblings.gz, path + ".gz");
    hit = siblings.hit;
  } else {
    const [br, gz] = await compressed(bytes);
    writeWhole(path + ".br", br);
    writeWhole(path + ".gz", gz);
  }
  return {
    file: relative(root, path),
    raw: bytes.length,
    gzip: statSync(path + ".gz").size,
    brotli: statSync(path + ".br").size,
    cached: hit,
  };
}

// What gets siblings: text, wasm and track files of 1 kB and more.
const compressible = (path) => COMPRESSED.some((ext) => path.endsWith(ext)) && statSync(path).size >= 1024;

if (warm) {
  const paths = process.argv.slice(4).filter(compressible);
  await Promise.all(paths.map((path) => cached(readFileSync(path))));
  process.exit(0);
}

const wanted = [...files(root)].filter(compressible);
const sizes = await Promise.all(wanted.map(compress));
sizes.sort((a, b) => a.file.localeCompare(b.file));
const mb = (n) => (n / 1e6).toFixed(2);
for (const s of sizes) {
  console.log(
    `${s.file}: ${mb(s.raw)} MB raw, ${mb(s.gzip)} MB gzip, ${mb(s.brotli)} MB brotli${s.cached ? " (cached)" : ""}`,
  );
}
if (jsonOut) writeFileSync(jsonOut, JSON.stringify(sizes, null, 2) + "\n");
