//! Intel Embree 3 backend through a hand-written FFI. This is the one module of the crate
//! that uses `unsafe`; it is compiled only when `build.rs` found libembree3 and set
//! `cfg(parallax_embree)`.
//!
//! The declarations in [`ffi`] are written against Embree 3.13.5's headers
//! (`/usr/include/embree3/rtcore_*.h`, Debian bookworm) configured with
//! `RTC_MAX_INSTANCE_LEVEL_COUNT == 1` and `RTC_MIN_WIDTH == 0`; `build.rs` refuses other
//! configurations, and the sizes are checked at compile time below.
//!
//! What is built: one device, one scene, one triangle geometry. Vertex and index buffers
//! are copies made with `rtcSetNewGeometryBuffer` (Embree pads a vertex buffer it
//! allocates for its 16-byte loads, and the accelerator then owns everything it points
//! to: no lifetime ties to the `Geometry`). The scene is committed with build quality
//! MEDIUM and, by default, `RTC_SCENE_FLAG_ROBUST` (see [`EmbreeOptions::robust`]).
//!
//! Mapping to the [`Accelerator`] contract:
//! * one geometry, so `primID` is the global triangle index in `Geometry` order;
//! * Embree's `u`, `v` are the barycentrics of vertices 1 and 2 (`p = (1-u-v) p0 + u p1 +
//!   v p2`), which is exactly `Hit { b1, b2 }`;
//! * Embree accepts hits with `tnear < t <= tfar`; the trait wants `t_min < t < t_max`, so
//!   a finite `t_max` is passed as the next float below it (an infinite one as is);
//! * occlusion: `rtcOccluded1` sets `tfar = -inf` when anything was found.
//!
//! Denormals: Embree recommends setting FTZ/DAZ in MXCSR on every tracing thread. That is
//! state of the caller's threads (doing it here would mean touching threads we do not
//! own, or a CSR write per ray), and setting it in the benchmark's rayon workers
//! (`start_handler`) changed no ray set beyond run-to-run noise, so it is left off.

use std::ffi::{c_char, c_void, CStr};
use std::ptr::NonNull;
use std::sync::Mutex;

use super::{AccelError, Accelerator};
use crate::geometry::{Geometry, Hit, Ray};

/// Raw Embree 3.13 declarations (only what this module calls).
#[allow(non_camel_case_types, non_snake_case, dead_code)]
mod ffi {
    use std::ffi::{c_char, c_int, c_uint, c_void};

    #[repr(C)]
    pub struct RTCDeviceTy {
        _private: [u8; 0],
    }
    #[repr(C)]
    pub struct RTCSceneTy {
        _private: [u8; 0],
    }
    #[repr(C)]
    pub struct RTCGeometryTy {
        _private: [u8; 0],
    }
    pub type RTCDevice = *mut RTCDeviceTy;
    pub type RTCScene = *mut RTCSceneTy;
    pub type RTCGeometry = *mut RTCGeometryTy;

    // C enums are passed as `int`.
    pub type RTCError = c_int;
    pub type RTCGeometryType = c_int;
    pub type RTCBufferType = c_int;
    pub type RTCFormat = c_int;
    pub type RTCBuildQuality = c_int;
    pub type RTCSceneFlags = c_int;
    pub type RTCIntersectContextFlags = c_int;

    pub const RTC_ERROR_NONE: RTCError = 0;
    pub const RTC_GEOMETRY_TYPE_TRIANGLE: RTCGeometryType = 0;
    pub const RTC_BUFFER_TYPE_INDEX: RTCBufferType = 0;
    pub const RTC_BUFFER_TYPE_VERTEX: RTCBufferType = 1;
    pub const RTC_FORMAT_UINT3: RTCFormat = 0x5003;
    pub const RTC_FORMAT_FLOAT3: RTCFormat = 0x9003;
    pub const RTC_BUILD_QUALITY_MEDIUM: RTCBuildQuality = 1;
    pub const RTC_SCENE_FLAG_NONE: RTCSceneFlags = 0;
    pub const RTC_SCENE_FLAG_ROBUST: RTCSceneFlags = 1 << 2;
    pub const RTC_INTERSECT_CONTEXT_FLAG_INCOHERENT: RTCIntersectContextFlags = 0;
    pub const RTC_INVALID_GEOMETRY_ID: c_uint = !0;

