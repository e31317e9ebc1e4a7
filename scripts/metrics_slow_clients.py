#!/usr/bin/env python3
"""Probes /healthz and /metrics of a running scn_server while slow and idle
clients hold connections to the same port (issue: one slow client must not
block the endpoint). Prints how many probes were answered and how fast.

  scripts/metrics_slow_clients.py --port 9090 --idle 500 --slow 1 --probes 20
"""
import argparse
import socket
import threading
import time


def probe(port, path, timeout):
    t0 = time.monotonic()
    try:
        s = socket.create_connection(("127.0.0.1", port), timeout=timeout)
        s.sendall(f"GET {path} HTTP/1.1\r\nHost: x\r\n\r\n".encode())
        data = b""
        while True:
            chunk = s.recv(65536)
            if not chunk:
                break
            data += chunk
        s.close()
        return data.startswith(b"HTTP/1.1 200"), time.monotonic() - t0
    except OSError:
        return False, time.monotonic() - t0


def slow_client(port, stop):
    s = socket.create_connection(("127.0.0.1", port))
    for b in b"GET /metrics HTTP/1.1\r\nHost: x\r\n\r\n":
        if stop.is_set():
            break
        try:
            s.send(bytes([b]))
        except OSError:
            break
        time.sleep(1.0)  # one byte a second
    s.close()


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--port", type=int, required=True)
    ap.add_argument("--idle", type=int, default=500)
    ap.add_argument("--slow", type=int, default=1)
    ap.add_argument("--probes", type=int, default=20)
    ap.add_argument("--timeout", type=float, default=2.0)
    a = ap.parse_args()
    stop = threading.Event()
    slow = [threading.Thread(target=slow_client, args=(a.port, stop)) for _ in range(a.slow)]
    for t in slow:
        t.start()
    idle = [socket.create_connection(("127.0.0.1", a.port)) for _ in range(a.idle)]
    ok, times = 0, []
    for i in range(a.probes):
        good, dt = probe(a.port, "/healthz" if i % 2 == 0 else "/metrics", a.timeout)
        ok += good
        times.append(dt)
        time.sleep(0.1)
    stop.set()
    for s in idle:
        s.close()
    for t in slow:
        t.join()
    times.sort()
    print(f"idle={a.idle} slow={a.slow}: {ok}/{a.probes} probes answered within {a.timeout} s; "
          f"median {1e3 * times[len(times) // 2]:.1f} ms, slowest {1e3 * times[-1]:.1f} ms")


if __name__ == "__main__":
    main()
