//! The procedural scene of an episode, drawn from its seed: the sun, the ground's texture
//! (a band-limited sum of value-noise octaves, each faded out where a pixel's footprint on
//! the ground is wider than its cells), the vehicle's colour, and the objects of the desert
//! (trees in groves, bushes, rocks and vehicle-sized confusers), generated cell by cell from
//! a counter-based hash so that any part of the infinite ground is the same whenever and
//! from wherever it is seen. No asset files.

use glam::{DVec2, DVec3};
use serde::Serialize;

use crate::error::Result;
use crate::hash::{hash, mix, tag, unit};
use crate::settings::RenderSettings;
use aerotrack_geometry::Terrain;

/// Side of a ground cell of the object generator, metres.
pub const CELL_M: f64 = 16.0;
/// Most objects of one kind in one cell.
const MAX_PER_CELL: u64 = 24;
/// Side of the texture's noise table (a power of two).
const TABLE: usize = 256;
/// Octaves of the ground texture: cells from 256 m down to 256/2¹³ m ≈ 3 cm, which a
/// 1024-px frame at 400× and 300 m resolves (about 1.6 cm a pixel).
pub(crate) const OCTAVES: usize = 14;
/// The coarsest octave's cell, metres.
const COARSEST_M: f64 = 256.0;

/// What an object is: it decides its shape (an oriented box for the vehicle and the wrecks,
/// an ellipsoid for the rest) and its id class.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum ObjectKind {
    /// The tracked vehicle (a box of the world's size).
    Vehicle,
    /// A tree: an ellipsoid crown above the ground.
    Tree,
    /// A bush: a low ellipsoid on the ground.
    Bush,
    /// A rock: a flattened ellipsoid, partly buried.
    Rock,
    /// A wreck: a box of a vehicle's size and colours.
    Wreck,
    /// A rock of a vehicle's size and colour.
    CarRock,
}

impl ObjectKind {
    /// Whether the shape is an oriented box (otherwise an ellipsoid).
    pub fn is_box(self) -> bool {
        matches!(self, ObjectKind::Vehicle | ObjectKind::Wreck)
    }
}

/// One object of the scene: a convex shape (box or ellipsoid by its kind) with a heading.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Object {
    /// What it is.
    pub kind: ObjectKind,
    /// Centre of the shape (world, metres).
    pub centre: DVec3,
    /// Half extents along its heading, across it and up (metres): the box's half sides or
    /// the ellipsoid's radii.
    pub half: DVec3,
    /// (cos, sin) of the heading, counter-clockwise from east.
    #[serde(skip)]
    pub dir: DVec2,
    /// Linear albedo (red, green, blue).
    pub albedo: [f32; 3],
}

impl Object {
    /// An object of `kind` centred at `centre` with half extents `half` and heading
    /// `heading_rad`.
    pub fn new(
        kind: ObjectKind,
        centre: DVec3,
        half: DVec3,
        heading_rad: f64,
        albedo: [f32; 3],
    ) -> Self {
        let (s, c) = libm::sincos(heading_rad);
        Self {
            kind,
            centre,
            half,
            dir: DVec2::new(c, s),
            albedo,
        }
    }

    /// A world displacement in the object's frame (along, left, up).
    #[inline]
    pub(crate) fn local(&self, v: DVec3) -> DVec3 {
        DVec3::new(
            self.dir.x * v.x + self.dir.y * v.y,
            -self.dir.y * v.x + self.dir.x * v.y,
            v.z,
        )
    }

    /// A local direction back in the world frame.
    #[inline]
    pub(crate) fn world(&self, l: DVec3) -> DVec3 {
        DVec3::new(
            self.dir.x * l.x - self.dir.y * l.y,
            self.dir.y * l.x + self.dir.x * l.y,
            l.z,
        )
    }

    /// The ray parameter `t > 0` where the ray `origin + t·d` enters the shape, or `None`.
    #[inline(always)]
    pub fn intersect(&self, origin: DVec3, d: DVec3) -> Option<f64> {
        let o = self.local(origin - self.centre);
        let l = self.local(d);
        if self.kind.is_box() {
            let h = self.half;
            let mut t0 = f64::NEG_INFINITY;
            let mut t1 = f64::INFINITY;
            for (oc, (dc, hc)) in [(o.x, (l.x, h.x)), (o.y, (l.y, h.y)), (o.z, (l.z, h.z))] {
                if dc == 0.0 {
                    if oc.abs() > hc {
                        return None;
                    }
                    continue;
                }
                let inv = 1.0 / dc;
                let a = (-hc - oc) * inv;
                let b = (hc - oc) * inv;
                t0 = t0.max(a.min(b));
                t1 = t1.min(a.max(b));
            }
            (t0 <= t1 && t0 > 0.0).then_some(t0)
        } else {
            let o = o / self.half;
            let l = l / self.half;
            let a = l.dot(l);
            let b = o.dot(l);
            let c = o.dot(o) - 1.0;
            let disc = b * b - a * c;
            if disc < 0.0 {
                return None;
            }
            let t = (-b - disc.sqrt()) / a;
            (t > 0.0).then_some(t)
        }
    }

