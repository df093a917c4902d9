# Independent oracle for test/io/test_point_cloud_io.cpp: decodes PCD (binary / binary_compressed LZF) in pure
# Python and prints point count, finite count, first finite point, mean and first colour.
# Usage: python3 pcd_oracle.py /work/shared/data/pcl_object_recognition/*.pcd
import struct, sys, math
def lzf(data, n):
    out = bytearray(); i = 0
    while i < len(data):
        c = data[i]; i += 1
        if c < 32:
            out += data[i:i+c+1]; i += c+1
        else:
            l = c >> 5
            if l == 7: l += data[i]; i += 1
            ref = len(out) - ((c & 31) << 8) - data[i] - 1; i += 1
            for _ in range(l+2): out.append(out[ref]); ref += 1
    assert len(out) == n
    return bytes(out)
for fn in sys.argv[1:]:
    b = open(fn,'rb').read()
    pos = 0; hdr = {}
    while True:
        e = b.index(b'\n', pos); line = b[pos:e].decode().strip(); pos = e+1
        if line.startswith('#'): continue
        k, *v = line.split(); hdr[k] = v
        if k == 'DATA': break
    fields = hdr['FIELDS']; sizes = list(map(int, hdr['SIZE'])); n = int(hdr['POINTS'][0])
    ps = sum(sizes)
    if hdr['DATA'][0] == 'binary_compressed':
        cs, us = struct.unpack('<II', b[pos:pos+8]); raw = lzf(b[pos+8:pos+8+cs], us)
        cols = []; off = 0
        for s in sizes: cols.append(raw[off:off+n*s]); off += n*s
        get = lambda i, f: struct.unpack_from('<f', cols[f], i*4)[0]
        getu = lambda i, f: struct.unpack_from('<I', cols[f], i*4)[0]
    else:
        raw = b[pos:pos+n*ps]
        offs = [sum(sizes[:k]) for k in range(len(sizes))]
        get = lambda i, f: struct.unpack_from('<f', raw, i*ps+offs[f])[0]
        getu = lambda i, f: struct.unpack_from('<I', raw, i*ps+offs[f])[0]
    fin = [i for i in range(n) if all(math.isfinite(get(i, f)) for f in range(3))]
    sx = sum(get(i,0) for i in fin)/len(fin); sy = sum(get(i,1) for i in fin)/len(fin); sz = sum(get(i,2) for i in fin)/len(fin)
    extra = ''
    if 'rgba' in fields or 'rgb' in fields:
        f = fields.index('rgba') if 'rgba' in fields else fields.index('rgb')
        c = getu(fin[0], f); extra = 'rgb0=%d,%d,%d' % ((c>>16)&255, (c>>8)&255, c&255)
    print(fn.split('/')[-1], hdr['DATA'][0], n, len(fin), 'first', fin[0], [get(fin[0],k) for k in range(3)], 'mean %.9f %.9f %.9f' % (sx, sy, sz), extra)
