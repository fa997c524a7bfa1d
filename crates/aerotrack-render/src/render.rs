//! The renderer: per pixel, a ray from the camera meets the terrain (a plane, or Newton's
//! iteration on the height function) and then, inside each object's screen rectangle, the
//! object's exact convex shape (ray casting with a depth test); shadows are rays toward the
//! sun inside each caster's shadow rectangle; shading is sun and sky light on the surface
//! normal, then Koschmieder haze on the range. Motion blur along the image motion of the
//! exposure, the optics' and turbulence's Gaussian, and the sensor noise follow as passes
//! over the linear image. Rows are processed in bands of [`BAND_ROWS`] on a thread pool;
//! every pixel's value is a function of the frame and of its own coordinates (the texture's
//! coarse anchors lie on a fixed grid, each from its own ray), so the bits do not depend on
//! the thread count. The passes over pixels are compiled for baseline x86-64 and for AVX2
//! ([`crate::simd`]), with the same bits.

use aerotrack_geometry::{CameraView, Intrinsics, MIN_DEPTH, VehicleBox, project_box};
use glam::{DVec2, DVec3};
use rayon::prelude::*;

use crate::error::{RenderError, Result};
use crate::frame::{
    Frame, FrameState, ID_GROUND, ID_OBJECT0, ID_SKY, ID_VEHICLE, Occluder, Truth, forward_of,
};
use crate::hash::{hash, mix, normals3, tag};
use crate::scene::{CELL_M, Object, ObjectKind, Scene};
use crate::settings::RenderSettings;
use crate::simd::{SimdBuild, multiversion};

/// Rows per band, the unit of work handed to a thread (fixed, so that the split is the same
/// whatever the thread count).
pub const BAND_ROWS: usize = 8;
/// Entries of the linear → sRGB table.
const LUT_SIZE: usize = 16384;
/// Largest cells enumerated for objects in one frame (wide views at low zoom).
const MAX_CELLS: usize = 40_000;
/// Sunlight and skylight (linear, per unit albedo), and the airlight the haze tends to.
const SUN: [f32; 3] = [1.0, 0.96, 0.88];
const SKY: [f32; 3] = [0.25, 0.29, 0.36];
const AIRLIGHT: [f32; 3] = [0.74, 0.78, 0.84];
const ZENITH: [f32; 3] = [0.30, 0.45, 0.78];
/// Newton steps of the ray–terrain intersection.
const NEWTON_STEPS: usize = 4;

#[derive(Clone, Copy, Debug)]
struct Px {
    t: f64,
    lit: f32,
    covered: bool,
}

impl Default for Px {
    fn default() -> Self {
        Self {
            t: f64::INFINITY,
            lit: 1.0,
            covered: false,
        }
    }
}

/// A pixel rectangle `[i0, i1) × [j0, j1)`.
#[derive(Clone, Copy, Debug, Default)]
struct Rect {
    i0: usize,
    i1: usize,
    j0: usize,
    j1: usize,
}

impl Rect {
    fn is_empty(&self) -> bool {
        self.i0 >= self.i1 || self.j0 >= self.j1
    }
}

#[derive(Clone, Copy, Debug)]
struct Drawn {
    obj: Object,
    id: u32,
    rect: Rect,
    shadow: Rect,
}

/// Everything a band needs, read-only.
struct Ctx<'a> {
    scene: &'a Scene,
    origin: DVec3,
    fwd_f: DVec3,
    right: DVec3,
    down: DVec3,
    focal: f64,
    w: usize,
    h: usize,
    half: DVec2,
    sun: DVec3,
    extinction: f64,
    drawn: Vec<Drawn>,
    // drawn index by id (usize::MAX: not drawn).
    index: Vec<usize>,
    // The ground texture's octaves 0..coarse are evaluated on the grid of every ANCHOR-th
    // row and column and interpolated bilinearly between (they have cells of 16 footprints
    // or more at the image centre: four grid points or more across a cell).
    coarse: usize,
}

impl Ctx<'_> {
    /// The (unnormalised) ray through the centre of pixel (i, j): the one expression every
    /// pass uses, so that they agree on each pixel's ray to the bit.
    #[inline(always)]
    fn ray(&self, i: usize, j: usize) -> DVec3 {
        let x = i as f64 + 0.5 - self.half.x;
        let y = j as f64 + 0.5 - self.half.y;
        self.fwd_f + self.down * y + self.right * x
    }

    /// Ray parameter where the ray meets the ground, or `None` (sky).
    #[inline(always)]
    fn ground_t(&self, d: DVec3) -> Option<f64> {
        if d.z.is_nan() || d.z >= 0.0 {
            return None;
        }
        let terrain = self.scene.terrain();
        let mut t = -self.origin.z / d.z;
        if !terrain.is_flat() {
            for _ in 0..NEWTON_STEPS {
                let p = self.origin + d * t;
                let (hgt, g) = terrain.height_and_gradient(p.x, p.y);
                let f = p.z - hgt;
                let df = d.z - g.x * d.x - g.y * d.y;
                if df.is_nan() || df >= 0.0 {
                    break;
                }
                t -= f / df;
            }
        }
        // Beyond 200 km the ground is airlight at any visibility we accept.
        (t > 0.0 && t * d.length() < 2e5).then_some(t)
    }
}

/// Rows and columns between the anchors of the texture's coarse octaves.
const ANCHOR: usize = 4;
/// The coarse octaves are those whose cells span this many footprints or more at the image
/// centre: four anchors or more across a cell.
const COARSE_FOOTPRINTS: f64 = 16.0;

