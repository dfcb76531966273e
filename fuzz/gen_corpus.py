#!/usr/bin/env python3
"""Writes the seed corpora of the fuzz targets into fuzz/corpus/<target>/ (deterministic).

protocol: one valid message of every type (from tests/protocol/malformed/generate.py's
          independent encoder), in both input modes of fuzz/protocol.cpp, plus the malformed
          files of tests/protocol/malformed/ as raw streams;
sequence: small valid range sequences (4 x 3 pixels) in fuzz/sequence.cpp's split format:
          with and without poses, lines/, a mask and intensity;
plan:     the default scanner with the uniform plan, patched plans and raw plans;
sweep:    small PCD (ascii, binary, binary_compressed), PLY (ascii, binary) and KITTI .bin
          files, behind fuzz/sweep.cpp's parser byte;
mcap:     small MCAP files (a PointCloud2 channel, chunks uncompressed, zstd and lz4 via the
          zstd and lz4 command-line tools, with and without a summary);
point_cloud: PointCloud2 messages in CDR (unorganised, organised with padding, odd fields).
Run: python3 fuzz/gen_corpus.py
"""
import glob
import os
import struct
import subprocess
import sys
import zlib

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, os.path.join(ROOT, 'tests', 'protocol', 'malformed'))
import generate as g  # noqa: E402


def out(target, name, data):
    d = os.path.join(HERE, 'corpus', target)
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, name), 'wb') as f:
        f.write(data)


def protocol():
    plan80 = g.plan(1, 7, 4, [0.5 - 0.01 * i for i in range(80)])
    msgs = {
        'sensor_hello': g.s('fovea-sim') + g.scanner() + struct.pack('<dBQQ', 4.0, 1, 0, 0),
        'controller_hello': g.s('fovea-node'),
        'frame_start': g.frame_start(1, 1, 0, 0.04, plan80, g.pose(1, 0.06, (1, 2, 0.5))),
        'sample_batch': g.batch(3, [g.sample(0.12 + 1e-6 * i, 2, 25 + i, 0.3, 0.1, 4.5, 0.4,
                                             0b011 if i else 0b111, 2) for i in range(3)] +
                                [g.sample(0.13, 2, 30, 0.3, 0.1, 0.0, 0.0, 0, -1)]),
        'frame_end': struct.pack('<QId', 3, 36000, 0.159),
        'mirror_plan': struct.pack('<Q', 5) + plan80,
        'plan_ack': struct.pack('<QQdd', 7, 5, 1.5, 60.0),
        'plan_rejected': struct.pack('<QQB', 7, 5, 2) + g.s('late: the slot had begun'),
        'controller_refused': g.s('already controlled'),
        'node_hello': g.s('fovea-node') + struct.pack('<B', 1) + g.scanner(),
        'subscribe': g.s('robot') + struct.pack('<B', 7),
        'range_frame': g.range_frame(rows=2, cols=3, flags=3, truth=[0, 170, 255, 0, 0, 255],
                                     missing=[0] * 6),
        'saliency': struct.pack('<QdII', 4, 0.3, 2, 2) + struct.pack('<2d', 0.2, 0.1) +
                    struct.pack('<4f', 0.0, 0.5, 1.0, 0.25),
        'region_of_interest': struct.pack('<QQQBBBI', 4, 7, 3, 0, 1, 1, 1) +
                              struct.pack('<dd', 0.2, -0.1),
        'user_input': struct.pack('<IB', 9, 1) + g.s('background') + struct.pack('<H', 1) +
                      g.s('attention.background.match_sigmas') + struct.pack('<d', 2.5),
        'user_input_roi': struct.pack('<IB', 10, 3) + struct.pack('<ddI', 0.2, -0.1, 20),
        'user_input_reply': struct.pack('<IB', 9, 1) + g.s('applies from the next uniform frame'),
        'input_in_force': g.input_state(3, 'background', 1, 1, 0.2, -0.1, 5, 12),
    }
    for name, payload in msgs.items():
        mtype = g.T[name.replace('_roi', '')]
        out('protocol', 'framed_' + name, b'\x00' + g.frame(mtype, payload))
        out('protocol', 'payload_' + name, b'\x01' + bytes([mtype]) + payload)
    # two messages back to back, with garbage between
    out('protocol', 'stream_pair', b'\x00' + g.frame(0x10, msgs['controller_hello']) + b'junk' +
        g.frame(0x04, msgs['frame_end']))
    for path in sorted(glob.glob(os.path.join(ROOT, 'tests', 'protocol', 'malformed', '*.bin'))):
        with open(path, 'rb') as f:
            data = f.read()
        if len(data) <= 4096:
            out('protocol', 'malformed_' + os.path.basename(path), b'\x00' + data)


