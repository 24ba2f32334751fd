"""The small PNG codec of the shell tests: test images written chunk by
chunk (so a test can make files libpng would never write), and epirect's
own 8-bit RGB output read back as gray. Standard library only."""
import struct
import zlib


def chunk(kind, data):
    """One PNG chunk: length, type, data, CRC."""
    crc = zlib.crc32(kind + data) & 0xffffffff
    return struct.pack('>I', len(data)) + kind + data + struct.pack('>I', crc)


def ihdr(w, h, depth=8, ctype=0, interlace=0):
    """The data of an IHDR chunk."""
    return struct.pack('>IIBBBBB', w, h, depth, ctype, 0, 0, interlace)


def write(path, header, rows, extra=b''):
    """A PNG of filter-0 rows (bytes each) after the IHDR data header;
    extra: chunks placed before IDAT."""
    raw = b''.join(b'\x00' + r for r in rows)
    with open(path, 'wb') as f:
        f.write(b'\x89PNG\r\n\x1a\n' + chunk(b'IHDR', header) + extra +
                chunk(b'IDAT', zlib.compress(raw)) + chunk(b'IEND', b''))


def _unfilter(raw, h, stride, bpp):
    rows, prev = [], bytearray(stride)
    for y in range(h):
        base = y * (stride + 1)
        f, line = raw[base], bytearray(raw[base + 1:base + 1 + stride])
        for i in range(stride):
            a = line[i - bpp] if i >= bpp else 0
            c = prev[i - bpp] if i >= bpp else 0
            b = prev[i]
            p = a + b - c
            paeth = a if abs(p - a) <= abs(p - b) and abs(p - a) <= abs(p - c) \
                else b if abs(p - b) <= abs(p - c) else c
            line[i] = (line[i] + [0, a, b, (a + b) // 2, paeth][f]) & 255
        rows.append(line)
        prev = line
    return rows


def read_rgb_as_gray(path):
    """Rows of (R+G+B)/3 of an 8-bit RGB, non-interlaced PNG (what epirect
    writes for an RGB input)."""
    b = open(path, 'rb').read()
    pos, idat, w, h = 8, b'', 0, 0
    while pos < len(b):
        n, kind = struct.unpack('>I4s', b[pos:pos + 8])
        if kind == b'IHDR':
            w, h, depth, ctype = struct.unpack('>IIBB', b[pos + 8:pos + 18])
            assert depth == 8 and ctype == 2
        if kind == b'IDAT':
            idat += b[pos + 8:pos + 8 + n]
        pos += 12 + n
    rows = _unfilter(zlib.decompress(idat), h, 3 * w, 3)
    return [[sum(r[3 * x:3 * x + 3]) / 3 for x in range(w)] for r in rows]
