// A minimal WebSocket server side (RFC 6455) on Node's built-ins: the
// handshake, text messages (with fragmentation), ping/pong and close.
// Enough for the fake server and for tests; not a general library.

import { createHash } from "node:crypto";

const GUID = "258EAFA5-E914-47DA-95CA-C5AB0DC85B11";
const MAX_MESSAGE = 1 << 20; // 1 MiB: anything larger closes the connection (1009)

export function acceptKey(key) {
  return createHash("sha1").update(key + GUID).digest("base64");
}

/** Encode one unmasked server frame. */
export function encodeFrame(opcode, payload) {
  const data = typeof payload === "string" ? Buffer.from(payload, "utf8") : payload ?? Buffer.alloc(0);
  const n = data.length;
  let head;
  if (n < 126) {
    head = Buffer.from([0x80 | opcode, n]);
  } else if (n < 65536) {
    head = Buffer.alloc(4);
    head[0] = 0x80 | opcode;
    head[1] = 126;
    head.writeUInt16BE(n, 2);
  } else {
    head = Buffer.alloc(10);
    head[0] = 0x80 | opcode;
    head[1] = 127;
    head.writeBigUInt64BE(BigInt(n), 2);
  }
  return Buffer.concat([head, data]);
}

/**
 * Parse as many complete frames as `buf` holds.
 * @returns {{frames: Array<{fin, opcode, masked, payload: Buffer}>, rest: Buffer, error?: {code, reason}}}
 */
export function parseFrames(buf) {
  const frames = [];
  let off = 0;
  for (;;) {
    if (buf.length - off < 2) break;
    const b0 = buf[off];
    const b1 = buf[off + 1];
    const fin = (b0 & 0x80) !== 0;
    if (b0 & 0x70) return { frames, rest: Buffer.alloc(0), error: { code: 1002, reason: "reserved bits set" } };
    const opcode = b0 & 0x0f;
    const masked = (b1 & 0x80) !== 0;
    let len = b1 & 0x7f;
    let p = off + 2;
    if (len === 126) {
      if (buf.length - p < 2) break;
      len = buf.readUInt16BE(p);
      p += 2;
    } else if (len === 127) {
      if (buf.length - p < 8) break;
      const big = buf.readBigUInt64BE(p);
      if (big > BigInt(MAX_MESSAGE)) return { frames, rest: Buffer.alloc(0), error: { code: 1009, reason: "message too big" } };
      len = Number(big);
      p += 8;
    }
    if (len > MAX_MESSAGE) return { frames, rest: Buffer.alloc(0), error: { code: 1009, reason: "message too big" } };
    const mlen = masked ? 4 : 0;
    if (buf.length - p < mlen + len) break;
    let payload = Buffer.from(buf.subarray(p + mlen, p + mlen + len));
    if (masked) {
      const m = buf.subarray(p, p + 4);
      for (let i = 0; i < payload.length; i++) payload[i] ^= m[i & 3];
    }
    frames.push({ fin, opcode, masked, payload });
    off = p + mlen + len;
  }
  return { frames, rest: buf.subarray(off) };
}

const utf8 = new TextDecoder("utf-8", { fatal: true });

/**
 * Upgrade an HTTP request to a WebSocket. Returns a connection object
 * {send(text), close(code, reason), onmessage, onclose, socket, bufferedAmount()}
 * or null after answering 400 when the request is not a WebSocket handshake.
 */
export function upgrade(req, socket, head) {
  const key = req.headers["sec-websocket-key"];
  const okUpgrade = (req.headers.upgrade || "").toLowerCase() === "websocket";
  if (!okUpgrade || !key || req.headers["sec-websocket-version"] !== "13") {
    socket.end("HTTP/1.1 400 Bad Request\r\nConnection: close\r\nContent-Length: 0\r\n\r\n");
    return null;
  }
  socket.write(
    "HTTP/1.1 101 Switching Protocols\r\n" +
      "Upgrade: websocket\r\n" +
      "Connection: Upgrade\r\n" +
      `Sec-WebSocket-Accept: ${acceptKey(key)}\r\n\r\n`,
  );
  socket.setNoDelay(true);
  const conn = {
    socket,
    open: true,
    onmessage: null,
    onclose: null,
    send(text) {
      if (!conn.open) return false;
      socket.write(encodeFrame(0x1, text));
      return true;
    },
    close(code = 1000, reason = "") {
      if (!conn.open) return;
      conn.open = false;
      const r = Buffer.from(reason, "utf8").subarray(0, 120);
      const p = Buffer.alloc(2 + r.length);
      p.writeUInt16BE(code, 0);
      r.copy(p, 2);
      socket.write(encodeFrame(0x8, p));
      socket.end();
      conn.onclose?.(code);
    },
    bufferedAmount() {
      return socket.writableLength;
    },
  };
  let buf = head && head.length ? Buffer.from(head) : Buffer.alloc(0);
  let parts = [];
  let partsLen = 0;
  let partOpcode = 0;
  const onData = (chunk) => {
    buf = buf.length ? Buffer.concat([buf, chunk]) : chunk;
    const { frames, rest, error } = parseFrames(buf);
    buf = Buffer.from(rest);
    for (const f of frames) {
      if (!conn.open) return;
      if (!f.masked) return conn.close(1002, "client frames must be masked");
      if (f.opcode === 0x8) {
        conn.close(1000);
        return;
      }
      if (f.opcode === 0x9) {
        socket.write(encodeFrame(0xa, f.payload));
        continue;
      }
      if (f.opcode === 0xa) continue;
      if (f.opcode === 0x1 || f.opcode === 0x2) {
        if (parts.length) return conn.close(1002, "new message inside a fragmented one");
        partOpcode = f.opcode;
      } else if (f.opcode !== 0x0 || !parts.length) {
        if (f.opcode !== 0x0) return conn.close(1002, `unknown opcode ${f.opcode}`);
        if (!parts.length) return conn.close(1002, "continuation without a message");
      }
      parts.push(f.payload);
      partsLen += f.payload.length;
      if (partsLen > MAX_MESSAGE) return conn.close(1009, "message too big");
      if (!f.fin) continue;
      const data = Buffer.concat(parts);
      parts = [];
      partsLen = 0;
      if (partOpcode === 0x2) {
        conn.onmessage?.(null, data);
        continue;
      }
      let text;
      try {
        text = utf8.decode(data);
      } catch {
        return conn.close(1007, "invalid UTF-8");
      }
      conn.onmessage?.(text, data);
    }
    if (error) conn.close(error.code, error.reason);
  };
  socket.on("data", onData);
  socket.on("close", () => {
    if (conn.open) {
      conn.open = false;
      conn.onclose?.(1006);
    }
  });
  socket.on("error", () => {});
  if (buf.length) {
    const b = buf;
    buf = Buffer.alloc(0);
    onData(b);
  }
  return conn;
}
