import { test, mock } from "node:test";
import assert from "node:assert/strict";
import { Connection, backoffMs, wsUrlFor, tokenFromHash } from "../../src/connection.js";

test("the WebSocket is /ws on the page's own host", () => {
  assert.equal(wsUrlFor("http://127.0.0.1:8080/"), "ws://127.0.0.1:8080/ws");
  assert.equal(wsUrlFor("http://127.0.0.1:8080/index.html#token=abc"), "ws://127.0.0.1:8080/ws");
  assert.equal(wsUrlFor("https://127.0.0.1/x/"), "wss://127.0.0.1/ws");
  assert.equal(wsUrlFor("http://127.0.0.1:18080/?ws=ws://127.0.0.1:9/ws"), "ws://127.0.0.1:9/ws");
});

test("token from the URL fragment", () => {
  assert.equal(tokenFromHash("#token=abc"), "abc");
  assert.equal(tokenFromHash("#x=1&token=a%20b"), "a b");
  assert.equal(tokenFromHash(""), null);
  assert.equal(tokenFromHash("#token="), null);
  assert.equal(tokenFromHash("#tokens=1"), null);
  assert.equal(tokenFromHash("#token=%E0%A4%A"), null);
});

test("backoff doubles from 0.5 s to at most 10 s, with ±20 % jitter", () => {
  const mid = () => 0.5;
  assert.deepEqual([0, 1, 2, 3, 4, 5, 6, 10].map((n) => backoffMs(n, mid)), [500, 1000, 2000, 4000, 8000, 10000, 10000, 10000]);
  assert.equal(backoffMs(0, () => 0), 400);
  assert.equal(backoffMs(0, () => 1), 600);
});

class FakeWS {
  static all = [];
  constructor(url) {
    this.url = url;
    this.readyState = 0;
    this.sent = [];
    FakeWS.all.push(this);
  }
  send(t) {
    this.sent.push(t);
  }
  close() {
    this.readyState = 3;
    this.onclose?.({ code: 1000, reason: "" });
  }
  open() {
    this.readyState = 1;
    this.onopen?.();
  }
  drop(code = 1006) {
    this.readyState = 3;
    this.onclose?.({ code, reason: "" });
  }
}

test("states connecting → open → closed, and reconnects with backoff", () => {
  mock.timers.enable({ apis: ["setTimeout"] });
  try {
    FakeWS.all = [];
    const states = [];
    const msgs = [];
    const c = new Connection("ws://127.0.0.1:1/ws", { onState: (s) => states.push(s), onMessage: (m) => msgs.push(m) }, FakeWS);
    c.connect();
    assert.equal(c.state, "connecting");
    assert.equal(c.send("x"), false);
    FakeWS.all[0].open();
    assert.equal(c.state, "open");
    assert.equal(c.send('{"cmd":"halt"}'), true);
    assert.deepEqual(FakeWS.all[0].sent, ['{"cmd":"halt"}']);
    FakeWS.all[0].onmessage({ data: '{"type":"hello"}' });
    FakeWS.all[0].onmessage({ data: new ArrayBuffer(2) });
    assert.deepEqual(msgs, ['{"type":"hello"}', null]);
    FakeWS.all[0].drop();
    assert.equal(c.state, "closed");
    assert.equal(FakeWS.all.length, 1);
    mock.timers.tick(700); // first retry ≤ 0.6 s
    assert.equal(FakeWS.all.length, 2);
    FakeWS.all[1].drop();
    mock.timers.tick(700);
    assert.equal(FakeWS.all.length, 2, "second retry waits longer");
    mock.timers.tick(600);
    assert.equal(FakeWS.all.length, 3);
    c.healthy();
    assert.equal(c.attempt, 0);
    c.close();
    mock.timers.tick(20000);
    assert.equal(FakeWS.all.length, 3, "no reconnect after close()");
    assert.ok(states.includes("connecting") && states.includes("open") && states.includes("closed"));
  } finally {
    mock.timers.reset();
  }
});

test("a throwing WebSocket constructor is a closed state with a retry, not a crash", () => {
  mock.timers.enable({ apis: ["setTimeout"] });
  try {
    let n = 0;
    class Bad {
      constructor() {
        n++;
        throw new Error("SecurityError");
      }
    }
    const c = new Connection("ws://bad", {}, Bad);
    c.connect();
    assert.equal(c.state, "closed");
    mock.timers.tick(700);
    assert.equal(n, 2);
    c.close();
  } finally {
    mock.timers.reset();
  }
});
