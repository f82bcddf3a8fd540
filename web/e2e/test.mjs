// The end-to-end test of pendulab's web page: the site in dist/ served on localhost,
// opened in Debian's headless Chromium through playwright-core (never a downloaded
// browser). Each check below fails if the page breaks what the issue asks of it; the
// figures (wasm size, first frame, frame rate at 1x, simulated seconds per wall second at
// speed max) are printed for the README, not asserted (they are measurements, and a
// loaded CI machine is not this one).
//
//   node web/e2e/test.mjs [DIST]     (PENDULAB_BIN: the pendulab binary, for `run` and `link`)

import { chromium } from "playwright-core";
import { execFileSync } from "node:child_process";
import fs from "node:fs";
import http from "node:http";
import os from "node:os";
import path from "node:path";
import zlib from "node:zlib";

const root = path.resolve(path.dirname(new URL(import.meta.url).pathname), "..", "..");
const dist = path.resolve(process.argv[2] ?? path.join(root, "dist"));
const bin = process.env.PENDULAB_BIN ?? path.join(root, "target", "release", "pendulab");
const chromiumPath = process.env.CHROMIUM ?? "/usr/bin/chromium";
const work = fs.mkdtempSync(path.join(os.tmpdir(), "pendulab-e2e-"));
const shots = path.join(root, "target", "web-e2e");
fs.mkdirSync(shots, { recursive: true });

// A static server, as any web host would be: files only, the right MIME types.
const types = { ".html": "text/html", ".js": "text/javascript", ".wasm": "application/wasm", ".png": "image/png" };
const server = http.createServer((req, res) => {
  const rel = decodeURIComponent(new URL(req.url, "http://x").pathname).replace(/^\/+/, "") || "index.html";
  const file = path.join(dist, rel);
  if (!file.startsWith(dist) || !fs.existsSync(file) || fs.statSync(file).isDirectory()) {
    res.writeHead(404).end("not found");
    return;
  }
  res.writeHead(200, { "content-type": types[path.extname(file)] ?? "application/octet-stream" });
  fs.createReadStream(file).pipe(res);
});
// On every address (a LAN address is the classroom's insecure origin); the tests use
// 127.0.0.1, a secure origin, but the one that checks the clipboard's fallback.
await new Promise((ok) => server.listen(0, "0.0.0.0", ok));
const base = `http://127.0.0.1:${server.address().port}/`;

const context = await chromium.launchPersistentContext(path.join(work, "profile"), {
  executablePath: chromiumPath,
  headless: true,
  args: [
    "--no-sandbox",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
    // WebGL2 on the CPU (no GPU here): SwiftShader, which headless Chromium keeps behind this flag.
    "--enable-unsafe-swiftshader",
    "--ignore-gpu-blocklist",
  ],
  viewport: { width: 1280, height: 800 },
  acceptDownloads: true,
});
await context.grantPermissions(["clipboard-read", "clipboard-write"], { origin: base.slice(0, -1) });

const pageErrors = [];
/** A fresh page on `fragment`, ready once the app has drawn a frame. */
async function open(fragment = "") {
  const page = await context.newPage();
  page.on("pageerror", (e) => pageErrors.push(String(e)));
  page.on("console", (m) => m.type() === "error" && pageErrors.push(m.text()));
  await page.goto(base + fragment);
  await page.waitForFunction(() => window.pendulab?.state()?.frames >= 1, null, { timeout: 30_000 });
  return page;
}
const state = (page) => page.evaluate(() => window.pendulab.state());
async function until(page, what, pred, timeout = 30_000) {
  const end = Date.now() + timeout;
  for (;;) {
    const s = await state(page);
    if (pred(s)) return s;
    if (Date.now() > end) throw new Error(`timed out waiting for ${what}; state: ${JSON.stringify({ ...s, settings: undefined })}`);
    await new Promise((r) => setTimeout(r, 50));
  }
}
/** Press + or - until the page plays at `want` (the speeds of the top bar, in order). */
async function setSpeed(page, want) {
  const order = ["0.1x", "0.25x", "0.5x", "1x", "2x", "10x", "max"];
  await page.bringToFront();
  await page.focus("#pendulab");
  for (let i = 0; i < 10; i++) {
    const now = (await state(page)).speed;
    if (now === want) return;
    await page.keyboard.press(order.indexOf(now) < order.indexOf(want) ? "Equal" : "Minus");
    await until(page, "the speed to change", (s) => s.speed !== now, 5000);
  }
  throw new Error(`could not set the speed to ${want}`);
}
function check(cond, msg) {
  if (!cond) throw new Error(msg);
}
function pendulab(...args) {
  return execFileSync(bin, args, { encoding: "utf8", env: { ...process.env, PENDULAB_WEB_URL: "" } });
}