    /// The outward unit normal at a surface point `p`, and the point in the shape's
    /// normalised local frame (each coordinate in [−1, 1]).
    #[inline(always)]
    pub(crate) fn normal_at(&self, p: DVec3) -> (DVec3, DVec3) {
        let q = self.local(p - self.centre) / self.half;
        let n = if self.kind.is_box() {
            let a = q.abs();
            if a.x >= a.y && a.x >= a.z {
                DVec3::new(q.x.signum(), 0.0, 0.0)
            } else if a.y >= a.z {
                DVec3::new(0.0, q.y.signum(), 0.0)
            } else {
                DVec3::new(0.0, 0.0, q.z.signum())
            }
        } else {
            q / self.half
        };
        (self.world(n).normalize(), q)
    }

    /// The corners of the shape's bounding box (world).
    pub(crate) fn bounds(&self) -> [DVec3; 8] {
        let mut out = [DVec3::ZERO; 8];
        for (k, o) in out.iter_mut().enumerate() {
            let s = DVec3::new(
                if k & 1 == 0 { -1.0 } else { 1.0 },
                if k & 2 == 0 { -1.0 } else { 1.0 },
                if k & 4 == 0 { -1.0 } else { 1.0 },
            );
            *o = self.centre + self.world(s * self.half);
        }
        out
    }
}

/// The vehicle colours a scene draws from (linear albedo): white, silver, black, olive, tan,
/// red, blue.
const PALETTE: [[f32; 3]; 7] = [
    [0.72, 0.72, 0.70],
    [0.42, 0.44, 0.47],
    [0.04, 0.04, 0.05],
    [0.10, 0.16, 0.07],
    [0.45, 0.36, 0.22],
    [0.45, 0.06, 0.05],
    [0.06, 0.12, 0.35],
];

/// Sand, gravel and pale crust: the ground's three albedos (linear).
const SAND: [f32; 3] = [0.56, 0.41, 0.25];
const GRAVEL: [f32; 3] = [0.38, 0.31, 0.23];
const CRUST: [f32; 3] = [0.66, 0.55, 0.40];

/// The cell of the noise table that holds v: an integer n with v − n in [0, 1] as a float,
/// and its low bits as an integer (two's complement, to be masked), for |v| < 2⁵¹; beyond
/// that, something finite. Adding 1.5 · 2⁵² rounds v − ½ (exact here) to the nearest
/// integer, held in the low bits of the sum's mantissa: floor(v) for every v that is not an
/// integer, and v or v − 1 for an integer v (a tie), where the bilinear lookup gives the
/// same value from either cell (at fraction 0 of one, 1 of the other). No float-to-integer
/// conversion (baseline x86-64 has no rounding instruction, and Rust's saturating `as`
/// adds compares and selects to the truncation) and no branch or select on the rounding
/// direction, which is as good as random from one octave to the next.
#[inline(always)]
fn floor(v: f64) -> (f64, usize) {
    const ROUND: f64 = 6_755_399_441_055_744.0;
    let s = (v - 0.5) + ROUND;
    (s - ROUND, s.to_bits() as usize)
}

/// The scene of one episode: everything about the picture that the episode seed decides.
#[derive(Clone, Debug)]
pub struct Scene {
    seed: u64,
    terrain: Terrain,
    densities: [f64; 4],
    texture: bool,
    sun: DVec3,
    vehicle_albedo: [f32; 3],
    // The noise table, each entry with its right-hand neighbour (wrapped): one load gives
    // the two values a row of the bilinear lookup needs.
    pairs: Box<[[f32; 2]; TABLE * TABLE]>,
    // Per octave: rotation (cos, sin), and the map from ground metres to table cells (the
    // rotation over the cell size) with its offset, [m00, m01, m10, m11, o0, o1].
    octave_rot: [DVec2; OCTAVES],
    octave_off: [DVec2; OCTAVES],
    octave_map: [[f64; 6]; OCTAVES],
    placed: Vec<Object>,
}

