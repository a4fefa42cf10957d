// Precompress the built site for serving: a `.br` (brotli, quality 11) and a `.gz` (gzip -9)
// beside every text or wasm file above 1 kB, which web/serve.py sends with
// `Content-Encoding` when the browser accepts it (any static host can do the same).
//
// Usage: node web/compress.mjs DIR   — prints one line per file: raw, gzip and brotli bytes.
import { readdirSync, readFileSync, statSync, writeFileSync } from "node:fs";
import { join, relative } from "node:path";
import { brotliCompressSync, constants, gzipSync } from "node:zlib";

const COMPRESSED = [".wasm", ".js", ".mjs", ".html", ".json", ".css", ".svg"];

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

const root = process.argv[2];
if (!root) {
    console.error("usage: node web/compress.mjs DIR");
    process.exit(2);
}
for (const path of [...files(root)]) {
    if (!COMPRESSED.some((ext) => path.endsWith(ext))) {
        continue;
    }
    const bytes = readFileSync(path);
    if (bytes.length < 1024) {
        continue;
    }
    const br = brotliCompressSync(bytes, {
        params: {
            [constants.BROTLI_PARAM_QUALITY]: 11,
            [constants.BROTLI_PARAM_SIZE_HINT]: bytes.length,
        },
    });
    const gz = gzipSync(bytes, { level: 9 });
    writeFileSync(path + ".br", br);
    writeFileSync(path + ".gz", gz);
    const mb = (n) => (n / 1e6).toFixed(2);
    console.log(`${relative(root, path)}: ${mb(bytes.length)} MB raw, ${mb(gz.length)} MB gzip, ${mb(br.length)} MB brotli`);
}
