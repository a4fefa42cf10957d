// Starts the app in the page (index.html), out of line so that the page's
// Content-Security-Policy can refuse every inline script.
import init, { start } from "./reward_studio.js";

const loading = document.getElementById("loading");

function showCrash(message) {
    loading.remove();
    document.getElementById("reward_studio_canvas").style.display = "none";
    document.getElementById("crash_message").textContent = message;
    document.getElementById("crash").style.display = "block";
}

document.getElementById("reload").addEventListener("click", () => location.reload());
// A link that crashes the app would crash it again on every reload: this one opens the page
// without it (the saved session comes back).
const withoutLink = document.getElementById("reload_without_link");
withoutLink.hidden = !location.hash;
withoutLink.addEventListener("click", () => {
    history.replaceState(null, "", location.pathname + location.search);
    location.reload();
});

try {
    await init();
    const handle = await start("reward_studio_canvas");
    window.reward_studio = handle;
    loading.remove();
    const watch = setInterval(() => {
        if (handle.has_panicked()) {
            clearInterval(watch);
            withoutLink.hidden = !location.hash;
            showCrash(handle.panic_message() ?? "unknown panic");
        }
    }, 250);
} catch (error) {
    console.error("Reward Studio failed to start:", error);
    showCrash(`The app could not start: ${error}\n\nIt needs WebGPU or WebGL 2 in this browser.`);
}