    /// `struct RTC_ALIGN(16) RTCRay`, 48 bytes.
    #[repr(C, align(16))]
    #[derive(Clone, Copy)]
    pub struct RTCRay {
        pub org_x: f32,
        pub org_y: f32,
        pub org_z: f32,
        pub tnear: f32,
        pub dir_x: f32,
        pub dir_y: f32,
        pub dir_z: f32,
        pub time: f32,
        pub tfar: f32,
        pub mask: c_uint,
        pub id: c_uint,
        pub flags: c_uint,
    }

    /// `struct RTC_ALIGN(16) RTCHit`, 32 bytes (`instID[RTC_MAX_INSTANCE_LEVEL_COUNT = 1]`).
    #[repr(C, align(16))]
    #[derive(Clone, Copy)]
    pub struct RTCHit {
        pub Ng_x: f32,
        pub Ng_y: f32,
        pub Ng_z: f32,
        pub u: f32,
        pub v: f32,
        pub primID: c_uint,
        pub geomID: c_uint,
        pub instID: [c_uint; 1],
    }

    /// `struct RTCRayHit`, 80 bytes, align 16.
    #[repr(C)]
    #[derive(Clone, Copy)]
    pub struct RTCRayHit {
        pub ray: RTCRay,
        pub hit: RTCHit,
    }

    /// `struct RTCIntersectContext` with `RTC_MAX_INSTANCE_LEVEL_COUNT == 1` (no
    /// `instStackSize`) and `RTC_MIN_WIDTH == 0` (no `minWidthDistanceFactor`): 24 bytes.
    #[repr(C)]
    pub struct RTCIntersectContext {
        pub flags: RTCIntersectContextFlags,
        pub filter: *const c_void,
        pub instID: [c_uint; 1],
    }

    pub type RTCErrorFunction =
        Option<unsafe extern "C" fn(user_ptr: *mut c_void, code: RTCError, str: *const c_char)>;

    // Linked by build.rs (`cargo:rustc-link-lib=dylib=embree3`).
    extern "C" {
        pub fn rtcNewDevice(config: *const c_char) -> RTCDevice;
        pub fn rtcReleaseDevice(device: RTCDevice);
        pub fn rtcGetDeviceError(device: RTCDevice) -> RTCError;
        pub fn rtcSetDeviceErrorFunction(device: RTCDevice, error: RTCErrorFunction, user_ptr: *mut c_void);

        pub fn rtcNewScene(device: RTCDevice) -> RTCScene;
        pub fn rtcReleaseScene(scene: RTCScene);
        pub fn rtcSetSceneFlags(scene: RTCScene, flags: RTCSceneFlags);
        pub fn rtcSetSceneBuildQuality(scene: RTCScene, quality: RTCBuildQuality);
        pub fn rtcAttachGeometry(scene: RTCScene, geometry: RTCGeometry) -> c_uint;
        pub fn rtcCommitScene(scene: RTCScene);

        pub fn rtcNewGeometry(device: RTCDevice, kind: RTCGeometryType) -> RTCGeometry;
        pub fn rtcReleaseGeometry(geometry: RTCGeometry);
        pub fn rtcCommitGeometry(geometry: RTCGeometry);
        pub fn rtcSetNewGeometryBuffer(
            geometry: RTCGeometry,
            kind: RTCBufferType,
            slot: c_uint,
            format: RTCFormat,
            byte_stride: usize,
            item_count: usize,
        ) -> *mut c_void;

        pub fn rtcIntersect1(scene: RTCScene, context: *mut RTCIntersectContext, rayhit: *mut RTCRayHit);
        pub fn rtcOccluded1(scene: RTCScene, context: *mut RTCIntersectContext, ray: *mut RTCRay);
    }

    // Layouts as in the 3.13.5 headers (x86_64 / aarch64, LP64).
    const _: () = {
        use std::mem::{align_of, offset_of, size_of};
        assert!(size_of::<RTCRay>() == 48 && align_of::<RTCRay>() == 16);
        assert!(size_of::<RTCHit>() == 32 && align_of::<RTCHit>() == 16);
        assert!(size_of::<RTCRayHit>() == 80 && offset_of!(RTCRayHit, hit) == 48);
        assert!(size_of::<RTCIntersectContext>() == 24);
        assert!(offset_of!(RTCIntersectContext, instID) == 16);
    };
}

