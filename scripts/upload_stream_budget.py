#!/usr/bin/env python3
"""Holds N streamed scene uploads of P points open against a running
scn_server and reports its resident memory (from /metrics) before, while
they are open, and after; and which streams the upload buffer budget
refused. Needs the generated Python stubs (build/client/python/gen).

  PYTHONPATH=build/client/python/gen scripts/upload_stream_budget.py GRPC_PORT METRICS_PORT 16 1900000
"""
import array, sys, threading, time, grpc, urllib.request

from scn.collision.v1 import collision_service_pb2 as pb, collision_service_pb2_grpc as pb_grpc
port, mport, n_streams, points = int(sys.argv[1]), int(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4])
def rss():
    t = urllib.request.urlopen(f"http://127.0.0.1:{mport}/metrics").read().decode()
    for l in t.splitlines():
        if l.startswith("process_resident_memory_bytes "): return float(l.split()[1]) / 2**20
vals = array.array('f', [0.001 * (i % 997) for i in range(3 * points)])
chunk = 3 * 65536
msgs = [pb.UploadSceneRequest(points=vals[i:i + chunk]) for i in range(0, len(vals), chunk)]
print(f"RSS before: {rss():.0f} MiB")
hold = threading.Event(); results = []
def run(k):
    ch = grpc.insecure_channel(f"127.0.0.1:{port}", options=[("grpc.max_send_message_length", 64 << 20), ("k", k)])
    stub = pb_grpc.CollisionServiceStub(ch)
    def gen():
        for m in msgs: yield m
        hold.wait()
    try:
        stub.UploadSceneStream(gen(), timeout=120); results.append("OK")
    except grpc.RpcError as e:
        results.append(e.code().name)
ts = [threading.Thread(target=run, args=(k,)) for k in range(n_streams)]
for t in ts: t.start()
time.sleep(15)
print(f"RSS with {n_streams} streams of {points} points open: {rss():.0f} MiB; finished early: {results}")
hold.set()
for t in ts: t.join()
print(f"RSS after: {rss():.0f} MiB; results: {sorted(results)}")
