// Drives the page of `teleop view` in Debian's chromium, headless (playwright-core): waits for
// live frames, checks that values change, clicks a fixture button and waits for the proxy to
// report that fixture, saves a screenshot and counts its colours (a blank page has one or two).
// Prints one JSON line {frames, changed, masterAlive, fixture, plots, colours, nonWhite,
// consoleErrors} or exits 1 with the error.
// With --reconnect (no system running): waits for "no master", prints {phase: "no master"},
// then waits for the page to notice the view server is gone and to reconnect by itself once it
// is back (the test restarts it), and prints {reconnected, framesBefore, framesAfter, master}.
// With --drive: selects the freehand fixture, presses the mouse on the master in the scene,
// drags to the circle's centre (at the master's height) and holds 1.5 s, releases, waits 1.5 s;
// prints {target, aimed, before, held, released, resumed, distanceBefore, distanceHeld, sent}
// (positions m, from the page's frames, i.e. MasterState as the view relays it).
// With --touch: the same drag by touch (a touch-enabled context, CDP touch events, so the page
// sees pointerType "touch"), after typing 350 N/m into the pointer-spring box (the page clamps
// it to 200 as the master does); prints the --drive fields plus {pointerType, stiffness}.
// With --clutch: clicks the clutch button, waits until the master reports the clutch (and the
// proxy forwards it), holds 1.5 s, clicks again and waits for the release; prints
// {held, forwarded, released, sent, failed}.
// With --trajectory NAME: waits for the list of trajectory files, picks NAME, clicks send, and
// waits for the proxy to report the revision the view sent; prints {files, revision, proxyRevision,
// curveSource, curvePoints}.
// With --follow SECONDS: lets the page plot figure 4 for that long and prints {plotted} (every
// point pushed into the plot: s, v_d, v along, master seq, proxy seq, proxy's master_seq, frame
// time ns, master stamp ns), for the test to compare with the samples it read over DDS.
// Usage: node tools/js/check_view.mjs URL SCREENSHOT.png [--fixture KIND] [--chromium PATH]
//        node tools/js/check_view.mjs URL --reconnect
//        node tools/js/check_view.mjs URL --drive | --touch | --clutch | --follow S
//        node tools/js/check_view.mjs URL --trajectory NAME
import { writeFileSync } from "node:fs";
import { inflateSync } from "node:zlib";
import { chromium } from "playwright-core";

const [url, shot] = process.argv.slice(2);
const arg = (name, fallback) => {
  const i = process.argv.indexOf(name);
  return i > 0 ? process.argv[i + 1] : fallback;
};
const fixture = arg("--fixture", "active");
const executablePath = arg("--chromium", "/usr/bin/chromium");

/// Distinct colours and non-white pixels of an 8-bit RGB/RGBA PNG (the five scanline filters).
function pngStats(buf) {
  let pos = 8, width = 0, height = 0, channels = 4;
  const idat = [];
  while (pos < buf.length) {
    const len = buf.readUInt32BE(pos), type = buf.toString("ascii", pos + 4, pos + 8);
    const data = buf.subarray(pos + 8, pos + 8 + len);
    if (type === "IHDR") {
      width = data.readUInt32BE(0); height = data.readUInt32BE(4);
      channels = data[9] === 6 ? 4 : data[9] === 2 ? 3 : 0;
      if (data[8] !== 8 || channels === 0) throw new Error("PNG: expected 8-bit RGB(A)");
    }
    if (type === "IDAT") idat.push(data);
    pos += 12 + len;
  }
  const raw = inflateSync(Buffer.concat(idat));
  const stride = width * channels, out = Buffer.alloc(stride * height);
  for (let y = 0; y < height; y++) {
    const f = raw[y * (stride + 1)], src = y * (stride + 1) + 1, dst = y * stride;
    for (let x = 0; x < stride; x++) {
      const a = x >= channels ? out[dst + x - channels] : 0, b = y > 0 ? out[dst - stride + x] : 0;
      const c = x >= channels && y > 0 ? out[dst - stride + x - channels] : 0;
      let v = raw[src + x];
      if (f === 1) v += a;
      else if (f === 2) v += b;
      else if (f === 3) v += (a + b) >> 1;
      else if (f === 4) {
        const p = a + b - c, pa = Math.abs(p - a), pb = Math.abs(p - b), pc = Math.abs(p - c);
        v += pa <= pb && pa <= pc ? a : pb <= pc ? b : c;
      }
      out[dst + x] = v & 255;
    }
  }
  const colours = new Set();
  let nonWhite = 0;
  for (let i = 0; i < out.length; i += channels) {
    const rgb = (out[i] << 16) | (out[i + 1] << 8) | out[i + 2];
    colours.add(rgb);
    if (rgb !== 0xffffff) nonWhite++;
  }
  return { width, height, colours: colours.size, nonWhite };
}

