#!/usr/bin/env node
// npm run e2e -- --url http://127.0.0.1:18080/ [--screenshot FILE] [--expect-motion]
//                [--bench] [--token T] [--chromium PATH] [--timeout S] [--size WxH]
//
// Loads the page in headless Chromium (playwright-core driving the system's
// /usr/bin/chromium; no browser is downloaded) and checks, through
// window.__diffctl and the canvas: the WebSocket connects and hello arrives,
// frames flow, the field and the robot are drawn, a click at world (0.4, 0.3)
// is answered ok for a set_point (and, with --expect-motion, the robot gets
// ≥ 2 cm closer within 10 s), HALT gives mode "halted" within 3 s, the
// velocity pad renews set_velocity while held and halts on release, the
// space bar halts. Saves a screenshot (default dist/e2e.png). --bench: fills the trails with 10 000 points each and reports
// the frames per second of continuous rendering over 3 s.
// Exits 0 when everything passed, 1 with the failure otherwise.

import { chromium } from "playwright-core";
import { mkdtemp, rm, mkdir } from "node:fs/promises";
import { tmpdir } from "node:os";
import path from "node:path";
import { fileURLToPath } from "node:url";

const WEB = path.resolve(path.dirname(fileURLToPath(import.meta.url)), "..", "..");

function parseArgs(argv) {
  const o = { url: null, screenshot: path.join(WEB, "dist", "e2e.png"), token: null, expectMotion: false, bench: false, chromium: "/usr/bin/chromium", timeout: 60, width: 1440, height: 900 };
  for (let i = 0; i < argv.length; i++) {
    const a = argv[i];
    const val = () => {
      if (i + 1 >= argv.length) throw new Error(`${a} needs a value`);
      return argv[++i];
    };
    if (a === "--url") o.url = val();
    else if (a === "--screenshot") o.screenshot = path.resolve(val());
    else if (a === "--expect-motion") o.expectMotion = true;
    else if (a === "--bench") o.bench = true;
    else if (a === "--chromium") o.chromium = val();
    else if (a === "--token") o.token = val();
    else if (a === "--timeout") o.timeout = Number(val());
    else if (a === "--size") [o.width, o.height] = val().split("x").map(Number);
    else throw new Error(`unknown option ${a} (usage: --url URL [--screenshot FILE] [--expect-motion] [--bench] [--token T])`);
  }
  if (!o.url) throw new Error("--url URL is required (e.g. --url http://127.0.0.1:18080/)");
  return o;
}

const log = (...a) => console.log(...a);
let step = "start";
const passed = [];

function check(cond, msg) {
  if (!cond) throw new Error(msg);
}

