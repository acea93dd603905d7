//! The analytic sky and sun of the `sunsky` emitter, as Mitsuba 3.9.1 evaluates them in its
//! RGB variants: the Hosek–Wilkie sky (L. Hosek & A. Wilkie, "An Analytic Model for Full
//! Spectral Sky-Dome Radiance", SIGGRAPH 2012, eq. 9 and §5's quintic Bézier over the
//! cube root of the solar elevation) with its RGB datasets, the sun as a uniform disk with
//! the radiance of Hosek & Wilkie's solar model ("Adding a Solar-Radiance Function to the
//! Hošek–Wilkie Skylight Model", IEEE CG&A 2013) and the solar position of Blanco-Muriel
//! et al., "Computing the Solar Vector", Solar Energy 70(5), 2001.
//!
//! The local frame is Mitsuba 3's: +z is the zenith, azimuth φ = atan2(y, x).
//!
//! Data (`crates/core/data/sunsky/`, 18 kB, Hosek & Wilkie's datasets under the 3-clause
//! BSD licence in `LICENSE` there, written by `make_tables.py` from Mitsuba's copy):
//! RGB sky coefficients `[turbidity 10][albedo 2][control point 6][channel 3][9]`, RGB
//! mean radiances `[10][2][6][3]`, and the sun-disk RGB radiance `[10][elevation 30][3]`
//! at elevations 2°, 5°, …, 89° (bilinear in turbidity and elevation, clamped outside, as
//! Mitsuba interpolates its `sun_irradiance` table).
//!
//! Arithmetic follows Mitsuba's single precision where it shows: the solar position is
//! computed in f32 in the same order (Mitsuba's Julian date is an f32 near 2.46 × 10⁶, so
//! it moves in steps of 0.25 day), and the aperture's solid-angle ratio uses f32 `1 − cos`.

#![allow(clippy::excessive_precision)] // constants as published / as Mitsuba prints them

use std::f32::consts::{FRAC_PI_2, PI, TAU};

use glam::Vec3;

use crate::Color;

/// Degrees to radians as Mitsuba's f32 `deg_to_rad` (the constant rounded once from f64).
const DEG: f32 = (std::f64::consts::PI / 180.0) as f32;

const DATA: &[u8] = include_bytes!("../../data/sunsky/sunsky_rgb.bin");
const TURBIDITIES: usize = 10;
const CTRL: usize = 6;
const PARAMS: usize = 9;
const SKY_PARAMS_LEN: usize = TURBIDITIES * 2 * CTRL * 3 * PARAMS;
const SKY_RAD_LEN: usize = TURBIDITIES * 2 * CTRL * 3;
const SUN_ELEVATIONS: usize = 30;
const SUN_LEN: usize = TURBIDITIES * SUN_ELEVATIONS * 3;
const _: () = assert!(DATA.len() == 4 * (SKY_PARAMS_LEN + SKY_RAD_LEN + SUN_LEN));

/// Mitsuba's `MI_CIE_Y_NORMALIZATION`, applied to every RGB value it returns.
const CIE_Y_NORMALIZATION: f32 = (1.0 / 106.7502593994140625) as f32;
/// Mitsuba's default sun aperture (full angle, degrees), the one the sun table is for.
pub const DEFAULT_SUN_APERTURE_DEGREES: f32 = 0.5358;

fn value(i: usize) -> f32 {
    let b = &DATA[4 * i..4 * i + 4];
    f32::from_le_bytes([b[0], b[1], b[2], b[3]])
}

/// Linear interpolation position on a table axis of `n` entries at fractional index `x`:
/// (lower index, weight of the upper one), clamped to the table.
fn axis(x: f32, n: usize) -> (usize, f32) {
    let x = x.clamp(0.0, (n - 1) as f32);
    let i = (x as usize).min(n - 2);
    (i, x - i as f32)
}

/// The nine coefficients A…I of Hosek & Wilkie's eq. 9 and the mean radiance L_M of one
/// colour channel, for one turbidity, ground albedo and solar elevation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SkyChannel {
    pub coefficients: [f32; PARAMS],
    pub radiance: f32,
}

