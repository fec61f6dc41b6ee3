// The fake server speaks the contract the page is tested against
// (docs/telemetry.md, docs/protocol.md): check it, through a minimal client.
import { test, before, after } from "node:test";
import assert from "node:assert/strict";
import http from "node:http";
import { mkdtemp, writeFile, rm } from "node:fs/promises";
import { tmpdir } from "node:os";
import path from "node:path";
import { randomBytes } from "node:crypto";
import { startServer, parseRequest, parseArgs } from "../../tools/fake_server.mjs";
import { parseFrames, acceptKey } from "../../tools/ws.mjs";
import { decodeMessage } from "../../src/decode.js";

let srv;
let dist;

before(async () => {
  dist = await mkdtemp(path.join(tmpdir(), "diffctl-dist-"));
  await writeFile(path.join(dist, "index.html"), "<!doctype html><title>t</title>");
  srv = await startServer({ ...parseArgs(["--port", "0", "--quiet"]), dist });
});

after(async () => {
  await srv.close();
  await rm(dist, { recursive: true, force: true });
});

function get(p) {
  return new Promise((resolve, reject) => {
    http.get({ host: "127.0.0.1", port: srv.port, path: p }, (res) => {
      let body = "";
      res.on("data", (c) => (body += c));
      res.on("end", () => resolve({ status: res.statusCode, type: res.headers["content-type"], body }));
    }).on("error", reject);
  });
}

/** A minimal WebSocket client: masked text frames out, messages in. */
function connect(port = srv.port) {
  return new Promise((resolve, reject) => {
    const key = randomBytes(16).toString("base64");
    const req = http.request({ host: "127.0.0.1", port, path: "/ws", headers: { Connection: "Upgrade", Upgrade: "websocket", "Sec-WebSocket-Key": key, "Sec-WebSocket-Version": "13" } });
    req.on("upgrade", (res, socket, head) => {
      assert.equal(res.headers["sec-websocket-accept"], acceptKey(key));
      const queue = [];
      const waiters = [];
      let buf = Buffer.alloc(0);
      const onData = (d) => {
        buf = Buffer.concat([buf, d]);
        const { frames, rest } = parseFrames(buf);
        buf = Buffer.from(rest);
        for (const f of frames) {
          if (f.opcode !== 1) continue;
          const text = f.payload.toString("utf8");
          const w = waiters.findIndex((x) => x.pred(text));
          if (w >= 0) waiters.splice(w, 1)[0].resolve(text);
          else queue.push(text);
        }
      };
      socket.on("data", onData);
      if (head.length) onData(head);
      const client = {
        send(text) {
          const data = Buffer.from(text, "utf8");
          const mask = randomBytes(4);
          const n = data.length;
          const head = n < 126 ? Buffer.from([0x81, 0x80 | n]) : n < 65536 ? Buffer.from([0x81, 0x80 | 126, n >> 8, n & 255]) : null;
          const payload = Buffer.from(data.map((b, i) => b ^ mask[i & 3]));
          socket.write(Buffer.concat([head, mask, payload]));
        },
        next(pred = () => true, ms = 3000) {
          const i = queue.findIndex(pred);
          if (i >= 0) return Promise.resolve(queue.splice(i, 1)[0]);
          return new Promise((res, rej) => {
            const w = { pred, resolve: res };
            waiters.push(w);
            setTimeout(() => rej(new Error(`timeout waiting for a message (${pred})`)), ms).unref();
          });
        },
        reply(id) {
          return this.next((t) => t.startsWith('{"ok"') && (id === undefined ? !t.includes('"id"') : JSON.parse(t).id === id)).then(JSON.parse);
        },
        close: () => socket.destroy(),
      };
      resolve(client);
    });
    req.on("response", (res) => reject(new Error(`no upgrade: HTTP ${res.statusCode}`)));
    req.on("error", reject);
    req.end();
  });
}