impl Ctx<'_> {
    /// The coarse octaves' count from the footprint at the image centre (0 when the centre
    /// sees no ground).
    fn centre_coarse(&self) -> usize {
        let d = self.fwd_f;
        match self.ground_t(d) {
            Some(t) => {
                let len = d.length();
                let n = self.scene.terrain().normal(0.0, 0.0);
                let cos = (d.dot(n) / len).abs().max(0.05);
                self.scene
                    .coarse_octaves(t * len / (self.focal * cos), COARSE_FOOTPRINTS)
            }
            None => 0,
        }
    }

    /// The ground point, footprint and normal of a ground pixel (i, j) whose ray parameter is
    /// `t`.
    #[inline(always)]
    fn ground_at(&self, i: usize, j: usize, t: f64) -> (DVec3, f64, DVec3) {
        let d = self.ray(i, j);
        let len = d.length();
        let p = self.origin + d * t;
        let (fp, n) = self.footprint(d, len, t * len, p);
        (p, fp, n)
    }

    /// The footprint and normal of the ground at `p`, seen along the ray `d` (length `len`)
    /// from `range` metres: the same arithmetic as [`Ctx::ground_at`], for a pixel whose
    /// ray, length and point are already at hand.
    #[inline(always)]
    fn footprint(&self, d: DVec3, len: f64, range: f64, p: DVec3) -> (f64, DVec3) {
        let n = self.normal(p);
        let cos = (d.dot(n) / len).abs().max(0.05);
        (range / (self.focal * cos), n)
    }

    /// The terrain's normal at `p`; on flat ground the value `Terrain::normal` gives,
    /// (−0, −0, 1), without its square root and division.
    #[inline(always)]
    fn normal(&self, p: DVec3) -> DVec3 {
        let terrain = self.scene.terrain();
        if terrain.is_flat() {
            DVec3::new(-0.0, -0.0, 1.0)
        } else {
            terrain.normal(p.x, p.y)
        }
    }
}

/// The renderer of one camera at one resolution: its settings, the thread pool and the
/// scratch buffers (reused from frame to frame).
pub struct Renderer {
    settings: RenderSettings,
    camera: Intrinsics,
    vehicle: VehicleBox,
    pool: rayon::ThreadPool,
    lut: Vec<u8>,
    px: Vec<Px>,
    lin: Vec<[f32; 3]>,
    tmp: Vec<[f32; 3]>,
    simd: SimdBuild,
}

impl Renderer {
    /// A renderer for `camera` (the world's: its zoom law and K; the resolution is the
    /// settings') and `vehicle` (its box), after checking the settings.
    pub fn new(
        camera: &Intrinsics,
        vehicle: &VehicleBox,
        settings: &RenderSettings,
    ) -> Result<Self> {
        settings.validate()?;
        let camera = Intrinsics::new(
            settings.width,
            settings.height,
            camera.zoom_min(),
            camera.zoom_max(),
            camera.k(),
        )?;
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(settings.threads)
            .thread_name(|i| format!("aerotrack-render-{i}"))
            .build()
            .map_err(|e| RenderError::Threads {
                threads: settings.threads,
                message: e.to_string(),
            })?;
        let lut = (0..LUT_SIZE)
            .map(|k| {
                let v = k as f32 / (LUT_SIZE - 1) as f32;
                let s = if v <= 0.003_130_8 {
                    12.92 * v
                } else {
                    1.055 * libm::powf(v, 1.0 / 2.4) - 0.055
                };
                (s * 255.0 + 0.5).clamp(0.0, 255.0) as u8
            })
            .collect();
        Ok(Self {
            settings: settings.clone(),
            camera,
            vehicle: *vehicle,
            pool,
            lut,
            px: Vec::new(),
            lin: Vec::new(),
            tmp: Vec::new(),
            simd: SimdBuild::active(),
        })
    }

    /// The SIMD build of the per-pixel passes this renderer runs ([`SimdBuild::active`] when
    /// it was made).
    pub fn simd(&self) -> SimdBuild {
        self.simd
    }

    /// Runs the per-pixel passes in `build` from now on: every build gives the same bits,
    /// so this changes only the speed (the tests and the bench compare them).
    ///
    /// # Errors
    /// [`RenderError::Simd`] when this CPU cannot run `build`; the renderer keeps its build.
    pub fn set_simd(&mut self, build: SimdBuild) -> Result<()> {
        let available = SimdBuild::available();
        if !available.contains(&build) {
            return Err(RenderError::Simd {
                build,
                available: available
                    .iter()
                    .map(|b| b.name())
                    .collect::<Vec<_>>()
                    .join(", "),
            });
        }
        self.simd = build;
        Ok(())
    }

    /// The settings.
    pub fn settings(&self) -> &RenderSettings {
        &self.settings
    }

    /// The camera at the render resolution (its focal length in pixels is the frame's).
    pub fn camera(&self) -> &Intrinsics {
        &self.camera
    }

    /// The posed camera of a state at the render resolution.
    pub fn view(&self, state: &FrameState) -> CameraView {
        let mut pose = state.pose;
        pose.zoom = self.camera.clamp_zoom(pose.zoom);
        CameraView::new(&self.camera, state.position, &pose)
    }

    /// The vehicle's ground centre in a state: its (x, y) on the terrain.
    pub fn vehicle_ground(&self, scene: &Scene, state: &FrameState) -> DVec3 {
        scene.terrain().ground_under(state.vehicle_xy)
    }

    /// The image motion of the exposure, pixels (a vector): the pixel where the previous
    /// frame's optical axis lies now, times exposure / dt. Its length is the teacher's blur
    /// (the camera's angular rate × exposure × focal length) to within the small-angle
    /// difference between a chord, an angle and a tangent.
    pub fn motion_blur_vector(&self, view: &CameraView, state: &FrameState) -> DVec2 {
        let Some(prev) = state.previous_forward else {
            return DVec2::ZERO;
        };
        let v = view.direction_to_camera(prev);
        if v.z.is_nan() || v.z <= MIN_DEPTH {
            return DVec2::ZERO;
        }
        DVec2::new(v.x, v.y)
            * (view.focal_px() / v.z)
            * (self.settings.exposure_s / self.settings.dt_s)
    }

    /// The optics' and turbulence's blur at a focal length, 1σ pixels.
    pub fn blur_sigma_px(&self, focal_px: f64) -> f64 {
        let turb = self.settings.turbulence_urad * 1e-6 * focal_px;
        (self.settings.optics_sigma_px * self.settings.optics_sigma_px + turb * turb).sqrt()
    }

    /// Renders the frame of `state` in `scene`.
    pub fn render(&mut self, scene: &Scene, state: &FrameState) -> Frame {
        let mut frame = Frame::default();
        self.render_into(scene, state, &mut frame);
        frame
    }

    /// Renders into `frame`, reusing its buffers.
    pub fn render_into(&mut self, scene: &Scene, state: &FrameState, frame: &mut Frame) {
        let view = self.view(state);
        let ground = self.vehicle_ground(scene, state);
        let vehicle_obj = self.vehicle_object(scene, state, ground);
        frame.objects.clear();
        let ctx = self.context(scene, &view, vehicle_obj, &mut frame.objects);
        self.reset_buffers(frame);
        self.geometry(&ctx, frame);

        // Post-processing: motion blur, optics, noise and quantisation.
        let blur = self.motion_blur_vector(&view, state);
        let sigma = self.blur_sigma_px(view.focal_px());
        self.blur_passes(blur, sigma);
        self.quantise_all(scene, state, frame);

        let proj = project_box(&view, &self.vehicle, ground, state.vehicle_heading_rad);
        frame.truth = truth(
            frame,
            &self.px,
            &proj,
            (self.vehicle.centroid(ground) - view.position()).length(),
            blur.length(),
            sigma,
            state.frame,
        );
    }

