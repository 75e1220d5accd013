#!/usr/bin/env python3
"""A Foxglove WebSocket client that stops reading: the bridge must drop for it, not queue.

    slow_client.py URL STOP_FILE

Connects with a 16 KiB socket receive buffer (set before connecting, so the TCP window stays
small), subscribes to every channel advertised until the plant's state is, then reads nothing
more until STOP_FILE exists. Node's sockets cannot set their receive buffer, and one that grew
while reading can absorb a whole short run. Exit 0 once subscribed and stopped, 1 on a protocol
error.
"""
import base64
import json
import os
import socket
import struct
import sys
import time


def main():
    url, stop = sys.argv[1], sys.argv[2]
    host, port = url.split("//", 1)[1].split(":")
    s = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 16384)
    s.connect((host, int(port)))
    key = base64.b64encode(os.urandom(16)).decode()
    s.sendall(("GET / HTTP/1.1\r\nHost: %s:%s\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
               "Sec-WebSocket-Key: %s\r\nSec-WebSocket-Version: 13\r\n"
               "Sec-WebSocket-Protocol: foxglove.websocket.v1\r\n\r\n" % (host, port, key)).encode())
    buf = b""
    while b"\r\n\r\n" not in buf:
        chunk = s.recv(4096)
        if not chunk:
            print("slow client: the bridge closed during the handshake")
            return 1
        buf += chunk
    head, buf = buf.split(b"\r\n\r\n", 1)
    if b" 101 " not in head.split(b"\r\n", 1)[0]:
        print("slow client: handshake refused: %r" % head[:80])
        return 1

    def need(n):
        nonlocal buf
        while len(buf) < n:
            chunk = s.recv(65536)
            if not chunk:
                raise EOFError
            buf += chunk

    def frame():
        nonlocal buf
        need(2)
        op, n = buf[0] & 0x0F, buf[1] & 0x7F
        at = 2
        if n == 126:
            need(4)
            n, at = struct.unpack(">H", buf[2:4])[0], 4
        elif n == 127:
            need(10)
            n, at = struct.unpack(">Q", buf[2:10])[0], 10
        need(at + n)
        payload, buf = buf[at:at + n], buf[at + n:]
        return op, payload

    def send_text(text):
        data, mask = text.encode(), os.urandom(4)
        n = len(data)
        header = bytes([0x81]) + (bytes([0x80 | n]) if n < 126 else bytes([0x80 | 126]) + struct.pack(">H", n))
        s.sendall(header + mask + bytes(b ^ mask[i % 4] for i, b in enumerate(data)))

    sub = 0
    try:
        while True:
            op, payload = frame()
            if op != 1:
                continue
            m = json.loads(payload)
            if m.get("op") != "advertise":
                continue
            subs = [{"id": sub + i, "channelId": c["id"]} for i, c in enumerate(m["channels"])]
            sub += len(subs)
            send_text(json.dumps({"op": "subscribe", "subscriptions": subs}))
            if any(c.get("topic") == "skyarm/plant/state" for c in m["channels"]):
                break
    except (EOFError, ValueError, KeyError) as e:
        print("slow client: %s" % (e or "the bridge closed"))
        return 1
    print("slow client: subscribed to %d channels, reading nothing more" % sub)
    sys.stdout.flush()
    while not os.path.exists(stop):
        time.sleep(0.1)
    s.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
