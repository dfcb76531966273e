#!/usr/bin/env python3
"""Writes the malformed (and a few valid) wire messages of this folder, from docs/protocol.md.

An implementation of the framing independent of the C++ codec: test_protocol decodes every
file, checks that each bad_*.bin is rejected with the code and reason listed in expected.tsv,
and that each valid_*.bin decodes to the values the test knows (so this script and the C++
encoder agree on the format). Run it from anywhere: python3 generate.py (it rewrites the folder's
*.bin files and expected.tsv; the output is deterministic).
"""
import math
import os
import struct
import zlib

HERE = os.path.dirname(os.path.abspath(__file__))
MAGIC = 0x41564F46
VERSION = 2
T = dict(sensor_hello=0x01, frame_start=0x02, sample_batch=0x03, frame_end=0x04,
         controller_hello=0x10, mirror_plan=0x11, plan_ack=0x12, plan_rejected=0x13,
         controller_refused=0x14, node_hello=0x20, subscribe=0x21, range_frame=0x22,
         saliency=0x23, region_of_interest=0x24, user_input=0x25, user_input_reply=0x26,
         input_in_force=0x27)


def header(mtype, length, crc, version=VERSION, flags=0, magic=MAGIC):
    h = struct.pack('<IBBHII', magic, version, mtype, flags, length, crc)
    return h + struct.pack('<I', zlib.crc32(h))


def frame(mtype, payload, **kw):
    return header(mtype, len(payload), zlib.crc32(payload), **kw) + payload


def s(text):
    b = text.encode()
    return struct.pack('<H', len(b)) + b


def scanner(fov_h=90.0, fov_v=62.5, rate=1e6, fps=25.0, mirror=1000.0, blank=0.1, optres=0.082,
            step=0.0, flyback=0.0):
    return struct.pack('<9d', fov_h, fov_v, rate, fps, mirror, blank, optres, step, flyback)


def plan(kind, seq, source, elevations, count=None):
    n = len(elevations) if count is None else count
    return (struct.pack('<BQqI', kind, seq, source, n) +
            b''.join(struct.pack('<d', e) for e in elevations))


def pose(present, t=0.0, xyz=(0, 0, 0), q=(0, 0, 0, 1)):
    if not present:
        return b'\x00'
    return b'\x01' + struct.pack('<8d', t, *xyz, *q)


def sample(t, line, index, az, el, rng, inten, flags, obj):
    return struct.pack('<dHHffffBh', t, line, index, az, el, rng, inten, flags, obj)


def batch(frame_no, samples, count=None):
    n = len(samples) if count is None else count
    return struct.pack('<QI', frame_no, n) + b''.join(samples)


def frame_start(frame_no, kind, fallback, start, p, odo, instant=0):
    return struct.pack('<QBBBd', frame_no, kind, fallback, instant, start) + p + odo


def input_state(iid=0, attention='background', heur=1, roi=0, top=0.0, bottom=0.0, left=0,
                since=0):
    return (struct.pack('<I', iid) + s(attention) +
            struct.pack('<BBddIQ', heur, roi, top, bottom, left, since))


def range_frame(rows=2, cols=3, valid=None, rng=None, complete=1, missing_count=0, flags=0,
                truth=None, missing=None, number=4, kind=0, declared_rows=None):
    cells = rows * cols
    valid = valid if valid is not None else [255] * cells
    rng = rng if rng is not None else [1.0 + 0.5 * i for i in range(cells)]
    p = struct.pack('<QQ', 0, 123456789)  # dropped_for_client, ready_ns
    p += struct.pack('<QBBdd', number, kind, 0, 0.16, 0.2)
    p += plan(0, 0, -1, [0.1 * (rows - i) for i in range(rows)])
    p += struct.pack('<BQ', complete, missing_count)
    p += pose(0)
    p += input_state()
    p += struct.pack('<IIB', declared_rows if declared_rows is not None else rows, cols, flags)
    p += b''.join(struct.pack('<d', 0.3 - 0.1 * i) for i in range(rows))
    p += b''.join(struct.pack('<d', 0.5 - 0.25 * i) for i in range(cols))
    p += b''.join(struct.pack('<f', x) for x in rng)
    p += b''.join(struct.pack('<f', 0.5) for _ in range(cells))
    p += bytes(valid)
    if truth is not None:
        p += bytes(truth)
    if missing is not None:
        p += bytes(missing)
    return p


