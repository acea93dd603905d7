//! The `sunsky` emitter: Mitsuba 3's parameters and defaults (the model is
//! `parallax_core::light::sunsky`, which matches Mitsuba 3.9.1's RGB output).
//!
//! | parameter | default | meaning |
//! |---|---|---|
//! | `turbidity` | 3 | 1–10 |
//! | `albedo` | 0.3 | ground albedo, a colour in [0, 1] (not a texture) |
//! | `sun_direction` | — | world direction toward the sun; excludes the time/place ones |
//! | `latitude`, `longitude`, `timezone` | 35.6894, 139.6917, 9 | Tokyo |
//! | `year`, `month`, `day` | 2010, 7, 10 | integers |
//! | `hour`, `minute`, `second` | 15, 0, 0 | local time |
//! | `sun_scale`, `sky_scale` | 1, 1 | ≥ 0 |
//! | `sun_aperture` | 0.5358 | full angle, degrees, in (0, 180) |
//! | `to_world` | identity | a rotation; locally +z is up |
//! | `complex_sun` | false | limb darkening: unsupported (uniform disk instead) |
//!
//! ```xml
//! <emitter type="sunsky">
//!     <float name="hour" value="17.5"/>
//!     <transform name="to_world"><rotate x="1" angle="-90"/></transform>
//! </emitter>
//! ```
//!
//! **Mitsuba 0.6 sunsky.** A Mitsuba 0.x file's sunsky is read the way Mitsuba 3 reads it
//! (Z-up, Mitsuba 3's defaults), as the reference scenes in `../shared/references` were
//! rendered, unless it names a parameter only 0.6 had: `scale`, `sunRadiusScale`,
//! `stretch`, `resolution` or `extend`. Then it is mapped to Mitsuba 0.6's meaning: Y-up
//! (the emitter's `to_world` is followed by the rotation that takes Mitsuba 3's frame to
//! 0.6's, local (x, y, z) → (−y, z, x), which also absorbs 3's 180° azimuth offset),
//! albedo default 0.15, `scale` multiplies `sunScale` and `skyScale`, `sunRadiusScale`
//! multiplies the aperture (irradiance kept, as in both versions); `resolution` is ignored,
//! `stretch` ≠ 1 and `extend` = true are unsupported. The radiance is Mitsuba 3's RGB
//! model, not 0.6's spectral one rendered into a bitmap.

#![allow(clippy::excessive_precision)] // constants as published / as Mitsuba prints them

use glam::{DMat4, DVec3, Mat3, Vec3};
use parallax_core::light::sunsky_model::{solar_direction, SolarTime, DEFAULT_SUN_APERTURE_DEGREES};

use crate::description::{EmitterKind, SceneError};
use crate::mitsuba::build::Ctx;
use crate::mitsuba::params::{ColorValue, Params};
use crate::mitsuba::tree::Object;
use crate::spectrum::ColorRole;

const TIME_AND_PLACE: [&str; 9] =
    ["latitude", "longitude", "timezone", "year", "month", "day", "hour", "minute", "second"];
const ONLY_IN_0_6: [&str; 5] = ["scale", "sun_radius_scale", "stretch", "resolution", "extend"];

/// Mitsuba 3's local frame (+z up) into Mitsuba 0.6's (+y up, azimuth turned by 180°).
fn frame_0_6() -> DMat4 {
    DMat4::from_cols(DVec3::Z.extend(0.0), (-DVec3::X).extend(0.0), DVec3::Y.extend(0.0), glam::DVec4::W)
}

fn float_in(
    p: &mut Params,
    name: &str,
    default: f64,
    ok: impl Fn(f64) -> bool,
    what: &str,
) -> Result<f64, SceneError> {
    let v = p.float(name)?.unwrap_or(default);
    if !(v.is_finite() && ok(v)) {
        return Err(SceneError::at(&p.loc_of(name), format!("sunsky '{name}' = {v}: must be {what}")));
    }
    Ok(v)
}

fn int_in(p: &mut Params, name: &str, default: i64, lo: i64, hi: i64) -> Result<i32, SceneError> {
    let v = p.integer(name)?.unwrap_or(default);
    if v < lo || v > hi {
        return Err(SceneError::at(
            &p.loc_of(name),
            format!("sunsky '{name}' = {v}: must be in [{lo}, {hi}]"),
        ));
    }
    Ok(v as i32)
}