/// Build options of the Embree backend.
#[derive(Clone, Copy, Debug)]
pub struct EmbreeOptions {
    /// `RTC_SCENE_FLAG_ROBUST`: conservative node traversal and a triangle test that is
    /// consistent across shared edges, so rays aimed at edges do not slip through (see
    /// the edge-probe test below: no ray leaks through an edge and few at exact vertices,
    /// where the non-robust mode leaks through both; the obvhs and brute-force backends
    /// leak nowhere).
    ///
    /// On by default. It costs some throughput (`bench.rs`), and Embree is still well ahead
    /// of obvhs with it (measured: `docs/decisions/acceleration.md`); in exchange every
    /// backend agrees on what a ray hits near edges and no light leaks through mesh seams.
    /// The non-robust mode (`embree-fast`) passes the oracle tests too; it is kept for the
    /// benchmark.
    pub robust: bool,
}

impl Default for EmbreeOptions {
    fn default() -> Self {
        EmbreeOptions { robust: true }
    }
}

/// Collects errors Embree reports through its error callback. Boxed so its address stays
/// fixed for as long as the device may call back.
struct ErrorSink {
    first: Mutex<Option<String>>,
}

/// Embree's error callback. It may run on Embree's build threads, hence the mutex; it
/// must not unwind into C, and nothing in it panics (a poisoned lock is taken anyway).
unsafe extern "C" fn on_error(user_ptr: *mut c_void, code: ffi::RTCError, msg: *const c_char) {
    // SAFETY: `user_ptr` is the `ErrorSink` registered with the device; it outlives the
    // device (it is dropped after `rtcReleaseDevice`). `msg` is null or a C string that
    // is valid for the duration of the call.
    let sink = unsafe { &*(user_ptr as *const ErrorSink) };
    let text = if msg.is_null() {
        String::new()
    } else {
        unsafe { CStr::from_ptr(msg) }.to_string_lossy().into_owned()
    };
    let mut first = sink.first.lock().unwrap_or_else(|p| p.into_inner());
    if first.is_none() {
        *first = Some(format!("{} (code {code})", text));
    }
}

/// A committed Embree scene over one triangle mesh.
pub struct EmbreeAccel {
    device: NonNull<ffi::RTCDeviceTy>,
    /// Null only while construction has not created it yet.
    scene: ffi::RTCScene,
    name: &'static str,
    /// Target of the error callback; dropped after the device.
    errors: Box<ErrorSink>,
}

// SAFETY: the handles are only used for queries after `rtcCommitScene` returned, and
// Embree documents `rtcIntersect1` and `rtcOccluded1` on a committed
// scene as safe to call from any number of threads at once (they only read the BVH;
// per-query state lives in the caller's ray/hit/context structs, which are on each
// caller's stack). Nothing mutates the scene after construction, and release happens in
// `Drop`, which has exclusive access. The error sink is behind a mutex.
unsafe impl Send for EmbreeAccel {}
unsafe impl Sync for EmbreeAccel {}

impl EmbreeAccel {
    pub fn new(geometry: &Geometry) -> Result<Self, AccelError> {
        Self::with_options(geometry, EmbreeOptions::default())
    }

