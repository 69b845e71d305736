//! Where the sun is: elevation and azimuth for a place and a moment, by the NOAA solar-position
//! algorithm (the NOAA Global Monitoring Laboratory's Solar Calculator and its spreadsheet, which
//! implement the low-accuracy solar theory of Meeus, *Astronomical Algorithms*, 1991, ch. 24–27 there,
//! ch. 25 and 28 in the 2nd edition: geometric mean longitude and anomaly, equation of centre,
//! apparent longitude with the nutation/aberration term, obliquity, declination, equation of time).
//! Stated accuracy ±0.01° in position for 1800–2100 (NOAA); the refraction correction is NOAA's
//! piecewise formula (Saemundsson/Bennett for the upper part, ch. 16 of Meeus). ΔT = TT − UT (about
//! 1 min) is ignored: the sun moves 0.0007° in that time.
//!
//! Times are civil: a date, a clock time and the zone's offset from UTC, written
//! `YYYY-MM-DDTHH:MM[:SS](Z|±HH:MM)` ([`LocalTime::parse`]).

use super::RenderError;

/// A place on the Earth.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Place {
    /// Geodetic latitude, degrees north (−90 to 90).
    pub latitude_deg: f64,
    /// Longitude, degrees east (−180 to 180).
    pub longitude_deg: f64,
}

impl Place {
    /// `LAT,LON` in degrees (north and east positive).
    pub fn parse(s: &str) -> Result<Self, RenderError> {
        let bad = || {
            RenderError(format!(
                "{s:?} is not LAT,LON in degrees (e.g. 29.52,103.33)"
            ))
        };
        let (a, b) = s.split_once(',').ok_or_else(bad)?;
        let lat: f64 = a.trim().parse().map_err(|_| bad())?;
        let lon: f64 = b.trim().parse().map_err(|_| bad())?;
        if !(lat.is_finite() && (-90.0..=90.0).contains(&lat)) {
            return Err(RenderError(format!(
                "latitude {lat} is out of range (-90 to 90)"
            )));
        }
        if !(lon.is_finite() && (-180.0..=180.0).contains(&lon)) {
            return Err(RenderError(format!(
                "longitude {lon} is out of range (-180 to 180)"
            )));
        }
        Ok(Self {
            latitude_deg: lat,
            longitude_deg: lon,
        })
    }
}

/// The Golden Summit (Jinding, 金顶) of Mount Emei, Sichuan, where the paper's Fig. 8 is set:
/// 29.52° N, 103.33° E (the summit is about 3077 m high).
pub const JINDING: Place = Place {
    latitude_deg: 29.52,
    longitude_deg: 103.33,
};
/// Altitude of the Golden Summit, m.
pub const JINDING_ALTITUDE_M: f64 = 3077.0;

/// A civil date and time with its offset from UTC.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LocalTime {
    pub year: i64,
    pub month: u32,
    pub day: u32,
    pub hour: u32,
    pub minute: u32,
    pub second: f64,
    /// Offset of the zone from UTC, minutes (China Standard Time: +480).
    pub offset_min: i32,
}

/// Days from 1970-01-01 to the proleptic Gregorian date (Hinnant's `days_from_civil`).
fn days_from_civil(y: i64, m: u32, d: u32) -> i64 {
    let y = if m <= 2 { y - 1 } else { y };
    let era = if y >= 0 { y } else { y - 399 } / 400;
    let yoe = y - era * 400;
    let mp = (m as i64 + 9) % 12;
    let doy = (153 * mp + 2) / 5 + d as i64 - 1;
    let doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
    era * 146_097 + doe - 719_468
}

fn days_in_month(y: i64, m: u32) -> u32 {
    match m {
        1 | 3 | 5 | 7 | 8 | 10 | 12 => 31,
        4 | 6 | 9 | 11 => 30,
        _ if (y % 4 == 0 && y % 100 != 0) || y % 400 == 0 => 29,
        _ => 28,
    }
}