    /// The vehicle of a state as an object: its box standing on `ground`, turned to its
    /// heading.
    fn vehicle_object(&self, scene: &Scene, state: &FrameState, ground: DVec3) -> Object {
        Object::new(
            ObjectKind::Vehicle,
            ground + DVec3::new(0.0, 0.0, 0.5 * self.vehicle.height()),
            0.5 * DVec3::new(
                self.vehicle.length(),
                self.vehicle.width(),
                self.vehicle.height(),
            ),
            state.vehicle_heading_rad,
            scene.vehicle_albedo(),
        )
    }

    /// The bands' context of a view: the camera's rays, the coarse octaves, and the drawn
    /// objects (the vehicle first, then those collected into `objects`) with their index.
    fn context<'a>(
        &self,
        scene: &'a Scene,
        view: &CameraView,
        vehicle_obj: Object,
        objects: &mut Vec<Object>,
    ) -> Ctx<'a> {
        let mut ctx = Ctx {
            scene,
            origin: view.position(),
            fwd_f: view.forward() * view.focal_px(),
            right: view.right(),
            down: view.down(),
            focal: view.focal_px(),
            w: self.settings.width as usize,
            h: self.settings.height as usize,
            half: view.half_extent_px(),
            sun: scene.sun(),
            extinction: 3.912 / (self.settings.visibility_km * 1000.0),
            drawn: Vec::new(),
            index: Vec::new(),
            coarse: 0,
        };
        ctx.coarse = ctx.centre_coarse();
        if let Some(d) = drawn(&ctx, view, vehicle_obj, ID_VEHICLE) {
            ctx.drawn.push(d);
        }
        self.collect_objects(view.focal_px(), view, scene, objects);
        for (k, obj) in objects.iter().enumerate() {
            if let Some(d) = drawn(&ctx, view, *obj, ID_OBJECT0 + k as u32) {
                ctx.drawn.push(d);
            }
        }
        ctx.index = vec![usize::MAX; ID_OBJECT0 as usize + objects.len()];
        for (k, d) in ctx.drawn.iter().enumerate() {
            ctx.index[d.id as usize] = k;
        }
        ctx
    }

    /// Sizes and clears the scratch buffers and the frame's to the settings' resolution.
    fn reset_buffers(&mut self, frame: &mut Frame) {
        let n = self.settings.width as usize * self.settings.height as usize;
        self.px.clear();
        self.px.resize(n, Px::default());
        self.lin.clear();
        self.lin.resize(n, [0.0; 3]);
        frame.width = self.settings.width;
        frame.height = self.settings.height;
        frame.ids.clear();
        frame.ids.resize(n, ID_SKY);
        frame.depth.clear();
        frame.depth.resize(n, f32::INFINITY);
        frame.rgb.clear();
        frame.rgb.resize(3 * n, 0);
    }

    /// The geometry, shadow and shading passes over all bands on the pool: the linear
    /// image, the ids and the depth.
    fn geometry(&mut self, ctx: &Ctx, frame: &mut Frame) {
        let chunk = BAND_ROWS * ctx.w;
        let simd = self.simd;
        let (px, lin, ids, depth) = (
            &mut self.px,
            &mut self.lin,
            &mut frame.ids,
            &mut frame.depth,
        );
        self.pool.install(|| {
            px.par_chunks_mut(chunk)
                .zip(lin.par_chunks_mut(chunk))
                .zip(ids.par_chunks_mut(chunk))
                .zip(depth.par_chunks_mut(chunk))
                .enumerate()
                .for_each(|(b, (((px, lin), ids), depth))| {
                    band(simd, ctx, b * BAND_ROWS, px, ids, lin, depth);
                });
        });
    }

    /// The motion blur along `blur` (pixels; skipped under 0.1) and the Gaussian of 1σ =
    /// `sigma` pixels (skipped under 0.05) on the linear image, band by band on the pool.
    fn blur_passes(&mut self, blur: DVec2, sigma: f64) {
        let w = self.settings.width as usize;
        let h = self.settings.height as usize;
        let chunk = BAND_ROWS * w;
        let simd = self.simd;
        self.tmp.clear();
        self.tmp.resize(w * h, [0.0; 3]);
        if blur.length() >= 0.1 {
            let (src, dst) = (&self.lin, &mut self.tmp);
            self.pool.install(|| {
                dst.par_chunks_mut(chunk).enumerate().for_each(|(b, out)| {
                    motion_band(simd, src, w, h, b * BAND_ROWS, blur, out);
                });
            });
            std::mem::swap(&mut self.lin, &mut self.tmp);
        }
        if sigma >= 0.05 {
            let weights = gaussian(sigma);
            let (src, dst) = (&self.lin, &mut self.tmp);
            self.pool.install(|| {
                dst.par_chunks_mut(chunk).enumerate().for_each(|(b, out)| {
                    gauss_band(simd, src, (w, h), b * BAND_ROWS, &weights, true, out);
                });
            });
            let (src, dst) = (&self.tmp, &mut self.lin);
            self.pool.install(|| {
                dst.par_chunks_mut(chunk).enumerate().for_each(|(b, out)| {
                    gauss_band(simd, src, (w, h), b * BAND_ROWS, &weights, false, out);
                });
            });
        }
    }

    /// The sensor noise (when the settings have it on) and the quantisation of the linear
    /// image into the frame's sRGB bytes, band by band on the pool.
    fn quantise_all(&self, scene: &Scene, state: &FrameState, frame: &mut Frame) {
        let chunk = BAND_ROWS * self.settings.width as usize;
        let noise = self.settings.noise.then(|| Noise {
            seed: hash(scene.seed(), tag::NOISE, self.settings.noise_seed, 0),
            frame: u64::from(state.frame),
            read2: (self.settings.read_noise * self.settings.read_noise) as f32,
            shot: self.settings.shot_noise as f32,
        });
        let simd = self.simd;
        let (src, lut, rgb) = (&self.lin, &self.lut, &mut frame.rgb);
        self.pool.install(|| {
            rgb.par_chunks_mut(3 * chunk)
                .enumerate()
                .for_each(|(b, out)| {
                    let first = b * chunk;
                    quantise(
                        simd,
                        &src[first..first + out.len() / 3],
                        first,
                        noise.as_ref(),
                        lut,
                        out,
                    );
                });
        });
    }

    /// The frame's objects: the generated ones of every ground cell the view can reach
    /// (row by row of cells, then the scene's placed ones), culled to those near enough
    /// and large enough to cover a pixel.
    fn collect_objects(&self, focal: f64, view: &CameraView, scene: &Scene, out: &mut Vec<Object>) {
        // Objects beyond `reach` are under a third of a pixel at this zoom or past the
        // setting's range; wide views that would need more than MAX_CELLS cells shrink it.
        let mut reach = self.settings.object_range_m.min(25.0 * focal);
        let mut candidates: Vec<Object> = Vec::new();
        while reach > 1.0 {
            let Some([lo, hi]) = reach_rect(view, reach) else {
                break;
            };
            let cell = |v: f64| libm::floor(v / CELL_M) as i64;
            let (c0, c1) = ((cell(lo.x), cell(lo.y)), (cell(hi.x), cell(hi.y)));
            let cells = (c1.0 - c0.0 + 1) as u128 * (c1.1 - c0.1 + 1) as u128;
            if cells > MAX_CELLS as u128 {
                reach *= 0.5;
                continue;
            }
            for cy in c0.1..=c1.1 {
                for cx in c0.0..=c1.0 {
                    scene.cell_objects(cx, cy, &mut candidates);
                }
            }
            break;
        }
        for obj in candidates {
            let c = view.to_camera(obj.centre);
            let range = (obj.centre - view.position()).length();
            let size = obj.half.max_element() * focal / c.z.max(MIN_DEPTH);
            if range > reach || (c.z > 0.0 && size < 0.3) {
                continue;
            }
            out.push(obj);
        }
        out.extend_from_slice(scene.placed());
    }
}