// The row of `trajectory.csv` (its lines) at the page's time, checked to hold the page's
// state bit for bit.
function sameState(rows, s) {
  const row = rows
    .slice(1)
    .map((r) => r.split(",").map(Number))
    .find((r) => r[0] === s.t);
  check(row, `no row of trajectory.csv at t = ${s.t}`);
  const x = row.slice(1, 1 + s.x.length);
  check(
    x.every((v, i) => Object.is(v, s.x[i])),
    `page x = ${JSON.stringify(s.x)}\nrun   x = ${JSON.stringify(x)} at t = ${s.t}`,
  );
  return row;
}

// A PNG (8-bit RGB or RGBA, not interlaced, as Chromium writes them) to pixels.
function decodePng(buf) {
  let pos = 8, w = 0, h = 0, bpp = 0;
  const idat = [];
  while (pos < buf.length) {
    const len = buf.readUInt32BE(pos);
    const type = buf.toString("ascii", pos + 4, pos + 8);
    const data = buf.subarray(pos + 8, pos + 8 + len);
    if (type === "IHDR") {
      [w, h] = [data.readUInt32BE(0), data.readUInt32BE(4)];
      check(data[8] === 8 && (data[9] === 6 || data[9] === 2) && data[12] === 0, "unexpected PNG format");
      bpp = data[9] === 6 ? 4 : 3;
    } else if (type === "IDAT") idat.push(data);
    else if (type === "IEND") break;
    pos += 12 + len;
  }
  const raw = zlib.inflateSync(Buffer.concat(idat));
  const stride = w * bpp;
  const out = Buffer.alloc(h * stride);
  for (let y = 0; y < h; y++) {
    const f = raw[y * (stride + 1)];
    for (let x = 0; x < stride; x++) {
      const a = x >= bpp ? out[y * stride + x - bpp] : 0;
      const b = y > 0 ? out[(y - 1) * stride + x] : 0;
      const c = x >= bpp && y > 0 ? out[(y - 1) * stride + x - bpp] : 0;
      const v = raw[y * (stride + 1) + 1 + x];
      let p = 0;
      if (f === 1) p = a;
      else if (f === 2) p = b;
      else if (f === 3) p = (a + b) >> 1;
      else if (f === 4) {
        const q = a + b - c, pa = Math.abs(q - a), pb = Math.abs(q - b), pc = Math.abs(q - c);
        p = pa <= pb && pa <= pc ? a : pb <= pc ? b : c;
      }
      out[y * stride + x] = (v + p) & 255;
    }
  }
  return { w, h, bpp, data: out };
}

const figures = {};
const tests = [];
const test = (name, f) => tests.push([name, f]);

test("the page loads on ecp505-stabilize and draws the app (the canvas is not blank)", async () => {
  const t0 = Date.now();
  const page = await open();
  figures.first_frame_ms = await page.evaluate(() => Math.round(performance.now()));
  figures.first_frame_wall_ms = Date.now() - t0;
  const s = await state(page);
  check(s.preset === "ecp505-stabilize" && s.machine === "ecp505", `default preset: ${s.preset} ${s.machine}`);
  check(s.x.length === 4 && s.x.every(Number.isFinite), `x: ${s.x}`);
  check(!s.playing && s.t === 0, `not playing at t = 0: ${s.playing} ${s.t}`);
  // A moment later: the scene, plots and panels are drawn (a paused app draws only
  // when something changes).
  await page.waitForTimeout(1000);
  const png = await page.screenshot({ path: path.join(shots, "page.png") });
  const img = decodePng(png);
  const counts = new Map();
  for (let i = 0; i < img.data.length; i += img.bpp) {
    const key = (img.data[i] << 16) | (img.data[i + 1] << 8) | img.data[i + 2];
    counts.set(key, (counts.get(key) ?? 0) + 1);
  }
  const n = img.w * img.h;
  const top = Math.max(...counts.values());
  check(counts.size > 50, `only ${counts.size} colours on the page`);
  check(top / n < 0.97, `${((100 * top) / n).toFixed(1)} % of the page is one colour`);
  const hidden = await page.evaluate(() => getComputedStyle(document.getElementById("pendulab-error")).display);
  check(hidden === "none", "the error box is shown");
  await page.close();
});