impl LocalTime {
    /// Parse `YYYY-MM-DDTHH:MM[:SS](Z|±HH:MM)` (ISO 8601 / RFC 3339 with minutes; the offset is
    /// required, so a time means one instant).
    pub fn parse(s: &str) -> Result<Self, RenderError> {
        let bad = |why: &str| {
            RenderError(format!(
                "{s:?} is not a local time YYYY-MM-DDTHH:MM[:SS]+HH:MM ({why})"
            ))
        };
        let (date, rest) = s
            .split_once(['T', ' '])
            .ok_or_else(|| bad("no T between date and time"))?;
        let d: Vec<&str> = date.split('-').collect();
        if d.len() != 3 {
            return Err(bad("the date is not YYYY-MM-DD"));
        }
        let num = |x: &str, what: &str| -> Result<i64, RenderError> {
            if x.is_empty() || !x.bytes().all(|b| b.is_ascii_digit()) {
                return Err(bad(what));
            }
            x.parse::<i64>().map_err(|_| bad(what))
        };
        let year = num(d[0], "year")?;
        let month = num(d[1], "month")? as u32;
        let day = num(d[2], "day")? as u32;
        if !(1800..=2200).contains(&year) {
            return Err(bad("years 1800 to 2200"));
        }
        if !(1..=12).contains(&month) || day < 1 || day > days_in_month(year, month) {
            return Err(bad("no such date"));
        }
        let zone_at = rest
            .find(['Z', 'z', '+', '-'])
            .ok_or_else(|| bad("no UTC offset: end with Z or ±HH:MM"))?;
        let (clock, zone) = rest.split_at(zone_at);
        let offset_min = match zone {
            "Z" | "z" => 0,
            z => {
                let sign = if z.starts_with('-') { -1 } else { 1 };
                let (h, m) = z[1..]
                    .split_once(':')
                    .ok_or_else(|| bad("the offset is not ±HH:MM"))?;
                let (h, m) = (num(h, "offset hours")?, num(m, "offset minutes")?);
                if h > 14 || m > 59 {
                    return Err(bad("offsets within ±14:00"));
                }
                sign * (h * 60 + m) as i32
            }
        };
        let c: Vec<&str> = clock.split(':').collect();
        if c.len() < 2 || c.len() > 3 {
            return Err(bad("the time is not HH:MM[:SS]"));
        }
        let hour = num(c[0], "hour")? as u32;
        let minute = num(c[1], "minute")? as u32;
        let second = match c.get(2) {
            Some(x) => x
                .parse::<f64>()
                .ok()
                .filter(|v| (0.0..60.0).contains(v))
                .ok_or_else(|| bad("seconds"))?,
            None => 0.0,
        };
        if hour > 23 || minute > 59 {
            return Err(bad("hours 0 to 23, minutes 0 to 59"));
        }
        Ok(Self {
            year,
            month,
            day,
            hour,
            minute,
            second,
            offset_min,
        })
    }

    /// The Julian Day (UT) of this instant.
    pub fn julian_day(&self) -> f64 {
        let days = days_from_civil(self.year, self.month, self.day) as f64;
        let minutes = self.hour as f64 * 60.0 + self.minute as f64 + self.second / 60.0
            - self.offset_min as f64;
        2_440_587.5 + days + minutes / 1440.0
    }
}

/// The sun's place in the sky and the quantities on the way.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SunPosition {
    /// Apparent elevation above the horizon, degrees, with refraction.
    pub elevation_deg: f64,
    /// Geometric elevation, degrees, without refraction.
    pub true_elevation_deg: f64,
    /// Azimuth east of north, degrees (0 to 360).
    pub azimuth_deg: f64,
    /// Declination, degrees.
    pub declination_deg: f64,
    /// Apparent ecliptic longitude, degrees.
    pub apparent_longitude_deg: f64,
    /// Equation of time (apparent minus mean solar time), minutes.
    pub equation_of_time_min: f64,
}

