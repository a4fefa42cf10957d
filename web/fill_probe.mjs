// Where the frame time goes in Debian's headless Chromium (SwiftShader): a probe, run by hand
// after a web build (`node web/fill_probe.mjs`); not part of the test command.
//
// 1. The app while playing at three window sizes: the frame interval scales with the pixel
//    count (the CPU side of a frame is ~4 ms: see `frame_cpu_ms` in the e2e log).
// 2. Raw WebGL 2 at 1280×800: full-screen blended quads with a plain shader and with a shader
//    like egui's (a texture sample and sRGB conversions with pow per fragment).
import { dirname, join } from "node:path";
import { fileURLToPath } from "node:url";
import { timeToFirstFrameMs, launchChromium, serveSite } from "./site.mjs";

const root = join(dirname(fileURLToPath(import.meta.url)), "..");
const { url, server } = await serveSite(root, join(root, "target", "site"));
const browser = await launchChromium();
const meanInterval = (page, work) => page.evaluate((work) => new Promise((resolve) => {
  const draw = work ? new Function("return " + work)()() : () => {};
  const times = [];
  const tick = (t) => {
    draw();
    times.push(t);
    if (times.length < 40) requestAnimationFrame(tick);
    else {
      const d = times.slice(1).map((x, i) => x - times[i]);
      resolve(d.reduce((a, b) => a + b, 0) / d.length);
    }
  };
  requestAnimationFrame(tick);
}), work);

const page = await browser.newPage({ viewport: { width: 1280, height: 800 } });
await timeToFirstFrameMs(page, url);
for (const [w, h] of [[1280, 800], [640, 400], [320, 200]]) {
  await page.setViewportSize({ width: w, height: h });
  await page.waitForTimeout(800);
  await page.evaluate(() => window.reward_studio.restart());
  await page.waitForTimeout(300);
  console.log(`app playing at ${w}×${h}: ${(await meanInterval(page)).toFixed(1)} ms per frame`);
}

const gl = await browser.newPage({ viewport: { width: 1280, height: 800 } });
for (const [layers, heavy] of [[1, false], [3, false], [1, true], [3, true]]) {
  await gl.setContent(`<canvas id=c width=1280 height=800></canvas>`);
  const setup = `() => {
    const gl = document.getElementById("c").getContext("webgl2", { antialias: false });
    const sh = (type, src) => { const s = gl.createShader(type); gl.shaderSource(s, src); gl.compileShader(s); return s; };
    const vs = "#version 300 es\\nin vec2 p; out vec4 col; void main(){ gl_Position=vec4(p,0,1); col=vec4(0.3,0.4,0.5,0.5); }";
    const plain = "#version 300 es\\nprecision mediump float; in vec4 col; out vec4 o; void main(){ o=col; }";
    const eguiLike = "#version 300 es\\nprecision highp float; in vec4 col; out vec4 o; uniform sampler2D t;" +
      "vec3 lin(vec3 s){ vec3 lo=s/12.92; vec3 hi=pow((s+0.055)/1.055,vec3(2.4)); return mix(hi,lo,vec3(lessThan(s,vec3(0.04045)))); }" +
      "vec3 gam(vec3 r){ vec3 lo=r*12.92; vec3 hi=1.055*pow(r,vec3(1.0/2.4))-0.055; return mix(hi,lo,vec3(lessThan(r,vec3(0.0031308)))); }" +
      "void main(){ vec4 tx=texture(t, gl_FragCoord.xy/1280.0); o=vec4(gam(lin(col.rgb)*lin(tx.rgb)), col.a*tx.a); }";
    const prog = gl.createProgram();
    gl.attachShader(prog, sh(gl.VERTEX_SHADER, vs));
    gl.attachShader(prog, sh(gl.FRAGMENT_SHADER, ${heavy} ? eguiLike : plain));
    gl.linkProgram(prog); gl.useProgram(prog);
    const tex = gl.createTexture(); gl.bindTexture(gl.TEXTURE_2D, tex);
    gl.texImage2D(gl.TEXTURE_2D, 0, gl.RGBA, 1, 1, 0, gl.RGBA, gl.UNSIGNED_BYTE, new Uint8Array([255, 255, 255, 255]));
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MIN_FILTER, gl.LINEAR);
    gl.bindBuffer(gl.ARRAY_BUFFER, gl.createBuffer());
    gl.bufferData(gl.ARRAY_BUFFER, new Float32Array([-1, -1, 1, -1, -1, 1, -1, 1, 1, -1, 1, 1]), gl.STATIC_DRAW);
    gl.enableVertexAttribArray(0); gl.vertexAttribPointer(0, 2, gl.FLOAT, false, 0, 0);
    gl.enable(gl.BLEND); gl.blendFunc(gl.ONE, gl.ONE_MINUS_SRC_ALPHA);
    return () => { gl.clear(gl.COLOR_BUFFER_BIT); for (let k = 0; k < ${layers}; k++) gl.drawArrays(gl.TRIANGLES, 0, 6); };
  }`;
  console.log(`WebGL 2, ${layers} full-screen layer(s), ${heavy ? "egui-like" : "plain"} shader: ${(await meanInterval(gl, setup)).toFixed(1)} ms per frame`);
}
await browser.close();
server.kill();
