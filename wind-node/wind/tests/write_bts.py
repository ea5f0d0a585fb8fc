#!/usr/bin/env python3
"""Independent TurbSim .bts writer for the hmc-wind tests (standard library only: struct, math, sys).

Written from the format description in the TurbSim user's guide (Jonkman, NREL, "Binary full-field files"),
not from the Rust code: int16 id, int32 NZ/NY/NTwr/NT, float32 dz/dy/dt/U_hub/z_hub/z_bottom, float32
slope/offset for u, v, w, int32 description length, description bytes, then for each time step the grid
(z outer, y, component fastest) followed by the tower points, as int16 = round(slope*v + offset),
little-endian. The scaling is TurbSim's: slope = 65535/(max-min), offset = -32768 - slope*min.

Usage: write_bts.py OUT.bts OUT.txt — writes the file and, in OUT.txt, the exact velocities (before
quantisation) in file order, one per line, plus the slopes on the first line.
"""
import math
import struct
import sys


def field(it, iz, iy, c, dt, dy, dz, z_bottom):
    t = it * dt
    y = -2.0 * dy + iy * dy
    z = z_bottom + iz * dz
    if c == 0:
        return 12.0 + 1.5 * math.sin(0.7 * t + 0.05 * y) + 0.01 * (z - 150.0)
    if c == 1:
        return 0.8 * math.cos(0.3 * t) - 0.02 * y
    return 0.4 * math.sin(1.1 * t + 0.1 * z)


def tower(it, i, c, dt):
    return [9.0 + math.sin(0.5 * it * dt + i), 0.1 * i, -0.2][c]


def main(out_bts, out_txt):
    nz, ny, ntwr, nt = 4, 5, 2, 60
    dz, dy, dt, u_hub, z_hub, z_bottom = 5.0, 8.0, 0.1, 12.0, 150.0, 142.5
    desc = b"written by write_bts.py (independent test writer)"
    values = []  # file order
    for it in range(nt):
        for iz in range(nz):
            for iy in range(ny):
                for c in range(3):
                    values.append((c, field(it, iz, iy, c, dt, dy, dz, z_bottom)))
        for i in range(ntwr):
            for c in range(3):
                values.append((c, tower(it, i, c, dt)))
    scal = []
    for c in range(3):
        vs = [v for cc, v in values if cc == c]
        lo, hi = min(vs), max(vs)
        slope = 65535.0 / (hi - lo)
        offset = -32768.0 - slope * lo
        # The file stores float32: quantise with the stored values, as a reader will decode with them.
        slope, offset = struct.unpack("<ff", struct.pack("<ff", slope, offset))
        scal.append((slope, offset))
    with open(out_bts, "wb") as f:
        f.write(struct.pack("<h4i", 7, nz, ny, ntwr, nt))
        f.write(struct.pack("<6f", dz, dy, dt, u_hub, z_hub, z_bottom))
        for slope, offset in scal:
            f.write(struct.pack("<2f", slope, offset))
        f.write(struct.pack("<i", len(desc)))
        f.write(desc)
        for c, v in values:
            slope, offset = scal[c]
            q = int(round(slope * v + offset))
            q = max(-32768, min(32767, q))
            f.write(struct.pack("<h", q))
    with open(out_txt, "w") as f:
        f.write(" ".join(repr(s) for s, _ in scal) + "\n")
        for _, v in values:
            f.write(repr(v) + "\n")


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    main(sys.argv[1], sys.argv[2])
