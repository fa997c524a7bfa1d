"""aerotrack's simulator step in plain Python: the benchmark's peer for the vector environment.

``PurePythonEnv`` is one environment of ``AeroTrackVectorEnv(n, scenario="random")`` (the
paper's world, the default detector, NEXT_STEP auto-reset at the time limit) written the
way a Python author would write the same simulator: floats, the ``math`` module, and a
``random.Random`` per random stream. It does what the Rust step (``aerotrack_sim::Env``)
does, in the same order, with the same random draws:

- the gimbal command: angles by alpha*a/z, the zoom by beta*a, tilt/roll/zoom clamped, pan
  wrapped into (-180, 180];
- the vehicle (``aerotrack_dynamics::Vehicle``): the random motion's Ornstein-Uhlenbeck
  turn-rate command, speed and turn-rate slew limits, the exact arc of the step, the heading
  kept as a unit vector;
- the UAV (``Uav``): the orbit on its standoff, the lagged velocity loop with feed-forward
  and position feedback, the speed limit, the AR(1) gusts clamped to 4 sigma;
- the gimbal vibration (AR(1) on tilt and roll, clamped; off, sigma = 0, in "random");
- the camera (pan, tilt, roll, zoom on the UAV), the vehicle box's silhouette (the
  26-region table), its projection, area, clipping to the image and visible fraction;
- the motion blur from the optical axis' rate, the teacher's p (the Johnson/ACQUIRE
  transfer function of the resolvable cycles after contrast loss and blur) and the
  detector's probability;
- the detector: a miss with probability 1 - p_detect, centre and size jitter, one frame of
  latency (four draws a frame whatever the outcome, as in Rust);
- the observation, the reward, the step count, the time limit, and NEXT_STEP auto-reset
  into the next episode (seed ``episode_seed(root, index, k)`` as the Rust vector
  environment), with every initial draw of a new episode.

The ground truth the Rust step reports is kept too (``info()`` gives it as a dict with the
keys of ``aerotrack._aerotrack.Env.info()``). The scenarios ``rectilinear``/``normal``,
``vibration`` and ``robustness`` (the signal cut) and the ideal sensor are there as well,
for the test against Rust; the speed and direction disturbances and the S-curve are not.

The random source is injectable: ``rng`` is a factory ``seed -> generator`` with the
methods ``random()`` ([0, 1), 53 bits), ``uniform(a, b)`` and ``getrandbits(1)``;
``random.Random`` by default. ``python/tests/test_pure_python_env.py`` passes a port of
the Rust generator (rand_pcg's Pcg64Mcg and rand's samplers) and checks the whole step,
noise included, against the Rust environment. The only other difference from Rust is the
platform's ``math`` functions where Rust calls the ``libm`` crate or its own series (the
camera's sine and cosine in degrees, the vehicle's small turns), which can differ in the
last bit.
"""

from __future__ import annotations

import math
import random
from math import atan2, cos, exp, log, pi, sin, sqrt

PI = pi
TAU = 2.0 * pi
MASK64 = (1 << 64) - 1

# The paper's world (aerotrack_sim::SimConfig::default and the built-in scenarios).
DT = 0.1
EPISODE_STEPS = 400
WIDTH, HEIGHT = 1024, 768
HALF_X, HALF_Y = WIDTH / 2.0, HEIGHT / 2.0
ZOOM_MIN, ZOOM_MAX = 1.0, 400.0
LENS_K = 8.0
FOCAL_PER_ZOOM = HALF_X / LENS_K
TILT_MIN, TILT_MAX, ROLL_MAX = -90.0, 0.0, 30.0
INITIAL_ZOOM, ALPHA, BETA = 50.0, 50.0, 5.0
BOX_LENGTH, BOX_WIDTH, BOX_HEIGHT = 4.5, 1.8, 1.5
SPAWN_HALF = 2000.0
# vehicle
NOMINAL_SPEED, MAX_SPEED, MAX_ACCEL = 12.0, 25.0, 3.0
MAX_TURN_RATE = math.radians(25.0)
MAX_TURN_ACCEL = math.radians(30.0)
RANDOM_SIGMA_DEG_S, RANDOM_TAU = 8.0, 4.0
# UAV
ALTITUDE, STANDOFF_MIN, STANDOFF_MAX = 300.0, 200.0, 450.0
ORBIT_MIN_DEG_S, ORBIT_MAX_DEG_S = 0.5, 2.0
UAV_TAU, POSITION_GAIN, UAV_MAX_SPEED = 2.0, 0.2, 30.0
GUST_SIGMA, GUST_TAU, GUST_CLAMP = 1.0, 3.0, 4.0
# vibration (sigma 0 except in the "vibration" scenario)
VIBRATION_TAU, VIBRATION_CLAMP = 0.3, 4.0
# detector
JITTER, DETECT_N50 = 0.05, 2.5
# teacher
N50, E0, E1 = 20.375, 2.7, 0.7
VISIBILITY_KM, TURBULENCE_URAD, EXPOSURE_S = 23.0, 10.0, 0.0008
# reward
REWARD_M, REWARD_N = 0.1, 0.1
MIN_DEPTH = 1e-9