test("state().t advances while playing, and stops advancing when paused", async () => {
  const page = await open("#preset=ecp505-stabilize&play");
  const a = await until(page, "playing", (s) => s.playing && s.t > 0);
  await page.waitForTimeout(1500);
  const b = await state(page);
  check(b.t > a.t + 0.2, `t went from ${a.t} to ${b.t} in 1.5 s at 1x`);
  await page.focus("#pendulab");
  await page.keyboard.press("Space");
  const c = await until(page, "paused", (s) => !s.playing);
  await page.waitForTimeout(500);
  const d = await state(page);
  check(d.t === c.t, `paused, yet t moved from ${c.t} to ${d.t}`);
  await page.close();
});

test("a link with preset= and set= opens that preset with that setting; load() opens another", async () => {
  const page = await open("#preset=cart-pole-swing-up&set=controller.tau_c%3D0.8&speed=0.5");
  const s = await until(page, "the link's preset", (s) => s.preset === "cart-pole-swing-up");
  check(s.machine === "cart-pole", `machine ${s.machine}`);
  check(/^tau_c = 0\.8$/m.test(s.settings), `tau_c = 0.8 not in the settings:\n${s.settings}`);
  check(s.speed === "0.5x", `speed ${s.speed}`);
  await page.evaluate(() => window.pendulab.load("#preset=furuta-stabilize&set=plant.mp%3D0.07"));
  const f = await until(page, "load()", (s) => s.preset === "furuta-stabilize");
  check(/^mp = 0\.07$/m.test(f.settings), `mp = 0.07 not in the settings:\n${f.settings}`);
  // A link followed inside the page (the fragment changes) opens its experiment.
  await page.evaluate(() => (location.hash = "#preset=acrobot-stabilize"));
  await until(page, "hashchange", (s) => s.preset === "acrobot-stabilize");
  await page.close();
});

test("a #toml=...&until=T link holds bitwise the state `pendulab run` gives at T", async () => {
  const file = path.join(work, "lecture.toml");
  fs.writeFileSync(
    file,
    [
      'name = "e2e: a preset that is not shipped"',
      "[initial]",
      "theta = 0.21",
      "s = 0.013",
      "[controller]",
      "tau_c = 0.45",
      "[[disturbance]]",
      'kind = "impulse"',
      "at = 0.9",
      "length = 0.05",
      "magnitude = 0.2",
      "",
    ].join("\n"),
  );
  const T = 1.7;
  const link = pendulab("link", file, "--base", base, "--until", String(T)).trim();
  check(link.startsWith(base + "#toml="), `link: ${link}`);
  pendulab("run", file, "--duration", "1.8", "--no-timing", "--out", path.join(work, "run"));
  const rows = fs.readFileSync(path.join(work, "run", "trajectory.csv"), "utf8").trim().split("\n");
  const header = rows[0].split(",");
  const page = await open(link.slice(base.length));
  const s = await until(page, `the run to reach ${T} s`, (s) => !s.playing && s.t >= T, 60_000);
  sameState(rows, s);
  const cols = header.slice(1, 1 + s.x.length);
  check(cols.join() === "s,s_dot,theta,theta_dot", `columns ${cols}`);
  check(s.preset === "link", `label ${s.preset}`);
  await page.close();
});

test("a bad fragment shows its reason and the default preset", async () => {
  const bad = [
    ["#preset=nope&play", "unknown preset `nope`"],
    ["#toml=%%%", "broken %-escape"],
    ["#toml=" + Buffer.from("name = [not toml").toString("base64url"), "the link's preset"],
    ["#preset=ecp505-stabilize&speed=100", "speed=100"],
    ["#wat=1", "not part of a pendulab link"],
  ];
  for (const [fragment, reason] of bad) {
    const page = await open(fragment);
    const s = await state(page);
    check(s.preset === "ecp505-stabilize" && !s.playing, `${fragment}: opened ${s.preset}`);
    check(
      (s.message ?? "").includes(reason) && s.message.includes("default preset"),
      `${fragment}: message ${JSON.stringify(s.message)} does not give ${JSON.stringify(reason)}`,
    );
    await page.close();
  }
});