def png(width, height, bits, values):
    raw = b''
    for r in range(height):
        raw += b'\x00'
        for c in range(width):
            v = values[r * width + c]
            raw += struct.pack('>H', v) if bits == 16 else bytes([v])

    def chunk(tag, body):
        return struct.pack('>I', len(body)) + tag + body + struct.pack('>I', zlib.crc32(tag + body))
    return (b'\x89PNG\r\n\x1a\n' + chunk(b'IHDR', struct.pack('>IIBBBBB', width, height, bits, 0, 0, 0, 0)) +
            chunk(b'IDAT', zlib.compress(raw)) + chunk(b'IEND', b''))


def sequence():
    sep = b'\n##\n'
    meta = (b'{"format": "range-sequence/1", "name": "fuzz", "width": 4, "height": 3, '
            b'"frames": %d, "frame_rate_hz": 25.0, "range_unit_m": 0.001, "max_range_m": 20.0, '
            b'"projection": {"type": "spherical", "fov_h_deg": 90.0, "fov_v_deg": 62.5, '
            b'"az_center_deg": 0.0, "el_center_deg": 0.0}, "camera_motion": "static"}')
    pinhole = (b'{"format": "range-sequence/1", "width": 4, "height": 3, "frames": 1, '
               b'"frame_rate_hz": 25.0, "range_unit_m": 0.001, "max_range_m": 20.0, '
               b'"projection": {"type": "pinhole", "fx": 2.0, "fy": 2.0, "cx": 1.5, "cy": 1.0}, '
               b'"camera_motion": "moving"}')
    rng = png(4, 3, 16, [1000 * (i + 1) for i in range(12)])
    mask = png(4, 3, 8, [0, 255, 170, 0] * 3)
    inten = png(4, 3, 8, [10 * i for i in range(12)])
    pose = b'0.0 1 2 0.5 0 0 0 1\n'
    lines = b'20\n0\n-20\n'
    out('sequence', 'minimal', sep.join([meta % 1, b'', b'', rng]))
    out('sequence', 'everything', sep.join([meta % 1, pose, lines, rng, mask, inten]))
    out('sequence', 'two_frames', sep.join([meta % 2, pose + b'0.04 1 2 0.5 0 0 0.6 0.8\n', b'', rng,
                                            b'', b'', rng]))
    out('sequence', 'pinhole', sep.join([pinhole, b'', b'', rng, mask]))


def plan():
    config = struct.pack('<9d', 90.0, 62.5, 1e6, 25.0, 1000.0, 0.1, 0.082, 0.0, 0.0)
    stepped = struct.pack('<9d', 90.0, 62.5, 1e6, 25.0, 1000.0, 0.1, 0.082, 2.0, 0.004)
    out('plan', 'uniform', config + b'\x01')
    out('plan', 'patched', config + b'\x01' + struct.pack('<Hd', 3, 0.2) + struct.pack('<Hd', 79, -0.6))
    out('plan', 'raw80', config + b'\x00' + b''.join(struct.pack('<d', 0.5 - 0.012 * i) for i in range(80)))
    out('plan', 'stepped', stepped + b'\x01' + struct.pack('<Hd', 10, 0.0))


def lzf_literals(raw):
    # LZF without back references: runs of up to 32 literals, each after a control byte L - 1.
    return b''.join(bytes([len(raw[i:i + 32]) - 1]) + raw[i:i + 32] for i in range(0, len(raw), 32))


def sweep():
    pts = [(1.5, -2.0, 0.25, 0.5), (10.0, 3.0, -1.0, 0.0), (-4.0, 0.5, 2.0, 0.99)]
    head = (b'VERSION 0.7\nFIELDS x y z intensity\nSIZE 4 4 4 4\nTYPE F F F F\nCOUNT 1 1 1 1\n'
            b'WIDTH 3\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 3\nDATA ')
    rec = b''.join(struct.pack('<4f', *p) for p in pts)
    soa = b''.join(struct.pack('<3f', *[p[f] for p in pts]) for f in range(4))
    ascii_rows = b''.join(b'%g %g %g %g\n' % p for p in pts)
    packed = lzf_literals(soa)
    out('sweep', 'pcd_ascii', b'\x00' + head + b'ascii\n' + ascii_rows)
    out('sweep', 'pcd_binary', b'\x00' + head + b'binary\n' + rec + bytes(16))
    out('sweep', 'pcd_compressed', b'\x00' + head + b'binary_compressed\n' +
        struct.pack('<II', len(packed), len(soa)) + packed)
    organised = head.replace(b'WIDTH 3\nHEIGHT 1', b'WIDTH 1\nHEIGHT 3')
    out('sweep', 'pcd_organised_nan', b'\x00' + organised + b'binary\n' + rec[:16] +
        struct.pack('<4f', float('nan'), float('nan'), float('nan'), 0.0) + rec[32:])
    ply = (b'ply\nformat %s 1.0\nelement vertex 3\nproperty float x\nproperty float y\n'
           b'property float z\nproperty uchar intensity\nend_header\n')
    out('sweep', 'ply_ascii', b'\x01' + ply % b'ascii' + b''.join(b'%g %g %g 7\n' % p[:3] for p in pts))
    out('sweep', 'ply_binary', b'\x01' + ply % b'binary_little_endian' +
        b''.join(struct.pack('<3fB', *p[:3], 7) for p in pts))
    out('sweep', 'kitti', b'\x02' + rec)