impl Scene {
    /// The scene of episode `episode_seed` under `settings` (checked first): the sun's
    /// azimuth (uniform) and elevation (25–65°), the vehicle's colour, the texture's noise
    /// table and octave offsets, all from the seed's own render stream.
    pub fn new(episode_seed: u64, settings: &RenderSettings) -> Result<Self> {
        settings.validate()?;
        let seed = hash(episode_seed, tag::RENDER, 0, 0);
        let look = |i: u64| unit(hash(seed, tag::LOOK, i, 0));
        let az = look(0) * std::f64::consts::TAU;
        let el = (25.0 + 40.0 * look(1)).to_radians();
        let (sa, ca) = libm::sincos(az);
        let (se, ce) = libm::sincos(el);
        let sun = DVec3::new(ce * ca, ce * sa, se);
        let pick = ((look(2) * PALETTE.len() as f64) as usize).min(PALETTE.len() - 1);
        let shade = (0.85 + 0.3 * look(3)) as f32;
        let vehicle_albedo = PALETTE[pick].map(|c| (c * shade).min(0.9));
        let table: Vec<f32> = (0..TABLE * TABLE)
            .map(|i| (2.0 * unit(hash(seed, tag::TEXTURE, i as u64, 0)) - 1.0) as f32)
            .collect();
        let pairs: Vec<[f32; 2]> = (0..TABLE * TABLE)
            .map(|i| {
                let right = (i & !(TABLE - 1)) | ((i + 1) & (TABLE - 1));
                [table[i], table[right]]
            })
            .collect();
        let pairs: Box<[[f32; 2]; TABLE * TABLE]> = pairs
            .into_boxed_slice()
            .try_into()
            .unwrap_or_else(|_| unreachable!("TABLE² pairs"));
        let mut octave_rot = [DVec2::X; OCTAVES];
        let mut octave_off = [DVec2::ZERO; OCTAVES];
        for k in 0..OCTAVES {
            let a = (k as f64 * 137.507_764 + 360.0 * look(10 + k as u64)).to_radians();
            let (s, c) = libm::sincos(a);
            octave_rot[k] = DVec2::new(c, s);
            octave_off[k] = DVec2::new(
                TABLE as f64 * look(40 + k as u64),
                TABLE as f64 * look(70 + k as u64),
            );
        }
        let mut octave_map = [[0.0; 6]; OCTAVES];
        for k in 0..OCTAVES {
            let (r, o) = (octave_rot[k], octave_off[k]);
            let inv = 1.0 / (COARSEST_M / (1u64 << k) as f64);
            octave_map[k] = [r.x * inv, -r.y * inv, r.y * inv, r.x * inv, o.x, o.y];
        }
        Ok(Self {
            seed,
            terrain: settings.terrain,
            octave_map,
            densities: [
                settings.tree_density_per_ha,
                settings.bush_density_per_ha,
                settings.rock_density_per_ha,
                settings.confuser_density_per_ha,
            ],
            texture: settings.texture,
            sun,
            vehicle_albedo,
            pairs,
            octave_rot,
            octave_off,
            placed: Vec::new(),
        })
    }

    /// The scene's own seed (derived from the episode's; it keys the sensor noise too).
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// The ground.
    pub fn terrain(&self) -> &Terrain {
        &self.terrain
    }

    /// Unit vector toward the sun.
    pub fn sun(&self) -> DVec3 {
        self.sun
    }

    /// Sets the sun's direction (normalised; kept above the horizon by at least 5°).
    pub fn set_sun(&mut self, toward_sun: DVec3) {
        let mut s = toward_sun.normalize();
        let min_z = libm::sin(5f64.to_radians());
        if s.z.is_nan() || s.z < min_z {
            s = DVec3::new(s.x, s.y, min_z).normalize();
        }
        self.sun = s;
    }

    /// The vehicle's albedo.
    pub fn vehicle_albedo(&self) -> [f32; 3] {
        self.vehicle_albedo
    }

    /// Sets the vehicle's albedo.
    pub fn set_vehicle_albedo(&mut self, albedo: [f32; 3]) {
        self.vehicle_albedo = albedo;
    }

    /// Adds an object by hand (beside the generated ones; drawn after them).
    pub fn place(&mut self, object: Object) {
        self.placed.push(object);
    }

    /// The objects placed by hand.
    pub fn placed(&self) -> &[Object] {
        &self.placed
    }

    /// A tree standing at (x, y) with crown radius `r` metres.
    pub fn tree(&self, x: f64, y: f64, r: f64) -> Object {
        let g = self.terrain.height(x, y);
        Object::new(
            ObjectKind::Tree,
            DVec3::new(x, y, g + 1.8 + 0.9 * r),
            DVec3::new(r, r, 0.9 * r),
            0.0,
            [0.09, 0.13, 0.05],
        )
    }

