# Directional albedos of Mitsuba 3.9.1 BSDFs (scalar_rgb), by a midpoint rule over the
# hemisphere of Mitsuba's own eval (which includes the cosine). The numbers are embedded in
# crates/core/tests/integration/bsdfs.rs (albedos_match_mitsuba).
# Run: pip install mitsuba==3.9.1; python3 tools/mitsuba/bsdf_albedo.py
import math
import mitsuba as mi

mi.set_variant('scalar_rgb')


def albedo(d, wi, n=160):
    b = mi.load_dict(d)
    ctx = mi.BSDFContext()
    si = mi.SurfaceInteraction3f()
    si.wi = mi.Vector3f(wi)
    si.n = [0, 0, 1]
    si.sh_frame = mi.Frame3f(si.n)
    s = 0.0
    for i in range(n):
        t = (i + 0.5) / n
        z = 1 - t * t
        dz = 2 * t / n
        r = math.sqrt(max(0, 1 - z * z))
        for j in range(2 * n):
            phi = 2 * math.pi * (j + 0.5) / (2 * n)
            v = b.eval(ctx, si, mi.Vector3f(r * math.cos(phi), r * math.sin(phi), z))
            s += v[0] * dz * 2 * math.pi / (2 * n)
    return s


def nrm(v):
    length = math.sqrt(sum(x * x for x in v))
    return [x / length for x in v]


print('roughconductor none ggx 0.3',
      albedo({'type': 'roughconductor', 'distribution': 'ggx', 'alpha': 0.3, 'material': 'none'},
             nrm([0.2, 0.1, 0.97])))
for wo in [nrm([0.3, -0.2, 0.9]), nrm([-0.8, 0.3, 0.35]), nrm([0.1, 0.95, 0.12])]:
    print(wo, 'roughplastic white ggx 0.3 eta 1.5',
          albedo({'type': 'roughplastic', 'distribution': 'ggx', 'alpha': 0.3, 'int_ior': 1.5, 'ext_ior': 1.0,
                  'diffuse_reflectance': {'type': 'rgb', 'value': [1, 1, 1]}}, wo, 100))