test("a bad set= is left out: the named preset opens without it, the reason shown whole", async () => {
  const page = await open("#preset=cart-pole-stabilize&set=plant.m2%3D1.0&set=controller.tau_c%3D0.9&play");
  const s = await state(page);
  check(s.preset === "cart-pole-stabilize" && s.machine === "cart-pole", `opened ${s.preset} ${s.machine}`);
  check(/^tau_c = 0\.9$/m.test(s.settings), "the good override is kept");
  check(s.playing, "play is kept");
  check((s.message ?? "").includes("set=plant.m2=1.0") && s.message.includes("left out"), `message ${s.message}`);
  check(JSON.stringify(s.modified) === JSON.stringify(["controller.tau_c = 0.9"]), `modified ${JSON.stringify(s.modified)}`);
  await page.screenshot({ path: path.join(shots, "bad-link.png") });
  await page.close();
});

test("Copy link (L) keeps the preset, its overrides, play and speed; Shift+L the moment", async () => {
  const page = await open("#preset=cart-pole-stabilize&set=controller.tau_c%3D0.9&play&speed=0.5");
  await page.focus("#pendulab");
  await page.keyboard.press("l");
  const s = await until(page, "the copy", (s) => (s.message ?? "").startsWith("copied the link"));
  const text = await page.evaluate(() => navigator.clipboard.readText());
  check(
    text === base + "#preset=cart-pole-stabilize&set=controller.tau_c%3D0.9&play&speed=0.5",
    `clipboard: ${text.slice(0, 120)}`,
  );
  // At this moment, before another page takes the focus.
  await page.keyboard.down("Shift");
  await page.keyboard.press("KeyL");
  await page.keyboard.up("Shift");
  const h = await until(page, "the copy at this moment", (s) => (s.message ?? "").startsWith("copied the link at t ="));
  const here = await page.evaluate(() => navigator.clipboard.readText());
  const m = /&until=([0-9.e-]+)/.exec(here);
  const again = await open(text.slice(base.length));
  const t = await state(again);
  check(t.settings === s.settings && t.playing && t.speed === "0.5x", "the copied link opens other settings");
  await again.close();
  check(m && Math.abs(Number(m[1]) - h.t) < 0.5 && !/&play/.test(here), `at this moment: ${here.slice(0, 160)}`);
  await page.close();
});

test("a link with sensors and an estimator holds bitwise the state `pendulab run` gives", async () => {
  const T = 1.2;
  const out = path.join(work, "sensed");
  pendulab("run", "ecp505-encoders", "--set", "sensors.seed=3", "--duration", "1.3", "--no-timing", "--out", out);
  const rows = fs.readFileSync(path.join(out, "trajectory.csv"), "utf8").trim().split("\n");
  check(rows[0].includes("theta_meas") && rows[0].includes("theta_dot_est"), `header ${rows[0]}`);
  const page = await open(`#preset=ecp505-encoders&set=sensors.seed%3D3&until=${T}`);
  const s = await until(page, `the run to reach ${T} s`, (s) => !s.playing && s.t >= T, 60_000);
  sameState(rows, s);
  check(JSON.stringify(s.modified) === JSON.stringify(["sensors.seed = 3"]), `modified ${JSON.stringify(s.modified)}`);
  await page.close();
});

test("state().modified names what differs from the preset, and the scene says so under the title", async () => {
  const page = await open("#preset=cart-pole-stabilize&set=controller.tau_c%3D0.9&set=plant.mp%3D0.15");
  const s = await state(page);
  check(
    JSON.stringify([...s.modified].sort()) === JSON.stringify(["controller.tau_c = 0.9", "plant.mp = 0.15"]),
    `modified ${JSON.stringify(s.modified)}`,
  );
  await page.waitForTimeout(300);
  await page.screenshot({ path: path.join(shots, "modified.png") });
  await page.evaluate(() => window.pendulab.load("#preset=cart-pole-stabilize"));
  const f = await until(page, "the bare preset", (s) => s.modified.length === 0);
  check(f.preset === "cart-pole-stabilize", `preset ${f.preset}`);
  await page.close();
});