# Derived constants, computed as the Rust code computes them.
DV_MAX = MAX_ACCEL * DT
DR_MAX = MAX_TURN_ACCEL * DT
OU_A = exp(-DT / RANDOM_TAU)
OU_B = math.radians(RANDOM_SIGMA_DEG_S) * sqrt(1.0 - OU_A * OU_A)
UAV_LAG = -math.expm1(-DT / UAV_TAU)
GUST_A = exp(-DT / GUST_TAU)
GUST_B = GUST_SIGMA * sqrt(1.0 - GUST_A * GUST_A)
GUST_BOUND = GUST_CLAMP * GUST_SIGMA
LN_N50 = log(N50)
LN_DETECT_N50 = log(DETECT_N50)
EXTINCTION = 3.912 / (VISIBILITY_KM * 1000.0)
TURBULENCE_RAD = TURBULENCE_URAD * 1e-6
HALF_L, HALF_W, HALF_H = 0.5 * BOX_LENGTH, 0.5 * BOX_WIDTH, 0.5 * BOX_HEIGHT
IMAGE_W, IMAGE_H, IMAGE_AREA = 2.0 * HALF_X, 2.0 * HALF_Y, 4.0 * HALF_X * HALF_Y

# Scenario name -> (random motion?, vibration sigma in degrees, signal cut [start, end) or None).
SCENARIOS = {
    "random": (True, 0.0, None),
    "rectilinear": (False, 0.0, None),
    "normal": (False, 0.0, None),
    "vibration": (False, 0.1, None),
    "robustness": (True, 0.0, (100, 120)),
}

# Signs (along, left, up) of the box's corners: bottom front-left, front-right, rear-right,
# rear-left, then the top face in the same order.
CORNER_SIGNS = (
    (1.0, 1.0, -1.0),
    (1.0, -1.0, -1.0),
    (-1.0, -1.0, -1.0),
    (-1.0, 1.0, -1.0),
    (1.0, 1.0, 1.0),
    (1.0, -1.0, 1.0),
    (-1.0, -1.0, 1.0),
    (-1.0, 1.0, 1.0),
)

# The box's silhouette (corners in cyclic order) seen from each region around it, indexed
# by the region code (bits 0/1: behind/ahead along the heading, 2/3: right/left, 4/5:
# below/above); empty for impossible codes and the inside (Schmalstieg & Tobler, 1999).
SILHOUETTE = (
    (),
    (2, 3, 7, 6),
    (0, 1, 5, 4),
    (),
    (1, 2, 6, 5),
    (1, 2, 3, 7, 6, 5),
    (0, 1, 2, 6, 5, 4),
    (),
    (0, 3, 7, 4),
    (0, 3, 2, 6, 7, 4),
    (0, 1, 5, 4, 7, 3),
    (),
    (),
    (),
    (),
    (),
    (0, 1, 2, 3),
    (0, 1, 2, 6, 7, 3),
    (0, 3, 2, 1, 5, 4),
    (),
    (0, 1, 5, 6, 2, 3),
    (0, 1, 5, 6, 7, 3),
    (0, 3, 2, 6, 5, 4),
    (),
    (0, 1, 2, 3, 7, 4),
    (0, 1, 2, 6, 7, 4),
    (1, 2, 3, 7, 4, 5),
    (),
    (),
    (),
    (),
    (),
    (4, 5, 6, 7),
    (2, 3, 7, 4, 5, 6),
    (0, 1, 5, 6, 7, 4),
    (),
    (1, 2, 6, 7, 4, 5),
    (1, 2, 3, 7, 4, 5),
    (0, 1, 2, 6, 7, 4),
    (),
    (0, 3, 7, 6, 5, 4),
    (0, 3, 2, 6, 5, 4),
    (0, 1, 5, 6, 7, 3),
)


