#!/usr/bin/env python3
"""Writes sunsky_rgb.bin, the RGB tables Parallax's `sunsky` emitter needs, from Mitsuba 3.9.1's
copy of the Hosek-Wilkie datasets (3-clause BSD, see LICENSE here).

    pip install mitsuba==3.9.1 && python3 make_tables.py

Layout: little-endian f32, no header, three arrays in C order:
  sky_params [turbidity 10][albedo 2][control point 6][channel 3][param 9]  (sky_params_rgb)
  sky_rad    [turbidity 10][albedo 2][control point 6][channel 3]           (sky_rad_rgb)
  sun_rgb    [turbidity 10][elevation 30][channel 3]
sky_params and sky_rad are copied from the dataset (f64 -> f32, as Mitsuba loads them).
sun_rgb is the sun-disk radiance Mitsuba's scalar_rgb sunsky returns (sun_scale 1, sky_scale 0,
default 0.5358 deg aperture, complex_sun off) for integer turbidity t = 1..10 and solar
elevation 2 + 3k degrees, k = 0..29: the grid of its `sun_irradiance` table, whose spectral
values Mitsuba projects linearly to RGB, so interpolating these RGB values is equivalent.
"""
import math, os, struct
import mitsuba as mi

mi.set_variant('scalar_rgb')
HERE = os.path.dirname(os.path.abspath(__file__))
DATA = os.path.join(os.path.dirname(mi.__file__), 'data', 'sunsky', 'sunsky_datasets.bin')


def fields(path):
    """Parses Mitsuba's TensorFile header: name -> (dtype, offset, shape)."""
    with open(path, 'rb') as f:
        raw = f.read()
    assert raw[:12] == b'tensor_file\0', 'not a Mitsuba tensor file'
    pos = 12 + 2  # magic, version
    (n,) = struct.unpack_from('<I', raw, pos); pos += 4
    out = {}
    for _ in range(n):
        (ln,) = struct.unpack_from('<H', raw, pos); pos += 2
        name = raw[pos:pos + ln].decode(); pos += ln
        (ndim,) = struct.unpack_from('<H', raw, pos); pos += 2
        (dtype,) = struct.unpack_from('<B', raw, pos); pos += 1
        (off,) = struct.unpack_from('<Q', raw, pos); pos += 8
        shape = struct.unpack_from('<%dQ' % ndim, raw, pos); pos += 8 * ndim
        out[name] = (dtype, off, shape)
    return raw, out


raw, f = fields(DATA)


def f64_array(name, shape):
    _, off, sh = f[name]
    assert tuple(sh) == shape, (name, sh)
    count = math.prod(shape)
    return list(struct.unpack_from('<%dd' % count, raw, off))


sky_params = f64_array('sky_params_rgb', (10, 2, 6, 3, 9))
sky_rad = f64_array('sky_rad_rgb', (10, 2, 6, 3))

sun = []
for t in range(1, 11):
    for k in range(30):
        e = math.radians(2 + 3 * k)
        d = [math.cos(e), 0.0, math.sin(e)]
        em = mi.load_dict({'type': 'sunsky', 'sun_direction': d, 'turbidity': float(t),
                           'sun_scale': 1.0, 'sky_scale': 0.0})
        si = mi.SurfaceInteraction3f()
        si.wi = -mi.ScalarVector3f(d)
        sun += list(em.eval(si))

with open(os.path.join(HERE, 'sunsky_rgb.bin'), 'wb') as out:
    for arr in (sky_params, sky_rad, sun):
        out.write(struct.pack('<%df' % len(arr), *arr))
print('wrote', len(sky_params) + len(sky_rad) + len(sun), 'floats')
