#!/usr/bin/env python3
"""Browser test of the snake replay page: a tiny training, a schedule replay written as HTML, the page loaded
from its file path in headless Chromium at two moments (#t=...&pause in the URL fragment), and the two
screenshots checked: the snake's colour (#d62728, only the segments use it) is there, and it moved.

Standard library only (PNG decoded with zlib + struct). Usage:
  snake_replay_browser.py COMPCTL CHROMIUM WORK_DIR
Exit code 0 on success; a message and 1 on failure.
"""
import json
import os
import struct
import subprocess
import sys
import tempfile
import zlib

SNAKE = (0xD6, 0x27, 0x28)


def decode_png(path):
    """(width, height, rows of (r, g, b) tuples) of an 8-bit non-interlaced RGB/RGBA/grey PNG."""
    with open(path, "rb") as f:
        data = f.read()
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        raise ValueError(path + ": not a PNG")
    pos, idat, header = 8, b"", None
    while pos < len(data):
        length, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + length]
        pos += 12 + length
        if kind == b"IHDR":
            header = struct.unpack(">IIBBBBB", body)
        elif kind == b"IDAT":
            idat += body
        elif kind == b"IEND":
            break
    width, height, depth, colour, _, _, interlace = header
    channels = {0: 1, 2: 3, 4: 2, 6: 4}.get(colour)
    if depth != 8 or channels is None or interlace != 0:
        raise ValueError("%s: unsupported PNG (depth %d, colour type %d, interlace %d)" %
                         (path, depth, colour, interlace))
    raw = zlib.decompress(idat)
    stride = width * channels
    rows, previous, at = [], bytearray(stride), 0
    for _ in range(height):
        kind = raw[at]
        line = bytearray(raw[at + 1:at + 1 + stride])
        at += 1 + stride
        for i in range(stride):
            left = line[i - channels] if i >= channels else 0
            up = previous[i]
            corner = previous[i - channels] if i >= channels else 0
            if kind == 1:
                line[i] = (line[i] + left) & 0xFF
            elif kind == 2:
                line[i] = (line[i] + up) & 0xFF
            elif kind == 3:
                line[i] = (line[i] + ((left + up) >> 1)) & 0xFF
            elif kind == 4:
                p = left + up - corner
                pa, pb, pc = abs(p - left), abs(p - up), abs(p - corner)
                predictor = left if pa <= pb and pa <= pc else (up if pb <= pc else corner)
                line[i] = (line[i] + predictor) & 0xFF
        previous = line
        if channels >= 3:
            rows.append([tuple(line[x * channels:x * channels + 3]) for x in range(width)])
        else:
            rows.append([(line[x * channels],) * 3 for x in range(width)])
    return width, height, rows


def snake_pixels(path):
    """The set of (x, y) whose colour is the snake's (within 2 per channel)."""
    _, _, rows = decode_png(path)
    found = set()
    for y, row in enumerate(rows):
        for x, c in enumerate(row):
            if abs(c[0] - SNAKE[0]) <= 2 and abs(c[1] - SNAKE[1]) <= 2 and abs(c[2] - SNAKE[2]) <= 2:
                found.add((x, y))
    return found


def run(command):
    result = subprocess.run(command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, timeout=120)
    if result.returncode != 0:
        raise RuntimeError("failed (%d): %s\n%s" % (result.returncode, " ".join(command),
                                                   result.stdout.decode(errors="replace")))
    return result.stdout.decode(errors="replace")


def screenshot(chromium, page, fragment, png, profile):
    run([chromium, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--user-data-dir=" + profile, "--screenshot=" + png, "--window-size=800,600",
         "--virtual-time-budget=2000", "file://" + os.path.abspath(page) + "#" + fragment])
    if not os.path.exists(png):
        raise RuntimeError("chromium wrote no screenshot " + png)


def main():
    if len(sys.argv) != 4:
        print(__doc__)
        return 1
    compctl, chromium, work = sys.argv[1:]
    os.makedirs(work, exist_ok=True)
    train = os.path.join(work, "train")
    run([compctl, "snake", "--episodes", "9", "--snake", '{"episode": {"control_steps": 20}}', "--seed", "3",
         "--quiet", "--out", train])
    page = os.path.join(work, "replay.html")
    run([compctl, "snake", "--play", os.path.join(train, "controller.json"), "--schedule", "straight:2,left:2",
         "--blend", "0.5", "--html", page, "--out", os.path.join(work, "schedule")])
    shots = []
    for i, fragment in enumerate(["t=0.5&pause", "t=3.5&pause"]):
        png = os.path.join(work, "shot%d.png" % i)
        if os.path.exists(png):
            os.remove(png)
        screenshot(chromium, page, fragment, png, tempfile.mkdtemp(prefix="compctl-chromium-"))
        shots.append(snake_pixels(png))
    counts = [len(s) for s in shots]
    moved = len(shots[0] ^ shots[1])
    print("snake pixels: %d and %d; pixels that changed: %d (screenshots in %s)" % (counts[0], counts[1], moved, work))
    if min(counts) < 100:
        print("FAIL: the snake is not drawn (fewer than 100 pixels of #d62728)")
        return 1
    if moved < 100:
        print("FAIL: the snake did not move between the screenshots")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
