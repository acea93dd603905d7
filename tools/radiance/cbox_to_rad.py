#!/usr/bin/env python3
"""Convert the Mitsuba 3 Cornell box (scene-mi3.xml) to Radiance input files.

Writes, into OUTDIR:
  cbox.rad  materials (plastic, no specular = Lambertian; light) and polygons
  cbox.vf   the view (rpict -vf cbox.vf), from the sensor's lookat and fov

Only what that scene uses is handled: <shape type="obj"> with an optional
<translate> in to_world, <bsdf type="diffuse"> with a spectral reflectance,
<emitter type="area"> with a spectral radiance, a perspective sensor with
<lookat>, fov and fov_axis.

Colours: the spectra are converted to RGB the way Parallax does it; its values
(`parallax info scene-mi3.xml`) are built in below. A material not in the table
gets the plain mean of its spectrum as grey (the irradiance-cache record count
depends only weakly on the colours).

Faces: every planar OBJ face becomes one Radiance polygon; a non-planar one
(the red wall's quad) is fan-triangulated like the OBJ loaders do. Faces are oriented by the
OBJ vertex normals when present, otherwise to face the centre of the scene's
bounding box (so the light, a Radiance `light` polygon, emits downwards; plastic
is two-sided anyway).

Usage: cbox_to_rad.py [SCENE.xml] [OUTDIR]
"""
import math
import os
import sys
import xml.etree.ElementTree as ET

DEFAULT_SCENE = "/work/shared/references/cornell-box-mitsuba3/scene-mi3.xml"

# `parallax info` of scene-mi3.xml (spectrum -> linear sRGB as Parallax converts it).
PARALLAX_RGB = {
    "box": (0.735013, 0.7356246, 0.73626435),
    "white": (0.735013, 0.7356246, 0.73626435),
    "red": (0.49132004, 0.049228106, 0.0509219),
    "green": (0.06828254, 0.39776018, 0.08629087),
    "light": (0.7763668, 0.77981, 0.7760291),
}
# The emitter's radiance as Parallax converts it (W/(m^2 sr), RGB).
PARALLAX_LIGHT_RGB = (20.710836, 10.854634, 2.771152)


def spectrum_mean(value):
    vals = [float(p.split(":")[1]) for p in value.split(",")]
    return sum(vals) / len(vals)


def parse_vec(s):
    return [float(x) for x in s.replace(",", " ").split()]


def sub(a, b):
    return [a[i] - b[i] for i in range(3)]


def cross(a, b):
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def dot(a, b):
    return sum(a[i] * b[i] for i in range(3))


def norm(a):
    l = math.sqrt(dot(a, a))
    return [x / l for x in a]


def read_obj(path, offset):
    verts, normals, faces = [], [], []
    for line in open(path):
        t = line.split()
        if not t:
            continue
        if t[0] == "v":
            verts.append([float(t[i + 1]) + offset[i] for i in range(3)])
        elif t[0] == "vn":
            normals.append([float(x) for x in t[1:4]])
        elif t[0] == "f":
            vi, ni = [], []
            for c in t[1:]:
                parts = c.split("/")
                vi.append(int(parts[0]) - 1)
                if len(parts) >= 3 and parts[2]:
                    ni.append(int(parts[2]) - 1)
            faces.append((vi, ni))
    out = []
    for vi, ni in faces:
        pts = [verts[i] for i in vi]
        n_obj = None
        if ni:
            n_obj = norm([sum(normals[i][k] for i in ni) for k in range(3)])
        out.append((pts, n_obj))
    return out


def face_normal(pts):
    # Newell's method.
    n = [0.0, 0.0, 0.0]
    for i in range(len(pts)):
        a, b = pts[i], pts[(i + 1) % len(pts)]
        n[0] += (a[1] - b[1]) * (a[2] + b[2])
        n[1] += (a[2] - b[2]) * (a[0] + b[0])
        n[2] += (a[0] - b[0]) * (a[1] + b[1])
    return norm(n)


def planar(pts, tol=1e-6):
    n = face_normal(pts)
    scale = max(abs(c) for p in pts for c in p) or 1.0
    return all(abs(dot(n, sub(p, pts[0]))) <= tol * scale for p in pts)