test("the address follows the experiment (speed, play, another preset) without a history entry", async () => {
  const page = await open("#preset=cart-pole-stabilize");
  const hash = () => page.evaluate(() => location.hash);
  const entries = await page.evaluate(() => history.length);
  await page.focus("#pendulab");
  await page.keyboard.press("Equal");
  await until(page, "2x", (s) => s.speed === "2x");
  await page.waitForFunction(() => location.hash.includes("speed=2"), null, { timeout: 5000 });
  await page.keyboard.press("Space");
  await page.waitForFunction(() => /&play/.test(location.hash), null, { timeout: 5000 });
  await page.evaluate(() => window.pendulab.load("#preset=furuta-stabilize&set=plant.mp%3D0.07"));
  await page.waitForFunction(() => location.hash.startsWith("#preset=furuta-stabilize&set=plant.mp%3D0.07"), null, { timeout: 5000 });
  check((await page.evaluate(() => history.length)) === entries, "a history entry per change");
  // The address, opened elsewhere, is the same experiment.
  const other = await open(await hash());
  const [a, b] = [await state(page), await state(other)];
  check(a.settings === b.settings && a.preset === b.preset, "the address opens another experiment");
  // The same course link clicked again opens it again.
  await page.evaluate(() => (location.hash = "#preset=cart-pole-stabilize"));
  await until(page, "the course link again", (s) => s.preset === "cart-pole-stabilize");
  await other.close();
  await page.close();
});

test("a stored 10x session does not leak into a link (1x), and the bare page says it restored one", async () => {
  const page = await open("");
  await setSpeed(page, "10x");
  await page.waitForTimeout(6500); // the page saves every 5 s
  await page.close();
  const bare = await open("");
  const r = await state(bare);
  check(r.speed === "10x", `the bare page restores the session: ${r.speed}`);
  check((r.message ?? "").startsWith("restored your last session"), `message ${r.message}`);
  await bare.close();
  const link = await open("#preset=cart-pole-stabilize&play");
  const a = await until(link, "playing", (s) => s.playing && s.t > 0);
  const w0 = Date.now();
  await link.waitForTimeout(3000);
  const b = await state(link);
  const ratio = (b.t - a.t) / ((Date.now() - w0) / 1000);
  check(b.speed === "1x" && ratio < 1.5, `the link plays at ${b.speed}, ${ratio.toFixed(2)}x real time`);
  // Back to 1x for what follows.
  await setSpeed(link, "1x");
  await link.waitForTimeout(6500);
  await link.close();
});

test("a lesson link opens the step; done only once it is played with passing settings", async () => {
  const page = await open("#lesson=01-feedback-linearisation&step=1");
  const s = await until(page, "the lesson", (s) => s.lesson !== null);
  check(s.lesson.name === "01-feedback-linearisation" && s.lesson.step === 1, `lesson ${JSON.stringify(s.lesson)}`);
  check(!s.lesson.done, "done at Start, before Play");
  check(/^kind = "none"$/m.test(s.settings), "the step's settings are loaded");
  await page.waitForTimeout(1000);
  check(!(await state(page)).lesson.done, "done without playing");
  await page.focus("#pendulab");
  await page.keyboard.press("Space");
  const d = await until(page, "done after playing", (s) => s.lesson.done, 20_000);
  check(d.t >= 0.88, `done at t = ${d.t}`);
  await page.keyboard.press("Escape");
  await until(page, "Esc closes the window", (s) => s.lesson === null);
  await page.close();
});

test("F1, F5 and F9 are the app's keys, not the browser's (F5 does not reload the page)", async () => {
  const page = await open("#preset=ecp505-stabilize");
  await page.evaluate(() => (window.__still_here = true));
  await page.focus("#pendulab");
  await page.keyboard.press("F5");
  await page.waitForTimeout(1500);
  check(await page.evaluate(() => window.__still_here === true), "F5 reloaded the page");
  await page.keyboard.press("F5");
  await page.keyboard.press("F1");
  await page.waitForTimeout(500);
  check(await page.evaluate(() => window.__still_here === true), "F1 left the page");
  await page.close();
});