    pub fn with_options(geometry: &Geometry, options: EmbreeOptions) -> Result<Self, AccelError> {
        let n_tris = geometry.triangle_count();
        let n_verts = geometry.positions.len();
        if n_tris > u32::MAX as usize || n_verts > u32::MAX as usize {
            return Err(AccelError::Embree("more than 2^32 triangles or vertices".into()));
        }

        // SAFETY: plain C calls; the config string is NUL-terminated.
        let device = unsafe { ffi::rtcNewDevice(c"threads=0".as_ptr()) };
        let Some(device) = NonNull::new(device) else {
            // Without a device the error is reported per thread, for a null device.
            let code = unsafe { ffi::rtcGetDeviceError(std::ptr::null_mut()) };
            return Err(AccelError::Embree(format!("rtcNewDevice failed (error code {code})")));
        };
        let errors = Box::new(ErrorSink { first: Mutex::new(None) });
        // SAFETY: `errors` is a Box moved into `accel` below, whose Drop releases the
        // device before the Box is freed, on success and on every error path.
        unsafe {
            ffi::rtcSetDeviceErrorFunction(
                device.as_ptr(),
                Some(on_error),
                &*errors as *const ErrorSink as *mut c_void,
            );
        }
        let name = if options.robust { "embree" } else { "embree-fast" };
        // From here on `accel`'s Drop releases whatever was created.
        let mut accel = EmbreeAccel { device, scene: std::ptr::null_mut(), name, errors };
        let scene = unsafe { ffi::rtcNewScene(device.as_ptr()) };
        if scene.is_null() {
            return Err(accel.error("rtcNewScene failed"));
        }
        accel.scene = scene;

        let flags = if options.robust { ffi::RTC_SCENE_FLAG_ROBUST } else { ffi::RTC_SCENE_FLAG_NONE };
        // SAFETY: valid scene handle; the geometry calls below get a valid device and
        // geometry, and write exactly the item counts the buffers were allocated with.
        unsafe {
            ffi::rtcSetSceneFlags(scene, flags);
            ffi::rtcSetSceneBuildQuality(scene, ffi::RTC_BUILD_QUALITY_MEDIUM);

            // An empty scene commits fine; zero-sized buffers would be an error.
            if n_tris > 0 && n_verts > 0 {
                let geom = ffi::rtcNewGeometry(device.as_ptr(), ffi::RTC_GEOMETRY_TYPE_TRIANGLE);
                if geom.is_null() {
                    return Err(accel.error("rtcNewGeometry failed"));
                }
                let vb = ffi::rtcSetNewGeometryBuffer(
                    geom,
                    ffi::RTC_BUFFER_TYPE_VERTEX,
                    0,
                    ffi::RTC_FORMAT_FLOAT3,
                    12,
                    n_verts,
                ) as *mut f32;
                let ib = ffi::rtcSetNewGeometryBuffer(
                    geom,
                    ffi::RTC_BUFFER_TYPE_INDEX,
                    0,
                    ffi::RTC_FORMAT_UINT3,
                    12,
                    n_tris,
                ) as *mut u32;
                if vb.is_null() || ib.is_null() {
                    ffi::rtcReleaseGeometry(geom);
                    return Err(accel.error("rtcSetNewGeometryBuffer failed"));
                }
                // Embree allocates these 16-byte aligned (and pads the vertex buffer).
                let vertices = std::slice::from_raw_parts_mut(vb, 3 * n_verts);
                for (dst, p) in vertices.chunks_exact_mut(3).zip(&geometry.positions) {
                    dst.copy_from_slice(&p.to_array());
                }
                let indices = std::slice::from_raw_parts_mut(ib, 3 * n_tris);
                for (dst, t) in indices.chunks_exact_mut(3).zip(&geometry.triangles) {
                    dst.copy_from_slice(t);
                }
                ffi::rtcCommitGeometry(geom);
                ffi::rtcAttachGeometry(scene, geom);
                // The scene holds its own reference.
                ffi::rtcReleaseGeometry(geom);
            }
            ffi::rtcCommitScene(scene);
        }
        if let Some(e) = accel.take_error() {
            return Err(AccelError::Embree(e));
        }
        Ok(accel)
    }

    fn take_error(&self) -> Option<String> {
        let reported = self.errors.first.lock().unwrap_or_else(|p| p.into_inner()).take();
        // SAFETY: valid device handle.
        let code = unsafe { ffi::rtcGetDeviceError(self.device.as_ptr()) };
        match (reported, code) {
            (Some(e), _) => Some(e),
            (None, ffi::RTC_ERROR_NONE) => None,
            (None, code) => Some(format!("error code {code}")),
        }
    }

    fn error(&self, what: &str) -> AccelError {
        match self.take_error() {
            Some(e) => AccelError::Embree(format!("{what}: {e}")),
            None => AccelError::Embree(what.to_string()),
        }
    }

    #[inline]
    fn rtc_ray(ray: &Ray) -> ffi::RTCRay {
        // Embree's interval is (tnear, tfar]; ours is open at both ends.
        let tfar = if ray.t_max.is_finite() { next_down(ray.t_max) } else { ray.t_max };
        ffi::RTCRay {
            org_x: ray.o.x,
            org_y: ray.o.y,
            org_z: ray.o.z,
            tnear: ray.t_min,
            dir_x: ray.d.x,
            dir_y: ray.d.y,
            dir_z: ray.d.z,
            time: 0.0,
            tfar,
            mask: !0,
            id: 0,
            flags: 0,
        }
    }

    /// What `rtcInitIntersectContext` does (it is an inline function in the header).
    #[inline]
    fn context() -> ffi::RTCIntersectContext {
        ffi::RTCIntersectContext {
            flags: ffi::RTC_INTERSECT_CONTEXT_FLAG_INCOHERENT,
            filter: std::ptr::null(),
            instID: [ffi::RTC_INVALID_GEOMETRY_ID],
        }
    }
}