    /// The texture's noise value of octave `k` at ground point `p` (bilinear in the table,
    /// wrapped), through the octave's precomputed map to table cells.
    #[inline(always)]
    fn octave(&self, k: usize, p: DVec2) -> f32 {
        let m = &self.octave_map[k];
        let ux = m[0] * p.x + m[1] * p.y + m[4];
        let uy = m[2] * p.x + m[3] * p.y + m[5];
        self.lookup(ux, uy)
    }

    /// The bilinear value of the noise table at table coordinates (ux, uy), wrapped.
    #[inline(always)]
    fn lookup(&self, ux: f64, uy: f64) -> f32 {
        let (fx, ix) = floor(ux);
        let (fy, iy) = floor(uy);
        let ax = (ux - fx) as f32;
        let ay = (uy - fy) as f32;
        let x0 = ix & (TABLE - 1);
        let y0 = iy & (TABLE - 1);
        let y1 = (y0 + 1) & (TABLE - 1);
        let t = &*self.pairs;
        // Masked indices: every one is below TABLE², which the compiler sees.
        let at = |y: usize| t[(y * TABLE + x0) & (TABLE * TABLE - 1)];
        let ([p00, p01], [p10, p11]) = (at(y0), at(y1));
        let a = p00 + (p01 - p00) * ax;
        let b = p10 + (p11 - p10) * ax;
        a + (b - a) * ay
    }

    /// The noise of octave `k`'s rotation and offset at cells of `cell` metres.
    #[inline(always)]
    fn noise(&self, k: usize, p: DVec2, cell: f64) -> f32 {
        let r = self.octave_rot[k];
        let u =
            DVec2::new(r.x * p.x - r.y * p.y, r.y * p.x + r.x * p.y) / cell + self.octave_off[k];
        self.lookup(u.x, u.y)
    }

    /// The ground's albedo at `p` seen through a pixel whose footprint there is
    /// `footprint_m` wide: octaves whose cells are narrower than twice the footprint fade
    /// out (to their mean, 0) and those narrower than the footprint are not evaluated — the
    /// texture's mipmap, computed instead of stored.
    #[inline]
    pub fn ground_albedo(&self, p: DVec2, footprint_m: f64) -> [f32; 3] {
        self.albedo_of(self.texture_sums(p, footprint_m, 0, OCTAVES))
    }

    /// The first octave whose cells are narrower than `ratio` footprints of `footprint_m`
    /// (the renderer evaluates the coarser ones only every few pixels and interpolates).
    pub(crate) fn coarse_octaves(&self, footprint_m: f64, ratio: f64) -> usize {
        let mut cell = COARSEST_M;
        let mut k = 0;
        while k < OCTAVES && cell >= ratio * footprint_m {
            cell *= 0.5;
            k += 1;
        }
        k
    }

    /// The texture's three sums (colour, crust, brightness) over octaves `from..to` at `p`
    /// for a footprint of `footprint_m`; they add over a split of the octaves.
    #[inline(always)]
    pub(crate) fn texture_sums(
        &self,
        p: DVec2,
        footprint_m: f64,
        from: usize,
        to: usize,
    ) -> [f32; 3] {
        if !self.texture {
            return [0.0; 3];
        }
        let mut colour = 0.0f32;
        let mut crust = 0.0f32;
        let mut bright = 0.0f32;
        let mut cell = COARSEST_M / (footprint_m * (1u64 << from) as f64);
        for k in from..to {
            // cell / footprint − 1, clamped
            let w = (cell - 1.0).clamp(0.0, 1.0) as f32;
            if w == 0.0 {
                break;
            }
            let n = self.octave(k, p) * w;
            if k < 3 {
                colour += n * [0.6, 0.3, 0.15][k];
            } else if k < 6 {
                crust += n * 0.4;
            }
            bright += n * if k < 4 { 0.05 } else { 0.09 };
            cell *= 0.5;
        }
        [colour, crust, bright]
    }

    /// The albedo of the texture's sums.
    #[inline(always)]
    pub(crate) fn albedo_of(&self, sums: [f32; 3]) -> [f32; 3] {
        if !self.texture {
            return SAND;
        }
        let [colour, crust, bright] = sums;
        let g = (0.5 + colour).clamp(0.0, 1.0);
        let c = (crust - 0.25).clamp(0.0, 0.5) * 2.0;
        let b = 1.0 + bright;
        let mut out = [0.0f32; 3];
        for (ch, o) in out.iter_mut().enumerate() {
            let base = SAND[ch] + (GRAVEL[ch] - SAND[ch]) * g;
            *o = (base + (CRUST[ch] - base) * c) * b;
        }
        out
    }

