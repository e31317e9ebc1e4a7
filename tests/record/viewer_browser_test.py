#!/usr/bin/env python3
"""The episode viewer in a real browser: starts `scn view EPISODE` on
loopback, loads the page in headless Chromium (software WebGL) at two
moments of the episode, and reads the screenshots: the perceived cloud's
colour and the robot's colour must cover enough pixels, and the robot's
pixels must move between the two moments (the timeline drives /tf).

  viewer_browser_test.py SCN_BIN EPISODE.mcap [OUT_DIR]
Exits 1 naming what it did not see. Leaves the screenshots in OUT_DIR.
"""
import os
import struct
import subprocess
import sys
import tempfile
import time
import zlib


def read_png(path):
    """(width, height, rows of RGB tuples' flat bytes, channels) of an 8-bit PNG."""
    data = open(path, "rb").read()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", "not a PNG"
    pos, idat, w = 8, b"", 0
    while pos < len(data):
        n, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + n]
        if kind == b"IHDR":
            w, h, depth, ctype, _, _, interlace = struct.unpack(">IIBBBBB", body)
            assert depth == 8 and ctype in (2, 6) and interlace == 0, "unsupported PNG"
            ch = 3 if ctype == 2 else 4
        elif kind == b"IDAT":
            idat += body
        pos += 12 + n
    raw = zlib.decompress(idat)
    stride = w * ch
    rows, prev = [], bytearray(stride)
    for y in range(h):
        f = raw[y * (stride + 1)]
        line = bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        if f == 1:
            for i in range(ch, stride):
                line[i] = (line[i] + line[i - ch]) & 255
        elif f == 2:
            for i in range(stride):
                line[i] = (line[i] + prev[i]) & 255
        elif f == 3:
            for i in range(stride):
                left = line[i - ch] if i >= ch else 0
                line[i] = (line[i] + ((left + prev[i]) >> 1)) & 255
        elif f == 4:
            for i in range(stride):
                a = line[i - ch] if i >= ch else 0
                b = prev[i]
                c = prev[i - ch] if i >= ch else 0
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                pred = a if pa <= pb and pa <= pc else (b if pb <= pc else c)
                line[i] = (line[i] + pred) & 255
        rows.append(line)
        prev = line
    return w, h, rows, ch


def classify(path):
    """Pixels of the perceived cloud's blue (#2aa8ff) and of the robot's
    orange (#ee8c26 under the page's lights), and the robot's centroid."""
    w, h, rows, ch = read_png(path)
    cloud = robot = 0
    sx = sy = 0
    for y in range(40, h):  # below the page's top bar
        line = rows[y]
        for x in range(w):
            r, g, b = line[x * ch], line[x * ch + 1], line[x * ch + 2]
            if b > 190 and r < 110 and 120 < g < 215:
                cloud += 1
            elif r > 110 and r - b > 60 and b < g < r:
                robot += 1
                sx += x
                sy += y
    centroid = (sx / robot, sy / robot) if robot else (0, 0)
    return cloud, robot, centroid


def main():
    scn, episode = sys.argv[1], sys.argv[2]
    out = sys.argv[3] if len(sys.argv) > 3 else tempfile.mkdtemp(prefix="scn_viewer_")
    os.makedirs(out, exist_ok=True)
    port_file = os.path.join(out, "view.port")
    if os.path.exists(port_file):
        os.remove(port_file)
    server = subprocess.Popen([scn, "view", episode, "--port", "0", "--port-file", port_file],
                              stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        deadline = time.time() + 20
        while not os.path.exists(port_file) and server.poll() is None and time.time() < deadline:
            time.sleep(0.05)
        if not os.path.exists(port_file):
            print("scn view did not start:", server.communicate(timeout=5)[0] if server.poll() is not None else "")
            return 1
        time.sleep(0.1)
        port = int(open(port_file).read().strip().split("=")[1])
        results = {}
        for t in ("0", "1"):
            shot = os.path.join(out, f"viewer_t{t}.png")
            if os.path.exists(shot):
                os.remove(shot)
            url = f"http://127.0.0.1:{port}/?file=episode.mcap&t={t}"
            subprocess.run(["chromium", "--headless=new", "--no-sandbox", "--use-angle=swiftshader",
                            "--enable-unsafe-swiftshader", "--hide-scrollbars",
                            f"--screenshot={shot}", "--window-size=900,650",
                            "--virtual-time-budget=8000", url],
                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, timeout=120)
            if not os.path.exists(shot):
                print(f"no screenshot of {url}")
                return 1
            results[t] = classify(shot)
            print(f"t={t}: {results[t][0]} cloud pixels, {results[t][1]} robot pixels, "
                  f"robot centroid ({results[t][2][0]:.0f}, {results[t][2][1]:.0f}) -> {shot}")
        ok = True
        # The first perception comes after the episode's first moment: the
        # cloud must show at its end.
        if results["1"][0] < 2000:
            print(f"t=1: the perceived cloud is not drawn ({results['1'][0]} pixels of its colour)")
            ok = False
        for t, (_, robot, _) in results.items():
            if robot < 1500:
                print(f"t={t}: the robot is not drawn ({robot} pixels of its colour)")
                ok = False
        (ax, ay), (bx, by) = results["0"][2], results["1"][2]
        moved = ((ax - bx) ** 2 + (ay - by) ** 2) ** 0.5
        # The pixel sets differ too: the same count could come from a pose change of no size.
        changed = abs(results["0"][1] - results["1"][1])
        print(f"the robot's centroid moved {moved:.1f} px and its pixel count by {changed}")
        if moved < 8:
            print("the timeline does not move the robot")
            ok = False
        return 0 if ok else 1
    finally:
        server.terminate()
        try:
            server.wait(timeout=5)
        except subprocess.TimeoutExpired:
            server.kill()


if __name__ == "__main__":
    sys.exit(main())