/// The sun's declination, apparent longitude and the equation of time at Julian Day `jd`
/// (NOAA spreadsheet columns G–V; Meeus ch. 25 low accuracy and eq. 28.3).
fn solar_coordinates(jd: f64) -> (f64, f64, f64) {
    let t = (jd - 2_451_545.0) / 36_525.0;
    let l0 = (280.46646 + t * (36000.76983 + t * 0.0003032)).rem_euclid(360.0);
    let m = 357.52911 + t * (35999.05029 - 0.0001537 * t);
    let e = 0.016708634 - t * (0.000042037 + 0.0000001267 * t);
    let mr = m.to_radians();
    let c = mr.sin() * (1.914602 - t * (0.004817 + 0.000014 * t))
        + (2.0 * mr).sin() * (0.019993 - 0.000101 * t)
        + (3.0 * mr).sin() * 0.000289;
    let true_long = l0 + c;
    let omega = (125.04 - 1934.136 * t).to_radians();
    let lambda = true_long - 0.00569 - 0.00478 * omega.sin();
    let eps0 = 23.0 + (26.0 + (21.448 - t * (46.815 + t * (0.00059 - t * 0.001813))) / 60.0) / 60.0;
    let eps = (eps0 + 0.00256 * omega.cos()).to_radians();
    let dec = (eps.sin() * lambda.to_radians().sin()).asin().to_degrees();
    let y = (eps / 2.0).tan().powi(2);
    let l0r = l0.to_radians();
    let eot = 4.0
        * (y * (2.0 * l0r).sin() - 2.0 * e * mr.sin() + 4.0 * e * y * mr.sin() * (2.0 * l0r).cos()
            - 0.5 * y * y * (4.0 * l0r).sin()
            - 1.25 * e * e * (2.0 * mr).sin())
        .to_degrees();
    (dec, lambda.rem_euclid(360.0), eot)
}

/// Atmospheric refraction at geometric elevation `e` degrees, degrees (NOAA's approximation).
pub fn refraction_deg(e: f64) -> f64 {
    let arcsec = if e > 85.0 {
        0.0
    } else if e > 5.0 {
        let t = e.to_radians().tan();
        58.1 / t - 0.07 / t.powi(3) + 0.000086 / t.powi(5)
    } else if e > -0.575 {
        1735.0 + e * (-518.2 + e * (103.4 + e * (-12.79 + e * 0.711)))
    } else {
        -20.772 / e.to_radians().tan()
    };
    arcsec / 3600.0
}