/// The largest float below a finite `x` (`f32::next_down`, stable only since Rust 1.86).
#[inline]
fn next_down(x: f32) -> f32 {
    let bits = x.to_bits();
    if x.is_nan() || x == f32::NEG_INFINITY {
        x
    } else if x == 0.0 {
        -f32::from_bits(1)
    } else if x > 0.0 {
        f32::from_bits(bits - 1)
    } else {
        f32::from_bits(bits + 1)
    }
}

impl Accelerator for EmbreeAccel {
    fn name(&self) -> &'static str {
        self.name
    }

    fn intersect(&self, ray: &Ray) -> Option<Hit> {
        let mut rayhit = ffi::RTCRayHit {
            ray: Self::rtc_ray(ray),
            hit: ffi::RTCHit {
                Ng_x: 0.0,
                Ng_y: 0.0,
                Ng_z: 0.0,
                u: 0.0,
                v: 0.0,
                primID: ffi::RTC_INVALID_GEOMETRY_ID,
                geomID: ffi::RTC_INVALID_GEOMETRY_ID,
                instID: [ffi::RTC_INVALID_GEOMETRY_ID],
            },
        };
        let mut ctx = Self::context();
        // SAFETY: committed scene (see the Send/Sync note); properly aligned, initialised
        // structs that live across the call.
        unsafe { ffi::rtcIntersect1(self.scene, &mut ctx, &mut rayhit) };
        (rayhit.hit.geomID != ffi::RTC_INVALID_GEOMETRY_ID).then_some(Hit {
            t: rayhit.ray.tfar,
            prim: rayhit.hit.primID,
            b1: rayhit.hit.u,
            b2: rayhit.hit.v,
        })
    }

    fn occluded(&self, ray: &Ray) -> bool {
        let mut r = Self::rtc_ray(ray);
        let mut ctx = Self::context();
        // SAFETY: as in `intersect`.
        unsafe { ffi::rtcOccluded1(self.scene, &mut ctx, &mut r) };
        r.tfar == f32::NEG_INFINITY
    }
}