async function main() {
  let opts;
  try {
    opts = parseArgs(process.argv.slice(2));
  } catch (e) {
    console.error(`e2e: ${e.message}`);
    process.exit(2);
  }
  const profile = await mkdtemp(path.join(tmpdir(), "diffctl-e2e-"));
  let context = null;
  const killer = setTimeout(async () => {
    console.error(`e2e: FAILED: global timeout of ${opts.timeout} s during step "${step}"`);
    try {
      await context?.close();
    } catch {}
    await rm(profile, { recursive: true, force: true }).catch(() => {});
    process.exit(1);
  }, opts.timeout * 1000);

  const pageErrors = [];
  try {
    step = "launch chromium";
    context = await chromium.launchPersistentContext(profile, {
      executablePath: opts.chromium,
      headless: true,
      args: ["--no-sandbox", "--disable-gpu", "--disable-background-networking", "--disable-component-update", "--disable-sync", "--no-first-run"],
      viewport: { width: opts.width, height: opts.height },
      deviceScaleFactor: 1,
    });
    const page = context.pages()[0] ?? (await context.newPage());
    page.on("pageerror", (e) => pageErrors.push(String(e)));
    page.on("console", (m) => {
      if (m.type() === "error") pageErrors.push(`console: ${m.text()}`);
    });

    step = `load ${opts.url}`;
    const url = opts.token ? `${opts.url.replace(/#.*$/, "")}#token=${encodeURIComponent(opts.token)}` : opts.url;
    page.on("dialog", (d) => d.dismiss()); // a token prompt: no token given
    const resp = await page.goto(url, { waitUntil: "load", timeout: 15000 });
    check(resp && resp.ok(), `loading ${opts.url} gave HTTP ${resp?.status()}`);
    await page.waitForFunction(() => typeof window.__diffctl === "object", null, { timeout: 5000 });
    passed.push("page loaded, window.__diffctl present");

    step = "WebSocket connects and hello arrives";
    await page.waitForFunction(() => window.__diffctl.state.connected && window.__diffctl.state.hello, null, { timeout: 10000 }).catch(async () => {
      const st = await page.evaluate(() => window.__diffctl.state.connection);
      throw new Error(`no hello within 10 s (connection: ${st})`);
    });
    const hello = await page.evaluate(() => window.__diffctl.state.hello);
    passed.push(`hello: source ${hello.source}, field [${hello.field.x_min}, ${hello.field.x_max}] x [${hello.field.y_min}, ${hello.field.y_max}]`);

    step = "frames arrive";
    await page.waitForFunction(() => window.__diffctl.state.framesReceived >= 5, null, { timeout: 10000 });
    passed.push("frames arrive");

    step = "the field and the robot are drawn";
    await page.waitForTimeout(300);
    const draw = await page.evaluate(() => {
      const d = window.__diffctl;
      const c = document.getElementById("field");
      const g = c.getContext("2d");
      const dpr = d.view.dpr;
      const f = d.state.lastFrame;
      const h = d.state.hello;
      const px = (wx, wy) => {
        const p = d.worldToCanvas(wx, wy);
        const data = g.getImageData(Math.round(p.x * dpr), Math.round(p.y * dpr), 1, 1).data;
        return [data[0], data[1], data[2]];
      };
      // An empty spot: inside the field, in the middle of a grid cell, away from the robot.
      const f0 = h.field;
      const s = d.view.scale;
      let empty = null;
      for (const [wx, wy] of [[f0.x_max - 0.13, f0.y_min + 0.13], [f0.x_min + 0.13, f0.y_min + 0.13], [f0.x_max - 0.13, f0.y_max - 0.37]]) {
        if (Math.hypot(wx - f.pose[0], wy - f.pose[1]) > 0.4) {
          empty = px(wx + 0.5 / s, wy + 0.5 / s);
          break;
        }
      }
      const outside = (() => {
        const data = g.getImageData(2, 2, 1, 1).data;
        return [data[0], data[1], data[2]];
      })();
      // The robot: the brightest difference from the empty colour in a 7x7 px box around the pose.
      const p = d.worldToCanvas(f.pose[0], f.pose[1]);
      const box = g.getImageData(Math.round(p.x * dpr) - 3, Math.round(p.y * dpr) - 3, 7, 7).data;
      let best = 0;
      for (let i = 0; i < box.length; i += 4) best = Math.max(best, Math.abs(box[i] - empty[0]) + Math.abs(box[i + 1] - empty[1]) + Math.abs(box[i + 2] - empty[2]));
      return { draws: d.draws, empty, outside, robotDiff: best, robotPx: [p.x, p.y] };
    });
    check(draw.draws > 0, "the canvas was never drawn");
    check(draw.empty.some((c, i) => c !== draw.outside[i]), `the field is not drawn (field pixel ${draw.empty} = background ${draw.outside})`);
    check(draw.robotDiff > 120, `the robot is not drawn at its canvas position ${draw.robotPx.map((v) => v.toFixed(0))} (colour difference ${draw.robotDiff} from the empty field)`);
    passed.push(`field and robot drawn (${draw.draws} draws; robot contrast ${draw.robotDiff})`);

    const target = { x: 0.4, y: 0.3 };
    const pageXY = (x, y) =>
      page.evaluate(({ x, y }) => {
        const p = window.__diffctl.worldToCanvas(x, y);
        const r = document.getElementById("field").getBoundingClientRect();
        return { x: r.left + p.x, y: r.top + p.y };
      }, { x, y });
    const distance = async () => {
      const pose = await page.evaluate(() => window.__diffctl.state.lastFrame.pose);
      return Math.hypot(pose[0] - target.x, pose[1] - target.y);
    };
    /** Click at world (x, y) and wait for the reply to the set_point it sends. */
    const clickSetPoint = async (x, y) => {
      const seen = await page.evaluate(() => (window.__diffctl.replies || []).length);
      const c = await pageXY(x, y);
      await page.mouse.click(c.x, c.y);
      const reply = await page
        .waitForFunction((n) => (window.__diffctl.replies || []).slice(n).find((r) => r.cmd === "set_point") ?? null, seen, { timeout: 5000 })
        .then((h) => h.jsonValue())
        .catch(() => null);
      check(reply, `no reply to the set_point at (${x}, ${y}) within 5 s`);
      check(reply.ok === true, `set_point at (${x}, ${y}) refused: ${reply.error}`);
      return reply;
    };

    if (opts.expectMotion && (await distance()) < 0.1) {
      // Already there (an earlier run): first go somewhere else, so that motion towards the target can be seen.
      step = "move away from (0.4, 0.3) first (the robot is already there)";
      await clickSetPoint(-0.2, -0.2);
      const t0 = Date.now();
      while ((await distance()) < 0.15 && Date.now() - t0 < 15000) await page.waitForTimeout(100);
      check((await distance()) >= 0.1, "the robot did not leave (0.4, 0.3) within 15 s");
      passed.push("moved away from (0.4, 0.3) first (an earlier run left the robot there)");
    }

    step = "click at world (0.4, 0.3) → set_point ok";
    const reply = await clickSetPoint(target.x, target.y);
    passed.push(`set_point ok (id ${reply.id})`);

    if (opts.expectMotion) {
      step = "the robot moves towards (0.4, 0.3)";
      const t0 = Date.now();
      const dStart = await distance();
      let best = dStart;
      while (Date.now() - t0 < 10000) {
        best = Math.min(best, await distance());
        if (dStart - best >= 0.02) break;
        await page.waitForTimeout(100);
      }
      check(dStart - best >= 0.02, `the robot did not get 2 cm closer to (0.4, 0.3) within 10 s (distance ${dStart.toFixed(3)} → ${best.toFixed(3)} m)`);
      passed.push(`robot moved towards the target: ${dStart.toFixed(3)} → ${best.toFixed(3)} m in ${((Date.now() - t0) / 1000).toFixed(1)} s`);
      // Let it get somewhere for the screenshot.
      await page.waitForTimeout(1500);
    }

    step = "HALT → mode halted within 3 s";
    await page.click("#halt");
    const halted = await page
      .waitForFunction(() => window.__diffctl.state.mode === "halted", null, { timeout: 3000 })
      .then(() => true)
      .catch(() => false);
    const haltReply = await page.evaluate(() => (window.__diffctl.replies || []).filter((r) => r.cmd === "halt").pop() ?? null);
    check(halted, `mode did not become "halted" within 3 s after HALT (mode ${await page.evaluate(() => window.__diffctl.state.mode)}; halt reply ${JSON.stringify(haltReply)})`);
    check(haltReply && haltReply.ok, `halt reply not ok: ${JSON.stringify(haltReply)}`);
    passed.push("HALT → mode halted");

    step = "velocity pad: held → set_velocity renewed every 0.2 s, released → halt";
    {
      const seen = await page.evaluate(() => (window.__diffctl.replies || []).length);
      const box = await page.locator("#pad").boundingBox();
      const cx = box.x + box.width / 2;
      const cy = box.y + box.height / 2;
      await page.mouse.move(cx, cy);
      await page.mouse.down();
      await page.mouse.move(cx, cy - box.height * 0.3, { steps: 4 }); // up on screen: world +y
      await page.waitForTimeout(1200);
      const held = await page.evaluate((n) => (window.__diffctl.replies || []).slice(n), seen);
      const mode = await page.evaluate(() => window.__diffctl.state.mode);
      await page.mouse.up();
      const vel = held.filter((r) => r.cmd === "set_velocity");
      check(vel.length >= 4, `only ${vel.length} set_velocity replies in 1.2 s of holding the pad (renewal every 0.2 s expected)`);
      const bad = vel.find((r) => !r.ok);
      check(!bad, `set_velocity refused: ${bad?.error}`);
      check(mode === "velocity", `mode ${mode} while the pad is held (velocity expected)`);
      const released = await page
        .waitForFunction((n) => (window.__diffctl.replies || []).slice(n).some((r) => r.cmd === "halt"), seen, { timeout: 3000 })
        .then(() => true)
        .catch(() => false);
      check(released, "no halt after releasing the velocity pad");
      await page.waitForFunction(() => window.__diffctl.state.mode === "halted", null, { timeout: 3000 });
      passed.push(`velocity pad: ${vel.length} set_velocity in 1.2 s (mode velocity), halt on release`);
    }

    step = "space bar → halt";
    {
      await clickSetPoint(0.1, 0.1);
      await page.waitForFunction(() => window.__diffctl.state.mode !== "halted", null, { timeout: 3000 });
      await page.keyboard.press("Space");
      await page.waitForFunction(() => window.__diffctl.state.mode === "halted", null, { timeout: 3000 }).catch(() => {
        throw new Error("mode did not become halted within 3 s of the space bar");
      });
      passed.push("space bar → halted");
    }

    if (opts.screenshot) {
      step = "screenshot";
      await mkdir(path.dirname(opts.screenshot), { recursive: true });
      await page.waitForTimeout(300);
      await page.screenshot({ path: opts.screenshot });
      passed.push(`screenshot: ${opts.screenshot}`);
    }

    if (opts.bench) {
      step = "render benchmark";
      for (const o of [
        { allTrails: false, full: false, what: "1 trail x 10000 points, live (incremental)" },
        { allTrails: false, full: true, what: "1 trail x 10000 points, full redraw every frame" },
        { allTrails: true, full: false, what: "3 trails x 10000 points, live (incremental)" },
        { allTrails: true, full: true, what: "3 trails x 10000 points, full redraw every frame" },
      ]) {
        const r = await page.evaluate((o) => window.__diffctl.bench({ points: 10000, ms: 3000, allTrails: o.allTrails, full: o.full }), o);
        passed.push(`bench: ${o.what}: ${r.fps.toFixed(1)} fps over ${r.seconds.toFixed(1)} s; draw ${r.drawMsMean.toFixed(2)} ms mean, ${r.drawMsP95.toFixed(2)} ms p95 (canvas ${r.canvas[0]}x${r.canvas[1]} @${r.canvas[2]}x)`);
      }
    }

    step = "no page errors";
    check(pageErrors.length === 0, `the page reported errors:\n  ${pageErrors.join("\n  ")}`);
    const st = await page.evaluate(() => window.__diffctl.state);
    check(st.badMessages === 0, `the page counted ${st.badMessages} bad message(s) from the server`);
    passed.push("no page errors, no bad messages");

    for (const p of passed) log(`ok   ${p}`);
    log(`e2e: PASSED (${passed.length} checks)`);
    await context.close();
    clearTimeout(killer);
    await rm(profile, { recursive: true, force: true });
    process.exit(0);
  } catch (e) {
    for (const p of passed) log(`ok   ${p}`);
    console.error(`e2e: FAILED at "${step}": ${e.message}`);
    if (pageErrors.length) console.error(`page errors:\n  ${pageErrors.join("\n  ")}`);
    try {
      if (context && opts.screenshot) await context.pages()[0]?.screenshot({ path: opts.screenshot });
    } catch {}
    try {
      await context?.close();
    } catch {}
    clearTimeout(killer);
    await rm(profile, { recursive: true, force: true }).catch(() => {});
    process.exit(1);
  }
}

main();