/// The sun seen from `place` at `time`.
pub fn sun_position(place: Place, time: &LocalTime) -> SunPosition {
    let jd = time.julian_day();
    let (dec, lambda, eot) = solar_coordinates(jd);
    // Minutes of the UT day, then true solar time at the longitude.
    let ut_min = ((jd + 0.5).fract()) * 1440.0;
    let tst = (ut_min + eot + 4.0 * place.longitude_deg).rem_euclid(1440.0);
    let ha = (tst / 4.0 - 180.0).to_radians();
    let (lat, d) = (place.latitude_deg.to_radians(), dec.to_radians());
    let sin_e = lat.sin() * d.sin() + lat.cos() * d.cos() * ha.cos();
    let e = sin_e.clamp(-1.0, 1.0).asin().to_degrees();
    // Azimuth from north through east: atan2(sin H, cos H sin φ − tan δ cos φ) + 180°.
    let az = (ha
        .sin()
        .atan2(ha.cos() * lat.sin() - d.tan() * lat.cos())
        .to_degrees()
        + 180.0)
        .rem_euclid(360.0);
    SunPosition {
        elevation_deg: e + refraction_deg(e),
        true_elevation_deg: e,
        azimuth_deg: az,
        declination_deg: dec,
        apparent_longitude_deg: lambda,
        equation_of_time_min: eot,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(s: &str) -> LocalTime {
        LocalTime::parse(s).unwrap()
    }

    #[test]
    fn julian_days_match_meeus() {
        // Meeus, Astronomical Algorithms (2nd ed.), ch. 7: J2000.0 = 2451545.0, 1957 Oct 4.81 =
        // 2436116.31, 1992 Oct 13.0 = 2448908.5 (Example 25.a).
        assert_eq!(at("2000-01-01T12:00Z").julian_day(), 2_451_545.0);
        assert!((at("1957-10-04T19:26:24Z").julian_day() - 2_436_116.31).abs() < 1e-6);
        assert_eq!(at("1992-10-13T08:00+08:00").julian_day(), 2_448_908.5);
    }

    #[test]
    fn the_sun_of_1992_october_13_is_where_meeus_puts_it() {
        // Meeus Example 25.a (low accuracy, 1992 Oct 13.0 TD): apparent longitude 199.90895°,
        // declination −7.78507°; Example 28.b: equation of time 13 min 42.7 s.
        let (dec, lambda, eot) = solar_coordinates(2_448_908.5);
        assert!((lambda - 199.90895).abs() < 0.002, "{lambda}");
        assert!((dec - -7.78507).abs() < 0.002, "{dec}");
        assert!((eot - 13.712).abs() < 0.02, "{eot}");
    }

    #[test]
    fn at_true_solar_noon_the_sun_is_due_south_at_ninety_minus_latitude_plus_declination() {
        // 2005-10-01 at Jinding: noon in true solar time is 12:00 − 4·103.33 min − E in UT.
        let t0 = at("2005-10-01T00:00Z");
        let mut noon_ut_min = 720.0 - 4.0 * JINDING.longitude_deg;
        for _ in 0..3 {
            let (_, _, eot) = solar_coordinates(t0.julian_day() + noon_ut_min / 1440.0);
            noon_ut_min = 720.0 - 4.0 * JINDING.longitude_deg - eot;
        }
        let mut t = t0;
        t.hour = (noon_ut_min / 60.0) as u32;
        t.minute = (noon_ut_min % 60.0) as u32;
        t.second = (noon_ut_min * 60.0) % 60.0;
        let p = sun_position(JINDING, &t);
        assert!((p.azimuth_deg - 180.0).abs() < 0.01, "{p:?}");
        assert!(
            (p.true_elevation_deg - (90.0 - JINDING.latitude_deg + p.declination_deg)).abs() < 1e-4,
            "{p:?}"
        );
        // Afternoon: the sun is west of south and lower.
        let later = sun_position(JINDING, &at("2005-10-01T16:00+08:00"));
        assert!(
            later.azimuth_deg > 200.0 && later.azimuth_deg < 270.0,
            "{later:?}"
        );
        assert!(later.elevation_deg < p.elevation_deg);
    }

    #[test]
    fn the_equinox_sun_rises_due_east_on_the_equator() {
        // 2024 March equinox 03:06 UT: declination ≈ 0. At longitude 0 the sun rises near 06:07 UT
        // (equation of time −7.4 min), at azimuth ≈ 90°.
        let p = sun_position(
            Place {
                latitude_deg: 0.0,
                longitude_deg: 0.0,
            },
            &at("2024-03-20T06:07:30Z"),
        );
        assert!(p.declination_deg.abs() < 0.1, "{p:?}");
        assert!((p.azimuth_deg - 90.0).abs() < 0.1, "{p:?}");
        assert!(p.true_elevation_deg.abs() < 0.2, "{p:?}");
        assert!((refraction_deg(0.0) - 0.482).abs() < 0.01);
    }

    #[test]
    fn bad_times_and_places_are_refused() {
        for s in [
            "2005-10-01",
            "2005-10-01T15:00",
            "2005-13-01T15:00+08:00",
            "2005-02-29T15:00+08:00",
            "2005-10-01T25:00+08:00",
            "2005-10-01T15:00+08",
            "05-10-01T15:00Z",
        ] {
            assert!(LocalTime::parse(s).is_err(), "{s}");
        }
        assert!(LocalTime::parse("2004-02-29T15:00-03:30").is_ok());
        for s in ["29.5", "95,10", "10,190", "a,b"] {
            assert!(Place::parse(s).is_err(), "{s}");
        }
        assert_eq!(Place::parse("29.52, 103.33").unwrap(), JINDING);
    }
}
