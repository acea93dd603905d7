# Mitsuba 3.9.1 (scalar_rgb) conductor presets as RGB: eta and k per channel.
import os, mitsuba as mi
mi.set_variant('scalar_rgb')
d = os.path.join(os.path.dirname(mi.__file__), 'data', 'ior')
names = sorted({f.rsplit('.', 2)[0] for f in os.listdir(d) if f.endswith('.eta.spd')})
for n in names:
    try:
        p = mi.traverse(mi.load_dict({'type': 'conductor', 'material': n}))
    except Exception:
        continue
    e, k = p['eta.value'], p['k.value']
    print(f'    ("{n}", [{e[0]:.6}, {e[1]:.6}, {e[2]:.6}], [{k[0]:.6}, {k[1]:.6}, {k[2]:.6}]),')