test("serves dist/ and refuses paths outside it", async () => {
  const r = await get("/");
  assert.equal(r.status, 200);
  assert.match(r.type, /text\/html/);
  assert.equal((await get("/nope.js")).status, 404);
  assert.ok([403, 404].includes((await get("/..%2f..%2fetc%2fpasswd")).status));
});

test("hello first, then a scene, then frames that the page decodes", async () => {
  const c = await connect();
  const hello = decodeMessage(await c.next());
  assert.equal(hello.kind, "hello");
  assert.deepEqual(hello.warnings, []);
  assert.equal(hello.msg.source, "run");
  assert.equal(hello.msg.requires_token, false);
  const scene = decodeMessage(await c.next((t) => t.includes('"scene"')));
  assert.equal(scene.kind, "scene");
  const frames = [];
  for (let i = 0; i < 5; i++) frames.push(decodeMessage(await c.next((t) => t.includes('"frame"'))));
  for (const f of frames) {
    assert.equal(f.kind, "frame");
    assert.deepEqual(f.warnings, []);
  }
  assert.ok(frames[4].msg.seq > frames[0].msg.seq);
  c.close();
});

test("a late client gets the history after the hello, before the scene and the frames", async () => {
  const first = await connect();
  for (let i = 0; i < 3; i++) await first.next((t) => t.includes('"frame"'));
  const late = await connect();
  assert.equal(decodeMessage(await late.next()).kind, "hello");
  const h = decodeMessage(await late.next());
  assert.equal(h.kind, "history");
  assert.deepEqual(h.warnings, []);
  assert.ok(h.msg.trail.length >= 1);
  assert.ok(h.msg.t_last >= h.msg.t_first);
  assert.equal(decodeMessage(await late.next()).kind, "scene");
  first.close();
  late.close();
});

test("replies: ok with the id last, errors with the server's message, one per request", async () => {
  const c = await connect();
  c.send('{"cmd":"set_point","x":0.4,"y":0.3,"id":1}');
  assert.deepEqual(await c.reply(1), { ok: true, id: 1 });
  c.send('{"cmd":"set_point","x":3,"y":0,"id":2}');
  const e = await c.reply(2);
  assert.equal(e.ok, false);
  assert.equal(e.error, "set_point: x = 3 m is outside the field [-2.5, 2.5] m (field.x_min..field.x_max)");
  c.send('{"cmd":"set_velocity","v":0.9,"angle":0,"id":"v"}');
  assert.equal((await c.reply("v")).error, "set_velocity: v = 0.9 m/s is outside [-0.5, 0.5] m/s (limits.v_max)");
  c.send('{"cmd":"set_point","x":0,"y":0,"heading":1,"id":3}');
  assert.equal((await c.reply(3)).error, "set_point: unknown field 'heading' (allowed: cmd, x, y, h, tolerance, id)");
  c.send("{'cmd':'halt'}");
  assert.match((await c.reply()).error, /^not valid JSON/);
  c.send(JSON.stringify({ cmd: "follow_path", v: 0.3, points: Array.from({ length: 900 }, (_, i) => [i / 1000, 0.5]), id: 4 }));
  assert.match((await c.reply()).error, /^line is \d+ bytes; at most 4096 allowed$/);
  c.send('{"cmd":"status","id":5}');
  const st = await c.reply(5);
  assert.equal(st.ok, true);
  assert.deepEqual(Object.keys(st).slice(0, 1), ["ok"]);
  assert.equal(Object.keys(st).pop(), "id");
  for (const k of ["t", "pose", "mode", "target", "velocity", "duty", "theta", "timing"]) assert.ok(k in st, k);
  c.send('{"cmd":"halt","id":6}');
  assert.deepEqual(await c.reply(6), { ok: true, id: 6 });
  const f = JSON.parse(await c.next((t) => t.includes('"mode":"halted"')));
  assert.equal(f.reason, "halt command");
  c.close();
});