def main():
    scene = sys.argv[1] if len(sys.argv) > 1 else DEFAULT_SCENE
    outdir = sys.argv[2] if len(sys.argv) > 2 else "."
    os.makedirs(outdir, exist_ok=True)
    base = os.path.dirname(os.path.abspath(scene))
    root = ET.parse(scene).getroot()
    defaults = {d.get("name"): d.get("value") for d in root.findall("default")}

    def val(v):
        return defaults.get(v[1:], v) if v and v.startswith("$") else v

    # Materials.
    mats = {}
    for b in root.findall("bsdf"):
        mid = b.get("id")
        refl = b.find("spectrum[@name='reflectance']")
        if mid in PARALLAX_RGB:
            mats[mid] = PARALLAX_RGB[mid]
        elif refl is not None:
            g = spectrum_mean(refl.get("value"))
            mats[mid] = (g, g, g)
        else:
            rgb = b.find("rgb[@name='reflectance']")
            mats[mid] = tuple(parse_vec(rgb.get("value"))) if rgb is not None else (0.5, 0.5, 0.5)

    # Shapes.
    shapes = []  # (name, material, emitting, faces)
    for s in root.findall("shape"):
        if s.get("type") != "obj":
            raise SystemExit("only obj shapes are handled")
        fn = s.find("string[@name='filename']").get("value")
        off = [0.0, 0.0, 0.0]
        tw = s.find("transform[@name='to_world']")
        if tw is not None:
            for t in tw:
                if t.tag == "translate":
                    off = [off[0] + float(t.get("x", 0)), off[1] + float(t.get("y", 0)), off[2] + float(t.get("z", 0))]
                else:
                    raise SystemExit("only translate is handled in to_world")
        ref = s.find("ref").get("id")
        em = s.find("emitter")
        faces = read_obj(os.path.join(base, fn), off)
        shapes.append((os.path.splitext(os.path.basename(fn))[0], ref, em, faces))

    allpts = [p for _, _, _, fs in shapes for f, _ in fs for p in f]
    lo = [min(p[i] for p in allpts) for i in range(3)]
    hi = [max(p[i] for p in allpts) for i in range(3)]
    centre = [(lo[i] + hi[i]) / 2 for i in range(3)]

    with open(os.path.join(outdir, "cbox.rad"), "w") as f:
        f.write("# Cornell box (Mitsuba 3 scene-mi3.xml), written by tools/radiance/cbox_to_rad.py\n")
        f.write("# bounds %s .. %s\n\n" % (lo, hi))
        for mid, (r, g, b) in mats.items():
            f.write("void plastic %s\n0\n0\n5 %.6g %.6g %.6g 0 0\n\n" % (mid, r, g, b))
        for name, ref, em, faces in shapes:
            mat = ref
            if em is not None:
                mat = "light_" + name
                f.write("void light %s\n0\n0\n3 %.6g %.6g %.6g\n\n" % ((mat,) + PARALLAX_LIGHT_RGB))
            polys = []
            for pts, n_obj in faces:
                if planar(pts):
                    polys.append((pts, n_obj))
                else:  # fan-triangulate, as the OBJ loaders (Mitsuba, Parallax) do
                    polys += [([pts[0], pts[i], pts[i + 1]], n_obj) for i in range(1, len(pts) - 1)]
            for k, (pts, n_obj) in enumerate(polys):
                n = face_normal(pts)
                want = n_obj if n_obj is not None else sub(centre, pts[0])
                if dot(n, want) < 0:
                    pts = pts[::-1]
                f.write("%s polygon %s.%d\n0\n0\n%d\n" % (mat, name, k, 3 * len(pts)))
                for p in pts:
                    f.write("\t%.6g %.6g %.6g\n" % tuple(p))
                f.write("\n")

    # View.
    sensor = root.find("sensor")
    fov = float(val(sensor.find("float[@name='fov']").get("value")))
    axis_el = sensor.find("string[@name='fov_axis']")
    axis = axis_el.get("value") if axis_el is not None else "x"
    film = sensor.find("film")
    w = int(val(film.find("integer[@name='width']").get("value")))
    h = int(val(film.find("integer[@name='height']").get("value")))
    la = sensor.find("transform[@name='to_world']/lookat")
    o = parse_vec(la.get("origin"))
    t = parse_vec(la.get("target"))
    up = parse_vec(la.get("up"))
    d = norm(sub(t, o))
    if axis == "smaller":
        axis = "x" if w <= h else "y"
    elif axis == "larger":
        axis = "x" if w >= h else "y"
    tf = math.tan(math.radians(fov) / 2)
    if axis == "x":
        th, tv = tf, tf * h / w
    else:
        tv, th = tf, tf * w / h
    vh = 2 * math.degrees(math.atan(th))
    vv = 2 * math.degrees(math.atan(tv))
    with open(os.path.join(outdir, "cbox.vf"), "w") as f:
        f.write("rview -vtv -vp %g %g %g -vd %g %g %g -vu %g %g %g -vh %.6g -vv %.6g\n"
                % tuple(o + d + up + [vh, vv]))
    print("wrote %s/cbox.rad and cbox.vf (%dx%d, -vh %.4f -vv %.4f)" % (outdir, w, h, vh, vv))


if __name__ == "__main__":
    main()
