//! The spectre: the observer's silhouette shadowing the fog along the sun's rays, with the umbra and
//! penumbra of the solar disk.
//!
//! The silhouette is an ellipse in the plane through its centre `C` perpendicular to the sun's
//! direction `ŝ` (see [`Silhouette`]). A point `P` of the fog with `d = (C − P)·ŝ > 0` lies behind
//! it; the ray from `P` towards a point of the solar disk at small angular offset `ρu⃗` crosses that
//! plane at the transverse position `(P − C)⊥ + d ρ u⃗`. The blocked fraction of the disk is the share
//! of the disk's points whose crossing falls inside the ellipse: [`DISK_SAMPLES`] points of a
//! sunflower (Vogel) pattern, equal-area, so it is 1 in the umbra, 0 outside the penumbra, and in
//! between follows the overlap of the disk and the ellipse. The umbra of a width `w` ends where
//! `d ρ = w/2`, ≈ 107 w behind (optics' `umbra_length_per_width`).

use super::scene::{Silhouette, Vec3};

/// Sample points on the solar disk for the blocked fraction.
pub const DISK_SAMPLES: usize = 96;

/// One ellipse of the silhouette in the sun's frame.
#[derive(Debug, Clone, Copy)]
struct Part {
    centre: Vec3,
    a: f64,
    b: f64,
}

/// The shadow caster in the sun's frame, ready for many queries.
#[derive(Debug, Clone)]
pub struct Shadow {
    parts: Vec<Part>,
    /// [`Shadow::reach_m`], computed once (it is asked per pixel).
    reach: f64,
    sun: Vec3,
    e1: Vec3,
    e2: Vec3,
    /// Sun's angular radius, rad.
    rho: f64,
    disk: Vec<[f64; 2]>,
}