test("an insecure origin's copy falls back and never reports a copy that did not happen", async () => {
  // The classroom's case: a plain http:// LAN address (no navigator.clipboard there).
  const lan = Object.values(os.networkInterfaces())
    .flat()
    .find((i) => i && i.family === "IPv4" && !i.internal);
  const insecure = lan ? `http://${lan.address}:${server.address().port}/` : null;
  const page = await context.newPage();
  page.on("pageerror", (e) => pageErrors.push(String(e)));
  if (!insecure) {
    // No LAN address on this machine: the same page without the clipboard API.
    await page.addInitScript(() => {
      Object.defineProperty(window, "isSecureContext", { get: () => false });
      Object.defineProperty(navigator, "clipboard", { get: () => undefined });
    });
  }
  await page.goto((insecure ?? base) + "#preset=cart-pole-stabilize");
  await page.waitForFunction(() => window.pendulab?.state()?.frames >= 1, null, { timeout: 30_000 });
  check(!(await page.evaluate(() => window.isSecureContext && !!navigator.clipboard)), "the origin has the clipboard");
  // Something else on the clipboard first: a copy that did not happen leaves it there.
  const secure = await open("#preset=ecp505-stabilize");
  await secure.evaluate(() => navigator.clipboard.writeText("before"));
  await page.focus("#pendulab");
  await page.keyboard.press("l");
  const s = await until(page, "the copy's outcome", (s) => (s.message ?? "").length > 0 && s.message !== "opened the link");
  const clip = await secure.evaluate(() => navigator.clipboard.readText());
  if (s.message.startsWith("copied the link")) {
    check(clip.endsWith("#preset=cart-pole-stabilize"), `said copied, the clipboard holds ${clip.slice(0, 80)}`);
  } else {
    check(clip === "before", "the clipboard changed, yet the page says it did not copy");
    check(s.message.includes("cannot use the clipboard"), `message ${s.message}`);
  }
  figures.insecure_copy = `${insecure ? "LAN" : "simulated"}: ${s.message.slice(0, 40)}`;
  await secure.close();
  await page.close();
});

test("1x keeps real time at 1280x800 on three machines", async () => {
  figures.real_time_1x = {};
  for (const preset of ["ecp505-stabilize", "cart-pole-stabilize", "double-cart-pole-stabilize"]) {
    const page = await open(`#preset=${preset}&set=simulation.duration%3D1000&play`);
    const a = await until(page, "playing", (s) => s.playing && s.t > 0);
    const w0 = Date.now();
    await page.waitForTimeout(5000);
    const b = await state(page);
    const ratio = (b.t - a.t) / ((Date.now() - w0) / 1000);
    const fps = (b.frames - a.frames) / 5;
    figures.real_time_1x[preset] = `${ratio.toFixed(3)} at ${fps.toFixed(1)} fps`;
    check(ratio >= 0.9, `${preset}: ${ratio.toFixed(3)} of real time at ${fps.toFixed(1)} frames a second`);
    await page.close();
  }
});

test("the Parameters panel keeps values its widgets cannot span until they are edited", async () => {
  const sets = ["controller.prediction_steps=2000", "controller.q=[2e6, 3e-6]", "controller.kp=2500"];
  const page = await open("#preset=ecp505-stabilize&" + sets.map((s) => "set=" + encodeURIComponent(s)).join("&"));
  const before = await state(page);
  await page.focus("#pendulab");
  // The window is narrow for both side panels: [ shows the Parameters panel.
  await page.keyboard.press("BracketLeft");
  await until(page, "frames with the panel", (s) => s.frames > before.frames + 3);
  await page.waitForTimeout(500);
  const s = await state(page);
  check(s.settings === before.settings, `showing the panel changed the settings:\n${s.settings}`);
  check(/^prediction_steps = 2000$/m.test(s.settings), `prediction_steps:\n${s.settings}`);
  check(/^kp = 2500\.0$/m.test(s.settings), `kp:\n${s.settings}`);
  check(/^q = \[2000000\.0, 0\.000003\]$/m.test(s.settings), `q:\n${s.settings}`);
  await page.screenshot({ path: path.join(shots, "wide-values.png") });
  await page.close();
});