/// The ground rectangle (x, y) the view can see objects in: the image border's rays on
/// the plane z = 0 (or `reach` metres along a ray that misses it), the camera's own ground
/// point, a margin for tall objects, clipped to `reach` around the camera.
fn reach_rect(view: &CameraView, reach: f64) -> Option<[DVec2; 2]> {
    let h = view.half_extent_px();
    let cam = view.position().truncate();
    let mut lo = DVec2::splat(f64::INFINITY);
    let mut hi = DVec2::splat(f64::NEG_INFINITY);
    let mut any = false;
    for (sx, sy) in [
        (-1.0, -1.0),
        (0.0, -1.0),
        (1.0, -1.0),
        (1.0, 0.0),
        (1.0, 1.0),
        (0.0, 1.0),
        (-1.0, 1.0),
        (-1.0, 0.0),
        (0.0, 0.0),
    ] {
        let px = DVec2::new(sx * h.x, sy * h.y);
        let u = view.pixel_ray(px);
        let p = match view.ground_point(px, 0.0) {
            Some(g) if (g.truncate() - cam).length() <= reach => g.truncate(),
            _ => {
                let dir = u.truncate();
                if dir.length() < 1e-12 {
                    continue;
                }
                // A ray that misses (or lands beyond reach): its direction out to reach, and
                // the camera's ground point (the view's near edge may be anywhere below).
                lo = lo.min(cam);
                hi = hi.max(cam);
                cam + dir.normalize() * reach
            }
        };
        any = true;
        lo = lo.min(p);
        hi = hi.max(p);
    }
    if !any {
        return None;
    }
    let margin = DVec2::splat(2.0 * CELL_M);
    let lo = (lo - margin).max(cam - DVec2::splat(reach));
    let hi = (hi + margin).min(cam + DVec2::splat(reach));
    (lo.x <= hi.x && lo.y <= hi.y).then_some([lo, hi])
}

/// The screen rectangle (pixel indices) of world points, one pixel of margin; the whole
/// image if any is behind the camera, `None` if all are or the rectangle is off the image.
fn rect_of(view: &CameraView, w: usize, h: usize, points: &[DVec3]) -> Option<Rect> {
    let half = view.half_extent_px();
    let mut lo = DVec2::splat(f64::INFINITY);
    let mut hi = DVec2::splat(f64::NEG_INFINITY);
    let mut behind = 0;
    for p in points {
        match view.project(*p) {
            Some(q) => {
                lo = lo.min(q);
                hi = hi.max(q);
            }
            None => behind += 1,
        }
    }
    if behind == points.len() {
        return None;
    }
    if behind > 0 {
        return Some(Rect {
            i0: 0,
            i1: w,
            j0: 0,
            j1: h,
        });
    }
    // Pixel i's centre is at x = i + 0.5 − w/2.
    let i0 = libm::floor(lo.x + half.x - 0.5) - 1.0;
    let i1 = libm::ceil(hi.x + half.x - 0.5) + 2.0;
    let j0 = libm::floor(lo.y + half.y - 0.5) - 1.0;
    let j1 = libm::ceil(hi.y + half.y - 0.5) + 2.0;
    let clamp = |v: f64, m: usize| v.clamp(0.0, m as f64) as usize;
    let r = Rect {
        i0: clamp(i0, w),
        i1: clamp(i1, w),
        j0: clamp(j0, h),
        j1: clamp(j1, h),
    };
    (!r.is_empty()).then_some(r)
}

/// An object with its screen rectangles, or `None` when neither it nor its shadow is in
/// the image.
fn drawn(ctx: &Ctx, view: &CameraView, obj: Object, id: u32) -> Option<Drawn> {
    let corners = obj.bounds();
    let rect = rect_of(view, ctx.w, ctx.h, &corners).unwrap_or_default();
    // The shadow: the corners pushed along the sun down to 1 m below the object's base (the
    // terrain is mild; the bound is generous).
    let base = obj.centre.z - obj.half.z - 1.0 - ctx.scene.terrain().amplitude_m() * 0.2;
    let mut pts = [DVec3::ZERO; 16];
    for (k, c) in corners.iter().enumerate() {
        pts[k] = *c;
        let drop = (c.z - base) / ctx.sun.z;
        pts[8 + k] = *c - ctx.sun * drop;
    }
    let shadow = rect_of(view, ctx.w, ctx.h, &pts).unwrap_or_default();
    if rect.is_empty() && shadow.is_empty() {
        return None;
    }
    Some(Drawn {
        obj,
        id,
        rect,
        shadow,
    })
}