    /// A low-frequency modulation of `p` in [−1, 1], the same at every footprint (groves,
    /// leaf mottling).
    #[inline(always)]
    pub(crate) fn mottle(&self, p: DVec2, cell: f64) -> f32 {
        self.noise(OCTAVES / 2, p, cell)
    }

    /// Appends the generated objects of ground cell (cx, cy) to `out`, in a fixed order.
    pub(crate) fn cell_objects(&self, cx: i64, cy: i64, out: &mut Vec<Object>) {
        let base = hash(self.seed, tag::CELL, cx as u64, cy as u64);
        let x0 = cx as f64 * CELL_M;
        let y0 = cy as f64 * CELL_M;
        let area_ha = CELL_M * CELL_M / 10_000.0;
        // Groves: the trees' density is scaled by a mask of mean ≈ 1 and a 150 m scale.
        let centre = DVec2::new(x0 + 0.5 * CELL_M, y0 + 0.5 * CELL_M);
        let grove = (2.5 * f64::from(self.mottle(centre, 150.0)) + 0.6).clamp(0.0, 2.5);
        let mods = [grove, 1.0, 1.0, 1.0];
        for kind in 0..4u64 {
            let expected = self.densities[kind as usize] * area_ha * mods[kind as usize];
            let h = mix(base ^ (kind + 1).wrapping_mul(0x2545_f491_4f6c_dd1d));
            let n = ((expected + unit(h)) as u64).min(MAX_PER_CELL);
            for i in 0..n {
                let r = |j: u64| unit(hash(h, i, j, 0));
                let x = x0 + CELL_M * r(0);
                let y = y0 + CELL_M * r(1);
                let g = self.terrain.height(x, y);
                let yaw = std::f64::consts::TAU * r(2);
                let tint = (0.85 + 0.3 * r(3)) as f32;
                let obj = match kind {
                    0 => {
                        let rad = 1.5 + 2.0 * r(4);
                        let trunk = 1.0 + 1.5 * r(5);
                        Object::new(
                            ObjectKind::Tree,
                            DVec3::new(x, y, g + trunk + 0.9 * rad),
                            DVec3::new(rad, rad * (0.85 + 0.3 * r(6)), 0.9 * rad),
                            yaw,
                            [0.09 * tint, 0.13 * tint, 0.05 * tint],
                        )
                    }
                    1 => {
                        let rad = 0.4 + 0.8 * r(4);
                        Object::new(
                            ObjectKind::Bush,
                            DVec3::new(x, y, g + 0.2 * rad),
                            DVec3::new(rad, rad * (0.8 + 0.4 * r(5)), 0.7 * rad),
                            yaw,
                            [0.20 * tint, 0.21 * tint, 0.11 * tint],
                        )
                    }
                    2 => {
                        let a = 0.3 + 1.2 * r(4);
                        let c = a * (0.4 + 0.4 * r(6));
                        Object::new(
                            ObjectKind::Rock,
                            DVec3::new(x, y, g + 0.2 * c),
                            DVec3::new(a, a * (0.6 + 0.4 * r(5)), c),
                            yaw,
                            [0.36 * tint, 0.32 * tint, 0.27 * tint],
                        )
                    }
                    _ => {
                        let colour = PALETTE[((r(7) * 7.0) as usize).min(6)];
                        if r(8) < 0.5 {
                            let l = 3.8 + 1.2 * r(4);
                            let w = 1.6 + 0.5 * r(5);
                            let ht = 1.2 + 0.5 * r(6);
                            // Wrecks: vehicle colours, dulled by dust and rust.
                            let rust = [1.0f32, 0.8, 0.65];
                            let albedo = [0, 1, 2]
                                .map(|ch| (0.6 * colour[ch] + 0.4 * SAND[ch] * rust[ch]) * tint);
                            Object::new(
                                ObjectKind::Wreck,
                                DVec3::new(x, y, g + 0.5 * ht),
                                DVec3::new(0.5 * l, 0.5 * w, 0.5 * ht),
                                yaw,
                                albedo,
                            )
                        } else {
                            let a = 1.8 + 0.7 * r(4);
                            Object::new(
                                ObjectKind::CarRock,
                                DVec3::new(x, y, g + 0.35 * a),
                                DVec3::new(a, a * (0.4 + 0.15 * r(5)), 0.8 * a * 0.45),
                                yaw,
                                colour.map(|c| (0.7 * c + 0.3 * 0.35) * tint),
                            )
                        }
                    }
                };
                out.push(obj);
            }
        }
    }
}