def splitmix64(z):
    """The SplitMix64 finaliser on a 64-bit integer."""
    z = (z + 0x9E3779B97F4A7C15) & MASK64
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & MASK64
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & MASK64
    return z ^ (z >> 31)


def derive_seed(root, stream):
    """The seed of sub-stream ``stream`` of ``root`` (aerotrack_sim::seed::derive_seed)."""
    return splitmix64(splitmix64(root) ^ splitmix64((stream + 0x5851F42D4C957F2D) & MASK64))


def episode_seed(root, index, episode):
    """The seed of episode ``episode`` of environment ``index`` under ``root``."""
    return derive_seed(derive_seed(root, index), episode)


# The streams of one episode seed (aerotrack_sim::seed::stream).
INIT, VEHICLE, UAV, VIBRATION, SENSOR = 1, 2, 3, 4, 5


def normal_pair(uniform01):
    """Two independent standard normals by Marsaglia's polar method from ``uniform01()``."""
    while True:
        u = uniform01() * 2.0 - 1.0
        v = uniform01() * 2.0 - 1.0
        s = u * u + v * v
        if 0.0 < s < 1.0:
            f = sqrt(-2.0 * log(s) / s)
            return u * f, v * f


def wrap_angle(a):
    """Radians into (-pi, pi]."""
    if -PI < a <= PI:
        return a
    w = (a + PI) % TAU - PI
    if w <= -PI:
        return w + TAU
    if w > PI:
        return w - TAU
    return w


def wrap_deg(a):
    """Degrees into (-180, 180]."""
    if -180.0 < a <= 180.0:
        return a
    if 180.0 < a <= 540.0:
        return a - 360.0
    if -540.0 < a <= -180.0:
        return a + 360.0
    r = a % 360.0
    return r - 360.0 if r > 180.0 else r


def polygon_area(poly):
    """Shoelace area of a list of (x, y)."""
    px, py = poly[-1]
    twice = 0.0
    for x, y in poly:
        twice += px * y - py * x
        px, py = x, y
    return 0.5 * abs(twice)


# (coordinate, sign, limit) of the image's edges: sign * p[coordinate] <= limit inside.
CLIP_EDGES = ((0, 1.0, HALF_X), (0, -1.0, HALF_X), (1, 1.0, HALF_Y), (1, -1.0, HALF_Y))


def clip_to_image(poly):
    """Sutherland-Hodgman against x <= w/2, x >= -w/2, y <= h/2, y >= -h/2."""
    for axis, sign, limit in CLIP_EDGES:
        if not poly:
            return poly
        out = []
        s = poly[-1]
        ds = (s[axis] if sign > 0.0 else -s[axis]) - limit
        for e in poly:
            de = (e[axis] if sign > 0.0 else -e[axis]) - limit
            if de <= 0.0:
                if ds > 0.0:
                    t = ds / (ds - de)
                    out.append((s[0] + (e[0] - s[0]) * t, s[1] + (e[1] - s[1]) * t))
                out.append(e)
            elif ds <= 0.0:
                t = ds / (ds - de)
                out.append((s[0] + (e[0] - s[0]) * t, s[1] + (e[1] - s[1]) * t))
            s, ds = e, de
        poly = out
    return poly


def ttpf(ratio, ln_ratio, e):
    """The transfer probability (N/N50)^E / (1 + (N/N50)^E) given ln(N/N50) and E."""
    if ratio >= 1.0:
        return 1.0 / (1.0 + exp(-e * ln_ratio))
    t = exp(e * ln_ratio)
    return t / (1.0 + t)