impl Drop for EmbreeAccel {
    fn drop(&mut self) {
        // SAFETY: we hold the only references to these handles; the scene (with its
        // geometry) goes first, then the device. `errors` is dropped after this body.
        unsafe {
            if !self.scene.is_null() {
                ffi::rtcReleaseScene(self.scene);
            }
            ffi::rtcReleaseDevice(self.device.as_ptr());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::Sampler;
    use glam::Vec3;

    #[test]
    fn next_down_is_the_previous_float() {
        assert!(next_down(1.0) < 1.0 && next_down(1.0) == f32::from_bits(1.0f32.to_bits() - 1));
        assert!(next_down(0.0) < 0.0);
        assert!(next_down(-1.0) < -1.0);
        assert_eq!(next_down(f32::MAX), f32::from_bits(f32::MAX.to_bits() - 1));
    }

    #[test]
    fn empty_geometry_builds_and_misses() {
        let accel = EmbreeAccel::new(&Geometry::default()).unwrap();
        assert!(accel.intersect(&Ray::new(Vec3::ZERO, Vec3::X)).is_none());
        assert!(!accel.occluded(&Ray::new(Vec3::ZERO, Vec3::X)));
    }

    #[test]
    fn single_triangle_hit_matches_the_contract() {
        let mut g = Geometry::default();
        g.append(&[Vec3::ZERO, Vec3::X, Vec3::Y], &[], &[], &[[0, 1, 2]]);
        let accel = EmbreeAccel::new(&g).unwrap();
        let hit = accel.intersect(&Ray::new(Vec3::new(0.25, 0.5, 1.0), -Vec3::Z)).unwrap();
        assert_eq!(hit.prim, 0);
        assert!((hit.t - 1.0).abs() < 1e-6);
        assert!((hit.b1 - 0.25).abs() < 1e-6 && (hit.b2 - 0.5).abs() < 1e-6);
        // Back face, segment ends and the open interval at t_max.
        assert!(accel.intersect(&Ray::new(Vec3::new(0.25, 0.5, -1.0), Vec3::Z)).is_some());
        let o = Vec3::new(0.25, 0.25, 1.0);
        assert!(accel.intersect(&Ray::segment(o, -Vec3::Z, 0.5)).is_none());
        // A segment ending a few ulps short of the surface: Embree's computed t for an
        // exact t = 1 carries the rounding of its ISA-specific kernel (on some CPUs it is
        // the float below 1), so the test stays clear of the exact boundary, where the
        // trait cannot promise more than Embree computes.
        assert!(!accel.occluded(&Ray::segment(o, -Vec3::Z, 1.0 - 1e-5)));
        assert!(accel.occluded(&Ray::segment(o, -Vec3::Z, 1.001)));
    }

    /// Rays aimed exactly at shared edges and vertices of a tilted planar grid with
    /// jittered vertices. Every ray crosses the plane, so a watertight backend hits every
    /// one and a leak is a miss. Of 40k rays, half at vertices: brute force, obvhs (the
    /// Woop–Benthin–Wald test, sign-exact) and the pure-Rust BVH must leak none; Embree
    /// robust none on edges and under 2% of the vertex rays (its Plücker edge tests agree
    /// between the two triangles of an edge but are not sign-exact, so the signs around a
    /// vertex can contradict each other). Embree non-robust is printed, not checked: it
    /// leaks on edges too, though none on quad diagonals, where both triangles share the
    /// base vertex of its Möller test (measured: `docs/decisions/acceleration.md`).
    #[test]
    fn robust_mode_does_not_leak_through_shared_edges() {
        let n = 32u32;
        let mut pos = Vec::new();
        for i in 0..=n {
            for j in 0..=n {
                let mut s = Sampler::for_domain(10, (i * (n + 1) + j) as u64, 5);
                let x = (i as f32 + 0.6 * s.next_1d() - 0.3) / n as f32 * 10.0 - 5.0;
                let z = (j as f32 + 0.6 * s.next_1d() - 0.3) / n as f32 * 10.0 - 5.0;
                pos.push(Vec3::new(x, 0.2 * x + 0.1 * z, z));
            }
        }
        let mut tris = Vec::new();
        for i in 0..n {
            for j in 0..n {
                let k = i * (n + 1) + j;
                tris.push([k, k + 1, k + n + 2]);
                tris.push([k, k + n + 2, k + n + 1]);
            }
        }
        let mut g = Geometry::default();
        g.append(&pos, &[], &[], &tris);
        let vertex = |i: u32, j: u32| pos[(i * (n + 1) + j) as usize];
        // Even k: aimed at an interior vertex; odd k: at a point of an interior edge.
        let rays: Vec<Ray> = (0..40_000u64)
            .map(|k| {
                let mut s = Sampler::for_domain(11, k, 5);
                let i = 1 + (s.next_1d() * (n - 2) as f32) as u32;
                let j = 1 + (s.next_1d() * (n - 2) as f32) as u32;
                let a = vertex(i, j);
                let t = s.next_1d();
                let target = match k % 8 {
                    0 | 2 => a,
                    1 | 3 => a.lerp(vertex(i + 1, j), t),
                    4 | 6 => a.lerp(vertex(i, j + 1), t),
                    _ => a.lerp(vertex(i + 1, j + 1), t),
                };
                let (x, z) = (s.next_1d() * 8.0 - 4.0, s.next_1d() * 8.0 - 4.0);
                let o = Vec3::new(x, 0.2 * x + 0.1 * z + 1.0 + 3.0 * s.next_1d(), z);
                Ray::new(o, (target - o).normalize())
            })
            .collect();
        // [vertex, edge] leaks; a leak is a closest-hit miss or an occlusion miss.
        let leaks = |accel: &dyn Accelerator| {
            let mut out = [0usize; 2];
            for (k, r) in rays.iter().enumerate() {
                if accel.intersect(r).is_none() || !accel.occluded(r) {
                    out[k % 2] += 1;
                }
            }
            out
        };
        let robust = EmbreeAccel::with_options(&g, EmbreeOptions { robust: true }).unwrap();
        let fast = EmbreeAccel::with_options(&g, EmbreeOptions { robust: false }).unwrap();
        let obvhs = super::super::bvh::ObvhsBvh::new(&g);
        let brute = super::super::brute::BruteForce::new(&g);
        let bvh = super::super::wide_bvh::WideBvh::new(&g);
        let (lr, lf, lo, lb) = (leaks(&robust), leaks(&fast), leaks(&obvhs), leaks(&brute));
        assert_eq!(leaks(&bvh), [0, 0], "the pure-Rust BVH leaks");
        eprintln!(
            "[vertex, edge] leaks of {}+{} rays: embree robust {lr:?}, non-robust {lf:?}, \
             obvhs {lo:?}, brute {lb:?}",
            rays.len() / 2,
            rays.len() / 2
        );
        assert_eq!(lb, [0, 0]);
        assert_eq!(lo, [0, 0]);
        assert_eq!(lr[1], 0, "robust Embree leaks through edges");
        assert!(lr[0] * 50 < rays.len() / 2, "robust Embree leaks at vertices: {lr:?}");
    }
}