multiversion! {
    /// The geometry, shadow and shading passes of one band of rows starting at row `j0`.
    fn band(
        ctx: &Ctx,
        j0: usize,
        px: &mut [Px],
        ids: &mut [u32],
        lin: &mut [[f32; 3]],
        depth: &mut [f32],
    ) {
        ground_pass(ctx, j0, px, ids);
        object_pass(ctx, j0, px, ids);
        shadow_pass(ctx, j0, px, ids);
        shade_band(ctx, j0, px, ids, lin, depth);
    }
}

/// The ground pass of a band: where each pixel's ray meets the terrain, its ray parameter
/// and the ground's id.
#[inline(always)]
fn ground_pass(ctx: &Ctx, j0: usize, px: &mut [Px], ids: &mut [u32]) {
    let w = ctx.w;
    let rows = px.len() / w;
    for r in 0..rows {
        for i in 0..w {
            let k = r * w + i;
            if let Some(t) = ctx.ground_t(ctx.ray(i, j0 + r)) {
                px[k].t = t;
                ids[k] = ID_GROUND;
            }
        }
    }
}

/// The object pass of a band: each drawn object ray-cast in its screen rectangle with a
/// depth test (the nearest hit takes the pixel), the vehicle's hits marked covered.
#[inline(always)]
fn object_pass(ctx: &Ctx, j0: usize, px: &mut [Px], ids: &mut [u32]) {
    let w = ctx.w;
    let j1 = j0 + px.len() / w;
    for dr in &ctx.drawn {
        let (a, b) = (dr.rect.j0.max(j0), dr.rect.j1.min(j1));
        for j in a..b {
            for i in dr.rect.i0..dr.rect.i1 {
                let k = (j - j0) * w + i;
                if let Some(t) = dr.obj.intersect(ctx.origin, ctx.ray(i, j)) {
                    if dr.id == ID_VEHICLE {
                        px[k].covered = true;
                    }
                    if t < px[k].t {
                        px[k].t = t;
                        ids[k] = dr.id;
                    }
                }
            }
        }
    }
}

/// The shadow pass of a band: a pixel in a caster's shadow rectangle (not sky, not the
/// caster) is unlit when the ray from its surface point toward the sun meets the caster.
#[inline(always)]
fn shadow_pass(ctx: &Ctx, j0: usize, px: &mut [Px], ids: &[u32]) {
    let w = ctx.w;
    let j1 = j0 + px.len() / w;
    for dr in &ctx.drawn {
        let (a, b) = (dr.shadow.j0.max(j0), dr.shadow.j1.min(j1));
        for j in a..b {
            for i in dr.shadow.i0..dr.shadow.i1 {
                let k = (j - j0) * w + i;
                let id = ids[k];
                if id == ID_SKY || id == dr.id || px[k].lit == 0.0 {
                    continue;
                }
                let p = ctx.origin + ctx.ray(i, j) * px[k].t + ctx.sun * 1e-3;
                if dr.obj.intersect(p, ctx.sun).is_some() {
                    px[k].lit = 0.0;
                }
            }
        }
    }
}

/// The coarse texture's anchors around one row: its sums at every [`ANCHOR`]-th column (and
/// the last) of the anchor rows above and below it (every [`ANCHOR`]-th row, and the last),
/// and the row's place between them. An anchor is `None` where its ray misses the ground.
struct Anchors {
    above: Vec<Option<[f32; 3]>>,
    below: Vec<Option<[f32; 3]>>,
    // the anchor row index loaded (j / ANCHOR of the rows it serves)
    loaded: Option<usize>,
    // the row's weight of the row below
    fy: f32,
}

impl Anchors {
    fn new(w: usize) -> Self {
        Self {
            above: vec![None; w / ANCHOR + 2],
            below: vec![None; w / ANCHOR + 2],
            loaded: None,
            fy: 0.0,
        }
    }

    /// Makes the anchors serve row `j` (a row evaluated once is reused by the rows below).
    fn serve(&mut self, ctx: &Ctx, j: usize) {
        let a = j / ANCHOR;
        let (ja, jb) = (a * ANCHOR, ((a + 1) * ANCHOR).min(ctx.h - 1));
        if self.loaded != Some(a) {
            if self.loaded.is_some_and(|l| l + 1 == a) {
                std::mem::swap(&mut self.above, &mut self.below);
            } else {
                anchor_row(ctx, ja, &mut self.above);
            }
            anchor_row(ctx, jb, &mut self.below);
            self.loaded = Some(a);
        }
        self.fy = if jb > ja {
            (j - ja) as f32 / (jb - ja) as f32
        } else {
            0.0
        };
    }

    /// The coarse sums at column `i` of the served row, bilinear between the four anchors
    /// around it, or `None` where one of them is `None`.
    #[inline(always)]
    fn at(&self, i: usize, w: usize) -> Option<[f32; 3]> {
        let a0 = i / ANCHOR;
        let i0 = a0 * ANCHOR;
        let i1 = ((a0 + 1) * ANCHOR).min(w - 1);
        let fx = if i1 > i0 {
            (i - i0) as f32 / (i1 - i0) as f32
        } else {
            0.0
        };
        let (c00, c10) = (
            self.above.get(a0)?.as_ref()?,
            self.above.get(a0 + 1)?.as_ref()?,
        );
        let (c01, c11) = (
            self.below.get(a0)?.as_ref()?,
            self.below.get(a0 + 1)?.as_ref()?,
        );
        let fy = self.fy;
        let mut out = [0.0f32; 3];
        for (c, o) in out.iter_mut().enumerate() {
            let top = c00[c] + (c10[c] - c00[c]) * fx;
            let bottom = c01[c] + (c11[c] - c01[c]) * fx;
            *o = top + (bottom - top) * fy;
        }
        Some(out)
    }
}

/// The shading pass of a band: each pixel's linear radiance and range, row by row (the
/// coarse texture's anchors around a row first).
#[inline(always)]
fn shade_band(
    ctx: &Ctx,
    j0: usize,
    px: &[Px],
    ids: &[u32],
    lin: &mut [[f32; 3]],
    depth: &mut [f32],
) {
    let w = ctx.w;
    let rows = px.len() / w;
    let mut anchors = Anchors::new(w);
    for r in 0..rows {
        let j = j0 + r;
        if ctx.coarse > 0 {
            anchors.serve(ctx, j);
        }
        for i in 0..w {
            let k = r * w + i;
            (lin[k], depth[k]) = shade(ctx, i, j, ids[k], px[k], &anchors);
        }
    }
}