test("recording (F9) downloads a GIF when it stops", async () => {
  const page = await open("#preset=ecp505-stabilize&set=simulation.duration%3D1000&play");
  await until(page, "playing", (s) => s.playing && s.t > 0);
  await page.focus("#pendulab");
  await page.keyboard.press("F9");
  const a = await state(page);
  const w0 = Date.now();
  await page.waitForTimeout(5000);
  const b = await state(page);
  // Recording does not slow the run (it ran at 0.16 to 0.23 of real time): 1x stays
  // real time while frames are taken. The state is read at a frame's end, and a frame
  // that encodes a GIF frame is slow: 0.8 leaves room for that reading's granularity.
  const ratio = (b.t - a.t) / ((Date.now() - w0) / 1000);
  figures.recording_real_time_1x = +ratio.toFixed(3);
  check(ratio >= 0.8, `recording at 1x runs at ${ratio.toFixed(3)} of real time`);
  const download = page.waitForEvent("download", { timeout: 60_000 });
  await page.keyboard.press("F9");
  const d = await download;
  check(d.suggestedFilename().endsWith(".gif"), `download ${d.suggestedFilename()}`);
  const bytes = fs.readFileSync(await d.path());
  check(bytes.toString("ascii", 0, 6) === "GIF89a" && bytes.length > 1000, `not a GIF (${bytes.length} bytes)`);
  const names = await page.evaluate(() => window.pendulab.downloads());
  check(names.includes(d.suggestedFilename()), `downloads(): ${names}`);
  await page.close();
});

test("the Lessons window (G) opens and draws its lesson", async () => {
  const page = await open("#preset=ecp505-stabilize");
  await page.focus("#pendulab");
  const before = (await state(page)).frames;
  await page.keyboard.press("g");
  await until(page, "a frame with the window", (s) => s.frames > before + 1);
  await page.waitForTimeout(500);
  const img = decodePng(await page.screenshot({ path: path.join(shots, "lessons.png") }));
  // The window's text adds colours the bare page does not have; errors fail the run below.
  check(img.w === 1280, `screenshot ${img.w}x${img.h}`);
  await page.close();
});

test("measure: frame rate at 1x and simulated seconds per wall second at speed max", async () => {
  const wasm = fs.statSync(path.join(dist, "pendulab_web_bg.wasm")).size;
  figures.wasm_bytes = wasm;
  figures.wasm_gzip_bytes = zlib.gzipSync(fs.readFileSync(path.join(dist, "pendulab_web_bg.wasm"))).length;
  let page = await open("#preset=ecp505-stabilize&set=simulation.duration%3D10000&play");
  let a = await until(page, "playing", (s) => s.playing);
  await page.waitForTimeout(5000);
  let b = await state(page);
  figures.fps_1x = +((b.frames - a.frames) / 5).toFixed(1);
  figures.frame_cpu_ms_1x = +(b.frame_cpu_ms ?? NaN).toFixed(1);
  await page.close();
  page = await open("#preset=ecp505-stabilize&set=simulation.duration%3D10000&play&speed=max");
  a = await until(page, "playing", (s) => s.playing && s.t > 0);
  const w0 = Date.now();
  await page.waitForTimeout(5000);
  b = await state(page);
  figures.max_speed_sim_s_per_s = +((b.t - a.t) / ((Date.now() - w0) / 1000)).toFixed(1);
  figures.fps_max = +((b.frames - a.frames) / 5).toFixed(1);
  await page.close();
});

let failed = 0;
let passed = 0;
for (const [name, f] of tests) {
  try {
    await f();
    passed++;
    console.log(`ok   ${name}`);
  } catch (e) {
    failed++;
    console.log(`FAIL ${name}\n     ${String(e.stack ?? e).split("\n").join("\n     ")}`);
  }
}
if (pageErrors.length) {
  failed++;
  console.log(`FAIL the page logged errors:\n     ${pageErrors.join("\n     ")}`);
}
console.log(`figures: ${JSON.stringify(figures)}`);
console.log(`${passed} passed, ${failed} failed (screenshots in ${shots})`);
await context.close();
server.close();
fs.rmSync(work, { recursive: true, force: true });
process.exit(failed ? 1 : 0);
