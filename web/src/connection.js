// The WebSocket to the server (`/ws` of the page's own host): states
// connecting → open → closed, reconnecting with an exponential backoff
// (0.5 s doubling to 10 s, with jitter), reset once a hello arrived.

/** Backoff before reconnect attempt n (0-based) [ms]. */
export function backoffMs(n, random = Math.random) {
  const base = Math.min(500 * 2 ** n, 10000);
  return Math.round(base * (0.8 + 0.4 * random()));
}

/** The WebSocket URL of a page at `href`: same host, path /ws; `?ws=URL` overrides. */
export function wsUrlFor(href) {
  const u = new URL(href);
  const override = u.searchParams.get("ws");
  if (override) return override;
  const proto = u.protocol === "https:" ? "wss:" : "ws:";
  return `${proto}//${u.host}/ws`;
}

/** The token of a URL fragment `#token=...` (also `#...&token=...`), or null. */
export function tokenFromHash(hash) {
  const h = (hash || "").replace(/^#/, "");
  for (const part of h.split("&")) {
    const i = part.indexOf("=");
    if (i > 0 && part.slice(0, i) === "token") {
      try {
        return decodeURIComponent(part.slice(i + 1)) || null;
      } catch {
        return null;
      }
    }
  }
  return null;
}

export class Connection {
  /**
   * @param {string} url
   * @param {{onState(state, info), onMessage(text), onOpen(), onClose(ev)}} handlers
   */
  constructor(url, handlers, WS = globalThis.WebSocket) {
    this.url = url;
    this.h = handlers;
    this.WS = WS;
    this.ws = null;
    this.state = "closed";
    this.attempt = 0;
    this.timer = null;
    this.stopped = false;
    this.nextRetryAt = null;
  }

  setState(s, info = {}) {
    this.state = s;
    this.h.onState?.(s, info);
  }

  connect() {
    this.stopped = false;
    clearTimeout(this.timer);
    this.timer = null;
    this.nextRetryAt = null;
    let ws;
    try {
      ws = new this.WS(this.url);
    } catch (e) {
      this.setState("closed", { error: String(e) });
      this.scheduleReconnect();
      return;
    }
    this.ws = ws;
    this.setState("connecting");
    ws.onopen = () => {
      if (ws !== this.ws) return;
      this.setState("open");
      this.h.onOpen?.();
    };
    ws.onmessage = (ev) => {
      if (ws !== this.ws) return;
      this.h.onMessage?.(typeof ev.data === "string" ? ev.data : null);
    };
    ws.onerror = () => {};
    ws.onclose = (ev) => {
      if (ws !== this.ws) return;
      this.ws = null;
      this.h.onClose?.(ev);
      this.setState("closed", { code: ev.code, reason: ev.reason });
      if (!this.stopped) this.scheduleReconnect();
    };
  }

  /** A hello arrived: the connection works, start the backoff from the beginning. */
  healthy() {
    this.attempt = 0;
  }

  scheduleReconnect() {
    const ms = backoffMs(this.attempt++);
    this.nextRetryAt = Date.now() + ms;
    this.timer = setTimeout(() => this.connect(), ms);
    this.h.onState?.(this.state, { retryInMs: ms });
  }

  /** Send text; false when not open. */
  send(text) {
    if (!this.ws || this.ws.readyState !== 1) return false;
    this.ws.send(text);
    return true;
  }

  /** Close now and reconnect at once (e.g. after entering a new token). */
  reconnectNow() {
    this.attempt = 0;
    const ws = this.ws;
    this.ws = null;
    if (ws) {
      try {
        ws.close();
      } catch {}
    }
    this.connect();
  }

  close() {
    this.stopped = true;
    clearTimeout(this.timer);
    if (this.ws) this.ws.close();
  }
}