const browser = await chromium.launch({
  executablePath,
  args: ["--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage", "--disable-background-networking"],
});
const touch = process.argv.includes("--touch");
const context = await browser.newContext({ viewport: { width: 1360, height: 1000 }, hasTouch: touch });
const page = await context.newPage();
const consoleErrors = [];
try {
  page.on("console", (m) => { if (m.type() === "error") consoleErrors.push(m.text()); });
  page.on("pageerror", (e) => consoleErrors.push(String(e)));
  await page.goto(url);
  if (process.argv.includes("--reconnect")) {
    const text = (id) => page.evaluate((i) => document.getElementById(i).textContent, id);
    await page.waitForFunction(() => window.__viz.frames > 5, null, { timeout: 30000 });
    console.log(JSON.stringify({ phase: "no master", master: await text("master-status") }));
    await page.waitForFunction(() => !window.__viz.connected, null, { timeout: 30000 });
    const lost = await text("status");
    const framesBefore = await page.evaluate(() => window.__viz.frames);
    await page.waitForFunction((n) => window.__viz.connected && window.__viz.frames > n + 5, framesBefore, { timeout: 40000 });
    console.log(JSON.stringify({ reconnected: true, lost, framesBefore, framesAfter: await page.evaluate(() => window.__viz.frames),
      status: await text("status"), master: await text("master-status"), consoleErrors }));
    await browser.close();
    process.exit(0);
  }
  await page.waitForFunction(() => window.__viz && window.__viz.frames > 30 && window.__viz.last.master.alive, null, { timeout: 90000 });
  if (process.argv.includes("--drive") || touch) {
    const dist = (a, b) => Math.hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]);
    const master = () => page.evaluate(() => window.__viz.last.master.position);
    await page.click('button[data-fixture="freehand"]');
    await page.waitForFunction(() => window.__viz.last.proxy.fixture === "freehand", null, { timeout: 10000 });
    if (touch) await page.fill("#stiffness", "350");
    const before = await master();
    const aimed = [0, 0, before[2]];
    const [x0, y0] = await page.evaluate((p) => window.__viz.toClient(p), before);
    const [x1, y1] = await page.evaluate((p) => window.__viz.toClient(p), aimed);
    const cdp = touch ? await context.newCDPSession(page) : null;
    const touchAt = (type, x, y) => cdp.send("Input.dispatchTouchEvent", { type, touchPoints: type === "touchEnd" ? [] : [{ x, y }] });
    if (touch) {
      await touchAt("touchStart", x0, y0);
      for (let i = 1; i <= 8; i++) {
        await touchAt("touchMove", x0 + ((x1 - x0) * i) / 8, y0 + ((y1 - y0) * i) / 8);
        await page.waitForTimeout(16);
      }
    } else {
      await page.mouse.move(x0, y0);
      await page.mouse.down();
      await page.mouse.move(x1, y1, { steps: 8 });
    }
    // The page may handle the last move late on a loaded machine (the target seen 1/8 short):
    // wait until it holds a target near the aim (2 s at most), then judge that target.
    await page.waitForFunction((a) => { const t = window.__viz.pointer.target;
      return t && Math.hypot(t[0] - a[0], t[1] - a[1], t[2] - a[2]) < 0.003; }, aimed, { timeout: 2000 }).catch(() => {});
    const target = await page.evaluate(() => window.__viz.pointer.target);
    const distanceBefore = dist(before, target);
    await page.waitForTimeout(1500);
    const held = await master();
    const sent = await page.evaluate(() => window.__viz.pointer.sent);
    const pointerType = await page.evaluate(() => window.__viz.pointer.type);
    const stiffness = await page.evaluate(() => window.__viz.pointer.stiffness);
    if (touch) await touchAt("touchEnd", x1, y1);
    else await page.mouse.up();
    await page.waitForTimeout(1500);
    const resumed = await master();
    console.log(JSON.stringify({ target, aimed, before, held, resumed, distanceBefore, distanceHeld: dist(held, target),
      aimError: dist(aimed, target), movedAfterRelease: dist(held, resumed), sent, pointerType, stiffness,
      stiffnessBox: await page.inputValue("#stiffness"),
      failed: await page.evaluate(() => window.__viz.pointer.failed), consoleErrors }));
    await browser.close();
    process.exit(0);
  }
  if (process.argv.includes("--clutch")) {
    await page.click("#clutch-button");
    await page.waitForFunction(() => window.__viz.last.master.clutch && window.__viz.last.proxy.clutch, null, { timeout: 10000 });
    const forwarded = await page.evaluate(() => window.__viz.last.proxy.clutch);
    await page.waitForTimeout(1500);
    const held = await page.evaluate(() => window.__viz.last.master.clutch);
    const note = await page.evaluate(() => document.getElementById("clutch-note").textContent);
    const badge = await page.evaluate(() => document.getElementById("clutch").textContent);
    await page.click("#clutch-button");
    await page.waitForFunction(() => !window.__viz.last.master.clutch, null, { timeout: 10000 });
    console.log(JSON.stringify({ held, forwarded, released: true, note, badge,
      sent: await page.evaluate(() => window.__viz.pointer.sent),
      failed: await page.evaluate(() => window.__viz.pointer.failed), consoleErrors }));
    await browser.close();
    process.exit(0);
  }
  if (arg("--trajectory", null) !== null) {
    const name = arg("--trajectory", null);
    await page.waitForFunction((n) => window.__viz.trajectories &&
      window.__viz.trajectories.files.some((f) => f.name === n), name, { timeout: 10000 });
    const files = await page.evaluate(() => window.__viz.trajectories.files);
    await page.selectOption("#trajectory", name);
    await page.click("#trajectory-send");
    await page.waitForFunction(() => window.__viz.trajectorySent, null, { timeout: 10000 });
    const revision = await page.evaluate(() => window.__viz.trajectorySent.revision);
    await page.waitForFunction((r) => window.__viz.last.proxy.trajectory_revision === r &&
      window.__viz.last.curve_source === "trajectory revision " + r, revision, { timeout: 15000 });
    await page.waitForTimeout(1200); // The curve is sent with the next second's frame at the latest.
    console.log(JSON.stringify({ files, revision, proxyRevision: await page.evaluate(() => window.__viz.last.proxy.trajectory_revision),
      curveSource: await page.evaluate(() => window.__viz.last.curve_source),
      sentFile: await page.evaluate(() => window.__viz.trajectorySent.file),
      curvePoints: await page.evaluate(() => window.__viz.curve.length), consoleErrors }));
    await browser.close();
    process.exit(0);
  }
  if (arg("--follow", null) !== null) {
    const seconds = Number(arg("--follow", "4"));
    const from = await page.evaluate(() => window.__viz.plotted.length);
    await page.waitForTimeout(seconds * 1000);
    const plotted = await page.evaluate((n) => window.__viz.plotted.slice(n), from);
    console.log(JSON.stringify({ plotted, frames: await page.evaluate(() => window.__viz.frames), consoleErrors }));
    await browser.close();
    process.exit(0);
  }
  const first = await page.evaluate(() => window.__viz.last);
  await page.waitForTimeout(1000);
  const second = await page.evaluate(() => window.__viz.last);
  const changed = JSON.stringify(first.master.position) !== JSON.stringify(second.master.position) &&
                  first.proxy.s !== second.proxy.s;
  await page.click(`button[data-fixture="${fixture}"]`);
  await page.waitForFunction((k) => window.__viz.last.proxy.fixture === k, fixture, { timeout: 10000 });
  await page.waitForTimeout(1500);
  const png = await page.screenshot({ fullPage: true });
  writeFileSync(shot, png);
  const last = await page.evaluate(() => window.__viz);
  console.log(JSON.stringify({
    frames: last.frames, changed, masterAlive: last.last.master.alive, fixture: last.last.proxy.fixture,
    plots: last.plots, ...pngStats(png), consoleErrors,
  }));
} catch (e) {
  const state = await page.evaluate(() => ({ frames: window.__viz?.frames, fixture: window.__viz?.last?.proxy?.fixture,
    result: document.getElementById("command-result")?.textContent, status: document.getElementById("status")?.textContent }))
    .catch(() => ({}));
  console.error("check_view: " + e.message + "; page: " + JSON.stringify(state) + "; console: " + JSON.stringify(consoleErrors));
  process.exitCode = 1;
} finally {
  await browser.close();
}