class PurePythonEnv:
    """One environment: ``reset(seed)`` and ``step(action)`` -> (observation, reward,
    truncated), the action four indices in 0..=4; auto-resets NEXT_STEP into episode k + 1
    of ``episode_seed(root, index, k + 1)`` (built at episode 0 of ``(root, index)``)."""

    __slots__ = (
        "bearing",
        "bsc",
        "bss",
        "bx",
        "by",
        "cut",
        "dx",
        "dy",
        "ended",
        "episode",
        "episode_steps",
        "gx",
        "gy",
        "heading",
        "ideal",
        "index",
        "obs",
        "orbit",
        "ou",
        "pan",
        "pending",
        "pfx",
        "pfy",
        "pfz",
        "r_sensor",
        "r_uav",
        "r_vehicle",
        "r_vib",
        "random_motion",
        "rng",
        "roll",
        "root",
        "seed",
        "speed",
        "standoff",
        "steps",
        "tilt",
        "time",
        "truth",
        "turn",
        "uvx",
        "uvy",
        "ux",
        "uy",
        "vib_a",
        "vib_b",
        "vib_bound",
        "vib_r",
        "vib_sigma",
        "vib_t",
        "vx",
        "vy",
        "zoom",
    )

    def __init__(
        self,
        root=0,
        index=0,
        scenario="random",
        sensor="default",
        episode_steps=EPISODE_STEPS,
        rng=random.Random,
    ):
        if scenario not in SCENARIOS:
            raise ValueError(f"scenario: expected one of {sorted(SCENARIOS)}, got {scenario!r}")
        if sensor not in ("default", "ideal"):
            raise ValueError(f"sensor: expected 'default' or 'ideal', got {sensor!r}")
        self.rng = rng
        self.root, self.index, self.episode = root, index, 0
        self.episode_steps = episode_steps
        self.random_motion, sigma, self.cut = SCENARIOS[scenario]
        self.vib_sigma = sigma
        self.vib_a = exp(-DT / VIBRATION_TAU)
        self.vib_b = sigma * sqrt(1.0 - self.vib_a * self.vib_a)
        self.vib_bound = VIBRATION_CLAMP * sigma
        self.ideal = sensor == "ideal"
        self.reset(episode_seed(root, index, 0))

    def reset(self, seed):
        """Starts the episode of ``seed``: the vehicle anywhere in the spawn square, the UAV
        on its standoff, the camera at the initial zoom aimed at the vehicle; returns the
        first observation."""
        rng = self.rng
        self.seed, self.steps, self.ended = seed, 0, False
        init = rng(derive_seed(seed, INIT))
        rv = self.r_vehicle = rng(derive_seed(seed, VEHICLE))
        ru = self.r_uav = rng(derive_seed(seed, UAV))
        rb = self.r_vib = rng(derive_seed(seed, VIBRATION))
        self.r_sensor = rng(derive_seed(seed, SENSOR))

        # the vehicle
        vx = init.uniform(-SPAWN_HALF, SPAWN_HALF)
        vy = init.uniform(-SPAWN_HALF, SPAWN_HALF)
        heading = wrap_angle(init.uniform(-PI, PI))
        self.vx, self.vy, self.heading = vx, vy, heading
        self.speed, self.turn, self.time = NOMINAL_SPEED, 0.0, 0.0
        rad_sigma = math.radians(RANDOM_SIGMA_DEG_S)
        self.ou = rad_sigma * normal_pair(rv.random)[0] if self.random_motion else 0.0
        dx, dy = cos(heading), sin(heading)
        self.dx, self.dy = dx, dy

        # the UAV
        r = ru.random
        bearing = PI - TAU * r()
        standoff = STANDOFF_MIN + (STANDOFF_MAX - STANDOFF_MIN) * r()
        rate = math.radians(ORBIT_MIN_DEG_S + (ORBIT_MAX_DEG_S - ORBIT_MIN_DEG_S) * r())
        orbit = rate if ru.getrandbits(1) else -rate
        gx, gy = normal_pair(r)
        gx, gy = gx * GUST_SIGMA, gy * GUST_SIGMA
        g2 = gx * gx + gy * gy
        if g2 > GUST_BOUND * GUST_BOUND:
            g = sqrt(g2)
            gx, gy = GUST_BOUND * (gx / g), GUST_BOUND * (gy / g)
        bx, by = cos(bearing), sin(bearing)
        ox, oy = bx * standoff, by * standoff
        uvx = dx * NOMINAL_SPEED + -oy * orbit
        uvy = dy * NOMINAL_SPEED + ox * orbit
        v2 = uvx * uvx + uvy * uvy
        if v2 > UAV_MAX_SPEED * UAV_MAX_SPEED:
            v = sqrt(v2)
            uvx, uvy = UAV_MAX_SPEED * (uvx / v), UAV_MAX_SPEED * (uvy / v)
        self.ux, self.uy, self.uvx, self.uvy = vx + ox, vy + oy, uvx, uvy
        self.bx, self.by, self.bearing, self.standoff, self.orbit = bx, by, bearing, standoff, orbit
        self.bsc, self.bss = cos(orbit * DT), sin(orbit * DT)
        self.gx, self.gy = gx, gy

        # the vibration, from its stationary distribution
        sigma = self.vib_sigma
        if sigma > 0.0:
            t, rr = normal_pair(rb.random)
            bound = self.vib_bound
            self.vib_t = min(max(t * sigma, -bound), bound)
            self.vib_r = min(max(rr * sigma, -bound), bound)
        else:
            self.vib_t = self.vib_r = 0.0

        # the camera aimed at the vehicle's centroid
        ddx, ddy, ddz = vx - self.ux, vy - self.uy, HALF_H - ALTITUDE
        horizontal = sqrt(ddx * ddx + ddy * ddy)
        pan = math.degrees(atan2(ddy, ddx)) if horizontal > 0.0 else 0.0
        tilt = math.degrees(atan2(ddz, horizontal))
        self.pan = wrap_deg(pan)
        self.tilt = min(max(tilt, TILT_MIN), TILT_MAX)
        self.roll, self.zoom = 0.0, INITIAL_ZOOM
        # the optical axis of this frame, so the first frame has no slew blur
        p = math.radians(self.pan)
        t = math.radians(min(max(self.tilt + self.vib_t, -90.0), 90.0))
        ct = cos(t)
        self.pfx, self.pfy, self.pfz = ct * cos(p), ct * sin(p), sin(t)
        self.pending = None
        return self._frame(True)

    def step(self, action):
        """Applies ``action`` (four indices in 0..=4: pitch, yaw, roll, zoom), advances the
        world by dt and returns (observation, reward, truncated)."""
        if self.ended:
            self.episode += 1
            return self.reset(episode_seed(self.root, self.index, self.episode)), 0.0, False

        # the gimbal: angles by alpha*a/z_{t-1}, then the zoom by beta*a
        a0, a1, a2, a3 = action
        k = ALPHA / self.zoom
        tilt = self.tilt + k * (a0 - 2)
        self.tilt = TILT_MIN if tilt < TILT_MIN else TILT_MAX if tilt > TILT_MAX else tilt
        pan = self.pan + k * (a1 - 2)
        self.pan = pan if -180.0 < pan <= 180.0 else wrap_deg(pan)
        roll = self.roll + k * (a2 - 2)
        self.roll = -ROLL_MAX if roll < -ROLL_MAX else ROLL_MAX if roll > ROLL_MAX else roll
        zoom = self.zoom + BETA * (a3 - 2)
        self.zoom = ZOOM_MIN if zoom < ZOOM_MIN else ZOOM_MAX if zoom > ZOOM_MAX else zoom

        # the vehicle: turn-rate command, slew limits, the exact arc of the step
        if self.random_motion:
            self.ou = ou = OU_A * self.ou + OU_B * normal_pair(self.r_vehicle.random)[0]
            command = (
                -MAX_TURN_RATE
                if ou < -MAX_TURN_RATE
                else MAX_TURN_RATE
                if ou > MAX_TURN_RATE
                else ou
            )
        else:
            command = 0.0
        v0 = self.speed
        dv = NOMINAL_SPEED - v0
        v1 = v0 + (-DV_MAX if dv < -DV_MAX else DV_MAX if dv > DV_MAX else dv)
        v1 = 0.0 if v1 < 0.0 else MAX_SPEED if v1 > MAX_SPEED else v1
        r0 = self.turn
        dr = command - r0
        r1 = r0 + (-DR_MAX if dr < -DR_MAX else DR_MAX if dr > DR_MAX else dr)
        r1 = -MAX_TURN_RATE if r1 < -MAX_TURN_RATE else MAX_TURN_RATE if r1 > MAX_TURN_RATE else r1
        half_turn = 0.25 * (r0 + r1) * DT
        ch, sh = cos(half_turn), sin(half_turn)
        sinc = sh / half_turn if half_turn else 1.0
        dx, dy = self.dx, self.dy
        chord = 0.5 * (v0 + v1) * DT * sinc
        vx = self.vx + (dx * ch - dy * sh) * chord
        vy = self.vy + (dx * sh + dy * ch) * chord
        cf, sf = ch * ch - sh * sh, 2.0 * ch * sh
        scale = 1.5 - 0.5 * (cf * cf + sf * sf) * (dx * dx + dy * dy)
        dx, dy = (dx * cf - dy * sf) * scale, (dx * sf + dy * cf) * scale
        heading = self.heading + 2.0 * half_turn
        self.heading = heading if -PI < heading <= PI else wrap_angle(heading)
        self.vx, self.vy, self.dx, self.dy = vx, vy, dx, dy
        self.speed, self.turn = v1, r1
        self.time += DT

        # the UAV: orbit, velocity command, lag, speed limit, gust, move
        bx, by = self.bx, self.by
        c, s = self.bsc, self.bss
        scale = 1.5 - 0.5 * (c * c + s * s) * (bx * bx + by * by)
        bx, by = (bx * c - by * s) * scale, (bx * s + by * c) * scale
        self.bx, self.by = bx, by
        bearing = self.bearing + self.orbit * DT
        self.bearing = bearing if -PI < bearing <= PI else wrap_angle(bearing)
        standoff, orbit = self.standoff, self.orbit
        ox, oy = bx * standoff, by * standoff
        ux, uy = self.ux, self.uy
        cx = dx * v1 + -oy * orbit + (vx + ox - ux) * POSITION_GAIN
        cy = dy * v1 + ox * orbit + (vy + oy - uy) * POSITION_GAIN
        uvx, uvy = self.uvx, self.uvy
        uvx += (cx - uvx) * UAV_LAG
        uvy += (cy - uvy) * UAV_LAG
        v2 = uvx * uvx + uvy * uvy
        if v2 > UAV_MAX_SPEED * UAV_MAX_SPEED:
            v = sqrt(v2)
            uvx, uvy = UAV_MAX_SPEED * (uvx / v), UAV_MAX_SPEED * (uvy / v)
        nx, ny = normal_pair(self.r_uav.random)
        gx = self.gx * GUST_A + nx * GUST_B
        gy = self.gy * GUST_A + ny * GUST_B
        g2 = gx * gx + gy * gy
        if g2 > GUST_BOUND * GUST_BOUND:
            g = sqrt(g2)
            gx, gy = GUST_BOUND * (gx / g), GUST_BOUND * (gy / g)
        self.gx, self.gy = gx, gy
        self.ux, self.uy = ux + (uvx + gx) * DT, uy + (uvy + gy) * DT
        self.uvx, self.uvy = uvx, uvy

        # the gimbal vibration
        if self.vib_sigma > 0.0:
            nt, nr = normal_pair(self.r_vib.random)
            bound, a, b = self.vib_bound, self.vib_a, self.vib_b
            self.vib_t = min(max(self.vib_t * a + nt * b, -bound), bound)
            self.vib_r = min(max(self.vib_r * a + nr * b, -bound), bound)
        self.steps += 1

        obs = self._frame(False)
        if obs[4] > 0.5:
            reward = REWARD_M * self.truth[3] - REWARD_N * sqrt(obs[0] * obs[0] + obs[1] * obs[1])
        else:
            reward = -REWARD_N
        truncated = self.ended = self.steps >= self.episode_steps
        return obs, reward, truncated

    def _frame(self, at_reset):
        """Renders the current frame: camera, box projection, blur, teacher, detector,
        observation (into ``self.obs``) and the truth (into ``self.truth``)."""
        # the actual camera: the command plus the vibration
        pan, zoom = self.pan, self.zoom
        tilt = self.tilt + self.vib_t
        tilt = -90.0 if tilt < -90.0 else 90.0 if tilt > 90.0 else tilt
        roll = self.roll + self.vib_r
        p, t = math.radians(pan), math.radians(tilt)
        sp, cp, st, ct = sin(p), cos(p), sin(t), cos(t)
        if roll:
            rr = math.radians(roll)
            sr, cr = sin(rr), cos(rr)
        else:
            sr, cr = 0.0, 1.0
        fx, fy, fz = ct * cp, ct * sp, st
        d0x, d0y, d0z = st * cp, st * sp, -ct
        rx, ry, rz = cr * sp + sr * d0x, cr * -cp + sr * d0y, sr * d0z
        dnx, dny, dnz = -sr * sp + cr * d0x, -sr * -cp + cr * d0y, cr * d0z
        focal = FOCAL_PER_ZOOM * zoom

        # the vehicle's centroid in the camera
        vx, vy, dx, dy = self.vx, self.vy, self.dx, self.dy
        ux, uy = self.ux, self.uy
        wx, wy, wz = vx - ux, vy - uy, HALF_H - ALTITUDE
        ccx = wx * rx + wy * ry + wz * rz
        ccy = wx * dnx + wy * dny + wz * dnz
        ccz = wx * fx + wy * fy + wz * fz
        if ccz > MIN_DEPTH:
            kk = focal / ccz
            centre = (ccx * kk, ccy * kk)
            visible = abs(centre[0]) <= HALF_X and abs(centre[1]) <= HALF_Y
        else:
            centre, visible = None, False

        # the box's silhouette from the camera's region around it, projected and clipped
        area = full = fraction = 0.0
        bbox = None
        lx = -wx * dx + -wy * dy
        ly = -wx * -dy + -wy * dx
        lz = -wz
        code = (
            (lx < -HALF_L)
            | (lx > HALF_L) << 1
            | (ly < -HALF_W) << 2
            | (ly > HALF_W) << 3
            | (lz < -HALF_H) << 4
            | (lz > HALF_H) << 5
        )
        silhouette = SILHOUETTE[code] if code < len(SILHOUETTE) else ()
        if silhouette:
            ax, ay = dx * HALF_L, dy * HALF_L
            a0 = (ax * rx + ay * ry, ax * dnx + ay * dny, ax * fx + ay * fy)
            ax, ay = -dy * HALF_W, dx * HALF_W
            a1 = (ax * rx + ay * ry, ax * dnx + ay * dny, ax * fx + ay * fy)
            a2 = (HALF_H * rz, HALF_H * dnz, HALF_H * fz)
            min_depth = ccz - abs(a0[2]) - abs(a1[2]) - abs(a2[2])
            if min_depth > MIN_DEPTH:
                hull: list[tuple[float, float]] = []
                for i in silhouette:
                    s0, s1, s2 = CORNER_SIGNS[i]
                    qz = ccz + a0[2] * s0 + a1[2] * s1 + a2[2] * s2
                    if not qz > MIN_DEPTH:
                        hull = []  # a corner behind the camera: no box
                        break
                    kq = focal / qz
                    hull.append(
                        (
                            (ccx + a0[0] * s0 + a1[0] * s1 + a2[0] * s2) * kq,
                            (ccy + a0[1] * s0 + a1[1] * s1 + a2[1] * s2) * kq,
                        )
                    )
                full = polygon_area(hull) if hull else 0.0
                if full > 0.0:
                    xs = [q[0] for q in hull]
                    ys = [q[1] for q in hull]
                    lo_x, hi_x, lo_y, hi_y = min(xs), max(xs), min(ys), max(ys)
                    if lo_x >= -HALF_X and lo_y >= -HALF_Y and hi_x <= HALF_X and hi_y <= HALF_Y:
                        area, fraction = full, 1.0
                        bbox = (lo_x, lo_y, hi_x, hi_y)
                    else:
                        clipped = clip_to_image(hull)
                        a = polygon_area(clipped) if clipped else 0.0
                        if a > 0.0:
                            area = a
                            fraction = min(max(a / full, 0.0), 1.0)
                            xs = [q[0] for q in clipped]
                            ys = [q[1] for q in clipped]
                            bbox = (min(xs), min(ys), max(xs), max(ys))
                else:
                    full = 0.0

        # motion blur from the optical axis' rate over the exposure
        ex, ey, ez = fx - self.pfx, fy - self.pfy, fz - self.pfz
        rate = sqrt(ex * ex + ey * ey + ez * ez) / DT
        self.pfx, self.pfy, self.pfz = fx, fy, fz
        range_m = sqrt(wx * wx + wy * wy + wz * wz)
        blur = rate * EXPOSURE_S * focal

        # the teacher's p and the detector's probability from the resolvable cycles
        teacher = detect = 0.0
        if full > 0.0:
            turb = TURBULENCE_RAD * focal
            n = (
                0.5
                * sqrt(full)
                * exp(-EXTINCTION * range_m)
                / sqrt(1.0 + (turb * turb + blur * blur))
            )
            if n > 0.0 and fraction > 0.0:
                ln_n = log(n)
                ratio = n / N50
                teacher = min(max(ttpf(ratio, ln_n - LN_N50, E0 + E1 * ratio) * fraction, 0.0), 1.0)
                ratio = n / DETECT_N50
                detect = min(
                    max(ttpf(ratio, ln_n - LN_DETECT_N50, E0 + E1 * ratio) * fraction, 0.0), 1.0
                )

        # the aspect: the UAV's bearing from the vehicle relative to its heading
        tx, ty = -wx, -wy
        aspect = math.degrees(atan2(dx * ty - dy * tx, dx * tx + dy * ty))
        if aspect <= -180.0:
            aspect = 180.0

        # the detector: a miss, jitter, one frame of latency
        if self.ideal:
            # (visible implies a centre)
            report = (centre[0], centre[1], area) if visible and centre is not None else None
        else:
            r = self.r_sensor.random
            u = r()
            jx, jy = normal_pair(r)
            js = normal_pair(r)[0]
            now = None
            if bbox is not None and u < detect:
                lo_x, lo_y, hi_x, hi_y = bbox
                x = 0.5 * (lo_x + hi_x) + jx * (hi_x - lo_x) * JITTER
                y = 0.5 * (lo_y + hi_y) + jy * (hi_y - lo_y) * JITTER
                k = 1.0 + JITTER * js
                k = k if k > 0.0 else 0.0
                now = (
                    -HALF_X if x < -HALF_X else HALF_X if x > HALF_X else x,
                    -HALF_Y if y < -HALF_Y else HALF_Y if y > HALF_Y else y,
                    area * k * k,
                )
            if at_reset:
                report = now
            else:
                report = self.pending
            self.pending = now
        cut = self.cut is not None and not at_reset and self.cut[0] <= self.steps < self.cut[1]
        zf = zoom / ZOOM_MAX
        if report is not None and not cut:
            obs = [report[0] / IMAGE_W, report[1] / IMAGE_H, zf, report[2] / IMAGE_AREA, 1.0]
        else:
            obs = [0.0, 0.0, zf, 0.0, 0.0]
        self.obs = obs
        self.truth = (
            centre,
            visible,
            area,
            teacher,
            range_m,
            aspect,
            tilt,
            roll,
            focal,
            cut,
            fraction,
        )
        return obs

    def info(self):
        """The ground truth of the latest frame, with the keys of the Rust ``Env.info()``."""
        centre, visible, area, teacher, range_m, aspect, tilt, roll, focal, cut, _ = self.truth
        cle = sqrt(centre[0] * centre[0] + centre[1] * centre[1]) if centre is not None else None
        return {
            "step": self.steps,
            "visible": visible,
            "detected": self.obs[4] > 0.5,
            "signal_cut": cut,
            "centre_px": centre,
            "cle_px": cle,
            "cle_deg": math.degrees(math.atan(cle / focal)) if cle is not None else None,
            "area_px": area,
            "teacher_p": teacher,
            "reward_p": teacher,
            "range_m": range_m,
            "aspect_deg": aspect,
            "camera": (self.pan, tilt, roll, self.zoom),
            "commanded": (self.pan, self.tilt, self.roll, self.zoom),
            "zoom": self.zoom,
            "uav_position": (self.ux, self.uy, ALTITUDE),
            "uav_velocity": (self.uvx + self.gx, self.uvy + self.gy, 0.0),
            "vehicle_position": (self.vx, self.vy, HALF_H),
            "vehicle_velocity": (self.dx * self.speed, self.dy * self.speed),
            "vehicle_heading_rad": self.heading,
        }