/// The coarse texture sums at anchor row `j`'s anchor columns, from each one's own ray
/// (`None` where it misses the ground): the same in every band and at every thread count.
#[inline(always)]
fn anchor_row(ctx: &Ctx, j: usize, anchors: &mut [Option<[f32; 3]>]) {
    let w = ctx.w;
    for (a, slot) in anchors.iter_mut().enumerate() {
        let i = (a * ANCHOR).min(w - 1);
        *slot = ctx.ground_t(ctx.ray(i, j)).map(|t| {
            let (p, fp, _) = ctx.ground_at(i, j, t);
            ctx.scene.texture_sums(p.truncate(), fp, 0, ctx.coarse)
        });
    }
}

/// The linear radiance and the range (∞ for the sky) of pixel (i, j), whose id is `id`,
/// given its row's coarse texture anchors.
#[inline(always)]
fn shade(ctx: &Ctx, i: usize, j: usize, id: u32, px: Px, anchors: &Anchors) -> ([f32; 3], f32) {
    let d = ctx.ray(i, j);
    let len = d.length();
    if id == ID_SKY {
        return (sky(d.z / len), f32::INFINITY);
    }
    let t = px.t;
    let p = ctx.origin + d * t;
    let range = t * len;
    let (n, albedo) = if id == ID_GROUND {
        ground_surface(ctx, i, (d, len, range, p), anchors)
    } else {
        surface(ctx, id, p, d, range, len)
    };
    let sun = (n.dot(ctx.sun).max(0.0) as f32) * px.lit;
    let sky_w = 0.6 + 0.4 * n.z as f32;
    let trans = libm::exp(-ctx.extinction * range) as f32;
    let mut out = [0.0f32; 3];
    for c in 0..3 {
        let l = albedo[c] * (SUN[c] * sun + SKY[c] * sky_w);
        out[c] = l * trans + AIRLIGHT[c] * (1.0 - trans);
    }
    (out, range as f32)
}

/// The normal and textured albedo of the ground pixel in column `i` whose ray, ray length,
/// range and ground point are `(d, len, range, p)`: the coarse octaves interpolated between
/// its row's anchors, the fine ones here.
#[inline(always)]
fn ground_surface(
    ctx: &Ctx,
    i: usize,
    (d, len, range, p): (DVec3, f64, f64, DVec3),
    anchors: &Anchors,
) -> (DVec3, [f32; 3]) {
    let (fp, n) = ctx.footprint(d, len, range, p);
    let coarse = match anchors.at(i, ctx.w) {
        Some(c) if ctx.coarse > 0 => c,
        _ => ctx.scene.texture_sums(p.truncate(), fp, 0, ctx.coarse),
    };
    let fine = ctx
        .scene
        .texture_sums(p.truncate(), fp, ctx.coarse, crate::scene::OCTAVES);
    (
        n,
        ctx.scene.albedo_of([
            coarse[0] + fine[0],
            coarse[1] + fine[1],
            coarse[2] + fine[2],
        ]),
    )
}

/// The sky's radiance along a ray of elevation sine `e`: airlight at the horizon, blue
/// toward the zenith.
#[inline(always)]
fn sky(e: f64) -> [f32; 3] {
    let a = (e.max(0.0).sqrt() as f32).min(1.0);
    [0, 1, 2].map(|c| AIRLIGHT[c] + (ZENITH[c] - AIRLIGHT[c]) * a)
}

/// The normal and albedo of the surface hit at `p` by the ray `d` (length `len`) of the
/// pixel whose id is `id`, at `range` metres.
#[inline(always)]
fn surface(ctx: &Ctx, id: u32, p: DVec3, d: DVec3, range: f64, len: f64) -> (DVec3, [f32; 3]) {
    if id == ID_GROUND {
        let n = ctx.scene.terrain().normal(p.x, p.y);
        let cos = (d.dot(n) / len).abs().max(0.05);
        let footprint = range / (ctx.focal * cos);
        return (n, ctx.scene.ground_albedo(p.truncate(), footprint));
    }
    let Some(dr) = ctx.index.get(id as usize).and_then(|&k| ctx.drawn.get(k)) else {
        return (DVec3::Z, [0.5; 3]);
    };
    let obj = &dr.obj;
    let (n, q) = obj.normal_at(p);
    let a = obj.albedo;
    let albedo = match obj.kind {
        ObjectKind::Vehicle | ObjectKind::Wreck => vehicle_albedo(a, q, obj.kind),
        ObjectKind::Tree | ObjectKind::Bush => {
            let m = ctx.scene.mottle(p.truncate() + DVec2::splat(p.z), 0.35);
            a.map(|c| c * (1.0 + 0.45 * m))
        }
        ObjectKind::Rock | ObjectKind::CarRock => {
            let m = ctx.scene.mottle(p.truncate() + DVec2::splat(p.z), 0.5);
            a.map(|c| c * (1.0 + 0.2 * m))
        }
    };
    (n, albedo)
}

/// A car's markings on the body colour, by the hit point in the box's normalised frame
/// (x forward, y left, z up, each in [−1, 1]): windscreen and rear window on the top, side
/// windows, wheels, lights. Wrecks keep the windows, dull.
#[inline(always)]
fn vehicle_albedo(body: [f32; 3], q: DVec3, kind: ObjectKind) -> [f32; 3] {
    const GLASS: [f32; 3] = [0.03, 0.035, 0.04];
    const TYRE: [f32; 3] = [0.02, 0.02, 0.02];
    let a = q.abs();
    let top = a.z >= a.x && a.z >= a.y && q.z > 0.0;
    let side = a.y >= a.x && a.y >= a.z;
    let glass = if top {
        (q.x > 0.05 && q.x < 0.42 && a.y < 0.85) || (q.x < -0.62 && q.x > -0.85 && a.y < 0.85)
    } else if side {
        q.z > 0.3 && q.z < 0.85 && q.x > -0.75 && q.x < 0.45
    } else {
        q.z > 0.3 && q.z < 0.85 && a.y < 0.85
    };
    let wheel = side && q.z < -0.45 && (a.x - 0.62).abs() < 0.17;
    if wheel {
        TYRE
    } else if glass {
        if kind == ObjectKind::Wreck {
            body.map(|c| 0.5 * c)
        } else {
            GLASS
        }
    } else {
        body
    }
}

