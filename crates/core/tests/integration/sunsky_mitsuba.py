#!/usr/bin/env python3
"""Prints the Mitsuba 3.9.1 numbers embedded in sunsky.rs (the integration test):
    pip install mitsuba==3.9.1 && python3 crates/core/tests/integration/sunsky_mitsuba.py
Variant scalar_rgb. Each case is a sunsky emitter; each row a world direction `d` looked
along (si.wi = -d) and the RGB that `emitter.eval` returns."""
import math
import mitsuba as mi

mi.set_variant('scalar_rgb')

M_BATH = [[0, -1, 0, 0], [0, 0, 1, 0], [1, 0, 0, 0], [0, 0, 0, 1]]


def sun_dir(elev_deg, az_rad):
    e = math.radians(elev_deg)
    return [math.cos(e) * math.cos(az_rad), math.cos(e) * math.sin(az_rad), math.sin(e)]


CASES = [
    # name, dict
    ('t3_a03_e30', {'sun_direction': sun_dir(30, 0.7)}),
    ('t2_a015_e1p7', {'sun_direction': sun_dir(1.7, -2.0), 'turbidity': 2.0, 'albedo': 0.15}),
    ('t7p3_a08_e60_ap2', {'sun_direction': sun_dir(60, 2.5), 'turbidity': 7.3, 'albedo': 0.8,
                          'sun_aperture': 2.0, 'sun_scale': 0.5, 'sky_scale': 3.0}),
    ('t10_rgb_e85', {'sun_direction': sun_dir(85, 1.0), 'turbidity': 10.0,
                     'albedo': {'type': 'rgb', 'value': [0.1, 0.5, 0.9]}}),
    ('t1_e8', {'sun_direction': sun_dir(8, 3.0), 'turbidity': 1.0, 'albedo': 0.0}),
    ('bathroom', {'year': 2019, 'month': 9, 'day': 20, 'hour': 17.0, 'minute': 30.0, 'second': 0.0,
                  'albedo': 0.15, 'sun_scale': 8.0, 'sky_scale': 8.0,
                  'to_world': mi.ScalarTransform4f(M_BATH)}),
]


def directions(sd):
    """A fixed spread of directions, the sun's centre and a point near it."""
    out = []
    for k in range(10):
        z = -0.2 + 1.2 * (k + 0.5) / 10
        phi = 2.3999632 * k
        r = math.sqrt(max(0.0, 1 - z * z))
        out.append([r * math.cos(phi), r * math.sin(phi), z])
    out.append(list(sd))
    # About 2 degrees from the sun's centre, toward the zenith: the circumsolar glow.
    near = [sd[0], sd[1], sd[2] + 0.035]
    n = math.sqrt(sum(x * x for x in near))
    out.append([x / n for x in near])
    return out


def rust(v):
    return '[' + ', '.join('%.9e' % x for x in v) + ']'


for name, props in CASES:
    em = mi.load_dict(dict({'type': 'sunsky'}, **props))
    p = mi.traverse(em)
    sd = list(p['sun_direction'])
    print('// %s: sun_direction (world) = %s' % (name, rust(sd)))
    dirs = directions(sd)
    if name == 'bathroom':
        # Mitsuba's local frame here is Z-up; pass the world directions through to_world.
        m = [row[:3] for row in M_BATH[:3]]
        local = [[sum(m[i][j] * d[j] for j in range(3)) for i in range(3)] for d in dirs[:-2]]
        near = [sd[0], sd[1] + 0.035, sd[2]]
        n = math.sqrt(sum(x * x for x in near))
        dirs = local + [sd, [x / n for x in near]]
    for d in dirs:
        si = mi.SurfaceInteraction3f()
        si.wi = -mi.ScalarVector3f(d)
        print('(%s, %s),' % (rust(d), rust(list(em.eval(si)))))
# Solar positions for other times and places (local frame, identity to_world).
for t in [dict(), dict(hour=9.25), dict(latitude=-33.9, longitude=18.4, timezone=2, month=12, day=21, hour=12.0),
          dict(latitude=64.1, longitude=-21.9, timezone=0, year=2024, month=3, day=1, hour=10.0, minute=42.0, second=7.0)]:
    em = mi.load_dict(dict({'type': 'sunsky'}, **t))
    print('solar %s -> %s' % (t, rust(list(mi.traverse(em)['sun_direction']))))