/// Interpolates the datasets: linearly in turbidity (1–10) and albedo (0–1), then by the
/// quintic Bézier in x = (elevation / (π/2))^(1/3) over the six control points.
pub fn sky_channels(turbidity: f32, albedo: Color, elevation: f32) -> [SkyChannel; 3] {
    let (t0, ft) = axis(turbidity - 1.0, TURBIDITIES);
    let x = (elevation.max(0.0) / FRAC_PI_2).cbrt().min(1.0 - f32::EPSILON);
    const BINOMIAL: [f32; CTRL] = [1.0, 5.0, 10.0, 10.0, 5.0, 1.0];
    let bernstein: [f32; CTRL] =
        std::array::from_fn(|k| BINOMIAL[k] * x.powi(k as i32) * (1.0 - x).powi((CTRL - 1 - k) as i32));
    std::array::from_fn(|ch| {
        let a = albedo[ch].clamp(0.0, 1.0);
        let mut out = SkyChannel { coefficients: [0.0; PARAMS], radiance: 0.0 };
        for (ti, wt) in [(t0, 1.0 - ft), (t0 + 1, ft)] {
            for (ai, wa) in [(0, 1.0 - a), (1, a)] {
                for (k, b) in bernstein.iter().enumerate() {
                    let w = wt * wa * b;
                    let base = ((ti * 2 + ai) * CTRL + k) * 3 + ch;
                    out.radiance += w * value(SKY_PARAMS_LEN + base);
                    for (p, c) in out.coefficients.iter_mut().enumerate() {
                        *c += w * value(base * PARAMS + p);
                    }
                }
            }
        }
        out
    })
}

/// Sky radiance (Mitsuba's RGB units, before `sky_scale`) at view zenith cosine
/// `cos_theta` ≥ 0 and angle `gamma` from the sun (Hosek & Wilkie eq. 9 times L_M).
pub fn sky_radiance(channels: &[SkyChannel; 3], cos_theta: f32, gamma: f32) -> Color {
    let cos_gamma = gamma.cos();
    let cos_gamma2 = cos_gamma * cos_gamma;
    let zenith = cos_theta.max(0.0).sqrt();
    let f = |c: &SkyChannel| {
        let [a, b, cc, d, e, f, g, h, i] = c.coefficients;
        let chi = (1.0 + cos_gamma2) / (1.0 + i * i - 2.0 * i * cos_gamma).powf(1.5);
        let c1 = 1.0 + a * (b / (cos_theta + 0.01)).exp();
        let c2 = cc + d * (e * gamma).exp() + f * cos_gamma2 + g * chi + h * zenith;
        c1 * c2 * c.radiance * CIE_Y_NORMALIZATION
    };
    Color::new(f(&channels[0]), f(&channels[1]), f(&channels[2]))
}

/// Radiance of the sun's disk (uniform, before `sun_scale`) for the default aperture, at
/// solar elevation `elevation` (radians); below 2° it is the 2° value, as in Mitsuba.
pub fn sun_radiance(turbidity: f32, elevation: f32) -> Color {
    let (t0, ft) = axis(turbidity - 1.0, TURBIDITIES);
    let (e0, fe) = axis((elevation.to_degrees() - 2.0) / 3.0, SUN_ELEVATIONS);
    let mut c = Color::ZERO;
    for (ti, wt) in [(t0, 1.0 - ft), (t0 + 1, ft)] {
        for (ei, we) in [(e0, 1.0 - fe), (e0 + 1, fe)] {
            let base = SKY_PARAMS_LEN + SKY_RAD_LEN + (ti * SUN_ELEVATIONS + ei) * 3;
            c += wt * we * Color::new(value(base), value(base + 1), value(base + 2));
        }
    }
    c
}

/// Half-angle (radians, f32 as Mitsuba's `deg_to_rad(0.5 * aperture)`) of a sun of full
/// `aperture_degrees`.
pub fn sun_half_angle(aperture_degrees: f32) -> f32 {
    (0.5 * aperture_degrees) * DEG
}

/// Factor that keeps the sun's irradiance when its aperture changes: the default disk's
/// solid angle over this one's, with Mitsuba's f32 `1 − cos` (which rounds by up to a few
/// tenths of a percent for sub-degree disks).
pub fn sun_area_ratio(half_angle: f32) -> f32 {
    let default_half = (std::f64::consts::PI * (0.5 * 0.5358) / 180.0) as f32;
    (1.0 - default_half.cos()) / (1.0 - half_angle.cos())
}

/// Angle between unit vectors, accurate for small and large angles (Dr.Jit's `unit_angle`).
pub fn unit_angle(a: Vec3, b: Vec3) -> f32 {
    let dot = a.dot(b);
    let inner = 2.0 * (0.5 * (b - a).length()).min(1.0).asin();
    let outer = PI - 2.0 * (0.5 * (b + a).length()).min(1.0).asin();
    if dot >= 0.0 {
        inner
    } else {
        outer
    }
}

