//! Geometry images of analytic surfaces with their exact sidebands: the built-in inputs of the demo, the tests and
//! `corpus/`. Each is sampled at the grid points (i/(n−1), j/(n−1)) of the unit square; samples of one surface
//! point on the border are made bit-identical, as a converter must make them.

use crate::error::{param, Result};
use crate::image::{max_sample, GeometryImage, SampleGrid};
use crate::sideband::Sideband;
use std::f64::consts::PI;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Shape {
    /// Genus 1, closed: R = 1, r = 0.4; opposite sides of the square identified (`a b ā b̄`).
    Torus,
    /// Genus 0, closed: an ellipsoid (1, 0.8, 0.6) through the octahedral flattening (`a ā b b̄ c c̄ d d̄`).
    Sphere,
    /// Genus 0 with two boundary loops: an open tube of varying radius (`∂ a ∂ ā`).
    Tube,
}

impl Shape {
    pub const ALL: [Shape; 3] = [Shape::Torus, Shape::Sphere, Shape::Tube];

    pub fn name(self) -> &'static str {
        match self {
            Shape::Torus => "torus",
            Shape::Sphere => "sphere",
            Shape::Tube => "tube",
        }
    }

    pub fn from_name(s: &str) -> Option<Shape> {
        Shape::ALL.into_iter().find(|x| x.name() == s)
    }

    /// Genus and number of boundary loops of the surface.
    pub fn topology(self) -> (u32, u32) {
        match self {
            Shape::Torus => (1, 0),
            Shape::Sphere => (0, 0),
            Shape::Tube => (0, 2),
        }
    }

    pub fn sideband(self, n: usize) -> Result<Sideband> {
        match self {
            Shape::Torus => Sideband::torus(n),
            Shape::Sphere => Sideband::octahedral(n),
            Shape::Tube => Sideband::tube(n),
        }
    }

    /// Position and unit normal at parameter (s, t) ∈ [0, 1]².
    pub fn eval(self, s: f64, t: f64) -> ([f64; 3], [f64; 3]) {
        match self {
            Shape::Torus => {
                let (u, v) = (2.0 * PI * s, 2.0 * PI * t);
                let (r0, r1) = (1.0, 0.4);
                let ring = r0 + r1 * v.cos();
                let p = [ring * u.cos(), ring * u.sin(), r1 * v.sin()];
                (p, [v.cos() * u.cos(), v.cos() * u.sin(), v.sin()])
            }
            Shape::Sphere => {
                let d = octahedral_direction(2.0 * s - 1.0, 2.0 * t - 1.0);
                let axes = [1.0, 0.8, 0.6];
                let p = [0, 1, 2].map(|a| axes[a] * d[a]);
                (p, normalize([0, 1, 2].map(|a| d[a] / axes[a])))
            }
            Shape::Tube => {
                let u = 2.0 * PI * s;
                let z = 2.0 * t;
                let r = 0.5 + 0.15 * (PI * z).sin();
                let dr = 0.15 * PI * (PI * z).cos();
                (
                    [r * u.cos(), r * u.sin(), z],
                    normalize([u.cos(), u.sin(), -dr]),
                )
            }
        }
    }

    /// The n×n geometry image (12-bit) and its sideband.
    pub fn geometry_image(self, n: usize) -> Result<(GeometryImage, Sideband)> {
        if n < 3 || !(n - 1).is_multiple_of(2) {
            return param(format!("analytic surfaces need an odd n ≥ 3, not {n}"));
        }
        let sideband = self.sideband(n)?;
        let d = (n - 1) as f64;
        let mut pos: Vec<[f64; 3]> = (0..n * n)
            .map(|k| self.eval((k % n) as f64 / d, (k / n) as f64 / d).0)
            .collect();
        for (k, &to) in sideband.fuse_map().iter().enumerate() {
            pos[k] = pos[to];
        }
        Ok((GeometryImage::from_positions(n, &pos, 12)?, sideband))
    }

    /// An m×m normal map with texel (a, b) at parameter (a/(m − 1), b/(m − 1)), so that texel centres line up with
    /// the geometry grid's corners under the paper's texture coordinates (§4; `spec/gim.md` §8).
    pub fn normal_map(self, m: usize, bit_depth: u8) -> Result<SampleGrid> {
        let max = f64::from(max_sample(bit_depth));
        let samples = (0..m * m)
            .map(|k| {
                let nrm = self
                    .eval(
                        (k % m) as f64 / (m - 1) as f64,
                        (k / m) as f64 / (m - 1) as f64,
                    )
                    .1;
                nrm.map(|v| ((v + 1.0) / 2.0 * max).round().clamp(0.0, max) as u16)
            })
            .collect();
        SampleGrid::new(m, bit_depth, samples)
    }
}

/// Inverse octahedral map: (s, t) ∈ [−1, 1]² to a unit vector; the lower half folds out to the square's corners.
fn octahedral_direction(s: f64, t: f64) -> [f64; 3] {
    let z = 1.0 - s.abs() - t.abs();
    let (x, y) = if z < 0.0 {
        ((1.0 - t.abs()) * s.signum(), (1.0 - s.abs()) * t.signum())
    } else {
        (s, t)
    };
    normalize([x, y, z])
}

fn normalize(v: [f64; 3]) -> [f64; 3] {
    let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    v.map(|c| c / l)
}