pub(crate) fn build_sunsky(
    obj: &Object,
    p: &mut Params,
    cx: &mut Ctx,
) -> Result<Option<EmitterKind>, SceneError> {
    let has = |name: &str| obj.props.iter().any(|q| q.name == name);
    let legacy = obj.legacy && ONLY_IN_0_6.iter().any(|n| has(n));

    let turbidity = float_in(p, "turbidity", 3.0, |t| (1.0..=10.0).contains(&t), "in [1, 10]")?;
    let albedo = match p.color("albedo", ColorRole::Reflectance, cx)? {
        None => Vec3::splat(if legacy { 0.15 } else { 0.3 }),
        Some(ColorValue::Rgb(c)) => c.as_vec3(),
        Some(ColorValue::Unsupported { what, loc }) => {
            cx.unsupported(
                &loc,
                "sunsky-albedo",
                || format!("{what} are not supported as sunsky 'albedo'"),
                "the emitter is skipped",
            )?;
            return Ok(None);
        }
    };
    let non_negative = |v: f64| v >= 0.0;
    let mut sun_scale = float_in(p, "sun_scale", 1.0, non_negative, "≥ 0")?;
    let mut sky_scale = float_in(p, "sky_scale", 1.0, non_negative, "≥ 0")?;
    let mut aperture = float_in(
        p,
        "sun_aperture",
        DEFAULT_SUN_APERTURE_DEGREES as f64,
        |a| a > 0.0 && a < 180.0,
        "in (0, 180) degrees",
    )?;
    if p.boolean("complex_sun")?.unwrap_or(false) {
        cx.unsupported(
            &p.loc_of("complex_sun"),
            "sunsky-complex-sun",
            || "sunsky 'complex_sun' (limb darkening) is not supported".into(),
            "the sun is a uniform disk",
        )?;
    }
    let mut to_world = p.transform("to_world")?.unwrap_or(DMat4::IDENTITY);
    if super::emitter::has_scale_or_shear(&to_world) {
        return Err(SceneError::at(&p.loc_of("to_world"), "a sunsky's to_world must be a rotation"));
    }
    if legacy {
        let scale = float_in(p, "scale", 1.0, non_negative, "≥ 0")?;
        sun_scale *= scale;
        sky_scale *= scale;
        aperture *= float_in(p, "sun_radius_scale", 1.0, |s| s > 0.0, "> 0")?;
        if !(aperture > 0.0 && aperture < 180.0) {
            return Err(SceneError::at(
                &p.loc_of("sun_radius_scale"),
                format!("sunsky: the sun's aperture would be {aperture}°"),
            ));
        }
        if float_in(p, "stretch", 1.0, |s| s > 0.0, "> 0")? != 1.0 {
            cx.unsupported(
                &p.loc_of("stretch"),
                "sunsky-stretch",
                || "Mitsuba 0.6 sunsky 'stretch' is not supported".into(),
                "it is ignored",
            )?;
        }
        if p.boolean("extend")?.unwrap_or(false) {
            cx.unsupported(
                &p.loc_of("extend"),
                "sunsky-extend",
                || "Mitsuba 0.6 sunsky 'extend' is not supported".into(),
                "the sky is black below the horizon",
            )?;
        }
        p.ignore(&["resolution"]);
        to_world *= frame_0_6();
    }

    let to_local = to_world.inverse();
    let sun_local = if has("sun_direction") {
        if let Some(n) = TIME_AND_PLACE.iter().find(|n| has(n)) {
            return Err(SceneError::at(
                &p.loc_of(n),
                "sunsky: give either 'sun_direction' or the time and place, not both",
            ));
        }
        let d = p.point("sun_direction")?.unwrap_or(DVec3::Z);
        let local = to_local.transform_vector3(d);
        if !(local.length() > 0.0 && local.is_finite()) {
            return Err(SceneError::at(
                &p.loc_of("sun_direction"),
                "sunsky 'sun_direction' must be a non-zero vector",
            ));
        }
        local.normalize().as_vec3()
    } else {
        let d = SolarTime::default();
        let t = SolarTime {
            latitude: float_in(p, "latitude", d.latitude as f64, |v| v.abs() <= 90.0, "in [-90, 90]")? as f32,
            longitude: float_in(p, "longitude", d.longitude as f64, |v| v.abs() <= 360.0, "in [-360, 360]")?
                as f32,
            timezone: float_in(p, "timezone", d.timezone as f64, |v| v.abs() <= 24.0, "in [-24, 24]")? as f32,
            year: int_in(p, "year", d.year as i64, -4000, 10000)?,
            month: int_in(p, "month", d.month as i64, 1, 12)?,
            day: int_in(p, "day", d.day as i64, 1, 31)?,
            hour: float_in(p, "hour", d.hour as f64, |v| (0.0..=24.0).contains(&v), "in [0, 24]")? as f32,
            minute: float_in(p, "minute", d.minute as f64, |v| (0.0..=60.0).contains(&v), "in [0, 60]")?
                as f32,
            second: float_in(p, "second", d.second as f64, |v| (0.0..=60.0).contains(&v), "in [0, 60]")?
                as f32,
        };
        solar_direction(&t)
    };
    if sun_local.z < 0.0 {
        cx.warnings.once("sunsky-night", || {
            format!("{}: the sun is below the horizon; the sunsky is black (as in Mitsuba)", obj.loc)
        });
    }
    Ok(Some(EmitterKind::SunSky {
        turbidity: turbidity as f32,
        albedo,
        sun_local,
        sun_scale: sun_scale as f32,
        sky_scale: sky_scale as f32,
        sun_aperture_degrees: aperture as f32,
        to_world: Mat3::from_mat4(to_world.as_mat4()),
    }))
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    use glam::{Mat3, Vec3};

    use crate::description::{EmitterKind, LoadOptions};
    use crate::source::MemFiles;

    fn sunsky(version: &str, body: &str) -> Result<EmitterKind, String> {
        let files = MemFiles::default().with(
            "/s/scene.xml",
            &format!("<scene version=\"{version}\"><emitter type=\"sunsky\">{body}</emitter></scene>"),
        );
        let d = crate::mitsuba::load(&files, Path::new("/s/scene.xml"), &LoadOptions::default())
            .map_err(|e| e.to_string())?;
        Ok(d.emitters[0].kind.clone())
    }

    fn fields(k: &EmitterKind) -> (f32, Vec3, Vec3, f32, f32, f32, Mat3) {
        match k {
            EmitterKind::SunSky {
                turbidity,
                albedo,
                sun_local,
                sun_scale,
                sky_scale,
                sun_aperture_degrees,
                to_world,
            } => (*turbidity, *albedo, *sun_local, *sun_scale, *sky_scale, *sun_aperture_degrees, *to_world),
            _ => panic!("not a sunsky"),
        }
    }

    #[test]
    fn mitsuba_3_defaults_and_sun_direction() {
        let (t, a, sun, s1, s2, ap, m) = fields(&sunsky("3.0.0", "").unwrap());
        assert_eq!((t, a, s1, s2, ap, m), (3.0, Vec3::splat(0.3), 1.0, 1.0, 0.5358, Mat3::IDENTITY));
        // Mitsuba 3.9.1's default sun (Tokyo, 10 July 2010, 15:00).
        assert!(sun.dot(Vec3::new(0.05138545, 0.69174796, 0.72030848)) > 0.99999, "{sun}");
        let k = sunsky(
            "3.0.0",
            r#"<vector name="sun_direction" x="0" y="1" z="1"/><float name="turbidity" value="5"/>
            <rgb name="albedo" value="0.1, 0.2, 0.3"/><transform name="to_world"><rotate x="1" angle="-90"/></transform>"#,
        )
        .unwrap();
        let (t, a, sun, ..) = fields(&k);
        assert_eq!((t, a), (5.0, Vec3::new(0.1, 0.2, 0.3)));
        assert!((sun - Vec3::new(0.0, -1.0, 1.0).normalize()).length() < 1e-5, "{sun}");
    }

    #[test]
    fn bad_values_are_errors() {
        for body in [
            r#"<float name="turbidity" value="11"/>"#,
            r#"<float name="albedo" value="1.5"/>"#,
            r#"<float name="sun_aperture" value="0"/>"#,
            r#"<vector name="sun_direction" x="0" y="0" z="1"/><float name="hour" value="3"/>"#,
            r#"<integer name="month" value="13"/>"#,
        ] {
            assert!(sunsky("3.0.0", body).is_err(), "{body}");
        }
    }

    #[test]
    fn mitsuba_0_6_sunsky_is_y_up_with_its_defaults() {
        // The original bathroom's emitter, and the Mitsuba 3 form its reference was rendered
        // with: both give the same sun in the world and the same scales.
        let old = sunsky(
            "0.6.0",
            r#"<integer name="year" value="2019"/><integer name="month" value="09"/><integer name="day" value="20"/>
            <float name="hour" value="17"/><float name="minute" value="30"/><float name="second" value="00"/>
            <float name="scale" value="8"/><float name="sunRadiusScale" value="2"/>"#,
        )
        .unwrap();
        let new = sunsky(
            "0.6.0",
            r#"<integer name="year" value="2019"/><integer name="month" value="9"/><integer name="day" value="20"/>
            <float name="hour" value="17"/><float name="minute" value="30"/><float name="second" value="0"/>
            <float name="albedo" value="0.15"/><float name="sun_scale" value="8"/><float name="sky_scale" value="8"/>
            <transform name="to_world"><matrix value="0 -1 0 0  0 0 1 0  1 0 0 0  0 0 0 1"/></transform>"#,
        )
        .unwrap();
        let (o, n) = (fields(&old), fields(&new));
        assert_eq!((o.1, o.3, o.4, o.5), (n.1, n.3, n.4, 2.0 * n.5));
        let (sun_o, sun_n) = (o.6 * o.2, n.6 * n.2);
        assert!((sun_o - sun_n).length() < 1e-6 && sun_o.x < -0.99, "{sun_o} vs {sun_n}");
    }
}
