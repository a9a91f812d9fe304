#!/usr/bin/python3
"""Hamming distance of CRC polynomials at a data length: why the checked downlink uses CRC-7/UMTS.

A CRC with generator g(x) of degree r misses an error pattern e(x) of the n = k + r codeword bits
exactly when g divides e, i.e. when the syndromes x^i mod g of the flipped positions XOR to zero.
The Hamming distance (HD) is the smallest weight of such a pattern: every error of fewer bits is
detected. This tool finds it by the syndromes (weight 2: two equal syndromes; 3: a pair's XOR
equal to a third; 4: two disjoint pairs with equal XOR), reports HD 2, 3, 4 or ">= 5", and for
HD <= 4 the number of undetected patterns of that weight (fewer is better at the same HD).

Init value, final XOR and bit reflection do not change the HD of a fixed-length message.

Examples (docs/telemetry.md, "The checked downlink"):
  tools/crc_hamming.py --width 7 --bits 21          every 7-bit polynomial at one frame's payload
  tools/crc_hamming.py --width 7 --bits 21 --poly 0x45 --lengths 8:64
  tools/crc_hamming.py --width 8 --bits 420 --poly 0x07 --poly 0xD5   a CRC-8 over a whole pack
  tools/crc_hamming.py --width 16 --bits 420 --poly 0x1021            CRC-16 (MAVLink's) over a pack
Polynomials are written without their x^r term (0x45 = x^7 + x^6 + x^2 + 1).
"""
import argparse
import sys
from collections import Counter

NAMES = {  # catalogued CRCs (reveng catalogue) by (width, poly)
    (7, 0x09): "CRC-7/MMC",
    (7, 0x45): "CRC-7/UMTS",
    (7, 0x4F): "CRC-7/ROHC",
    (8, 0x07): "CRC-8/SMBUS",
    (8, 0x2F): "CRC-8/AUTOSAR",
    (8, 0x31): "CRC-8/MAXIM",
    (8, 0x9B): "CRC-8/WCDMA",
    (8, 0xD5): "CRC-8/DVB-S2 (CRSF)",
    (16, 0x1021): "CRC-16/MCRF4XX (MAVLink; CCITT poly)",
    (16, 0x8005): "CRC-16/ARC",
}


def syndromes(width, poly, n):
    g = (1 << width) | poly
    s, v = [], 1
    for _ in range(n):
        s.append(v)
        v <<= 1
        if v >> width & 1:
            v ^= g
    return s


def hamming_distance(width, poly, k):
    """(HD, number of undetected patterns of weight HD) for k data bits; HD 5 means '>= 5'."""
    if poly & 1 == 0:
        return 1, 0  # g(0) = 0: a multiple of x, not a CRC
    n = k + width
    s = syndromes(width, poly, n)
    w2 = sum(m * (m - 1) // 2 for m in Counter(s).values())
    if w2:
        return 2, w2
    where = {v: i for i, v in enumerate(s)}
    w3 = 0
    pairs = Counter()
    for i in range(n):
        for j in range(i + 1, n):
            x = s[i] ^ s[j]
            pairs[x] += 1
            if where.get(x, -1) > j:
                w3 += 1
    if w3:
        return 3, w3
    # With no weight 2 or 3, equal pair XORs come from disjoint pairs; each 4-set splits 3 ways.
    w4 = sum(m * (m - 1) // 2 for m in pairs.values()) // 3
    if w4:
        return 4, w4
    return 5, 0


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--width", type=int, default=7)
    ap.add_argument("--bits", type=int, default=21, help="data bits covered by the check")
    ap.add_argument("--poly", action="append", type=lambda v: int(v, 0), help="polynomial(s); default all")
    ap.add_argument("--lengths", help="A:B: also the HD at every data length A..B (with --poly)")
    ap.add_argument("--top", type=int, default=12, help="rows to print when listing every polynomial")
    a = ap.parse_args()
    if a.poly is None:
        if a.width > 12:
            sys.exit("crc_hamming: give --poly for widths above 12")
        polys = [p for p in range(1 << a.width) if p & 1]
    else:
        polys = a.poly
    rows = []
    for p in polys:
        hd, count = hamming_distance(a.width, p, a.bits)
        rows.append((-hd, count, p, hd))
    rows.sort()
    print(f"width {a.width}, {a.bits} data bits ({a.bits + a.width}-bit codeword): {len(polys)} polynomial(s)")
    print("| poly | name | HD | undetected patterns of weight HD |")
    print("| --- | --- | --- | --- |")
    shown = rows if a.poly is not None else rows[: a.top]
    named = [r for r in rows if (a.width, r[2]) in NAMES and r not in shown] if a.poly is None else []
    for _, count, p, hd in shown + named:
        hd_text = ">= 5" if hd == 5 else str(hd)
        print(f"| 0x{p:0{(a.width + 3) // 4}X} | {NAMES.get((a.width, p), '')} | {hd_text} | {count if hd < 5 else ''} |")
    if a.lengths and a.poly is not None:
        lo, hi = (int(v) for v in a.lengths.split(":"))
        for p in a.poly:
            spans, start, prev = [], lo, None
            for k in range(lo, hi + 1):
                hd = hamming_distance(a.width, p, k)[0]
                if prev is not None and hd != prev:
                    spans.append((start, k - 1, prev))
                    start = k
                prev = hd
            spans.append((start, hi, prev))
            text = ", ".join(f"HD {'>= 5' if h == 5 else h} for {s}..{e} bits" for s, e, h in spans)
            print(f"0x{p:X}: {text}")


if __name__ == "__main__":
    main()