fn dot(a: Vec3, b: Vec3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

impl Shadow {
    /// For the sun towards unit vector `sun`, of angular diameter `diameter_deg`, with the eye at
    /// the origin.
    pub fn new(s: &Silhouette, sun: Vec3, diameter_deg: f64) -> Self {
        Self::of_parts(std::slice::from_ref(s), sun, diameter_deg)
    }

    /// For a silhouette made of several ellipses (a point of the disk hidden by any is hidden).
    pub fn of_parts(parts: &[Silhouette], sun: Vec3, diameter_deg: f64) -> Self {
        // e1 horizontal and perpendicular to the sun; e2 = ŝ × e1 in the plane, upward.
        let h = (sun[0] * sun[0] + sun[1] * sun[1]).sqrt().max(1e-12);
        let e1 = [sun[1] / h, -sun[0] / h, 0.0];
        let mut e2 = [
            sun[1] * e1[2] - sun[2] * e1[1],
            sun[2] * e1[0] - sun[0] * e1[2],
            sun[0] * e1[1] - sun[1] * e1[0],
        ];
        if e2[2] < 0.0 {
            e2 = e2.map(|x| -x);
        }
        // |ẑ⊥| in the plane perpendicular to ŝ is cos e; a horizontal length along the sun's
        // azimuth projects there with sin e.
        let (cos_e, sin_e) = (h, sun[2].abs());
        let rho = (diameter_deg / 2.0).to_radians();
        let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
        let disk = if rho > 0.0 {
            (0..DISK_SAMPLES)
                .map(|k| {
                    let r = ((k as f64 + 0.5) / DISK_SAMPLES as f64).sqrt();
                    let p = k as f64 * golden;
                    [r * p.cos(), r * p.sin()]
                })
                .collect()
        } else {
            vec![[0.0, 0.0]]
        };
        let parts = parts
            .iter()
            .map(|s| Part {
                centre: [0.0, 0.0, -s.centre_below_eye_m],
                a: (s.width_m / 2.0).max(1e-9),
                b: (s.height_m / 2.0 * if s.lying { sin_e } else { cos_e }).max(1e-9),
            })
            .collect::<Vec<Part>>();
        let off = (1.0 - sun[2] * sun[2]).sqrt();
        let reach = parts
            .iter()
            .map(|p| p.a.max(p.b) + p.centre[2].abs() * off)
            .fold(0.0, f64::max);
        Self {
            parts,
            reach,
            sun,
            e1,
            e2,
            rho,
            disk,
        }
    }

    /// A radius, m, beyond which (transversally, at distance `d`) nothing is shadowed:
    /// the ellipses' larger semi-axis plus their centres' offset from the eye's axis, plus the
    /// penumbra's spread `d ρ` (the caller adds that).
    pub fn reach_m(&self) -> f64 {
        self.reach
    }

    /// Sun's angular radius, rad.
    pub fn rho(&self) -> f64 {
        self.rho
    }

    /// Fraction of the solar disk that the silhouette hides from the point `p` (0 to 1).
    pub fn blocked_fraction(&self, p: Vec3) -> f64 {
        // Per part: the transverse position (x0, y0) in its frame and the spread d ρ.
        let mut near = [(0.0f64, 0.0f64, 0.0f64, 0usize); 8];
        let mut n_near = 0;
        for (k, part) in self.parts.iter().enumerate() {
            let q = [
                p[0] - part.centre[0],
                p[1] - part.centre[1],
                p[2] - part.centre[2],
            ];
            let d = -dot(q, self.sun);
            if d <= 0.0 {
                continue;
            }
            let x0 = dot(q, self.e1);
            let y0 = dot(q, self.e2);
            let spread = d * self.rho;
            // Quick tests: wholly outside, or wholly inside, the ellipse.
            let (ea, eb) = (x0 / part.a, y0 / part.b);
            let r_norm = (ea * ea + eb * eb).sqrt();
            let s_norm = spread / part.a.min(part.b);
            if r_norm > 1.0 + s_norm {
                continue;
            }
            if r_norm + s_norm < 1.0 {
                return 1.0;
            }
            if n_near < near.len() {
                near[n_near] = (x0, y0, spread, k);
                n_near += 1;
            }
        }
        if n_near == 0 {
            return 0.0;
        }
        let near = &near[..n_near];
        let inside = self
            .disk
            .iter()
            .filter(|u| {
                near.iter().any(|&(x0, y0, spread, k)| {
                    let part = &self.parts[k];
                    let x = (x0 + spread * u[0]) / part.a;
                    let y = (y0 + spread * u[1]) / part.b;
                    x * x + y * y <= 1.0
                })
            })
            .count();
        inside as f64 / self.disk.len() as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn caster(w: f64) -> Shadow {
        let s = Silhouette {
            width_m: w,
            height_m: w,
            centre_below_eye_m: 0.0,
            lying: false,
        };
        // The sun straight along +x, on the horizon (elevation only matters for the height's
        // foreshortening, absent here: cos 0 = 1).
        Shadow::new(
            &s,
            [1.0, 0.0, 0.0],
            glory_optics::solar::SUN_ANGULAR_DIAMETER_DEG,
        )
    }

    #[test]
    fn the_umbra_ends_about_107_widths_behind() {
        let w = 0.5;
        let c = caster(w);
        let end = glory_optics::solar::umbra_length_per_width() * w;
        assert_eq!(c.blocked_fraction([-0.9 * end, 0.0, 0.0]), 1.0);
        let f = c.blocked_fraction([-1.2 * end, 0.0, 0.0]);
        assert!(f < 1.0 && f > 0.5, "{f}");
        // Far behind, the disk is partly hidden: the area ratio (w/2)² / (d ρ)².
        let d = 10.0 * end;
        let ratio = (w / 2.0 / (d * c.rho())).powi(2);
        let f = c.blocked_fraction([-d, 0.0, 0.0]);
        assert!((f - ratio).abs() < 0.03, "{f} vs {ratio}");
    }

    #[test]
    fn a_second_part_adds_its_shadow_and_a_lying_one_is_foreshortened_by_the_sine() {
        let sun = super::super::scene::direction(30.0, 90.0);
        let body = Silhouette {
            width_m: 1.0,
            height_m: 1.0,
            centre_below_eye_m: 0.0,
            lying: false,
        };
        let wing = Silhouette {
            height_m: 20.0,
            lying: true,
            ..body
        };
        let one = Shadow::of_parts(&[body], sun, 0.0);
        let two = Shadow::of_parts(&[body, wing], sun, 0.0);
        // 5 m behind the eye along the sun, displaced 4 m along e2 (inside the wing's 20·sin 30°/2 =
        // 5 m semi-axis, outside the body's 0.5·cos 30° one).
        let behind = sun.map(|x| -5.0 * x);
        let p = [
            behind[0] + 4.0 * two.e2[0],
            behind[1] + 4.0 * two.e2[1],
            behind[2] + 4.0 * two.e2[2],
        ];
        assert_eq!(one.blocked_fraction(p), 0.0);
        assert_eq!(two.blocked_fraction(p), 1.0);
        let q = [
            behind[0] + 5.5 * two.e2[0],
            behind[1] + 5.5 * two.e2[1],
            behind[2] + 5.5 * two.e2[2],
        ];
        assert_eq!(two.blocked_fraction(q), 0.0);
    }

    #[test]
    fn nothing_in_front_or_to_the_side_is_shadowed() {
        let c = caster(0.5);
        assert_eq!(c.blocked_fraction([10.0, 0.0, 0.0]), 0.0);
        assert_eq!(c.blocked_fraction([-10.0, 1.0, 0.0]), 0.0);
    }
}
