// Reward Studio's Python worker in the browser: Pyodide (CPython compiled to wasm), loaded from
// this site's own ./pyodide/ folder the first time a Python reward is used, running the same
// worker script as the native python3 worker (src/python/worker.py, sent by the page).
//
// The page starts it from a blob: URL of this text (compiled into the module), so that the
// worker inherits the page's Content-Security-Policy, the <meta> tag's included, on any host;
// a worker started from its own URL takes its policy from that response's headers only.
//
// Messages from the page:
//   {type: "init", script, file, base}  run the worker script (first message); base: the
//                                       page's URL, against which ./pyodide/ is found
//   {type: "request", id, text, reply, tools}  one protocol request (JSON text); reply: answer
//                                       wanted; tools: it needs flake8 and the fixer installed
// Messages to the page:
//   {type: "ready", ms}                 Pyodide is loaded (ms: how long it took)
//   {type: "reply", id, text, ms}       the answer to request id, and how long it took
//   {type: "alive"}                     still working (at most every 100 ms), for the page's
//                                       per-call time limit: a silent worker is stopped
//   {type: "failed", message}           Pyodide could not start

let handle = null;
let pyodide = null;
let tools = null;
let lastAlive = 0;
// The site's address (import.meta.url is the blob's).
let base = null;

// The validator's flake8 and the fixer (pure-Python wheels the build put in ./pyodide/wheels),
// unpacked into site-packages the first time a check or a fix is asked for.
function installTools() {
    tools ??= (async () => {
        const wheels = new URL("./pyodide/wheels/", base);
        const names = await (await fetch(new URL("index.json", wheels))).json();
        const sitePackages = pyodide.runPython("import site; site.getsitepackages()[0]");
        for (const name of names) {
            const wheel = await (await fetch(new URL(name, wheels))).arrayBuffer();
            pyodide.unpackArchive(wheel, "wheel", { extractDir: sitePackages });
        }
        pyodide.runPython("import importlib; importlib.invalidate_caches()");
    })();
    return tools;
}

function alive() {
    const now = performance.now();
    if (now - lastAlive >= 100) {
        lastAlive = now;
        postMessage({ type: "alive" });
    }
}

async function start(script, file) {
    const started = performance.now();
    const { loadPyodide } = await import(new URL("./pyodide/pyodide.mjs", base).href);
    pyodide = await loadPyodide({ indexURL: new URL("./pyodide/", base).href });
    pyodide.globals.set("_worker_script", script);
    pyodide.globals.set("_worker_file", file);
    pyodide.runPython("exec(compile(_worker_script, _worker_file, 'exec'))");
    pyodide.globals.set("progress", alive);
    handle = pyodide.globals.get("handle");
    postMessage({ type: "ready", ms: performance.now() - started });
}

let ready = null;

onmessage = async (event) => {
    const message = event.data;
    if (message.type === "init") {
        base = message.base;
        ready = start(message.script, message.file).catch((error) => {
            postMessage({ type: "failed", message: String(error) });
            throw error;
        });
        return;
    }
    try {
        await ready;
    } catch {
        return;
    }
    if (message.type === "request") {
        if (message.tools) {
            try {
                await installTools();
            } catch (error) {
                tools = null;
                postMessage({ type: "reply", id: message.id, ms: 0, text: JSON.stringify({
                    ok: false, failure: { kind: "runtime", message: `the validator's tools did not load: ${error}` },
                }) });
                return;
            }
        }
        const started = performance.now();
        lastAlive = started;
        const text = handle(message.text);
        if (message.reply) {
            postMessage({ type: "reply", id: message.id, text: text ?? "", ms: performance.now() - started });
        }
    }
};
