# Mitsuba 3.9.1 roughplastic eval/pdf values embedded in crates/core/tests/integration/bsdfs.rs
# (rough_plastic_eval_matches_mitsuba). Run: python3 tools/mitsuba/bsdf_eval.py
import mitsuba as mi, math
mi.set_variant('scalar_rgb')
def nrm(v):
    l = math.sqrt(sum(x*x for x in v)); return [x/l for x in v]
b = mi.load_dict({'type':'roughplastic','distribution':'beckmann','alpha':0.1,'int_ior':2.0,'diffuse_reflectance':{'type':'rgb','value':[0.07,0.09,0.13]}})
ctx = mi.BSDFContext(); si = mi.SurfaceInteraction3f(); si.wi = mi.Vector3f(nrm([0.3,-0.2,0.9])); si.n=[0,0,1]; si.sh_frame = mi.Frame3f(si.n)
for wo in [nrm([-0.3,0.2,0.9]), nrm([-0.25,0.22,0.9]), nrm([0.5,0.5,0.3]), nrm([-0.6,0.1,0.5])]:
    v = b.eval(ctx, si, mi.Vector3f(wo)); p = b.pdf(ctx, si, mi.Vector3f(wo))
    print(wo, [v[0], v[1], v[2]], p)