/// Bilinear sample of a linear image at pixel-index coordinates (x, y), clamped.
#[inline(always)]
fn sample(img: &[[f32; 3]], w: usize, h: usize, x: f64, y: f64) -> [f32; 3] {
    let x = x.clamp(0.0, (w - 1) as f64);
    let y = y.clamp(0.0, (h - 1) as f64);
    // Non-negative and below 2³¹ after the clamp, so truncation is the floor (through i32:
    // the conversion to a 64-bit unsigned integer is several instructions on x86-64).
    let x0 = x as i32 as usize;
    let y0 = y as i32 as usize;
    let x1 = (x0 + 1).min(w - 1);
    let y1 = (y0 + 1).min(h - 1);
    let ax = (x - x0 as f64) as f32;
    let ay = (y - y0 as f64) as f32;
    let (p00, p10, p01, p11) = (
        img[y0 * w + x0],
        img[y0 * w + x1],
        img[y1 * w + x0],
        img[y1 * w + x1],
    );
    let mut out = [0.0f32; 3];
    for (c, o) in out.iter_mut().enumerate() {
        let a = p00[c] + (p10[c] - p00[c]) * ax;
        let b = p01[c] + (p11[c] - p01[c]) * ax;
        *o = a + (b - a) * ay;
    }
    out
}

/// `out[i] += ` the bilinear blend of source rows `a` (above) and `b` (below) between their
/// columns i and i + 1 with the weights `ax` (right) and `ay` (below), as [`sample`] blends
/// one pixel; `a` and `b` hold one column more than `out`. Flat over the channels, so the
/// compiler can vectorise it.
#[inline(always)]
fn blend_rows(a: &[[f32; 3]], b: &[[f32; 3]], ax: f32, ay: f32, out: &mut [[f32; 3]]) {
    let m = 3 * out.len();
    let (a, b) = (a.as_flattened(), b.as_flattened());
    let cols = a[..m]
        .iter()
        .zip(&a[3..m + 3])
        .zip(b[..m].iter().zip(&b[3..m + 3]));
    for (o, ((p00, p10), (p01, p11))) in out.as_flattened_mut().iter_mut().zip(cols) {
        let top = p00 + (p10 - p00) * ax;
        let bottom = p01 + (p11 - p01) * ax;
        *o += top + (bottom - top) * ay;
    }
}

multiversion! {
    /// Motion blur of one band: the mean of n = ⌈|b|⌉ + 1 bilinear samples at the midpoints of
    /// n equal parts of the blur vector `b`, centred on the pixel: a box kernel of length |b|
    /// along the motion (samples at the segment's two ends would make it n/(n − 1) too long).
    /// A sample's offset is the same for every pixel, so inside a row it is a whole-pixel
    /// shift and one fraction: the row is a blend of two shifted source rows
    /// ([`blend_rows`]); the columns whose sample reaches past the left or right edge are
    /// sampled one by one, clamped ([`sample`]). Each pixel adds its samples in their order.
    fn motion_band(src: &[[f32; 3]], w: usize, h: usize, j0: usize, b: DVec2, out: &mut [[f32; 3]]) {
        let n = (libm::ceil(b.length()) as usize + 1).max(2);
        let inv = 1.0 / n as f32;
        // The samples' offsets along the motion, and their whole-pixel shifts and fractions
        // across the row.
        let offsets: Vec<(DVec2, isize, f32)> = (0..n)
            .map(|s| {
                let f = (s as f64 + 0.5) / n as f64 - 0.5;
                let off = DVec2::new(b.x * f, b.y * f);
                let shift = libm::floor(off.x);
                (off, shift as isize, (off.x - shift) as f32)
            })
            .collect();
        for (r, row) in out.chunks_mut(w).enumerate() {
            let j = (j0 + r) as f64;
            row.fill([0.0; 3]);
            for &(off, dx, ax) in &offsets {
                // columns i with 0 <= i + dx and i + dx + 1 <= w - 1 blend whole rows
                let lo = (-dx).clamp(0, w as isize) as usize;
                let hi = (w as isize - 1 - dx).clamp(lo as isize, w as isize) as usize;
                for i in (0..lo).chain(hi..w) {
                    let v = sample(src, w, h, i as f64 + off.x, j + off.y);
                    for c in 0..3 {
                        row[i][c] += v[c];
                    }
                }
                if lo < hi {
                    let y = (j + off.y).clamp(0.0, (h - 1) as f64);
                    let y0 = y as i32 as usize;
                    let y1 = (y0 + 1).min(h - 1);
                    let ay = (y - y0 as f64) as f32;
                    let from = (lo as isize + dx) as usize;
                    let cols = from..from + hi - lo + 1;
                    let (above, below) = (&src[y0 * w..][cols.clone()], &src[y1 * w..][cols]);
                    blend_rows(above, below, ax, ay, &mut row[lo..hi]);
                }
            }
            for o in row.as_flattened_mut() {
                *o *= inv;
            }
        }
    }
}

/// Normalised Gaussian weights of 1σ = `sigma` pixels, radius ⌈3σ⌉ (at most 24).
fn gaussian(sigma: f64) -> Vec<f32> {
    let r = (libm::ceil(3.0 * sigma) as usize).clamp(1, 24);
    let mut w: Vec<f32> = (0..=2 * r)
        .map(|k| {
            let x = k as f64 - r as f64;
            libm::exp(-x * x / (2.0 * sigma * sigma)) as f32
        })
        .collect();
    let sum: f32 = w.iter().sum();
    for v in &mut w {
        *v /= sum;
    }
    w
}