def cdr_str(text, at):
    """A CDR string at payload offset `at` (4-aligned): length with the NUL, bytes, NUL."""
    pad = b'\0' * ((4 - at % 4) % 4)
    return pad + struct.pack('<I', len(text) + 1) + text.encode() + b'\0'


def point_cloud2(fields, width, height, point_step, data):
    """sensor_msgs/msg/PointCloud2 in CDR: fields as (name, offset, datatype)."""
    body = bytearray(struct.pack('<iI', 7, 8))
    body += cdr_str('lidar', len(body))
    body += struct.pack('<III', height, width, len(fields))
    for name, offset, datatype in fields:
        body += cdr_str(name, len(body))
        body += struct.pack('<I', offset) + bytes([datatype])
        body += b'\0' * ((4 - len(body) % 4) % 4) + struct.pack('<I', 1)
    body += bytes([0])  # is_bigendian
    body += b'\0' * ((4 - len(body) % 4) % 4)
    body += struct.pack('<III', point_step, point_step * width, len(data)) + data + bytes([1])
    return b'\0\x01\0\0' + bytes(body)


def xyz_cloud(n):
    return point_cloud2([('x', 0, 7), ('y', 4, 7), ('z', 8, 7), ('intensity', 12, 7)], n, 1, 16,
                        b''.join(struct.pack('<4f', 1.0 + i, 0.5 * i, -0.25 * i, 0.1 * i) for i in range(n)))


def point_cloud():
    out('point_cloud', 'xyzi', xyz_cloud(3))
    organised = b''.join(struct.pack('<HxxdffI', r, 0.5, float(c), 3.0, 0) for r in range(2) for c in range(2))
    out('point_cloud', 'organised', point_cloud2([('ring', 0, 4), ('z', 4, 8), ('y', 12, 7), ('x', 16, 7)],
                                                 2, 2, 24, organised))


def record(opcode, body):
    return bytes([opcode]) + struct.pack('<Q', len(body)) + body


def mstr(text):
    return struct.pack('<I', len(text)) + text.encode()


MAGIC = b'\x89MCAP0\r\n'


def mcap_file(compression, summary):
    schema = record(3, struct.pack('<H', 1) + mstr('sensor_msgs/msg/PointCloud2') + mstr('ros2msg') + mstr('uint32 height'))
    channel = record(4, struct.pack('<HH', 0, 1) + mstr('/points') + mstr('cdr') + struct.pack('<I', 0))
    messages = b''.join(record(5, struct.pack('<HIQQ', 0, i, 100 + i, 100 + i) + xyz_cloud(2)) for i in range(3))
    plain = schema + channel + messages
    if compression:
        tool = ['zstd', '-q', '-c'] if compression == 'zstd' else ['lz4', '-q', '-c', '--content-size']
        packed = subprocess.run(tool, input=plain, capture_output=True, check=True).stdout
    else:
        packed = plain
    chunk = record(6, struct.pack('<QQQI', 100, 102, len(plain), zlib.crc32(plain)) + mstr(compression) +
                   struct.pack('<Q', len(packed)) + packed)
    head = MAGIC + record(1, mstr('ros2') + mstr('gen_corpus'))
    data = head + chunk
    data += record(15, struct.pack('<I', zlib.crc32(data)))
    if not summary:
        return data + record(2, struct.pack('<QQI', 0, 0, 0)) + MAGIC
    start = len(data)
    stats = record(11, struct.pack('<QHIIIIQQ', 3, 1, 1, 0, 0, 1, 100, 102) + struct.pack('<I', 10) + struct.pack('<HQ', 0, 3))
    summ = schema + channel + stats
    footer = record(2, struct.pack('<QQ', start, 0))
    return data + summ + footer + struct.pack('<I', zlib.crc32(summ + footer)) + MAGIC


def mcap():
    for compression in ['', 'zstd', 'lz4']:
        name = compression or 'none'
        out('mcap', name + '-summary', mcap_file(compression, True))
        out('mcap', name, mcap_file(compression, False))


if __name__ == '__main__':
    protocol()
    sequence()
    plan()
    sweep()
    mcap()
    point_cloud()