def main():
    files = {}   # name -> bytes
    expect = []  # (name, code, reason substring)

    def bad(name, data, code, reason):
        files[name] = data
        expect.append((name, code, reason))

    uniform = [math.radians(31.25 - (i + 0.5) * 62.5 / 80) for i in range(80)]
    good_samples = [sample(1.0 + i * 1e-6, 2, 25 + i, 0.5 - 0.01 * i, 0.2, 3.0 + i, 0.25, 1 | 2, 7)
                    for i in range(3)]

    # --- valid messages (the C++ test checks their decoded values) ---
    files['valid_sample_batch.bin'] = frame(T['sample_batch'], batch(5, good_samples))
    files['valid_frame_start.bin'] = frame(
        T['frame_start'], frame_start(3, 1, 0, 0.12, plan(1, 9, 0, uniform),
                                      pose(1, 0.14, (1.0, 2.0, 0.5), (0, 0, 0.6, 0.8)),
                                      instant=1))
    files['valid_user_input.bin'] = frame(
        T['user_input'], struct.pack('<IB', 7, 3) + struct.pack('<ddI', 0.2, -0.1, 12))
    files['valid_range_frame.bin'] = frame(T['range_frame'], range_frame())

    # --- framing ---
    ok = frame(T['frame_end'], struct.pack('<QId', 3, 36000, 0.16))
    bad('bad_truncated_header.bin', ok[:10], 'truncated', 'header: 10 bytes')
    bad('bad_magic.bin', b'FOVB' + ok[4:], 'bad_magic', 'no magic')
    corrupt = bytearray(ok)
    corrupt[9] ^= 0x01  # length byte changed, header CRC not updated
    bad('bad_header_crc.bin', bytes(corrupt), 'bad_header_crc', 'header CRC mismatch')
    bad('bad_version.bin', frame(T['frame_end'], ok[20:], version=VERSION + 1),
        'unsupported_version', 'version %d' % (VERSION + 1))
    bad('bad_unknown_type.bin', frame(0x7F, ok[20:]), 'unknown_type', 'unknown type 127')
    bad('bad_flags.bin', frame(T['frame_end'], ok[20:], flags=4), 'bad_flags', 'flags = 4')
    bad('bad_oversized_sample_batch.bin', header(T['sample_batch'], 3_000_000, 0),
        'oversized', 'sample_batch payload of 3000000 bytes exceeds the limit')
    bad('bad_oversized_control.bin', header(T['mirror_plan'], 2_000_000, 0), 'oversized',
        'mirror_plan payload of 2000000 bytes')
    corrupt = bytearray(ok)
    corrupt[25] ^= 0x10
    bad('bad_payload_crc.bin', bytes(corrupt), 'bad_payload_crc', 'payload CRC mismatch')
    bad('bad_truncated_frame.bin', ok[:-3], 'truncated', 'frame_end: frame of 40 bytes, given 37')
    bad('bad_trailing_frame.bin', ok + b'\x00', 'trailing_bytes', 'frame of 40 bytes, given 41')

    # --- sample batches ---
    bad('bad_batch_count_short.bin', frame(T['sample_batch'], batch(5, good_samples[:2], 3)),
        'truncated', 'count 3 needs 93 sample bytes, payload has 62')
    bad('bad_batch_trailing.bin', frame(T['sample_batch'], batch(5, good_samples, 2)),
        'trailing_bytes', 'count 2 needs 62 sample bytes, payload has 93')
    bad('bad_batch_count_limit.bin', frame(T['sample_batch'], batch(5, good_samples, 70000)),
        'limit_exceeded', 'count = 70000 exceeds the limit 65536')
    bad('bad_sample_negative_range.bin', frame(T['sample_batch'], batch(5, [
        good_samples[0], sample(1.0, 2, 26, 0.4, 0.2, -1.0, 0.25, 1, 7)])),
        'bad_field', 'sample 1: valid sample without a finite positive range')
    bad('bad_sample_nan_time.bin', frame(T['sample_batch'], batch(5, [
        sample(float('nan'), 2, 26, 0.4, 0.2, 1.0, 0.25, 1, 7)])),
        'bad_field', 'sample 0: time_s is not finite')
    bad('bad_sample_flags.bin', frame(T['sample_batch'], batch(5, [
        sample(1.0, 2, 26, 0.4, 0.2, 1.0, 0.25, 0x11, 7)])),
        'bad_field', 'sample 0: unknown flag bits')
    bad('bad_sample_invalid_with_range.bin', frame(T['sample_batch'], batch(5, [
        sample(1.0, 2, 26, 0.4, 0.2, 2.0, 0.0, 0, -1)])),
        'bad_field', 'invalid sample with nonzero range')
    bad('bad_sample_intensity.bin', frame(T['sample_batch'], batch(5, [
        sample(1.0, 2, 26, 0.4, 0.2, 2.0, 1.5, 1, -1)])),
        'bad_field', 'intensity outside [0, 1]')
    bad('bad_sample_truth_object.bin', frame(T['sample_batch'], batch(5, [
        sample(1.0, 2, 26, 0.4, 0.2, 2.0, 0.5, 1, -2)])),
        'bad_field', 'truth_object below -1')

    # --- frame start, plans, poses ---
    bad('bad_frame_start_kind.bin', frame(T['frame_start'], frame_start(
        3, 0, 0, 0.12, plan(0, 0, -1, uniform), pose(0))),
        'bad_field', 'kind uniform of frame 3: even frames are uniform, odd zoomed')
    bad('bad_frame_start_bool.bin', frame(T['frame_start'], frame_start(
        3, 1, 2, 0.12, plan(0, 0, -1, uniform), pose(0))),
        'bad_field', 'plan_fallback = 2: must be 0 or 1')
    bad('bad_frame_start_instant_bool.bin', frame(T['frame_start'], frame_start(
        3, 1, 0, 0.12, plan(0, 0, -1, uniform), pose(0), instant=3)),
        'bad_field', 'instant = 3: must be 0 or 1')
    bad('bad_frame_start_fallback_uniform.bin', frame(T['frame_start'], frame_start(
        2, 0, 1, 0.08, plan(0, 0, -1, uniform), pose(0))),
        'bad_field', 'plan_fallback set on a uniform slot')
    bad('bad_frame_start_inf_time.bin', frame(T['frame_start'], frame_start(
        2, 0, 0, float('inf'), plan(0, 0, -1, uniform), pose(0))),
        'bad_field', 'start_time_s is not finite')
    bad('bad_pose_quaternion.bin', frame(T['frame_start'], frame_start(
        2, 0, 0, 0.08, plan(0, 0, -1, uniform), pose(1, 0.1, (0, 0, 0), (0, 0, 0, 2)))),
        'bad_field', 'odometry: quaternion norm 2')
    bad('bad_pose_flag.bin', frame(T['frame_start'], frame_start(
        2, 0, 0, 0.08, plan(0, 0, -1, uniform), b'\x05')),
        'bad_field', 'odometry = 5: must be 0 or 1')
    elev = list(uniform)
    elev[2] = float('nan')
    bad('bad_plan_nan.bin', frame(T['mirror_plan'], struct.pack('<Q', 3) + plan(1, 1, 0, elev)),
        'bad_field', 'plan.elevation_rad[2] is not finite')
    bad('bad_plan_kind.bin', frame(T['mirror_plan'], struct.pack('<Q', 3) + plan(2, 1, 0, uniform)),
        'bad_field', 'plan.kind = 2')
    bad('bad_plan_lines_limit.bin',
        frame(T['mirror_plan'], struct.pack('<Q', 3) + plan(1, 1, 0, uniform[:4], 70000)),
        'limit_exceeded', 'plan.lines = 70000 exceeds the limit 65535')
    bad('bad_plan_lines_short.bin',
        frame(T['mirror_plan'], struct.pack('<Q', 3) + plan(1, 1, 0, uniform[:10], 80)),
        'truncated', 'plan.elevation_rad: 80 elements need 640 bytes, 80 left')
    bad('bad_plan_source.bin', frame(T['mirror_plan'], struct.pack('<Q', 3) + plan(1, 1, -5, uniform)),
        'bad_field', 'plan.source_uniform_frame = -5: must be >= -1')
    bad('bad_plan_trailing.bin',
        frame(T['mirror_plan'], struct.pack('<Q', 3) + plan(1, 1, 0, uniform) + b'\x01\x02'),
        'trailing_bytes', '2 bytes after the last field')

    # --- hellos, strings, control ---
    bad('bad_sensor_hello_scanner.bin', frame(T['sensor_hello'], s('sim') + scanner(fov_h=-3.0) +
                                              struct.pack('<dBQQ', 1.0, 1, 0, 0)),
        'bad_field', 'scanner: scanner.fov_h_deg')
    bad('bad_sensor_hello_speed.bin', frame(T['sensor_hello'], s('sim') + scanner() +
                                            struct.pack('<dBQQ', 0.0, 1, 0, 0)),
        'bad_field', 'speed = 0')
    bad('bad_sensor_hello_lines.bin', frame(T['sensor_hello'], s('sim') + scanner(fps=0.01) +
                                            struct.pack('<dBQQ', 1.0, 1, 0, 0)),
        'limit_exceeded', 'lines per frame exceed the limit 65535')
    bad('bad_string_limit.bin', frame(T['controller_hello'], struct.pack('<H', 2000) + b'x' * 2000),
        'limit_exceeded', 'node_name: string of 2000 bytes exceeds 1024')
    bad('bad_string_short.bin', frame(T['controller_hello'], struct.pack('<H', 10) + b'node'),
        'truncated', 'a field needs 10 bytes at offset 2')
    bad('bad_subscribe_streams.bin', frame(T['subscribe'], s('robot') + b'\x08'),
        'bad_field', 'streams = 8: only bits 0..2 are defined')
    bad('bad_user_input_id.bin', frame(T['user_input'], struct.pack('<IB', 0, 4)),
        'bad_field', 'request_id must be > 0')
    bad('bad_user_input_kind.bin', frame(T['user_input'], struct.pack('<IB', 1, 9)),
        'bad_field', 'kind = 9: must be 1..4')
    bad('bad_user_input_band.bin',
        frame(T['user_input'], struct.pack('<IB', 1, 3) + struct.pack('<ddI', -0.1, 0.2, 0)),
        'bad_field', 'band: top_rad must be above bottom_rad')
    bad('bad_user_input_empty_algorithm.bin',
        frame(T['user_input'], struct.pack('<IB', 1, 1) + s('') + struct.pack('<H', 0)),
        'bad_field', 'algorithm is empty')
    bad('bad_user_input_parameter.bin',
        frame(T['user_input'], struct.pack('<IB', 1, 1) + s('background') + struct.pack('<H', 1) +
              s('attention.background.match_sigmas') + struct.pack('<d', float('inf'))),
        'bad_field', 'parameter value is not finite')
    bad('bad_plan_rejected_code.bin',
        frame(T['plan_rejected'], struct.pack('<QQB', 1, 3, 0) + s('x')),
        'bad_field', 'code = 0: must be 1..5')
    bad('bad_plan_ack_nan.bin',
        frame(T['plan_ack'], struct.pack('<QQdd', 1, 3, float('nan'), 1.0)),
        'bad_field', 'latency_ms is not finite')
    bad('bad_frame_end_inf.bin', frame(T['frame_end'], struct.pack('<QId', 3, 1, float('-inf'))),
        'bad_field', 'end_time_s is not finite')
    bad('bad_roi_inverted.bin', frame(T['region_of_interest'], struct.pack(
        '<QQQBBBI', 2, 5, 3, 0, 1, 1, 1) + struct.pack('<dd', -0.2, 0.1)),
        'bad_field', 'region 0: top_rad below bottom_rad')
    bad('bad_roi_source.bin', frame(T['region_of_interest'], struct.pack(
        '<QQQBBBI', 2, 5, 3, 7, 1, 1, 0)), 'bad_field', 'source = 7')
    bad('bad_input_in_force_roi.bin', frame(T['input_in_force'], input_state(
        3, 'background', 1, 1, -0.2, 0.1, 0, 4)),
        'bad_field', 'input.roi: top_rad must be above bottom_rad')

    # --- frames and saliency maps toward the robot ---
    bad('bad_range_frame_valid.bin', frame(T['range_frame'], range_frame(valid=[255, 7, 255, 0, 255, 255],
                                                                        rng=[1, 1, 1, 0, 1, 1])),
        'bad_field', 'cell (0, 1): valid must be 0 or 255')
    bad('bad_range_frame_invalid_range.bin', frame(T['range_frame'], range_frame(
        valid=[255, 255, 255, 0, 255, 255], rng=[1, 1, 1, 2.5, 1, 1])),
        'bad_field', 'cell (1, 0): invalid cell with a nonzero range')
    bad('bad_range_frame_complete_missing.bin', frame(T['range_frame'], range_frame(
        complete=1, missing_count=2)), 'bad_field', 'a complete frame with missing samples')
    bad('bad_range_frame_missing_count.bin', frame(T['range_frame'], range_frame(
        complete=0, missing_count=3, flags=2, missing=[255, 0, 0, 0, 0, 0],
        valid=[0, 255, 255, 255, 255, 255], rng=[0, 1, 1, 1, 1, 1])),
        'bad_field', 'missing_samples = 3 but the mask marks 1 cells')
    bad('bad_range_frame_truth.bin', frame(T['range_frame'], range_frame(
        flags=1, truth=[0, 255, 170, 9, 0, 0])), 'bad_field', 'cell (1, 0): truth must be 0, 170 or 255')
    bad('bad_range_frame_grid_limit.bin', frame(T['range_frame'], range_frame(declared_rows=70000)),
        'limit_exceeded', 'grid 70000 x 3 exceeds the limits')
    bad('bad_range_frame_short.bin', frame(T['range_frame'], range_frame()[:-4]),
        'truncated', 'grid 2 x 3 needs 94 image bytes, payload has 90')
    bad('bad_range_frame_kind.bin', frame(T['range_frame'], range_frame(number=5, kind=0)),
        'bad_field', 'kind uniform of frame 5')
    sal = (struct.pack('<QdII', 2, 1.5, 2, 2) + struct.pack('<2d', 0.2, 0.1) +
           struct.pack('<4f', 0.0, 0.5, 1.5, 1.0))
    bad('bad_saliency_range.bin', frame(T['saliency'], sal), 'bad_field',
        'saliency (1, 0) outside [0, 1]')
    bad('bad_saliency_empty.bin', frame(T['saliency'], struct.pack('<QdII', 2, 1.5, 0, 4)),
        'bad_field', 'saliency: empty grid 0 x 4')

    for name in os.listdir(HERE):
        if name.endswith('.bin'):
            os.remove(os.path.join(HERE, name))
    for name, data in sorted(files.items()):
        with open(os.path.join(HERE, name), 'wb') as f:
            f.write(data)
    with open(os.path.join(HERE, 'expected.tsv'), 'w') as f:
        f.write('# file\tcode\treason substring (written by generate.py)\n')
        for name, code, reason in expect:
            f.write(f'{name}\t{code}\t{reason}\n')
    print(f'wrote {len(files)} files ({len(expect)} malformed)')


if __name__ == '__main__':
    main()