multiversion! {
    /// One separable Gaussian pass of one band (horizontal or vertical), edges clamped. Each
    /// output pixel is Σₖ wₖ·v(k) summed in the order of k from 0.0, as a per-pixel loop would;
    /// the loops run weight by weight over a whole row so that they stream through memory.
    fn gauss_band(
        src: &[[f32; 3]],
        size: (usize, usize),
        j0: usize,
        weights: &[f32],
        horizontal: bool,
        out: &mut [[f32; 3]],
    ) {
        let (w, h) = size;
        let r = weights.len() / 2;
        for (row_i, row) in out.chunks_mut(w).enumerate() {
            let j = j0 + row_i;
            row.fill([0.0; 3]);
            for (k, &wk) in weights.iter().enumerate() {
                let add = |o: &mut [f32; 3], v: &[f32; 3]| {
                    for c in 0..3 {
                        o[c] += wk * v[c];
                    }
                };
                if horizontal {
                    // Source column i + k − r, clamped to [0, w − 1]: the clamped columns at
                    // each edge, the shifted row between.
                    let line = &src[j * w..(j + 1) * w];
                    let lo = r.saturating_sub(k).min(w);
                    let hi = (w + r).saturating_sub(k).clamp(lo, w);
                    for o in &mut row[..lo] {
                        add(o, &line[0]);
                    }
                    if lo < hi {
                        let from = lo + k - r;
                        axpy(wk, &line[from..from + hi - lo], &mut row[lo..hi]);
                    }
                    for o in &mut row[hi..] {
                        add(o, &line[w - 1]);
                    }
                } else {
                    let y = (j + k).saturating_sub(r).min(h - 1);
                    axpy(wk, &src[y * w..(y + 1) * w], row);
                }
            }
        }
    }
}

/// `out += a · x`, element by element over the channels of the pixels (one multiply and
/// one add each, as in a per-pixel loop; flat, so the compiler can vectorise it).
#[inline]
fn axpy(a: f32, x: &[[f32; 3]], out: &mut [[f32; 3]]) {
    for (o, v) in out.as_flattened_mut().iter_mut().zip(x.as_flattened()) {
        *o += a * v;
    }
}

/// The sensor noise's parameters for one frame.
struct Noise {
    seed: u64,
    frame: u64,
    read2: f32,
    shot: f32,
}

multiversion! {
    /// Sensor noise (Gaussian with variance read² + shot·signal, from the hash of seed, frame
    /// and pixel) and quantisation to 8-bit sRGB through the table, in three sweeps over the
    /// band: the normals (integer hashing), the noisy values' table indices (elementwise,
    /// which the compiler vectorises), the table lookups.
    fn quantise(src: &[[f32; 3]], first: usize, noise: Option<&Noise>, lut: &[u8], out: &mut [u8]) {
        let scale = (LUT_SIZE - 1) as f32;
        // in [0.5, LUT_SIZE − 0.5] (0 for NaN): through i32, the cheap conversion
        let index = |x: f32| (x.clamp(0.0, 1.0) * scale + 0.5) as i32;
        // pixels a sweep, so that its scratch lives on the stack
        const CHUNK: usize = 256;
        let (mut idx, mut g) = ([0i32; 3 * CHUNK], [0.0f32; 3 * CHUNK]);
        for (c, (px, out)) in src.chunks(CHUNK).zip(out.chunks_mut(3 * CHUNK)).enumerate() {
            let (flat, n) = (px.as_flattened(), 3 * px.len());
            let (idx, g) = (&mut idx[..n], &mut g[..n]);
            if let Some(nz) = noise {
                for (k, gk) in g.chunks_exact_mut(3).enumerate() {
                    // One hash of (seed, frame, pixel) and one mix more: 128 bits, three
                    // normals.
                    let h = hash(nz.seed, nz.frame, (first + c * CHUNK + k) as u64, 0);
                    gk.copy_from_slice(&normals3(h, mix(h ^ 0x9e37_79b9_7f4a_7c15)));
                }
                for ((i, &x), &g) in idx.iter_mut().zip(flat).zip(g.iter()) {
                    *i = index(x + (nz.read2 + nz.shot * x.max(0.0)).sqrt() * g);
                }
            } else {
                for (i, &x) in idx.iter_mut().zip(flat) {
                    *i = index(x);
                }
            }
            for (o, &i) in out.iter_mut().zip(idx.iter()) {
                *o = lut[(i as usize).min(LUT_SIZE - 1)];
            }
        }
    }
}

/// The truth of a rendered frame from its id buffer and coverage.
fn truth(
    frame: &Frame,
    px: &[Px],
    proj: &aerotrack_geometry::BoxProjection,
    range_m: f64,
    blur_px: f64,
    sigma_px: f64,
    frame_no: u32,
) -> Truth {
    let w = frame.width as usize;
    let half = DVec2::new(f64::from(frame.width), f64::from(frame.height)) * 0.5;
    let mut visible = 0u64;
    let mut covered = 0u64;
    let mut sum = DVec2::ZERO;
    let mut lo = DVec2::splat(f64::INFINITY);
    let mut hi = DVec2::splat(f64::NEG_INFINITY);
    let mut hidden_by: std::collections::BTreeMap<u32, u64> = Default::default();
    for (k, (&id, p)) in frame.ids.iter().zip(px).enumerate() {
        if p.covered {
            covered += 1;
            if id != ID_VEHICLE {
                *hidden_by.entry(id).or_default() += 1;
            }
        }
        if id == ID_VEHICLE {
            visible += 1;
            let c = DVec2::new((k % w) as f64, (k / w) as f64) - half;
            sum += c + DVec2::splat(0.5);
            lo = lo.min(c);
            hi = hi.max(c + DVec2::ONE);
        }
    }
    let unoccluded = if covered > 0 {
        visible as f64 / covered as f64
    } else {
        0.0
    };
    let terrain_hidden = hidden_by.remove(&ID_GROUND).unwrap_or(0);
    let occluders = hidden_by
        .into_iter()
        .filter_map(|(id, pixels)| {
            let o = frame.objects.get(id.checked_sub(ID_OBJECT0)? as usize)?;
            Some(Occluder {
                id,
                kind: o.kind,
                centre: o.centre.to_array(),
                pixels,
            })
        })
        .collect();
    Truth {
        frame: frame_no,
        vehicle_pixels: visible,
        covered_pixels: covered,
        centroid_px: (visible > 0).then(|| (sum / visible as f64).to_array()),
        bbox_px: (visible > 0).then(|| [lo.to_array(), hi.to_array()]),
        hull_area_px: proj.full_area_px,
        in_image_fraction: proj.visible_fraction,
        unoccluded_fraction: unoccluded,
        visible_fraction: proj.visible_fraction * unoccluded,
        hidden: covered > 0 && visible == 0,
        terrain_hidden_pixels: terrain_hidden,
        range_m,
        motion_blur_px: blur_px,
        blur_sigma_px: sigma_px,
        occluders,
    }
}

/// The optical axis of a state (for the next frame's [`FrameState::previous_forward`]).
pub fn forward_of_state(state: &FrameState) -> DVec3 {
    forward_of(&state.pose)
}