test("parseRequest: the checks of docs/protocol.md that the page relies on", () => {
  const refuse = (t) => {
    try {
      parseRequest(t);
    } catch (e) {
      return { error: e.message, id: e.id };
    }
    return null;
  };
  assert.deepEqual(parseRequest('{"cmd":"halt"}').req, { cmd: "halt" });
  assert.equal(refuse(" ").error, 'empty line: expected a JSON object such as {"cmd": "status"}');
  assert.equal(refuse('{"cmd":"halt","id":null}').id, undefined);
  assert.equal(refuse('{"id":1}').error, "missing field 'cmd' (a request is {\"cmd\": NAME, ...} with NAME one of: set_velocity, set_angular_velocity, set_point, set_trajectory, follow_path, halt, status, auth)");
  assert.equal(refuse('{"cmd":"stop","id":4}').id, 4);
  assert.equal(refuse('{"cmd":"follow_path","v":0.2,"points":[[0,0],[0,0]]}').error, "follow_path: points 0 and 1 coincide");
  assert.equal(refuse('{"cmd":"follow_path","v":0,"points":[[0,0],[1,0]]}').error, "follow_path: v = 0 m/s is outside (0, 0.5] m/s (limits.v_max)");
  assert.equal(refuse('{"cmd":"set_velocity","v":"0.3","angle":0}').error, 'set_velocity: field \'v\' must be a number [m/s] (got a string: "0.3")');
  assert.match(refuse('{"cmd":"replay_seek","t":1}').error, /^unknown command 'replay_seek'/);
  assert.equal(refuse('{"cmd":"set_point","x":0,"y":0}'), null);
  assert.throws(() => parseRequest('{"cmd":"set_point","x":0,"y":0}', { replay: true }), /refused/);
  assert.deepEqual(parseRequest('{"cmd":"replay_speed","speed":2}', { replay: true }).req, { cmd: "replay_speed", speed: 2 });
});

test("only loopback", () => {
  assert.throws(() => parseArgs(["--host", "0.0.0.0"]), /loopback/);
  assert.equal(parseArgs([]).host, "127.0.0.1");
});

test("with a token: hello says so, nothing else flows until auth; a wrong token closes", async () => {
  const s2 = await startServer({ ...parseArgs(["--port", "0", "--quiet", "--token", "s3cret"]), dist });
  try {
    const bad = await connect(s2.port);
    assert.equal(decodeMessage(await bad.next()).msg.requires_token, true);
    bad.send('{"cmd":"status","id":1}');
    const r = await bad.reply(1);
    assert.equal(r.ok, false);
    assert.match(r.error, /auth/);
    bad.close();
    const c = await connect(s2.port);
    await c.next((t) => t.includes('"hello"'));
    await assert.rejects(c.next((t) => t.includes('"frame"'), 300), /timeout/);
    c.send('{"cmd":"auth","token":"s3cret","id":1}');
    assert.deepEqual(await c.reply(1), { ok: true, id: 1 });
    assert.equal(decodeMessage(await c.next((t) => t.includes('"frame"'))).kind, "frame");
    c.close();
  } finally {
    await s2.close();
  }
});

test("replay: hello.replay, seek and speed accepted, motion refused", async () => {
  const s3 = await startServer({ ...parseArgs(["--port", "0", "--quiet", "--replay"]), dist });
  try {
    const c = await connect(s3.port);
    const h = decodeMessage(await c.next()).msg;
    assert.equal(h.source, "replay");
    assert.ok(h.replay.t_end > h.replay.t_start);
    c.send('{"cmd":"set_point","x":0,"y":0,"id":1}');
    assert.match((await c.reply(1)).error, /refused/);
    c.send('{"cmd":"replay_speed","speed":0,"id":2}');
    assert.deepEqual(await c.reply(2), { ok: true, id: 2 });
    c.send('{"cmd":"replay_seek","t":20,"id":3}');
    assert.deepEqual(await c.reply(3), { ok: true, id: 3 });
    const f = JSON.parse(await c.next((t) => t.includes('"frame"') && JSON.parse(t).t >= 19.9));
    assert.ok(f.t < 20.1);
    c.send('{"cmd":"replay_speed","speed":101,"id":4}');
    assert.equal((await c.reply(4)).ok, false);
    c.close();
  } finally {
    await s3.close();
  }
});