/// Where and when the sun is computed; defaults are Mitsuba 3's (Tokyo, 10 July 2010, 15:00).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SolarTime {
    pub year: i32,
    pub month: i32,
    pub day: i32,
    pub hour: f32,
    pub minute: f32,
    pub second: f32,
    /// Degrees north.
    pub latitude: f32,
    /// Degrees east.
    pub longitude: f32,
    /// Hours ahead of UTC.
    pub timezone: f32,
}

impl Default for SolarTime {
    fn default() -> Self {
        SolarTime {
            year: 2010,
            month: 7,
            day: 10,
            hour: 15.0,
            minute: 0.0,
            second: 0.0,
            latitude: 35.6894,
            longitude: 139.6917,
            timezone: 9.0,
        }
    }
}

/// Unit direction toward the sun in the local frame (+z zenith), by Blanco-Muriel et al.'s
/// algorithm in Mitsuba's arrangement: azimuth measured from north through east, turned by
/// 180° (local +x points south, +y west), and its parallax term added to the zenith angle.
pub fn solar_direction(t: &SolarTime) -> Vec3 {
    let dec_hours = t.hour - t.timezone + (t.minute + t.second / 60.0) / 60.0;
    // Integer arithmetic truncates toward zero, as in C.
    let aux1 = (t.month - 14) / 12;
    let aux2 = (1461 * (t.year + 4800 + aux1)) / 4 + (367 * (t.month - 2 - 12 * aux1)) / 12
        - (3 * ((t.year + 4900 + aux1) / 100)) / 4
        + t.day
        - 32075;
    let julian = aux2 as f32 - 0.5 + dec_hours / 24.0;
    let n = julian - 2451545.0;

    let omega = 2.1429 - 0.0010394594 * n;
    let mean_longitude = 4.8950630 + 0.017202791698 * n;
    let anomaly = 6.2400600 + 0.0172019699 * n;
    let ecliptic_longitude = mean_longitude + 0.03341607 * anomaly.sin() + 0.00034894 * (2.0 * anomaly).sin()
        - 0.0001134
        - 0.0000203 * omega.sin();
    let obliquity = 0.4090928 - 6.2140e-9 * n + 0.0000396 * omega.cos();

    let sin_long = ecliptic_longitude.sin();
    let mut right_ascension = (obliquity.cos() * sin_long).atan2(ecliptic_longitude.cos());
    if right_ascension < 0.0 {
        right_ascension += TAU;
    }
    let declination = (obliquity.sin() * sin_long).asin();

    let gmst = 6.6974243242 + 0.0657098283 * n + dec_hours;
    let lmst = (gmst * 15.0 + t.longitude) * DEG;
    let latitude = t.latitude * DEG;
    let (sin_lat, cos_lat) = latitude.sin_cos();
    let hour_angle = lmst - right_ascension;
    let cos_ha = hour_angle.cos();
    let mut zenith =
        (cos_lat * cos_ha * declination.cos() + declination.sin() * sin_lat).clamp(-1.0, 1.0).acos();
    let mut azimuth = (-hour_angle.sin()).atan2(declination.tan() * cos_lat - sin_lat * cos_ha);
    if azimuth < 0.0 {
        azimuth += TAU;
    }
    const EARTH_RADIUS_OVER_AU: f32 = (6371.01 / 149597890.0) as f32;
    zenith += EARTH_RADIUS_OVER_AU * zenith.sin();
    let phi = azimuth - PI;
    let (sin_t, cos_t) = zenith.sin_cos();
    Vec3::new(phi.cos() * sin_t, phi.sin() * sin_t, cos_t)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tables_are_finite_and_the_sky_is_positive() {
        for i in 0..SKY_PARAMS_LEN + SKY_RAD_LEN + SUN_LEN {
            assert!(value(i).is_finite());
        }
        let ch = sky_channels(3.0, Color::splat(0.3), 0.5);
        let l = sky_radiance(&ch, 1.0, 1.0);
        assert!(l.min_element() > 0.0, "{l}");
    }

    #[test]
    fn unit_angle_matches_acos() {
        let a = Vec3::new(0.3, 0.4, (1.0f32 - 0.25).sqrt()).normalize();
        for b in [Vec3::X, Vec3::Z, -a, a, Vec3::new(-0.6, 0.0, 0.8)] {
            assert!((unit_angle(a, b) - a.dot(b).clamp(-1.0, 1.0).acos()).abs() < 2e-3);
        }
    }

    #[test]
    fn default_aperture_has_unit_area_ratio() {
        assert_eq!(sun_area_ratio(sun_half_angle(DEFAULT_SUN_APERTURE_DEGREES)), 1.0);
    }
}
