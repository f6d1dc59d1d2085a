#!/usr/bin/env python3
"""Checks that a PNG screenshot shows a rendered page, not a blank one: decodes it (8-bit RGB or
RGBA, as Chromium writes), and requires at least MIN_COLOURS distinct colours and at least
MIN_INK of the pixels differing from the most common (background) colour.
Usage: png_check.py FILE [MIN_COLOURS] [MIN_INK]  -> prints the figures, exit 1 when blank."""
import struct, sys, zlib
from collections import Counter

def pixels(path):
    data = open(path, "rb").read()
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        sys.exit(f"{path}: not a PNG")
    pos, idat, w = 8, b"", 0
    while pos < len(data):
        n, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + n]
        if kind == b"IHDR":
            w, h, depth, ctype = struct.unpack(">IIBB", body[:10])
            if depth != 8 or ctype not in (2, 6):
                sys.exit(f"{path}: colour type {ctype}, depth {depth} not handled")
            bpp = 3 if ctype == 2 else 4
        elif kind == b"IDAT":
            idat += body
        pos += 12 + n
    raw, stride, prev, out = zlib.decompress(idat), w * bpp, bytearray(w * bpp), []
    for y in range(h):
        f, line = raw[y * (stride + 1)], bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for i in range(stride):  # PNG filters (RFC 2083, 6)
            a = line[i - bpp] if i >= bpp else 0
            b, c = prev[i], prev[i - bpp] if i >= bpp else 0
            if f == 1: line[i] = (line[i] + a) & 255
            elif f == 2: line[i] = (line[i] + b) & 255
            elif f == 3: line[i] = (line[i] + (a + b) // 2) & 255
            elif f == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                line[i] = (line[i] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        out.extend(bytes(line[i:i + 3]) for i in range(0, stride, bpp * 4))  # every 4th pixel
        prev = line
    return w, h, out

w, h, px = pixels(sys.argv[1])
min_colours = int(sys.argv[2]) if len(sys.argv) > 2 else 16
min_ink = float(sys.argv[3]) if len(sys.argv) > 3 else 0.02
counts = Counter(px)
ink = 1 - counts.most_common(1)[0][1] / len(px)
print(f"{sys.argv[1]}: {w}x{h}, {len(counts)} colours, {100 * ink:.1f} % not background")
sys.exit(0 if len(counts) >= min_colours and ink >= min_ink else 1)
